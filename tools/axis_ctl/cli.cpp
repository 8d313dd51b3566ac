#include "cli.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace axisctl {
namespace {

const char* const kExitText =
    "exit status:\n"
    "  0  success\n"
    "  1  usage error (unknown option, missing or malformed value)\n"
    "  2  refused by the axis: it answered ERROR (the code's name is printed; for 'rejected' also the rule the\n"
    "     parameter set broke)\n"
    "  3  timeout: no reply within --timeout, or a --wait that did not finish within --wait-timeout\n"
    "  4  CAN interface error (no CAN in the kernel, no such interface, down, permissions)\n"
    "  5  the axis faulted, or was disabled, while axisctl waited for it\n"
    "  6  the node speaks another protocol version (axisctl reads protocol_version before its first request)\n";

const OptionSpec* find_option(const std::vector<OptionSpec>& specs, const std::string& name) {
  for (const auto& o : specs) {
    if (name == o.name) return &o;
  }
  return nullptr;
}

std::string options_text(const std::vector<OptionSpec>& specs) {
  std::ostringstream out;
  for (const auto& o : specs) {
    std::string left = std::string("  --") + o.name;
    if (o.value_name != nullptr) left += std::string(" ") + o.value_name;
    out << left;
    if (left.size() < 24) {
      out << std::string(24 - left.size(), ' ');
    } else {
      out << "\n" << std::string(24, ' ');
    }
    // Word-wrapped to 120 columns, continuation lines under the first.
    std::istringstream words(o.help);
    std::string word;
    std::size_t column = 24;
    bool first = true;
    while (words >> word) {
      if (!first && column + 1 + word.size() > 120) {
        out << "\n" << std::string(24, ' ');
        column = 24;
        first = true;
      }
      if (!first) {
        out << ' ';
        column++;
      }
      out << word;
      column += word.size();
      first = false;
    }
    out << "\n";
  }
  return out.str();
}

void apply_global(GlobalOptions& g, const std::string& name, const std::string& value) {
  if (name == "iface") {
    if (value.empty()) throw UsageError("--iface needs an interface name");
    g.iface = value;
  } else if (name == "node") {
    const long long n = parse_integer(value, "--node");
    if (n < 1 || n > 63) throw UsageError("--node must be in 1..63");
    g.node = static_cast<int>(n);
  } else if (name == "timeout") {
    g.timeout_s = parse_number(value, "--timeout");
    if (g.timeout_s <= 0.0) throw UsageError("--timeout must be positive");
  } else if (name == "sync-ticks") {
    const long long n = parse_integer(value, "--sync-ticks");
    if (n < 1 || n > 65535) throw UsageError("--sync-ticks must be in 1..65535");
    g.sync_ticks = static_cast<int>(n);
  } else if (name == "lockstep") {
    g.lockstep = true;
  } else if (name == "json") {
    g.json = true;
  }
}

}  // namespace

const std::vector<OptionSpec>& global_options() {
  static const std::vector<OptionSpec> specs = {
      {"iface", "IFACE", "the CAN interface (default vcan0)"},
      {"node", "N", "the axis's node id, 1..63 (default 1)"},
      {"timeout", "S", "how long to wait for a reply, seconds (default 1)"},
      {"lockstep", nullptr,
       "the bus clock is driven by SYNC frames (axisd --lockstep): where time must pass, axisctl sends the SYNCs "
       "itself and waits for every node's STATUS+MOTION answer before the next"},
      {"sync-ticks", "N", "with --lockstep: ticks per SYNC while waiting or streaming (default 10)"},
      {"json", nullptr, "print JSON where the output is structured (status, get, set, params, move, xy-move)"},
      {"help", nullptr, "this text (also after a command: its own options)"},
  };
  return specs;
}

