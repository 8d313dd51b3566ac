#include "sim_drive_options.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <string_view>

// axis-sim's parameter table (set_parameter, parameter_help): the same names, units and defaults.
#include "../axis_sim/options.hpp"
#include "../axis_sim/track_run.hpp"

namespace sim_drive {
namespace {

// The axis-sim parameters that describe the plant and the encoder: the ones a drive has.
constexpr const char* kPlantParameters[] = {
    "J",
    "B",
    "fs",
    "fs-pos",
    "fs-neg",
    "fc",
    "fc-pos",
    "fc-neg",
    "stribeck-velocity",
    "friction-position-ripple",
    "friction-position-period",
    "friction-time-variation",
    "friction-time-period",
    "sim-step",
    "encoder-resolution",
    // The plant model (8/10): rigid or two-mass, and the disturbances (axis-sim's names).
    "plant",
    "motor-share",
    "resonance-hz",
    "damping-ratio",
    "encoder-side",
    "cogging",
    "cogging-period",
    "torque-noise",
    "load-step",
    "load-step-time",
    "load-random",
    "load-random-bandwidth",
    "disturbance-seed",
};

bool is_plant_parameter(std::string_view name) {
  for (const char* p : kPlantParameters) {
    if (name == p) return true;
  }
  return false;
}

constexpr const char* kValuedOptions[] = {
    "iface",
    "node",
    "period-us",
    "initial-position-m",
    "duration",
    "poll-budget",
    "rated-torque-mN",
    "max-torque-permille",
    "heartbeat-ms",
    "polarity",
    "quick-stop-option",
    "fault-after-syncs",
    "fault-code",
    "drop-tpdo-after-syncs",
    "drop-tpdo-count",
    "tpdo-delay-us",
    "tpdo-delay-syncs",
    "abort-sdo",
    "refuse-mode-10",
    "log",
    "stats-json",
    "stage-axis",
};

bool is_valued_option(std::string_view name) {
  for (const char* p : kValuedOptions) {
    if (name == p) return true;
  }
  return false;
}

bool to_double(const std::string& s, double& out) {
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size() && std::isfinite(out);
}

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%0*X", digits, v);
  return b;
}

std::vector<std::string> words(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> w;
  std::string s;
  while (in >> s) w.push_back(s);
  return w;
}

bool parse_refusal(const std::string& s, sim_hal::ModeRefusal& out) {
  if (s == "readback") {
    out = sim_hal::ModeRefusal::readback;
  } else if (s == "abort") {
    out = sim_hal::ModeRefusal::abort;
  } else if (s == "off" || s == "none") {
    out = sim_hal::ModeRefusal::none;
  } else {
    return false;
  }
  return true;
}

}  // namespace

bool parse_uint(const std::string& s, std::uint64_t max, std::uint64_t& out) {
  if (s.empty() || s[0] == '-' || s[0] == '+') return false;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(s.c_str(), &end, 0);
  if (errno != 0 || end != s.c_str() + s.size() || v > max) return false;
  out = v;
  return true;
}

bool parse_abort_spec(const std::string& s, SdoAbortSpec& out) {
  const auto colon = s.find(':');
  const auto eq = s.find('=');
  if (colon == std::string::npos || eq == std::string::npos || eq < colon) return false;
  std::uint64_t index = 0, sub = 0, code = 0;
  const std::string sub_text = s.substr(colon + 1, eq - colon - 1);
  if (!parse_uint(s.substr(0, colon), 0xFFFF, index)) return false;
  if (sub_text == "*") {
    sub = 0xFF;
  } else {
    // The subindex is hex as in "0x6060:00" (CANopen's usual index:subindex notation).
    const std::string t = sub_text.rfind("0x", 0) == 0 ? sub_text : "0x" + sub_text;
    if (!parse_uint(t, 0xFF, sub)) return false;
  }
  if (!parse_uint(s.substr(eq + 1), 0xFFFFFFFFULL, code)) return false;
  out = {static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub), static_cast<std::uint32_t>(code)};
  return true;
}

