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
  // The drive backend: "sim" (the simulated plant in process) or "cia402" (a CiA 402 drive over CAN).
  std::string drive = "sim";
  int drive_delay_ticks = 0;      // sim: the transport delay the simulated drive adds (0..8 ticks)
  int drive_rated_torque_mN = 0;  // sim: round commands to per mille of this rated torque, as over CAN (0: off)
  // sim: "" the paper's plant with the shipped parameters; "x" or "y": that axis of the XY stage with the plant and
  // parameters `axis-sim track` gives it (tools/axis_sim/track_run.hpp stage_axis_setup; docs/tracking.md)
  std::string stage_axis;
  std::string drive_iface = "vcan1";           // cia402: the drive's CAN interface (its own bus: docs/cia402.md)
  int drive_node = 1;                          // cia402: the drive's CANopen node id, 1..127
  int tpdo_window_us = 500;                    // cia402, real time: how long after SYNC the tick waits for the TPDO(s)
  std::string drive_reaction = "zero-torque";  // cia402: zero-torque | quick-stop on a fault
  bool drive_velocity_tpdo = false;            // cia402: map velocity actual value into TPDO2
  int drive_heartbeat_ms = 100;                // cia402: the drive's heartbeat producer time (0x1017)
  int drive_consumer_ms = 250;                 // cia402: the master's heartbeat timeout for the drive
};

// Parses argv; on error returns false with a message in `error`. `help` is set for --help/-h.
bool parse(int argc, char** argv, Options& o, std::string& error, bool& help);
void print_help();

}  // namespace axisd