const std::vector<CommandSpec>& commands() {
  static const std::vector<OptionSpec> move_options = {
      {"counts", nullptr, "TARGET is in encoder counts (default: metres, converted with the node's metres_per_count)"},
      {"velocity", "MPS", "the move's velocity limit, m/s (default: the node's profile_velocity_mps)"},
      {"accel", "MPS2", "the move's acceleration limit, m/s^2 (default: the node's profile_acceleration_mps2)"},
      {"wait", nullptr, "wait until STATUS shows at-target with the profile inactive"},
      {"wait-timeout", "S", "with --wait: give up after S seconds (bus time with --lockstep; default 30)"},
  };
  static const std::vector<CommandSpec> specs = {
      {"enable", "", 0, 0, "enable the axis (it holds where it is); waits for the ACK or ERROR", "", {}},
      {"disable", "", 0, 0, "disable the axis (command 0); waits for the ACK or ERROR", "", {}},
      {"clear-fault", "", 0, 0, "clear a fault (the axis is then disabled); waits for the ACK or ERROR", "", {}},
      {"move", "TARGET", 1, 1, "a point-to-point move to TARGET (metres, or counts with --counts)",
       "The node generates a trapezoidal profile from its current setpoint. The limits travel in the MOVE frame in\n"
       "units of 1e-4 m/s (at most 6.5535 m/s) and 1e-3 m/s^2 (at most 65.535 m/s^2). With --wait, exit 5 if the axis\n"
       "faults or is disabled before it arrives, exit 3 after --wait-timeout.\n",
       move_options},
      {"xy-move",
       "X Y",
       2,
       2,
       "a coordinated straight-line move of two axes to (X, Y) (metres, or counts with --counts)",
       "Reads both positions (STATUS) and the path limits (--velocity/--accel, else the smaller of the two nodes'\n"
       "profile_velocity_mps and profile_acceleration_mps2), then gives each axis the limits scaled by\n"
       "|d_axis| / |d_path|, so that both trapezoids are scaled copies of the path's and arrive together, and sends\n"
       "both MOVEs. An axis that does not move gets no MOVE. --node is not used.\n",
       {{"x-node", "N", "the X axis's node (default 1)"},
        {"y-node", "N", "the Y axis's node (default 2)"},
        move_options[0],
        {"velocity", "MPS", "the path's velocity limit, m/s"},
        {"accel", "MPS2", "the path's acceleration limit, m/s^2"},
        {"wait", nullptr, "wait until both axes are at target"},
        move_options[4]}},
      {"get", "NAME|ID", 1, 1, "read one parameter (by name or numeric id) and print it with its unit", "", {}},
      {"set",
       "NAME VALUE",
       2,
       2,
       "write one parameter; prints the value the axis now has",
       "VALUE: an integer for i32 parameters, a number for f32 ones. compensator also takes none, conventional,\n"
       "kubo, proposed, proposed-sampled; timeout_action takes hold, disable, fault. A refused value (exit 2) changes\n"
       "nothing on the axis.\n",
       {}},
      {"params", "", 0, 0, "read every parameter of the table; a table with units, or JSON", "", {}},
      {"status",
       "",
       0,
       0,
       "wait for the node's next STATUS+MOTION pair and print it decoded",
       "Prints state and fault by name, the flags by name, the position in counts and metres, velocity (m/s), u and\n"
       "u_c (N) and the node's tick (low 16 bits). With --lockstep it sends one SYNC(1) to get the pair.\n",
       {}},
      {"stream",
       "",
       0,
       0,
       "STATUS+MOTION to CSV on stdout: a header line, then one row per pair",
       "Columns: host_time_s (seconds since the stream started, host clock), node, tick (the node's tick, low 16\n"
       "bits), state, fault (names), flags (the STATUS flags byte as an integer: 1 profile_active, 2 at_target,\n"
       "4 host_timeout, 8 bus_warning, 16 node_conflict, 32 errors_suppressed), last_error (name), position_counts,\n"
       "position_m, velocity_mps, u_N, u_c_N. With --lockstep axisctl sends SYNC(--sync-ticks) per row and each\n"
       "row is the pair that answers it; --duration is then bus time.\n",
       {{"count", "N", "stop after N rows"},
        {"duration", "S", "stop after S seconds (default without --count: until interrupted)"},
        {"nodes", "LIST", "comma-separated nodes to stream (default: --node)"}}},
      {"track",
       "",
       0,
       0,
       "two axes follow a streamed path (circle, square, CSV) over CAN; the circular test's report",
       "X on --x-node and Y on --y-node follow the path of `axis-sim track` (the same path options; lengths in mm,\n"
       "feeds in mm/min) as a setpoint stream (STREAM_BEGIN, STREAM_POINT, STREAM_LAST; docs/protocol.md): both axes\n"
       "are enabled, both streams begin with start_on_sync and are released by one SYNC, so they start on the same\n"
       "tick (printed, from the first STATUS with stream_active and its MOTION tick). The points carry the position\n"
       "offset by the axis's position at the start and the velocity in 2^k counts/s, k the smallest that fits the\n"
       "feed in an i16 (csv: positions only). With --lockstep axisctl sends SYNC(1) per tick and reads every STATUS:\n"
       "deterministic, one sample per tick; in real time the points go out on the host clock and the samples are\n"
       "the STATUS frames at the node's status rate. Report: as axis-sim track (table, or --json with its fields,\n"
       "docs/tracking.md), measured on the encoder counts. A refused point (ERROR stream_refused: gap, late,\n"
       "overrun, ...) exits 2, an axis fault (stream_timeout after an underrun) exits 5; both axes are then sent\n"
       "STREAM_ABORT.\n",
       {{"x-node", "N", "the X axis's node (default 1)"},
        {"y-node", "N", "the Y axis's node (default 2)"},
        {"path", "WORD", "circle | square | csv (default circle)"},
        {"radius", "MM", "circle radius (default 25)"},
        {"feed", "MM_PER_MIN", "path speed (default 2000); rises and falls smoothly over a quarter turn"},
        {"direction", "WORD", "ccw | cw (default ccw)"},
        {"start-angle", "DEG", "where the tool starts on the circle, seen from its centre (default 0: on +x)"},
        {"side", "MM", "square: side length (default 50)"},
        {"corner-radius", "MM", "square: corner radius (default 5)"},
        {"path-csv", "FILE", "csv: rows t,x,y (s, m, m), sent as positions only"},
        {"stream-rate", "HZ", "setpoints per second, dividing the node's control rate (default 1000)"},
        {"lead-periods", "N",
         "how many setpoint periods ahead of the tick axisctl sends (default 3 in lock-step, 28 in real time; [2, "
         "30])"},
        {"start-after", "TICKS", "the streams start this many ticks after the releasing SYNC (default 10)"},
        {"stream-timeout", "TICKS",
         "the hold after an underrun before the stream_timeout fault, 10..2550 in tens "
         "(default 100)"},
        {"settle", "S", "run on after the path's end, seconds (default 0.2)"},
        {"no-velocity", nullptr, "send positions only (DLC 6; the node's Catmull-Rom tangents)"},
        {"csv", "FILE",
         "per sample: tick_x, tick_y, t_s, x_counts, y_counts, x_m, y_m, ux, ucx, uy, ucy, "
         "flags_x, flags_y (t_s from the streams' first tick)"}}},
      {"heartbeat",
       "",
       0,
       0,
       "send HOST_HEARTBEAT at --rate for --duration (a live host for scripts)",
       "The first heartbeat arms the node's setpoint timeout (setpoint_timeout_ms); stopping it fires the timeout\n"
       "action. With --lockstep each heartbeat is followed by a SYNC of control_rate_hz/rate ticks, and --duration\n"
       "is bus time.\n",
       {{"rate", "HZ", "heartbeats per second (default 10)"},
        {"duration", "S", "for how long, seconds (default 10; 0: until interrupted)"}}},
  };
  return specs;
}

