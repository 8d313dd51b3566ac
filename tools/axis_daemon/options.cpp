#include "options.hpp"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string_view>

namespace axisd {
namespace {

bool to_double(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0';
}
bool to_int(const char* s, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < -1000000000L || v > 1000000000L) return false;
  out = static_cast<int>(v);
  return true;
}

}  // namespace

void print_help() {
  const Options d;
  std::printf(
      "usage: axisd [OPTIONS]\n"
      "\n"
      "The axis firmware's Linux build: one axis (the firmware's tick, the CAN setpoint protocol of\n"
      "docs/protocol.md) at 1 kHz with the shipped parameters, taking setpoints from a CAN interface, and driving\n"
      "either the simulated plant in process (--drive sim) or a CiA 402 servo drive in cyclic synchronous torque\n"
      "mode on its own CAN interface (--drive cia402; docs/cia402.md; tools/sim-drive is a simulated one).\n"
      "Stop it with SIGINT or SIGTERM (exit status 0).\n"
      "\n"
      "options:\n"
      "  --iface IFACE          CAN interface of the setpoint protocol; none: no bus at all (real time only, for\n"
      "                         benchmarks of the loop's timing: bench/rt_bench.py) [default %s]\n"
      "  --node N               node id, 1..63 [default %d]\n"
      "  --lockstep             deterministic lock-step: time advances only by broadcast SYNC frames (id 0x001,\n"
      "                         DLC 0: one tick, DLC 2: uint16 ticks); after each SYNC's ticks the node sends one\n"
      "                         STATUS and MOTION pair. Default: real time, an absolute clock_nanosleep loop\n"
      "  --duration S           real time: stop after S seconds (0: run until signalled) [default 0]\n"
      "  --poll-budget N        frames handled at most per period, and for at most a fifth of the period before\n"
      "                         the tick and until 70 %% of it after; the rest wait in the socket queue, so a\n"
      "                         flood costs frames, never the tick [default %d]\n"
      "  --rx-buffer BYTES      the CAN socket's receive buffer (SO_RCVBUF; the kernel doubles it, capped by\n"
      "                         net.core.rmem_max): frames beyond the budget wait there [default: the kernel's]\n"
      "  --compensator K        none | conventional | kubo | proposed | proposed-sampled [default %s]\n"
      "  --initial-position M   sim: the plant's position at start, m [default 0]\n"
      "  --drive KIND           sim | cia402 [default %s]\n"
      "  --drive-delay-ticks N  sim: transport delay of the simulated drive, 0..8 ticks (1 models the CAN path of\n"
      "                         a CiA 402 drive; the stability certificate takes it) [default %d]\n"
      "  --drive-rated-torque-mN MN  sim: round each command to per mille of this rated torque, as RPDO1 and\n"
      "                         a CiA 402 drive do (sim-drive's default 10000: 0.01 N); 0: exact [default %d]\n"
      "  --drive-iface IFACE    cia402: the drive's CAN interface; must differ from --iface (the setpoint\n"
      "                         protocol's ids overlap CANopen's, docs/cia402.md) [default %s]\n"
      "  --drive-node N         cia402: the drive's CANopen node id, 1..127 [default %d]\n"
      "  --tpdo-window-us US    cia402, real time: the tick waits this long after SYNC for the drive's TPDO(s);\n"
      "                         a cycle without it counts as missed (2 in a row: fault) [default %d]\n"
      "  --drive-reaction R     cia402: zero-torque | quick-stop, what the master makes the drive do on a fault\n"
      "                         [default %s]\n"
      "  --drive-velocity-tpdo  cia402: map velocity actual value (0x606C) into TPDO2 (default: TPDO1 only)\n"
      "  --drive-heartbeat-ms MS  cia402: the drive's heartbeat producer time, written to 0x1017 [default %d]\n"
      "  --drive-consumer-ms MS   cia402: the master's timeout for that heartbeat, > producer time [default %d]\n"
      "  --status-rate HZ       STATUS/MOTION rate at start (parameter status_rate_hz) [default %d]\n"
      "  --setpoint-timeout MS  parameter setpoint_timeout_ms at start (0: off) [default %d]\n"
      "  --no-rt                do not try SCHED_FIFO and mlockall (real-time mode tries both and warns when\n"
      "                         not permitted)\n"
      "  --stats-json FILE      at exit (and on SIGUSR1, while running: to stderr without this option) write\n"
      "                         statistics: ticks, late ticks, lateness (mean, p99, max), overruns, frames, drops, "
      "the\n"
      "                         drive's counters and state, and the\n"
      "                         setpoint-to-first-tick latency of every MOVE (median, p99, max; us and ticks)\n"
      "  --quiet                no start-up line on stderr\n"
      "  -h, --help             this text\n"
      "\n"
      "exit status: 0 stopped by a signal or --duration; 1 usage error; 4 CAN interface error\n",
      d.iface.c_str(), d.node, d.poll_budget, d.compensator.c_str(), d.drive.c_str(), d.drive_delay_ticks,
      d.drive_rated_torque_mN, d.drive_iface.c_str(), d.drive_node, d.tpdo_window_us, d.drive_reaction.c_str(),
      d.drive_heartbeat_ms, d.drive_consumer_ms, d.status_rate_hz, d.setpoint_timeout_ms);
}

