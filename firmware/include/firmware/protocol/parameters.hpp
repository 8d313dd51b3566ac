// The parameters that the setpoint protocol can set and get (docs/protocol.md has the table with units and ranges).
// Each one is a field of firmware::axis::AxisParams or of the node's own NodeSettings; this table names it once, with
// its wire type, unit and range, so that the decoder, axisctl and the DBC test all read the same list.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "firmware/axis/params.hpp"

namespace firmware::protocol {

// Raised when the wire contract changes (docs/protocol.md, the DBC's ProtocolVersion; axisctl refuses another one).
// 2: the faults 11-13 and the parameters 19-22. 3: the friction table, parameters 23-30.
// 4: the setpoint stream: STREAM_BEGIN/POINT/LAST/ABORT/STATUS, ERROR stream_refused, fault stream_timeout, STATUS
// flags 6-7.
inline constexpr std::int32_t kProtocolVersion = 4;

enum class ParamId : std::uint8_t {
  kp = 0,                             // N/m
  kd = 1,                             // N*s/m
  compensator = 2,                    // firmware::control::CompensatorKind
  fo_pos = 3,                         // N, Eq. (4) over-compensation, +x
  fo_neg = 4,                         // N, -x (a magnitude)
  fu_pos = 5,                         // N, Eq. (4) under-compensation, +x
  fu_neg = 6,                         // N
  f_hat_pos = 7,                      // N, Eq. (1) / Kubo estimate, +x
  f_hat_neg = 8,                      // N
  soft_limit_min_counts = 9,          // counts
  soft_limit_max_counts = 10,         // counts
  torque_limit_N = 11,                // N (controller units with Kt = 1)
  status_rate_hz = 12,                // Hz, 0 = no status frames
  setpoint_timeout_ms = 13,           // ms, 0 = off
  timeout_action = 14,                // TimeoutAction
  profile_velocity_mps = 15,          // m/s, 0 = unlimited
  profile_acceleration_mps2 = 16,     // m/s^2, 0 = unlimited
  metres_per_count = 17,              // m, read-only: the encoder scale, for clients that work in metres
  control_rate_hz = 18,               // Hz, read-only: one tick is 1/control_rate_hz
  following_error_limit_counts = 19,  // counts, 0 = off (AxisParams::faults)
  following_error_time_ms = 20,       // ms
  stall_time_ms = 21,                 // ms, 0 = off
  max_counts_per_tick = 22,           // counts, 0 = off: the encoder-glitch limit
  // The friction table (AxisParams::friction_table, control/friction_table.hpp). Its nodes are read and written one
  // at a time: friction_table_index selects one (node + 65 * quantity, quantity 0 fs_pos, 1 fs_neg, 2 fc_pos,
  // 3 fc_neg), friction_table_value is it. Write them with the table disabled, then enable it.
  friction_table_enabled = 23,       // 0 off, 1 on
  friction_table_start_counts = 24,  // counts: node 0's position
  friction_table_cell_counts = 25,   // counts: the nodes' spacing
  friction_table_cells = 26,         // cells, nodes 0..cells
  friction_table_margin_N = 27,      // N: f_o(x) = f_s(x) + margin, f_u(x) <= f_c(x) - margin
  friction_table_fu_fraction = 28,   // f_u(x) <= this * f_c(x)
  friction_table_index = 29,         // the node settings' selector of friction_table_value
  friction_table_value = 30,         // N: the selected node's value
  protocol_version = 31,             // read-only
};

enum class ParamType : std::uint8_t { f32 = 0, i32 = 1 };

// What the axis does when the host heartbeat stops (setpoint_timeout_ms after the last HOST_HEARTBEAT).
enum class TimeoutAction : std::uint8_t {
  hold = 0,     // stop the profile at the profile acceleration and hold position, stay enabled (the default)
  disable = 1,  // disable: command 0
  fault = 2,    // fault host_timeout: command 0 until clear_fault
};

// The node's settings that are not the control law's.
struct NodeSettings {
  std::int32_t soft_limit_min_counts = -1'000'000;  // a MOVE target must lie in [min, max]
  std::int32_t soft_limit_max_counts = 1'000'000;
  std::int32_t status_rate_hz = 100;  // STATUS and MOTION every round(control_rate / rate) ticks
  std::int32_t setpoint_timeout_ms = 1000;
  TimeoutAction timeout_action = TimeoutAction::hold;
  float profile_velocity_mps = 0.1F;       // MOVE's default velocity limit (0: unlimited)
  float profile_acceleration_mps2 = 2.0F;  // MOVE's default acceleration limit (0: unlimited)
  std::int32_t friction_table_index = 0;   // which node friction_table_value reads and writes, [0, 4 * 65)
};
// friction_table_index: the node and the quantity it selects.
inline constexpr std::int32_t kFrictionTableIndexCount = 4 * control::FrictionTableParams::kMaxNodes;

struct NodeConfig {
  axis::AxisParams axis{};
  NodeSettings node{};
};

// A parameter's value as its 32 bits on the wire: an IEEE-754 float or a two's-complement int32, per ParamInfo.
struct ParamValue {
  std::uint32_t bits = 0;
  static ParamValue of_float(float f) noexcept {
    ParamValue v;
    std::memcpy(&v.bits, &f, sizeof f);
    return v;
  }
  static ParamValue of_int(std::int32_t i) noexcept { return ParamValue{static_cast<std::uint32_t>(i)}; }
  [[nodiscard]] float as_float() const noexcept {
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
  }
  [[nodiscard]] std::int32_t as_int() const noexcept { return static_cast<std::int32_t>(bits); }
};

struct ParamInfo {
  ParamId id;
  const char* name;  // as axisctl and docs/protocol.md spell it
  ParamType type;
  const char* unit;
  float min_f;  // f32: the accepted range [min_f, max_f]
  float max_f;
  std::int32_t min_i;  // i32: the accepted range [min_i, max_i]
  std::int32_t max_i;
  bool read_only;
};

// The whole table, in id order.
const ParamInfo* param_table(std::size_t& count) noexcept;
const ParamInfo* find_param(std::uint8_t raw_id) noexcept;
const ParamInfo* find_param(const char* name) noexcept;  // nullptr when unknown

// The parameter's current value in a configuration.
ParamValue get(const NodeConfig& c, ParamId id) noexcept;
// Writes the value into c (no range check: see check_value); false for a read-only id.
bool set(NodeConfig& c, ParamId id, ParamValue v) noexcept;

enum class ValueCheck : std::uint8_t { ok, not_finite, out_of_range };
// The value against the parameter's type and range (a float must be finite).
ValueCheck check_value(const ParamInfo& info, ParamValue v) noexcept;
// True for the parameters that live in NodeSettings (soft limits, status rate, timeout, profile limits): setting
// them leaves the control law, its validation and its state alone.
bool is_node_setting(ParamId id) noexcept;
// The node settings as a whole (e.g. soft_limit_min_counts <= soft_limit_max_counts).
bool node_settings_valid(const NodeSettings& s) noexcept;

}  // namespace firmware::protocol