const CommandSpec* find_command(const std::string& name) {
  for (const auto& c : commands()) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

double Invocation::number(const std::string& name, double fallback) const {
  auto it = options.find(name);
  if (it == options.end()) return fallback;
  return parse_number(it->second, "--" + name);
}

Invocation parse_command_line(const std::vector<std::string>& args) {
  Invocation inv;
  bool options_done = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (options_done || a.size() < 2 || a.compare(0, 2, "--") != 0) {
      if (a == "-h" && !options_done) {
        inv.help = true;
      } else if (inv.command == nullptr) {
        inv.command = find_command(a);
        if (inv.command == nullptr) throw UsageError("unknown command '" + a + "' (axisctl --help)");
      } else {
        inv.positional.push_back(a);
      }
      continue;
    }
    if (a == "--") {
      options_done = true;
      continue;
    }
    std::string name = a.substr(2);
    std::string value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      has_value = true;
    }
    if (name == "help") {
      inv.help = true;
      continue;
    }
    const OptionSpec* spec = find_option(global_options(), name);
    const bool global = spec != nullptr;
    if (!global && inv.command != nullptr) spec = find_option(inv.command->options, name);
    if (spec == nullptr) {
      throw UsageError("unknown option --" + name +
                       (inv.command != nullptr ? " for " + std::string(inv.command->name) : std::string()) +
                       " (axisctl " + (inv.command != nullptr ? std::string(inv.command->name) + " " : "") + "--help)");
    }
    if (spec->value_name != nullptr && !has_value) {
      if (i + 1 >= args.size()) throw UsageError("--" + name + " needs a value (" + spec->value_name + ")");
      value = args[++i];
    } else if (spec->value_name == nullptr && has_value) {
      throw UsageError("--" + name + " takes no value");
    }
    if (global) {
      apply_global(inv.global, name, value);
    } else {
      inv.options[name] = value;
    }
  }
  if (inv.help) return inv;
  if (inv.command == nullptr) throw UsageError("no command given (axisctl --help)");
  const auto n = static_cast<int>(inv.positional.size());
  if (n < inv.command->min_positional || n > inv.command->max_positional) {
    throw UsageError(std::string("usage: axisctl ") + inv.command->name +
                     (inv.command->arguments[0] != '\0' ? std::string(" ") + inv.command->arguments : "") +
                     " [OPTIONS] (axisctl " + inv.command->name + " --help)");
  }
  return inv;
}

