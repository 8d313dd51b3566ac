// Unit conversion and parameter values for axisctl: metres <-> counts with the node's metres_per_count, the MOVE
// frame's limit fields, and parameter values parsed from and printed to text (the compensator and timeout_action
// names). Pure, no I/O.
#pragma once

#include <cstdint>
#include <string>

#include "firmware/protocol/parameters.hpp"
#include "json_out.hpp"

namespace axisctl {

// The nearest count to a position in metres; throws UsageError when metres_per_count is not positive or the result
// does not fit the 32-bit count range.
std::int32_t metres_to_counts(double position_m, double metres_per_count);
double counts_to_metres(std::int64_t position_counts, double metres_per_count);

// Checks a MOVE limit given on the command line against what its frame field can carry (a uint16 in `unit`s, 0
// meaning "the node's default"): positive, at least half a unit, at most 65535 units. Throws UsageError.
void check_move_limit(double value, double unit, const std::string& what);

// A parameter given by name or by numeric id (0..255; an id outside the table is passed on for the node to refuse).
// `info` is nullptr for an id outside the table. Throws UsageError for an unknown name or a malformed id.
struct ParamRef {
  std::uint8_t raw_id = 0;
  const firmware::protocol::ParamInfo* info = nullptr;
};
ParamRef parse_param_ref(const std::string& text);

// A value for the parameter: an integer for i32 (or a name for compensator and timeout_action), a number for f32.
// Throws UsageError when malformed or outside the type's range (the node checks the parameter's own range).
firmware::protocol::ParamValue parse_param_value(const firmware::protocol::ParamInfo& info, const std::string& text);

// The value as text: integers plainly, floats with 9 significant digits; compensator and timeout_action add their
// name, e.g. "4 (proposed-sampled)".
std::string format_param_value(const firmware::protocol::ParamInfo& info, firmware::protocol::ParamValue v);
// The name of an enumerated value (compensator, timeout_action), or "" for other parameters or unknown values.
std::string param_value_name(const firmware::protocol::ParamInfo& info, firmware::protocol::ParamValue v);

// The protocol version a node reported (GET_PARAM protocol_version) against axisctl's own
// (firmware::protocol::kProtocolVersion): "" when they are the same, else the message that goes with kExitVersion.
std::string protocol_version_mismatch(std::uint8_t node, std::int32_t reported);

// A parameter's value as JSON (nlohmann-json): an integer for i32, for f32 a number with 9 significant digits (the
// float reads back exactly, as from format_param_value's text).
tools_common::Json param_value_json(const firmware::protocol::ParamInfo& info, firmware::protocol::ParamValue v);

}  // namespace axisctl
