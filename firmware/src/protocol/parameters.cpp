#include "firmware/protocol/parameters.hpp"

#include <cmath>
#include <cstring>
#include <limits>

namespace firmware::protocol {
namespace {

constexpr std::int32_t kI32Min = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kI32Max = std::numeric_limits<std::int32_t>::max();

constexpr ParamInfo f32(ParamId id, const char* name, const char* unit, float lo, float hi) {
  return ParamInfo{id, name, ParamType::f32, unit, lo, hi, 0, 0, false};
}
constexpr ParamInfo i32(ParamId id, const char* name, const char* unit, std::int32_t lo, std::int32_t hi) {
  return ParamInfo{id, name, ParamType::i32, unit, 0.0F, 0.0F, lo, hi, false};
}

// The ranges are the protocol's first check; the axis's validate() (stability certificate included) is the second.
constexpr ParamInfo kTable[] = {
    f32(ParamId::kp, "kp", "N/m", 0.0F, 1e9F),
    f32(ParamId::kd, "kd", "N*s/m", 0.0F, 1e9F),
    i32(ParamId::compensator, "compensator", "kind", 0, 4),
    f32(ParamId::fo_pos, "fo_pos", "N", 0.0F, 1e6F),
    f32(ParamId::fo_neg, "fo_neg", "N", 0.0F, 1e6F),
    f32(ParamId::fu_pos, "fu_pos", "N", 0.0F, 1e6F),
    f32(ParamId::fu_neg, "fu_neg", "N", 0.0F, 1e6F),
    f32(ParamId::f_hat_pos, "f_hat_pos", "N", 0.0F, 1e6F),
    f32(ParamId::f_hat_neg, "f_hat_neg", "N", 0.0F, 1e6F),
    i32(ParamId::soft_limit_min_counts, "soft_limit_min_counts", "counts", kI32Min, kI32Max),
    i32(ParamId::soft_limit_max_counts, "soft_limit_max_counts", "counts", kI32Min, kI32Max),
    f32(ParamId::torque_limit_N, "torque_limit_N", "N", 0.0F, 1e6F),
    i32(ParamId::status_rate_hz, "status_rate_hz", "Hz", 0, 1000),
    i32(ParamId::setpoint_timeout_ms, "setpoint_timeout_ms", "ms", 0, 60000),
    i32(ParamId::timeout_action, "timeout_action", "action", 0, 2),
    f32(ParamId::profile_velocity_mps, "profile_velocity_mps", "m/s", 0.0F, 10.0F),
    f32(ParamId::profile_acceleration_mps2, "profile_acceleration_mps2", "m/s^2", 0.0F, 1000.0F),
    ParamInfo{ParamId::metres_per_count, "metres_per_count", ParamType::f32, "m", 0.0F, 1e-2F, 0, 0, true},
    ParamInfo{ParamId::control_rate_hz, "control_rate_hz", ParamType::f32, "Hz", 10.0F, 1e6F, 0, 0, true},
    i32(ParamId::following_error_limit_counts, "following_error_limit_counts", "counts", 0, 1000000000),
    i32(ParamId::following_error_time_ms, "following_error_time_ms", "ms", 0, 60000),
    i32(ParamId::stall_time_ms, "stall_time_ms", "ms", 0, 60000),
    i32(ParamId::max_counts_per_tick, "max_counts_per_tick", "counts", 0, 1000000000),
    i32(ParamId::friction_table_enabled, "friction_table_enabled", "", 0, 1),
    i32(ParamId::friction_table_start_counts, "friction_table_start_counts", "counts", kI32Min, kI32Max),
    i32(ParamId::friction_table_cell_counts, "friction_table_cell_counts", "counts", 1, 100000000),
    i32(ParamId::friction_table_cells, "friction_table_cells", "cells", 0, control::FrictionTableParams::kMaxCells),
    f32(ParamId::friction_table_margin_N, "friction_table_margin_N", "N", 0.0F, 1e6F),
    f32(ParamId::friction_table_fu_fraction, "friction_table_fu_fraction", "", 0.0F, 1.0F),
    i32(ParamId::friction_table_index, "friction_table_index", "", 0, kFrictionTableIndexCount - 1),
    f32(ParamId::friction_table_value, "friction_table_value", "N", 0.0F, 1e6F),
    ParamInfo{ParamId::protocol_version, "protocol_version", ParamType::i32, "", 0.0F, 0.0F, 0, 255, true},
};
constexpr std::size_t kCount = sizeof kTable / sizeof kTable[0];

// The table node friction_table_index selects (validated: in [0, kFrictionTableIndexCount)).
template <typename Params>  // axis::AxisParams, const or not
auto& table_entry(Params& a, std::int32_t index) noexcept {
  auto& t = a.friction_table;
  constexpr std::int32_t kNodes = control::FrictionTableParams::kMaxNodes;
  const auto node = static_cast<std::size_t>(index % kNodes);
  switch (index / kNodes) {
    case 0: return t.fs_pos_N[node];
    case 1: return t.fs_neg_N[node];
    case 2: return t.fc_pos_N[node];
    default: return t.fc_neg_N[node];
  }
}

}  // namespace

const ParamInfo* param_table(std::size_t& count) noexcept {
  count = kCount;
  return kTable;
}

const ParamInfo* find_param(std::uint8_t raw_id) noexcept {
  for (const ParamInfo& p : kTable) {
    if (static_cast<std::uint8_t>(p.id) == raw_id) return &p;
  }
  return nullptr;
}

const ParamInfo* find_param(const char* name) noexcept {
  if (name == nullptr) return nullptr;
  for (const ParamInfo& p : kTable) {
    if (std::strcmp(p.name, name) == 0) return &p;
  }
  return nullptr;
}

ParamValue get(const NodeConfig& c, ParamId id) noexcept {
  const auto& a = c.axis;
  const auto& k = a.compensator;
  const auto& n = c.node;
  switch (id) {
    case ParamId::kp: return ParamValue::of_float(a.gains.kp);
    case ParamId::kd: return ParamValue::of_float(a.gains.kd);
    case ParamId::compensator: return ParamValue::of_int(static_cast<std::int32_t>(k.kind));
    case ParamId::fo_pos: return ParamValue::of_float(k.fo_pos);
    case ParamId::fo_neg: return ParamValue::of_float(k.fo_neg);
    case ParamId::fu_pos: return ParamValue::of_float(k.fu_pos);
    case ParamId::fu_neg: return ParamValue::of_float(k.fu_neg);
    case ParamId::f_hat_pos: return ParamValue::of_float(k.conventional_f_pos);
    case ParamId::f_hat_neg: return ParamValue::of_float(k.conventional_f_neg);
    case ParamId::soft_limit_min_counts: return ParamValue::of_int(n.soft_limit_min_counts);
    case ParamId::soft_limit_max_counts: return ParamValue::of_int(n.soft_limit_max_counts);
    case ParamId::torque_limit_N: return ParamValue::of_float(a.torque_limit);
    case ParamId::status_rate_hz: return ParamValue::of_int(n.status_rate_hz);
    case ParamId::setpoint_timeout_ms: return ParamValue::of_int(n.setpoint_timeout_ms);
    case ParamId::timeout_action: return ParamValue::of_int(static_cast<std::int32_t>(n.timeout_action));
    case ParamId::profile_velocity_mps: return ParamValue::of_float(n.profile_velocity_mps);
    case ParamId::profile_acceleration_mps2: return ParamValue::of_float(n.profile_acceleration_mps2);
    case ParamId::metres_per_count: return ParamValue::of_float(a.metres_per_count);
    case ParamId::control_rate_hz: return ParamValue::of_float(a.control_rate_hz);
    case ParamId::following_error_limit_counts: return ParamValue::of_int(a.faults.following_error_limit_counts);
    case ParamId::following_error_time_ms: return ParamValue::of_int(a.faults.following_error_time_ms);
    case ParamId::stall_time_ms: return ParamValue::of_int(a.faults.stall_time_ms);
    case ParamId::max_counts_per_tick: return ParamValue::of_int(a.faults.max_counts_per_tick);
    case ParamId::friction_table_enabled: return ParamValue::of_int(a.friction_table.enabled ? 1 : 0);
    case ParamId::friction_table_start_counts: return ParamValue::of_int(a.friction_table.start_counts);
    case ParamId::friction_table_cell_counts: return ParamValue::of_int(a.friction_table.cell_counts);
    case ParamId::friction_table_cells: return ParamValue::of_int(a.friction_table.cells);
    case ParamId::friction_table_margin_N: return ParamValue::of_float(a.friction_table.margin_N);
    case ParamId::friction_table_fu_fraction: return ParamValue::of_float(a.friction_table.fu_fraction);
    case ParamId::friction_table_index: return ParamValue::of_int(n.friction_table_index);
    case ParamId::friction_table_value: return ParamValue::of_float(table_entry(a, n.friction_table_index));
    case ParamId::protocol_version: return ParamValue::of_int(kProtocolVersion);
  }
  return ParamValue{};
}

bool set(NodeConfig& c, ParamId id, ParamValue v) noexcept {
  auto& a = c.axis;
  auto& k = a.compensator;
  auto& n = c.node;
  const float f = v.as_float();
  const std::int32_t i = v.as_int();
  switch (id) {
    case ParamId::kp: a.gains.kp = f; return true;
    case ParamId::kd: a.gains.kd = f; return true;
    case ParamId::compensator: k.kind = static_cast<control::CompensatorKind>(i); return true;
    case ParamId::fo_pos: k.fo_pos = f; return true;
    case ParamId::fo_neg: k.fo_neg = f; return true;
    case ParamId::fu_pos: k.fu_pos = f; return true;
    case ParamId::fu_neg: k.fu_neg = f; return true;
    case ParamId::f_hat_pos: k.conventional_f_pos = f; return true;
    case ParamId::f_hat_neg: k.conventional_f_neg = f; return true;
    case ParamId::soft_limit_min_counts: n.soft_limit_min_counts = i; return true;
    case ParamId::soft_limit_max_counts: n.soft_limit_max_counts = i; return true;
    case ParamId::torque_limit_N: a.torque_limit = f; return true;
    case ParamId::status_rate_hz: n.status_rate_hz = i; return true;
    case ParamId::setpoint_timeout_ms: n.setpoint_timeout_ms = i; return true;
    case ParamId::timeout_action: n.timeout_action = static_cast<TimeoutAction>(i); return true;
    case ParamId::profile_velocity_mps: n.profile_velocity_mps = f; return true;
    case ParamId::profile_acceleration_mps2: n.profile_acceleration_mps2 = f; return true;
    case ParamId::following_error_limit_counts: a.faults.following_error_limit_counts = i; return true;
    case ParamId::following_error_time_ms: a.faults.following_error_time_ms = i; return true;
    case ParamId::stall_time_ms: a.faults.stall_time_ms = i; return true;
    case ParamId::max_counts_per_tick: a.faults.max_counts_per_tick = i; return true;
    case ParamId::friction_table_enabled: a.friction_table.enabled = i != 0; return true;
    case ParamId::friction_table_start_counts: a.friction_table.start_counts = i; return true;
    case ParamId::friction_table_cell_counts: a.friction_table.cell_counts = i; return true;
    case ParamId::friction_table_cells: a.friction_table.cells = i; return true;
    case ParamId::friction_table_margin_N: a.friction_table.margin_N = f; return true;
    case ParamId::friction_table_fu_fraction: a.friction_table.fu_fraction = f; return true;
    case ParamId::friction_table_index: n.friction_table_index = i; return true;
    case ParamId::friction_table_value:
      if (n.friction_table_index < 0 || n.friction_table_index >= kFrictionTableIndexCount) return false;
      table_entry(a, n.friction_table_index) = f;
      return true;
    case ParamId::metres_per_count:
    case ParamId::control_rate_hz:
    case ParamId::protocol_version: return false;
  }
  return false;
}

ValueCheck check_value(const ParamInfo& info, ParamValue v) noexcept {
  if (info.type == ParamType::i32) {
    const std::int32_t i = v.as_int();
    return (i >= info.min_i && i <= info.max_i) ? ValueCheck::ok : ValueCheck::out_of_range;
  }
  const float f = v.as_float();
  if (!std::isfinite(f)) return ValueCheck::not_finite;
  return (f >= info.min_f && f <= info.max_f) ? ValueCheck::ok : ValueCheck::out_of_range;
}

bool is_node_setting(ParamId id) noexcept {
  switch (id) {
    case ParamId::soft_limit_min_counts:
    case ParamId::soft_limit_max_counts:
    case ParamId::status_rate_hz:
    case ParamId::setpoint_timeout_ms:
    case ParamId::timeout_action:
    case ParamId::profile_velocity_mps:
    case ParamId::profile_acceleration_mps2:
    case ParamId::friction_table_index: return true;
    default: return false;
  }
}

bool node_settings_valid(const NodeSettings& s) noexcept {
  return s.soft_limit_min_counts <= s.soft_limit_max_counts && s.status_rate_hz >= 0 && s.status_rate_hz <= 1000 &&
         s.setpoint_timeout_ms >= 0 && s.setpoint_timeout_ms <= 60000 &&
         static_cast<std::uint8_t>(s.timeout_action) <= 2 && std::isfinite(s.profile_velocity_mps) &&
         s.profile_velocity_mps >= 0.0F && s.profile_velocity_mps <= 10.0F &&
         std::isfinite(s.profile_acceleration_mps2) && s.profile_acceleration_mps2 >= 0.0F &&
         s.profile_acceleration_mps2 <= 1000.0F && s.friction_table_index >= 0 &&
         s.friction_table_index < kFrictionTableIndexCount;
}

}  // namespace firmware::protocol