void print_help() {
  const Options d;
  std::printf(
      "usage: sim-drive [OPTIONS]\n"
      "\n"
      "A simulated CiA 402 servo drive (CANopen node, cyclic synchronous torque, mode 10) on a CAN interface, with\n"
      "the paper's plant (Eq. 22, stick-slip friction) inside: what `axisd --drive cia402` boots and closes its loop\n"
      "through. NMT slave (boot-up message at start), expedited SDO server, PDOs as the master maps them (the\n"
      "power-on mappings are deliberately not a CST master's), heartbeat producer, EMCY, the CiA 402 state machine.\n"
      "Per SYNC: (a) synchronous RPDO data takes effect, (b) the state machine steps, (c) position and velocity are\n"
      "sampled and the synchronous TPDOs sent, (d) the plant advances with the torque (one period of transport "
      "delay).\n"
      "Stop it with SIGINT, SIGTERM or the stdin command `quit` (exit status 0).\n"
      "\n"
      "options:\n"
      "  --iface IFACE                 CAN interface [default %s]\n"
      "  --node N                      CANopen node id, 1..127 [default %d]\n"
      "  --lockstep                    the plant advances exactly one period per SYNC and the node's time (heartbeat,\n"
      "                                delays) is the SYNC count (deterministic); before SYNCs flow (no SYNC for\n"
      "                                100 ms) the heartbeat runs on the wall clock. Default: real time, the plant\n"
      "                                advances by the measured time between SYNCs, clamped to 4 periods\n"
      "  --period-us US                the SYNC period, us [default %u]\n"
      "  --initial-position-m M        the plant's position at power-on, m [default 0]\n"
      "  --duration S                  stop after S seconds of wall time (0: run until stopped) [default 0]\n"
      "  --poll-budget N               frames handled at most per loop iteration [default %d]\n"
      "\n"
      "object defaults (the master may change them by SDO):\n"
      "  --rated-torque-mN MN          0x6076 motor rated torque, mN (linear motor): 1 per mille = MN/1000 mN\n"
      "                                [default %u]\n"
      "  --max-torque-permille P       0x6072 max torque, per mille of 0x6076 [default %u]\n"
      "  --heartbeat-ms MS             0x1017 producer heartbeat time, ms (0: off) [default %u]\n"
      "  --polarity P                  0x607E: 0x80 position (and torque) negated, 0x40 velocity negated [default 0]\n"
      "  --quick-stop-option Q         0x605A, 0..8: 0 coast; 1..4 brake at max torque until v = 0, then switch on\n"
      "                                disabled; 5..8 brake and stay in quick stop active [default %d]\n"
      "\n"
      "the plant and the encoder (axis-sim's parameters, same names and defaults; the drive applies the force\n"
      "0x6071 * 0x6076 / 1e6 N directly, so axis-sim's Kt does not apply here):\n",
      d.iface.c_str(), d.node, d.period_us, d.poll_budget, d.rated_torque_mN, d.max_torque_permille, d.heartbeat_ms,
      d.quick_stop_option);
  std::istringstream help(axis_sim::parameter_help());
  std::string line;
  while (std::getline(help, line)) {
    const auto b = line.find("--");
    if (b == std::string::npos) continue;
    const auto e = line.find(' ', b);
    if (is_plant_parameter(line.substr(b + 2, e - b - 2))) std::printf("%s\n", line.c_str());
  }
  std::printf(
      "\n"
      "  --stage-axis AXIS             x | y: that axis of the XY stage (sim_hal/xy_stage.hpp) with exactly the\n"
      "                                plant (mass, friction, encoder) `axis-sim track` and `axisd --stage-axis`\n"
      "                                give it, instead of the plant parameters above (not with them)\n"
      "\n"
      "fault injection at start (and at run time through stdin, below):\n"
      "  --no-heartbeat                send no heartbeat (the boot-up message is still sent)\n"
      "  --fault-after-syncs N         after the N-th SYNC raise a drive fault: state fault, statusword bit 3,\n"
      "                                0x603F = the code, EMCY with it [default: never]\n"
      "  --fault-code CODE             the EMCY error code of that fault [default 0x%04X]\n"
      "  --drop-tpdo-after-syncs N     after the N-th SYNC drop TPDOs [default: never]\n"
      "  --drop-tpdo-count K           ... the next K TPDO frames (0: all from then on) [default 0]\n"
      "  --tpdo-delay-us US            hold every TPDO this long (real time) [default 0]\n"
      "  --tpdo-delay-syncs N          hold every TPDO until N SYNCs later (lock-step) [default 0]\n"
      "  --sdo-silent                  answer no SDO request\n"
      "  --abort-sdo IDX:SUB=CODE      abort reads and writes of this object with CODE, e.g. 0x6060:00=0x06090030\n"
      "                                (SUB in hex, * for every subindex); repeatable, at most %zu\n"
      "  --refuse-mode-10 HOW          readback: 0x6060 = 10 acknowledged but 0x6061 keeps the old mode;\n"
      "                                abort: 0x6060 = 10 aborted with 0x06090030 [default: accepted]\n"
      "\n"
      "output:\n"
      "  --log FILE                    CSV, one line per SYNC: sync,position_counts,velocity_counts_per_s,\n"
      "                                applied_force_N,statusword\n"
      "  --stats-json FILE             at exit: frames in and out per kind, SYNCs, fault-injection counts\n"
      "  --quiet                       no start-up line on stderr\n"
      "  -h, --help                    this text\n"
      "\n"
      "%s"
      "\n"
      "exit status: 0 stopped (signal, --duration, quit); 1 usage error; 4 CAN interface error\n",
      d.fault_code, sim_hal::Cia402DriveNode::kMaxSdoAborts, command_help());
}