std::string tool_help() {
  std::ostringstream out;
  out << "usage: axisctl [GLOBAL OPTIONS] COMMAND [ARGS] [OPTIONS]\n"
         "\n"
         "The host client of the axis setpoint protocol (docs/protocol.md) on a CAN interface: commands one axis node\n"
         "(axisd, or the firmware on a board) and prints its replies. Lengths in metres unless --counts.\n"
         "\n"
         "commands:\n";
  for (const auto& c : commands()) {
    std::string left = std::string("  ") + c.name;
    if (c.arguments[0] != '\0') left += std::string(" ") + c.arguments;
    out << left;
    if (left.size() < 22) {
      out << std::string(22 - left.size(), ' ');
    } else {
      out << "\n" << std::string(22, ' ');
    }
    out << c.summary << "\n";
  }
  out << "\nglobal options (before or after the command):\n"
      << options_text(global_options()) << "\n"
      << "`axisctl COMMAND --help` shows the command's own options. Use `--` before a negative target.\n\n"
      << kExitText;
  return out.str();
}

std::string command_help(const CommandSpec& c) {
  std::ostringstream out;
  out << "usage: axisctl " << c.name;
  if (c.arguments[0] != '\0') out << " " << c.arguments;
  out << " [OPTIONS]\n\n" << c.summary << "\n";
  if (c.details[0] != '\0') out << "\n" << c.details;
  if (!c.options.empty()) out << "\noptions:\n" << options_text(c.options);
  out << "\nglobal options:\n" << options_text(global_options()) << "\n" << kExitText;
  return out.str();
}

double parse_number(const std::string& text, const std::string& what) {
  if (text.empty()) throw UsageError(what + ": a number is needed");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) {
    throw UsageError(what + ": '" + text + "' is not a finite number");
  }
  return v;
}

long long parse_integer(const std::string& text, const std::string& what) {
  if (text.empty()) throw UsageError(what + ": an integer is needed");
  errno = 0;
  char* end = nullptr;
  // Decimal, or hexadecimal with 0x (not C's octal: "010" is ten).
  const std::size_t digits = (text[0] == '-' || text[0] == '+') ? 1 : 0;
  const bool hex =
      text.size() > digits + 2 && text[digits] == '0' && (text[digits + 1] == 'x' || text[digits + 1] == 'X');
  const long long v = std::strtoll(text.c_str(), &end, hex ? 16 : 10);
  if (end != text.c_str() + text.size() || errno == ERANGE) {
    throw UsageError(what + ": '" + text + "' is not an integer");
  }
  return v;
}

}  // namespace axisctl
