#include "options.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <stdexcept>
#include <vector>

#include "cli_help.hpp"

namespace axisd {
namespace {

bool to_double(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0';
}
bool to_int(const std::string& s, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || v < -1000000000L || v > 1000000000L) return false;
  out = static_cast<int>(v);
  return true;
}

// A value refused by its option's check, with the option's documented message.
struct BadValue : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The command line (CLI11): the options, their help and their checks. The checks run as each option is read
// (trigger_on_parse), so that the first bad value on the command line is the one reported, as before CLI11.
void build(CLI::App& app, Options& o) {
  const Options d;
  tools_common::configure_app(app, 25);
  app.description(
      "The axis firmware's Linux build: one axis (the firmware's tick, the CAN setpoint protocol of\n"
      "docs/protocol.md) at 1 kHz with the shipped parameters, taking setpoints from a CAN interface, and driving\n"
      "either the simulated plant in process (--drive sim) or a CiA 402 servo drive in cyclic synchronous torque\n"
      "mode on its own CAN interface (--drive cia402; docs/cia402.md; tools/sim-drive is a simulated one).\n"
      "Stop it with SIGINT or SIGTERM (exit status 0). Values as --name VALUE or --name=VALUE.\n");
  app.footer("exit status: 0 stopped by a signal or --duration; 1 usage error; 4 CAN interface error");
  using Check = std::function<bool(const std::string&)>;
  const auto valued = [&app](const char* name, const char* value_name, const std::string& help, Check check,
                             const char* message) {
    app.add_option_function<std::string>(
           name,
           [check, message](const std::string& v) {
             if (!check(v)) throw BadValue(message);
           },
           help)
        ->type_name(value_name)
        ->trigger_on_parse();
  };
  const auto text = [](std::string& field) {
    return [&field](const std::string& v) {
      field = v;
      return true;
    };
  };
  const auto integer = [](int& field, int lo, int hi) {
    return [&field, lo, hi](const std::string& v) { return to_int(v, field) && field >= lo && field <= hi; };
  };
  const auto one_of = [](std::string& field, std::vector<std::string> names) {
    return [&field, names](const std::string& v) {
      field = v;
      for (const auto& n : names) {
        if (v == n) return true;
      }
      return false;
    };
  };
  const std::string dflt = " [default ";
  valued("--iface", "IFACE",
         "CAN interface of the setpoint protocol; none: no bus at all (real time only, for benchmarks of the loop's "
         "timing: bench/rt_bench.py)" +
             dflt + d.iface + "]",
         text(o.iface), "");
  valued("--node", "N", "node id, 1..63" + dflt + std::to_string(d.node) + "]", integer(o.node, 1, 63),
         "--node must be an integer in 1..63");
  app.add_flag("--lockstep", o.lockstep,
               "deterministic lock-step: time advances only by broadcast SYNC frames (id 0x001, DLC 0: one tick, DLC "
               "2: uint16 ticks); after each SYNC's ticks the node sends one STATUS and MOTION pair. Default: real "
               "time, an absolute clock_nanosleep loop");
  valued(
      "--duration", "S", "real time: stop after S seconds (0: run until signalled) [default 0]",
      [&o](const std::string& v) { return to_double(v, o.duration_s) && o.duration_s >= 0.0; },
      "--duration must be a number of seconds >= 0");
  valued("--poll-budget", "N",
         "frames handled at most per period, and for at most a fifth of the period before the tick and until 70 % "
         "of it after; the rest wait in the socket queue, so a flood costs frames, never the tick" +
             dflt + std::to_string(d.poll_budget) + "]",
         integer(o.poll_budget, 1, 100000), "--poll-budget must be an integer in 1..100000");
  valued("--rx-buffer", "BYTES",
         "the CAN socket's receive buffer (SO_RCVBUF; the kernel doubles it, capped by net.core.rmem_max): frames "
         "beyond the budget wait there [default: the kernel's]",
         integer(o.rx_buffer_bytes, 1024, 256 * 1024 * 1024),
         "--rx-buffer must be a number of bytes in 1024..268435456");
  valued("--compensator", "K", "none | conventional | kubo | proposed | proposed-sampled" + dflt + d.compensator + "]",
         one_of(o.compensator, {"none", "conventional", "kubo", "proposed", "proposed-sampled"}),
         "--compensator must be none, conventional, kubo, proposed or proposed-sampled");
  valued(
      "--initial-position", "M", "sim: the plant's position at start, m [default 0]",
      [&o](const std::string& v) {
        return to_double(v, o.initial_position_m) && o.initial_position_m > -1e3 && o.initial_position_m < 1e3;
      },
      "--initial-position must be a position in m, |x| < 1000");
  valued("--drive", "KIND", "sim | cia402" + dflt + d.drive + "]", one_of(o.drive, {"sim", "cia402"}),
         "--drive must be sim or cia402");
  valued("--drive-delay-ticks", "N",
         "sim: transport delay of the simulated drive, 0..8 ticks (1 models the CAN path of a CiA 402 drive; the "
         "stability certificate takes it)" +
             dflt + std::to_string(d.drive_delay_ticks) + "]",
         integer(o.drive_delay_ticks, 0, 8), "--drive-delay-ticks must be an integer in 0..8");
  valued("--drive-rated-torque-mN", "MN",
         "sim: round each command to per mille of this rated torque, as RPDO1 and a CiA 402 drive do (sim-drive's "
         "default 10000: 0.01 N); 0: exact" +
             dflt + std::to_string(d.drive_rated_torque_mN) + "]",
         integer(o.drive_rated_torque_mN, 0, 1000000000),
         "--drive-rated-torque-mN must be an integer >= 0 (mN; 0: exact commands)");
  valued("--stage-axis", "AXIS",
         "x | y, run that axis of the XY stage (sim_hal/xy_stage.hpp) with exactly the parameters `axis-sim track` "
         "gives it (gains scaled with the axis's mass, the compensator's forces with its friction, the feed-forward "
         "from its J and B; --compensator as given), instead of the shipped parameters; sim: with that axis's plant "
         "too; cia402: the drive is `sim-drive --stage-axis` of the same axis (tools/hil --track); for axisctl "
         "track's comparison with axis-sim track (docs/tracking.md \"Over CAN\")",
         one_of(o.stage_axis, {"x", "y"}), "--stage-axis must be x or y");
  valued("--drive-iface", "IFACE",
         "cia402: the drive's CAN interface; must differ from --iface (the setpoint protocol's ids overlap "
         "CANopen's, docs/cia402.md)" +
             dflt + d.drive_iface + "]",
         text(o.drive_iface), "");
  valued("--drive-node", "N", "cia402: the drive's CANopen node id, 1..127" + dflt + std::to_string(d.drive_node) + "]",
         integer(o.drive_node, 1, 127), "--drive-node must be an integer in 1..127");
  valued("--tpdo-window-us", "US",
         "cia402, real time: the tick waits this long after SYNC for the drive's TPDO(s); a cycle without it counts "
         "as missed (2 in a row: fault)" +
             dflt + std::to_string(d.tpdo_window_us) + "]",
         integer(o.tpdo_window_us, 10, 100000), "--tpdo-window-us must be an integer in 10..100000");
  valued(
      "--drive-reaction", "R",
      "cia402: zero-torque | quick-stop, what the master makes the drive do on a fault" + dflt + d.drive_reaction + "]",
      one_of(o.drive_reaction, {"zero-torque", "quick-stop"}), "--drive-reaction must be zero-torque or quick-stop");
  app.add_flag("--drive-velocity-tpdo", o.drive_velocity_tpdo,
               "cia402: map velocity actual value (0x606C) into TPDO2 (default: TPDO1 only)");
  valued("--drive-heartbeat-ms", "MS",
         "cia402: the drive's heartbeat producer time, written to 0x1017" + dflt +
             std::to_string(d.drive_heartbeat_ms) + "]",
         integer(o.drive_heartbeat_ms, 1, 10000), "--drive-heartbeat-ms must be an integer in 1..10000");
  valued("--drive-consumer-ms", "MS",
         "cia402: the master's timeout for that heartbeat, > producer time" + dflt +
             std::to_string(d.drive_consumer_ms) + "]",
         integer(o.drive_consumer_ms, 2, 60000), "--drive-consumer-ms must be an integer in 2..60000");
  valued("--status-rate", "HZ",
         "STATUS/MOTION rate at start (parameter status_rate_hz)" + dflt + std::to_string(d.status_rate_hz) + "]",
         integer(o.status_rate_hz, 0, 1000), "--status-rate must be an integer in 0..1000 Hz");
  valued("--setpoint-timeout", "MS",
         "parameter setpoint_timeout_ms at start (0: off)" + dflt + std::to_string(d.setpoint_timeout_ms) + "]",
         integer(o.setpoint_timeout_ms, 0, 60000), "--setpoint-timeout must be an integer in 0..60000 ms");
  app.add_flag_callback(
      "--no-rt", [&o] { o.realtime_priority = false; },
      "do not try SCHED_FIFO and mlockall (real-time mode tries both and warns when not permitted)");
  valued("--stats-json", "FILE",
         "at exit (and on SIGUSR1, while running: to stderr without this option) write statistics: ticks, late "
         "ticks, lateness (mean, p99, max), overruns, frames, drops, the drive's counters and state, and the "
         "setpoint-to-first-tick latency of every MOVE (median, p99, max; us and ticks)",
         text(o.stats_json), "");
  app.add_flag("--quiet", o.quiet, "no start-up line on stderr");
}

}  // namespace

void print_help() {
  Options scratch;
  CLI::App app{"", "axisd"};
  build(app, scratch);
  std::fputs(app.help().c_str(), stdout);
}

bool parse(int argc, char** argv, Options& o, std::string& error, bool& help) {
  help = false;
  CLI::App app{"", "axisd"};
  build(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    help = true;
    return true;
  } catch (const BadValue& e) {
    error = e.what();
    return false;
  } catch (const CLI::ParseError& e) {
    error = tools_common::cli_error_text(e);
    return false;
  }
  if (const auto rest = app.remaining(); !rest.empty()) {
    error = "unknown option " + rest.front() + " (see --help)";
    return false;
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
  if (!o.stage_axis.empty() && o.initial_position_m != 0.0) {
    error = "--stage-axis starts the stage's axis at 0 (no --initial-position)";
    return false;
  }
  if (o.drive_consumer_ms <= o.drive_heartbeat_ms) {
    error = "--drive-consumer-ms must be longer than --drive-heartbeat-ms";
    return false;
  }
  return true;
}

}  // namespace axisd