const char* command_help() {
  return "stdin commands (one per line; each answered on stdout by one line, \"ok ...\" or \"error: ...\"):\n"
         "  heartbeat off | heartbeat on   stop / resume the heartbeat\n"
         "  fault CODE                     raise a drive fault with this EMCY error code (e.g. fault 0x2310)\n"
         "  drop-tpdo N | all | off        drop the next N TPDO frames / all of them / stop dropping\n"
         "  tpdo-delay-us N                hold every TPDO N us (0: off)\n"
         "  tpdo-delay-syncs N             hold every TPDO until N SYNCs later (0: off)\n"
         "  sdo silent | sdo normal        stop / resume answering SDO requests\n"
         "  abort-sdo IDX:SUB=CODE | abort-sdo clear   abort an object's SDO access with CODE / no more\n"
         "  refuse-mode-10 readback | abort | off      refuse 0x6060 = 10 (see --refuse-mode-10) / accept it\n"
         "  status                         one line: NMT state, CiA 402 state, statusword, position, SYNCs\n"
         "  help                           this list\n"
         "  quit                           stop (exit status 0)\n";
}

bool parse(int argc, char** argv, Options& o, std::string& error, bool& help) {
  help = false;
  bool plant_given = false;
  for (int i = 1; i < argc; ++i) {
    std::string name = argv[i];
    std::string value;
    bool has_value = false;
    if (name == "-h" || name == "--help") {
      help = true;
      return true;
    }
    if (name.rfind("--", 0) != 0) {
      error = "unexpected argument '" + name + "' (see sim-drive --help)";
      return false;
    }
    name = name.substr(2);
    if (const auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.resize(eq);
      has_value = true;
    }
    // Flags.
    if (name == "lockstep" || name == "no-heartbeat" || name == "sdo-silent" || name == "quiet") {
      if (has_value) {
        error = "--" + name + " takes no value";
        return false;
      }
      if (name == "lockstep") o.lockstep = true;
      if (name == "no-heartbeat") o.no_heartbeat = true;
      if (name == "sdo-silent") o.sdo_silent = true;
      if (name == "quiet") o.quiet = true;
      continue;
    }
    if (!is_valued_option(name) && !is_plant_parameter(name)) {
      error = "unknown option --" + name + " (see sim-drive --help)";
      return false;
    }
    if (!has_value) {
      if (i + 1 >= argc) {
        error = "--" + name + " needs a value";
        return false;
      }
      value = argv[++i];
    }
    std::uint64_t u = 0;
    auto uint_option = [&](std::uint64_t lo, std::uint64_t hi, const char* what) {
      if (!parse_uint(value, hi, u) || u < lo) {
        error = "--" + name + " must be " + what;
        return false;
      }
      return true;
    };
    if (name == "iface") {
      o.iface = value;
    } else if (name == "node") {
      if (!uint_option(1, 127, "an integer in 1..127")) return false;
      o.node = static_cast<int>(u);
    } else if (name == "period-us") {
      if (!uint_option(100, 1000000, "a period in us, 100..1000000")) return false;
      o.period_us = static_cast<std::uint32_t>(u);
    } else if (name == "initial-position-m") {
      if (!to_double(value, o.initial_position_m) || std::abs(o.initial_position_m) > 1e3) {
        error = "--initial-position-m must be a position in m";
        return false;
      }
    } else if (name == "duration") {
      if (!to_double(value, o.duration_s) || o.duration_s < 0.0) {
        error = "--duration must be a number of seconds >= 0";
        return false;
      }
    } else if (name == "poll-budget") {
      if (!uint_option(1, 100000, "an integer in 1..100000")) return false;
      o.poll_budget = static_cast<int>(u);
    } else if (name == "rated-torque-mN") {
      if (!uint_option(1, 0xFFFFFFFFULL, "an integer in 1..4294967295 (mN)")) return false;
      o.rated_torque_mN = static_cast<std::uint32_t>(u);
    } else if (name == "max-torque-permille") {
      if (!uint_option(0, 0xFFFF, "an integer in 0..65535")) return false;
      o.max_torque_permille = static_cast<std::uint16_t>(u);
    } else if (name == "heartbeat-ms") {
      if (!uint_option(0, 0xFFFF, "an integer in 0..65535 (ms)")) return false;
      o.heartbeat_ms = static_cast<std::uint16_t>(u);
    } else if (name == "polarity") {
      if (!parse_uint(value, 0xFF, u) || (u & ~0xC0ULL) != 0) {
        error = "--polarity must be 0, 0x40, 0x80 or 0xC0";
        return false;
      }
      o.polarity = static_cast<std::uint8_t>(u);
    } else if (name == "quick-stop-option") {
      if (!uint_option(0, 8, "an integer in 0..8")) return false;
      o.quick_stop_option = static_cast<std::int16_t>(u);
    } else if (name == "fault-after-syncs") {
      if (!uint_option(0, 1ULL << 62, "a number of SYNCs >= 0")) return false;
      o.fault_after_syncs = static_cast<std::int64_t>(u);
    } else if (name == "fault-code") {
      if (!uint_option(0, 0xFFFF, "an EMCY error code, 0..0xFFFF")) return false;
      o.fault_code = static_cast<std::uint16_t>(u);
    } else if (name == "drop-tpdo-after-syncs") {
      if (!uint_option(0, 1ULL << 62, "a number of SYNCs >= 0")) return false;
      o.drop_tpdo_after_syncs = static_cast<std::int64_t>(u);
    } else if (name == "drop-tpdo-count") {
      if (!uint_option(0, 0xFFFFFFFFULL, "a number of frames >= 0")) return false;
      o.drop_tpdo_count = static_cast<std::uint32_t>(u);
    } else if (name == "tpdo-delay-us") {
      if (!uint_option(0, 10'000'000, "a delay in us, 0..10000000")) return false;
      o.tpdo_delay_us = static_cast<std::uint32_t>(u);
    } else if (name == "tpdo-delay-syncs") {
      if (!uint_option(0, 10000, "a number of SYNCs, 0..10000")) return false;
      o.tpdo_delay_syncs = static_cast<std::uint32_t>(u);
    } else if (name == "abort-sdo") {
      SdoAbortSpec a;
      if (!parse_abort_spec(value, a)) {
        error = "--abort-sdo must be INDEX:SUB=CODE, e.g. 0x6060:00=0x06090030";
        return false;
      }
      if (o.sdo_aborts.size() >= sim_hal::Cia402DriveNode::kMaxSdoAborts) {
        error = "--abort-sdo given more than " + std::to_string(sim_hal::Cia402DriveNode::kMaxSdoAborts) + " times";
        return false;
      }
      o.sdo_aborts.push_back(a);
    } else if (name == "refuse-mode-10") {
      if (!parse_refusal(value, o.refuse_mode_10) || o.refuse_mode_10 == sim_hal::ModeRefusal::none) {
        error = "--refuse-mode-10 must be readback or abort";
        return false;
      }
    } else if (name == "log") {
      o.log = value;
    } else if (name == "stats-json") {
      o.stats_json = value;
    } else if (name == "stage-axis") {
      if (value != "x" && value != "y") {
        error = "--stage-axis must be x or y";
        return false;
      }
      o.stage_axis = value;
    } else if (is_plant_parameter(name)) {
      plant_given = true;
      if (auto err = axis_sim::set_parameter(o.sim, name, value); !err.empty()) {
        error = "--" + err;
        return false;
      }
    } else {
      error = "unknown option --" + name + " (see sim-drive --help)";
      return false;
    }
  }
  if (!o.stage_axis.empty()) {
    if (plant_given) {
      error = "--stage-axis is the XY stage axis's plant: not with the plant parameters";
      return false;
    }
    try {
      const axis_sim::StageAxisSetup s = axis_sim::stage_axis_setup(axis_sim::TrackConfig{}, o.stage_axis[0]);
      o.stage_plant = s.plant;
      o.stage_model = s.model;
      o.sim.encoder_resolution_m = s.drive.metres_per_count;
    } catch (const std::invalid_argument& e) {
      error = std::string("--stage-axis: ") + e.what();
      return false;
    }
  }
  if (!(o.sim.encoder_resolution_m > 0.0)) {
    error = "--encoder-resolution must be > 0";
    return false;
  }
  if (!(o.sim.plant.J_kg > 0.0)) {
    error = "--J must be > 0";
    return false;
  }
  if (const std::string why = axis_sim::check(o.sim); !why.empty()) {
    error = why;
    return false;
  }
  return true;
}

