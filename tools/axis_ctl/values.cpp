#include "values.hpp"

#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>

#include "cli.hpp"

namespace axisctl {
namespace {

using firmware::protocol::ParamId;
using firmware::protocol::ParamInfo;
using firmware::protocol::ParamType;
using firmware::protocol::ParamValue;

// The names as axisctl accepts them, indexed by the enumerator's value.
constexpr const char* kCompensatorNames[] = {"none", "conventional", "kubo", "proposed", "proposed-sampled"};
constexpr const char* kTimeoutActionNames[] = {"hold", "disable", "fault"};

template <std::size_t N>
int index_of(const char* const (&names)[N], const std::string& text) {
  for (std::size_t i = 0; i < N; ++i) {
    if (text == names[i]) return static_cast<int>(i);
  }
  return -1;
}

std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace

std::string protocol_version_mismatch(std::uint8_t node, std::int32_t reported) {
  const std::int32_t own = firmware::protocol::kProtocolVersion;
  if (reported == own) return {};
  // Frames and parameters differ between versions: reading another's STATUS or parameter ids would be guesswork.
  return "node " + std::to_string(node) + " speaks protocol version " + std::to_string(reported) + ", axisctl speaks " +
         std::to_string(own) + ": use the axisctl built with that node's firmware";
}

std::int32_t metres_to_counts(double position_m, double metres_per_count) {
  if (!(metres_per_count > 0.0) || !std::isfinite(metres_per_count)) {
    throw UsageError("the node reports metres_per_count = " + fmt("%g", metres_per_count) + ", cannot convert metres");
  }
  const double counts = std::nearbyint(position_m / metres_per_count);
  if (!(counts >= std::numeric_limits<std::int32_t>::min() && counts <= std::numeric_limits<std::int32_t>::max())) {
    throw UsageError(fmt("%g m", position_m) + " is outside the 32-bit count range");
  }
  return static_cast<std::int32_t>(counts);
}

double counts_to_metres(std::int64_t position_counts, double metres_per_count) {
  return static_cast<double>(position_counts) * metres_per_count;
}

void check_move_limit(double value, double unit, const std::string& what) {
  if (!(value > 0.0)) throw UsageError(what + " must be positive");
  if (value < 0.5 * unit) throw UsageError(what + " is below the MOVE frame's resolution of " + fmt("%g", unit));
  if (value > 65535.0 * unit)
    throw UsageError(what + " is above the MOVE frame's maximum of " + fmt("%g", 65535.0 * unit));
}

ParamRef parse_param_ref(const std::string& text) {
  ParamRef ref;
  if (const ParamInfo* info = firmware::protocol::find_param(text.c_str()); info != nullptr) {
    ref.info = info;
    ref.raw_id = static_cast<std::uint8_t>(info->id);
    return ref;
  }
  if (text.empty() || !(text[0] >= '0' && text[0] <= '9')) {
    throw UsageError("unknown parameter '" + text + "' (axisctl params lists them)");
  }
  const long long id = parse_integer(text, "parameter id");
  if (id < 0 || id > 255) throw UsageError("a parameter id is in 0..255");
  ref.raw_id = static_cast<std::uint8_t>(id);
  ref.info = firmware::protocol::find_param(ref.raw_id);
  return ref;
}

ParamValue parse_param_value(const ParamInfo& info, const std::string& text) {
  const std::string what = std::string("value of ") + info.name;
  if (info.type == ParamType::f32) {
    const double v = parse_number(text, what);
    // Judged after rounding to float, not before: FLT_MAX printed with 9 digits (3.40282347e+38) is above FLT_MAX as
    // a double but rounds to it. Everything below FLT_MAX + half its ulp (2^103) does; from there on it is inf.
    constexpr double kFloatMax = static_cast<double>(std::numeric_limits<float>::max());
    constexpr double kRoundsToInf = kFloatMax + 0x1p103;
    if (std::fabs(v) >= kRoundsToInf) throw UsageError(what + " does not fit a float");
    if (std::fabs(v) > kFloatMax)
      return ParamValue::of_float(v > 0.0 ? std::numeric_limits<float>::max() : -std::numeric_limits<float>::max());
    return ParamValue::of_float(static_cast<float>(v));
  }
  int named = -1;
  if (info.id == ParamId::compensator) named = index_of(kCompensatorNames, text);
  if (info.id == ParamId::timeout_action) named = index_of(kTimeoutActionNames, text);
  if (named >= 0) return ParamValue::of_int(named);
  const long long v = parse_integer(text, what);
  if (v < std::numeric_limits<std::int32_t>::min() || v > std::numeric_limits<std::int32_t>::max()) {
    throw UsageError(what + " does not fit an int32");
  }
  return ParamValue::of_int(static_cast<std::int32_t>(v));
}

std::string param_value_name(const ParamInfo& info, ParamValue v) {
  const std::int32_t i = v.as_int();
  if (info.id == ParamId::compensator && i >= 0 && i < 5) return kCompensatorNames[i];
  if (info.id == ParamId::timeout_action && i >= 0 && i < 3) return kTimeoutActionNames[i];
  return "";
}

std::string format_param_value(const ParamInfo& info, ParamValue v) {
  if (info.type == ParamType::f32) return fmt("%.9g", static_cast<double>(v.as_float()));
  std::string s = std::to_string(v.as_int());
  if (const std::string name = param_value_name(info, v); !name.empty()) s += " (" + name + ")";
  return s;
}

tools_common::Json param_value_json(const ParamInfo& info, ParamValue v) {
  if (info.type == ParamType::f32) return tools_common::json_number(static_cast<double>(v.as_float()), 9);
  return v.as_int();
}

}  // namespace axisctl