bool parse(int argc, char** argv, Options& o, std::string& error, bool& help) {
  help = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    auto value = [&](const char*& v) {
      if (i + 1 >= argc) {
        error = std::string(a) + " needs a value";
        return false;
      }
      v = argv[++i];
      return true;
    };
    const char* v = nullptr;
    if (a == "-h" || a == "--help") {
      help = true;
      return true;
    } else if (a == "--lockstep") {
      o.lockstep = true;
    } else if (a == "--no-rt") {
      o.realtime_priority = false;
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--iface") {
      if (!value(v)) return false;
      o.iface = v;
    } else if (a == "--node") {
      if (!value(v)) return false;
      if (!to_int(v, o.node) || o.node < 1 || o.node > 63) {
        error = "--node must be an integer in 1..63";
        return false;
      }
    } else if (a == "--duration") {
      if (!value(v)) return false;
      if (!to_double(v, o.duration_s) || !(o.duration_s >= 0.0)) {
        error = "--duration must be a number of seconds >= 0";
        return false;
      }
    } else if (a == "--poll-budget") {
      if (!value(v)) return false;
      if (!to_int(v, o.poll_budget) || o.poll_budget < 1 || o.poll_budget > 100000) {
        error = "--poll-budget must be an integer in 1..100000";
        return false;
      }
    } else if (a == "--rx-buffer") {
      if (!value(v)) return false;
      if (!to_int(v, o.rx_buffer_bytes) || o.rx_buffer_bytes < 1024 || o.rx_buffer_bytes > 256 * 1024 * 1024) {
        error = "--rx-buffer must be a number of bytes in 1024..268435456";
        return false;
      }
    } else if (a == "--compensator") {
      if (!value(v)) return false;
      o.compensator = v;
      if (o.compensator != "none" && o.compensator != "conventional" && o.compensator != "kubo" &&
          o.compensator != "proposed" && o.compensator != "proposed-sampled") {
        error = "--compensator must be none, conventional, kubo, proposed or proposed-sampled";
        return false;
      }
    } else if (a == "--initial-position") {
      if (!value(v)) return false;
      if (!to_double(v, o.initial_position_m) || !(o.initial_position_m > -1e3 && o.initial_position_m < 1e3)) {
        error = "--initial-position must be a position in m, |x| < 1000";
        return false;
      }
    } else if (a == "--status-rate") {
      if (!value(v)) return false;
      if (!to_int(v, o.status_rate_hz) || o.status_rate_hz < 0 || o.status_rate_hz > 1000) {
        error = "--status-rate must be an integer in 0..1000 Hz";
        return false;
      }
    } else if (a == "--setpoint-timeout") {
      if (!value(v)) return false;
      if (!to_int(v, o.setpoint_timeout_ms) || o.setpoint_timeout_ms < 0 || o.setpoint_timeout_ms > 60000) {
        error = "--setpoint-timeout must be an integer in 0..60000 ms";
        return false;
      }
    } else if (a == "--drive") {
      if (!value(v)) return false;
      o.drive = v;
      if (o.drive != "sim" && o.drive != "cia402") {
        error = "--drive must be sim or cia402";
        return false;
      }
    } else if (a == "--drive-delay-ticks") {
      if (!value(v)) return false;
      if (!to_int(v, o.drive_delay_ticks) || o.drive_delay_ticks < 0 || o.drive_delay_ticks > 8) {
        error = "--drive-delay-ticks must be an integer in 0..8";
        return false;
      }
    } else if (a == "--drive-rated-torque-mN") {
      if (!value(v)) return false;
      if (!to_int(v, o.drive_rated_torque_mN) || o.drive_rated_torque_mN < 0) {
        error = "--drive-rated-torque-mN must be an integer >= 0 (mN; 0: exact commands)";
        return false;
      }
    } else if (a == "--drive-iface") {
      if (!value(v)) return false;
      o.drive_iface = v;
    } else if (a == "--drive-node") {
      if (!value(v)) return false;
      if (!to_int(v, o.drive_node) || o.drive_node < 1 || o.drive_node > 127) {
        error = "--drive-node must be an integer in 1..127";
        return false;
      }
    } else if (a == "--tpdo-window-us") {
      if (!value(v)) return false;
      if (!to_int(v, o.tpdo_window_us) || o.tpdo_window_us < 10 || o.tpdo_window_us > 100000) {
        error = "--tpdo-window-us must be an integer in 10..100000";
        return false;
      }
    } else if (a == "--drive-reaction") {
      if (!value(v)) return false;
      o.drive_reaction = v;
      if (o.drive_reaction != "zero-torque" && o.drive_reaction != "quick-stop") {
        error = "--drive-reaction must be zero-torque or quick-stop";
        return false;
      }
    } else if (a == "--drive-velocity-tpdo") {
      o.drive_velocity_tpdo = true;
    } else if (a == "--drive-heartbeat-ms") {
      if (!value(v)) return false;
      if (!to_int(v, o.drive_heartbeat_ms) || o.drive_heartbeat_ms < 1 || o.drive_heartbeat_ms > 10000) {
        error = "--drive-heartbeat-ms must be an integer in 1..10000";
        return false;
      }
    } else if (a == "--drive-consumer-ms") {
      if (!value(v)) return false;
      if (!to_int(v, o.drive_consumer_ms) || o.drive_consumer_ms < 2 || o.drive_consumer_ms > 60000) {
        error = "--drive-consumer-ms must be an integer in 2..60000";
        return false;
      }
    } else if (a == "--stats-json") {
      if (!value(v)) return false;
      o.stats_json = v;
    } else {
      error = "unknown option " + std::string(a) + " (see --help)";
      return false;
    }
  }
  if (o.iface == "none" && o.lockstep) {
    error = "--iface none has no SYNC frames: it runs in real time only (not with --lockstep)";
    return false;
  }
  if (o.drive == "cia402" && o.drive_iface == o.iface) {
    error =
        "--drive-iface must differ from --iface: the drive has its own bus (the setpoint protocol's ids "
        "overlap CANopen's; docs/cia402.md)";
    return false;
  }
  if (o.drive_consumer_ms <= o.drive_heartbeat_ms) {
    error = "--drive-consumer-ms must be longer than --drive-heartbeat-ms";
    return false;
  }
  return true;
}

}  // namespace axisd