sim_hal::Cia402DriveConfig to_config(const Options& o) {
  sim_hal::Cia402DriveConfig c;
  c.node_id = static_cast<std::uint8_t>(o.node);
  c.period_us = o.period_us;
  c.time_base = o.lockstep ? sim_hal::TimeBase::sync_count : sim_hal::TimeBase::caller;
  c.watch_sync = !o.lockstep;  // lock-step: the host pauses SYNCs at will, no lost master
  c.plant = o.stage_axis.empty() ? o.sim.plant : o.stage_plant;
  c.plant.Kt = 1.0;  // the drive applies a force: the command is in N
  c.plant_model = o.stage_axis.empty() ? axis_sim::plant_model(o.sim) : o.stage_model;
  c.metres_per_count = o.sim.encoder_resolution_m;
  c.initial_position_m = o.initial_position_m;
  c.rated_torque_mN = o.rated_torque_mN;
  c.max_torque_permille = o.max_torque_permille;
  c.heartbeat_ms = o.heartbeat_ms;
  c.polarity = o.polarity;
  c.quick_stop_option = o.quick_stop_option;
  return c;
}

std::string run_command(sim_hal::Cia402DriveNode& node, const std::string& line, bool& quit) {
  const auto w = words(line.substr(0, line.find('#')));
  if (w.empty()) return {};
  const std::string& c = w[0];
  auto arg = [&](std::size_t i) { return i < w.size() ? w[i] : std::string(); };
  std::uint64_t u = 0;
  if (w.size() > 2) return "error: too many words in '" + line + "' (see help)";
  if (c == "quit" || c == "exit") {
    quit = true;
    return "ok quit";
  }
  if (c == "help") return command_help();
  if (c == "status") {
    char b[256];
    std::snprintf(b, sizeof b,
                  "status nmt=%s state=%s statusword=0x%04X position_counts=%d velocity_counts_per_s=%d "
                  "error_code=0x%04X syncs=%llu",
                  hal::canopen::to_string(node.nmt_state()), hal::cia402::to_string(node.state()), node.statusword(),
                  node.position_counts(), node.velocity_counts_per_s(), node.error_code(),
                  static_cast<unsigned long long>(node.counters().syncs));
    return b;
  }
  if (c == "heartbeat" && (arg(1) == "on" || arg(1) == "off")) {
    node.set_heartbeat_enabled(arg(1) == "on");
    return "ok heartbeat " + arg(1);
  }
  if (c == "fault") {
    if (!parse_uint(arg(1), 0xFFFF, u)) return "error: fault needs an EMCY error code 0..0xFFFF, e.g. fault 0x2310";
    node.raise_fault(static_cast<std::uint16_t>(u));
    return "ok fault " + hex(static_cast<std::uint32_t>(u), 4);
  }
  if (c == "drop-tpdo") {
    if (arg(1) == "all") {
      node.set_drop_all_tpdos(true);
      return "ok drop-tpdo all";
    }
    if (arg(1) == "off") {
      node.set_drop_all_tpdos(false);
      node.drop_tpdos(0);
      return "ok drop-tpdo off";
    }
    if (!parse_uint(arg(1), 0xFFFFFFFFULL, u)) return "error: drop-tpdo needs N, all or off";
    node.drop_tpdos(static_cast<std::uint32_t>(u));
    return "ok drop-tpdo " + std::to_string(u);
  }
  if (c == "tpdo-delay-us") {
    if (!parse_uint(arg(1), 10'000'000, u)) return "error: tpdo-delay-us needs 0..10000000";
    node.set_tpdo_delay_us(static_cast<std::uint32_t>(u));
    return "ok tpdo-delay-us " + std::to_string(u);
  }
  if (c == "tpdo-delay-syncs") {
    if (!parse_uint(arg(1), 10000, u)) return "error: tpdo-delay-syncs needs 0..10000";
    node.set_tpdo_delay_syncs(static_cast<std::uint32_t>(u));
    return "ok tpdo-delay-syncs " + std::to_string(u);
  }
  if (c == "sdo" && (arg(1) == "silent" || arg(1) == "normal")) {
    node.set_sdo_silent(arg(1) == "silent");
    return "ok sdo " + arg(1);
  }
  if (c == "abort-sdo") {
    if (arg(1) == "clear") {
      node.clear_sdo_aborts();
      return "ok abort-sdo clear";
    }
    SdoAbortSpec a;
    if (!parse_abort_spec(arg(1), a))
      return "error: abort-sdo needs INDEX:SUB=CODE (e.g. 0x6060:00=0x06090030) or clear";
    if (!node.add_sdo_abort(a.index, a.subindex, a.code)) return "error: too many aborts (abort-sdo clear first)";
    return "ok abort-sdo " + arg(1);
  }
  if (c == "refuse-mode-10") {
    sim_hal::ModeRefusal m{};
    if (!parse_refusal(arg(1), m)) return "error: refuse-mode-10 needs readback, abort or off";
    node.set_mode_refusal(m);
    return std::string("ok refuse-mode-10 ") + sim_hal::to_string(m);
  }
  return "error: unknown command '" + line + "' (see help)";
}

}  // namespace sim_drive
