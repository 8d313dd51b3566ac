// axisd's command line (see `axisd --help`).
#pragma once

#include <cstdint>
#include <string>

namespace axisd {

struct Options {
  std::string iface = "vcan0";
  int node = 1;
  bool lockstep = false;    // time advances by SYNC frames only (deterministic; for tests)
  double duration_s = 0.0;  // real time: stop after this long (0: until SIGINT/SIGTERM)
  int poll_budget = 64;     // frames handled at most per tick (real time) or per poll (lock-step)
  int rx_buffer_bytes = 0;  // SO_RCVBUF of the CAN socket (0: the kernel's default)
  std::string compensator = "proposed-sampled";
  double initial_position_m = 0.0;
  int status_rate_hz = 100;
  int setpoint_timeout_ms = 1000;
  bool realtime_priority = true;  // try SCHED_FIFO and mlockall
  std::string stats_json;         // write statistics here at exit
  bool quiet = false;
};

// Parses argv; on error returns false with a message in `error`. `help` is set for --help/-h.
bool parse(int argc, char** argv, Options& o, std::string& error, bool& help);
void print_help();

}  // namespace axisd
