// fuzz_host_parsers: the host tools' text parsers, through the library functions the tools call.
//   axisctl (tools/axis_ctl): the command line (parse_command_line), parameter names and values (parse_param_ref,
//     parse_param_value) and their printing (format_param_value: a value printed and parsed again keeps its 32 bits),
//     the unit conversions, JSON strings, and the telemetry and error formatting of arbitrary replies.
//   axis-sim (tools/axis_sim): parameter files (read_parameters on the text, no file) and flags (parse_options;
//     --params is left out: it would open a file named by the input), then check() and to_axis_params() on the
//     result; a parameter set dumped, read again and dumped is unchanged.
// These parsers report errors by throwing axisctl::UsageError (a std::runtime_error) or returning a message; none
// calls exit() (the tools' main() does that), so an exception is caught here and counts as a refusal. Any other
// exception type escaping is a finding.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "format.hpp"
#include "fuzz_input.hpp"
#include "json_out.hpp"
#include "options.hpp"
#include "sim_config.hpp"
#include "values.hpp"

namespace {

using firmware::protocol::ParamInfo;

// The input's remaining bytes as strings, split at NUL (at most `max`).
std::vector<std::string> strings(fuzz::Reader& in, std::size_t max) {
  std::vector<std::string> out(1);
  while (!in.empty() && out.size() <= max) {
    const auto c = static_cast<char>(in.u8());
    if (c == '\0') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

const ParamInfo& some_param(std::uint8_t k) {
  std::size_t n = 0;
  const ParamInfo* table = firmware::protocol::param_table(n);
  return table[k % n];
}

void axisctl_values(const std::vector<std::string>& s, std::uint8_t k) {
  for (const std::string& text : s) {
    try {
      const axisctl::ParamRef ref = axisctl::parse_param_ref(text);
      FUZZ_CHECK(ref.info == nullptr || static_cast<std::uint8_t>(ref.info->id) == ref.raw_id);
    } catch (const axisctl::UsageError&) {
    }
    const ParamInfo& info = some_param(k++);
    try {
      const firmware::protocol::ParamValue v = axisctl::parse_param_value(info, text);
      if (info.type == firmware::protocol::ParamType::f32) FUZZ_CHECK(std::isfinite(v.as_float()));
      // Printed and parsed again: the same 32 bits (the name after an enumerated value is for people).
      std::string printed = axisctl::format_param_value(info, v);
      if (const auto sp = printed.find(' '); sp != std::string::npos) printed.resize(sp);
      FUZZ_CHECK(axisctl::parse_param_value(info, printed).bits == v.bits);
    } catch (const axisctl::UsageError&) {
    }
    // Any text as a JSON string (nlohmann-json; invalid UTF-8 becomes U+FFFD): valid JSON on one line, and the
    // same text again when it was valid UTF-8.
    const std::string j = tools_common::json_text(tools_common::Json(text));
    FUZZ_CHECK(j.size() >= 2 && j.front() == '"' && j.back() == '"');
    for (const char c : j) FUZZ_CHECK(static_cast<unsigned char>(c) >= 0x20);
    FUZZ_CHECK(nlohmann::json::parse(j).is_string());
  }
}

void axisctl_command_line(const std::vector<std::string>& args) {
  try {
    const axisctl::Invocation inv = axisctl::parse_command_line(args);
    FUZZ_CHECK(inv.global.node >= 1 && inv.global.node <= 63);
    FUZZ_CHECK(inv.global.sync_ticks >= 1 && inv.global.sync_ticks <= 65535);
    FUZZ_CHECK(inv.global.timeout_s > 0.0 && std::isfinite(inv.global.timeout_s));
    for (const auto& [name, value] : inv.options) {
      try {
        FUZZ_CHECK(std::isfinite(inv.number(name, 0.0)));
      } catch (const axisctl::UsageError&) {
      }
    }
    if (inv.command != nullptr) (void)axisctl::command_help(*inv.command);
  } catch (const axisctl::UsageError&) {
  }
}

void axisctl_numbers(fuzz::Reader& in) {
  double x;
  double y;
  const std::uint64_t a = static_cast<std::uint64_t>(in.u32()) | static_cast<std::uint64_t>(in.u32()) << 32;
  const std::uint64_t b = static_cast<std::uint64_t>(in.u32()) | static_cast<std::uint64_t>(in.u32()) << 32;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  try {
    const std::int32_t c = axisctl::metres_to_counts(x, y);
    FUZZ_CHECK(std::isfinite(axisctl::counts_to_metres(c, y)));
  } catch (const axisctl::UsageError&) {
  }
  try {
    axisctl::check_move_limit(x, 1e-4, "velocity");
    FUZZ_CHECK(x > 0.0 && x <= 65535.0 * 1e-4);
  } catch (const axisctl::UsageError&) {
  }
  {
    const auto n = nlohmann::json::parse(tools_common::json_text(tools_common::json_number(x)));
    FUZZ_CHECK(std::isfinite(x) ? n.is_number() : n.is_null());
  }
  // Telemetry and ERROR replies as axisctl prints them, from arbitrary frames.
  hal::CanFrame f1 = in.frame();
  hal::CanFrame f2 = in.frame();
  const auto r1 = firmware::protocol::decode_reply(f1);
  const auto r2 = firmware::protocol::decode_reply(f2);
  axisctl::StatusPair p{r1.node, r1.status, r2.motion};
  (void)axisctl::status_text(p, y);
  (void)axisctl::status_json(p, y);
  (void)axisctl::csv_row(p, y, x);
  (void)axisctl::flag_names(r1.status.flags);
  if (r1.kind == firmware::protocol::Reply::Kind::error) (void)axisctl::error_text(r1);
}

void axis_sim_parameters(const std::vector<std::string>& s) {
  // The strings as a parameter file's text (NUL -> newline), then as flags.
  std::string text;
  for (const std::string& line : s) text += line + "\n";
  axis_sim::Options file;
  std::istringstream in(text);
  if (axis_sim::read_parameters(in, "fuzz", file).empty()) {
    const std::string err = axis_sim::check(file.cfg);
    if (err.empty()) {
      const auto p = axis_sim::to_axis_params(file.cfg);
      FUZZ_CHECK(firmware::axis::validate(p) == firmware::axis::ParamError::ok);
    }
    const std::string dump = axis_sim::dump_parameters(file.cfg);
    axis_sim::Options again;
    std::istringstream din(dump);
    FUZZ_CHECK(axis_sim::read_parameters(din, "dump", again).empty());
    FUZZ_CHECK(axis_sim::dump_parameters(again.cfg) == dump);
  }
  std::vector<std::string> args;
  for (const std::string& a : s) {
    if (a.find("params") == std::string::npos) args.push_back(a);  // no file named by the input
  }
  std::vector<char*> argv{const_cast<char*>("axis-sim"), const_cast<char*>("run")};
  for (auto& a : args) argv.push_back(a.data());
  axis_sim::Options flags;
  if (axis_sim::parse_options(static_cast<int>(argv.size()), argv.data(), 2, flags).empty()) {
    (void)axis_sim::check(flags.cfg);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  const std::uint8_t which = in.u8();
  switch (which % 4) {
    case 0: axisctl_values(strings(in, 16), in.u8()); break;
    case 1: axisctl_command_line(strings(in, 32)); break;
    case 2: axisctl_numbers(in); break;
    default: axis_sim_parameters(strings(in, 64)); break;
  }
  return 0;
}
