// CiA 402 definitions: the state machine's transitions and the torque unit conversion (hal/cia402/cia402.hpp).
#include "hal/cia402/cia402.hpp"

#include <cmath>

namespace hal::cia402 {

const char* to_string(State s) noexcept {
  switch (s) {
    case State::not_ready_to_switch_on: return "not_ready_to_switch_on";
    case State::switch_on_disabled: return "switch_on_disabled";
    case State::ready_to_switch_on: return "ready_to_switch_on";
    case State::switched_on: return "switched_on";
    case State::operation_enabled: return "operation_enabled";
    case State::quick_stop_active: return "quick_stop_active";
    case State::fault_reaction_active: return "fault_reaction_active";
    case State::fault: return "fault";
  }
  return "unknown";
}

ControlCommand decode_command(std::uint16_t cw) noexcept {
  if ((cw & 0x80U) != 0) return ControlCommand::fault_reset;
  const unsigned low = cw & 0x0FU;
  if ((low & 0x02U) == 0) return ControlCommand::disable_voltage;  // x x 0 x
  if ((low & 0x06U) == 0x02U) return ControlCommand::quick_stop;   // x 0 1 x
  if ((low & 0x07U) == 0x06U) return ControlCommand::shutdown;     // x 1 1 0
  if (low == 0x07U) return ControlCommand::switch_on;              // 0 1 1 1 (also disable operation)
  if (low == 0x0FU) return ControlCommand::enable_operation;       // 1 1 1 1
  return ControlCommand::none;
}

State next_state(State s, ControlCommand c, bool reset_edge) noexcept {
  switch (s) {
    case State::not_ready_to_switch_on:
    case State::fault_reaction_active: return s;  // the drive leaves these by itself
    case State::fault: return c == ControlCommand::fault_reset && reset_edge ? State::switch_on_disabled : s;
    case State::switch_on_disabled: return c == ControlCommand::shutdown ? State::ready_to_switch_on : s;  // 2
    case State::ready_to_switch_on:
      if (c == ControlCommand::switch_on) return State::switched_on;         // 3
      if (c == ControlCommand::enable_operation) return State::switched_on;  // 3, then 4 next
      if (c == ControlCommand::disable_voltage || c == ControlCommand::quick_stop) return State::switch_on_disabled;
      return s;  // 7
    case State::switched_on:
      if (c == ControlCommand::enable_operation) return State::operation_enabled;  // 4
      if (c == ControlCommand::shutdown) return State::ready_to_switch_on;         // 6
      if (c == ControlCommand::disable_voltage || c == ControlCommand::quick_stop) return State::switch_on_disabled;
      return s;  // 10
    case State::operation_enabled:
      if (c == ControlCommand::switch_on) return State::switched_on;               // 5 disable operation
      if (c == ControlCommand::shutdown) return State::ready_to_switch_on;         // 8
      if (c == ControlCommand::disable_voltage) return State::switch_on_disabled;  // 9
      if (c == ControlCommand::quick_stop) return State::quick_stop_active;        // 11
      return s;
    case State::quick_stop_active:
      // 12: disable voltage; 16 (enable operation) is optional in CiA 402 and not offered here.
      if (c == ControlCommand::disable_voltage) return State::switch_on_disabled;
      return s;
  }
  return s;
}

TorqueScale torque_scale(float kt, std::uint32_t rated_milli, std::uint16_t max_permille) noexcept {
  TorqueScale s;
  if (!std::isfinite(kt) || rated_milli == 0) return s;
  // In double once (the M4F emulates it): the tick then needs one float multiply per command.
  s.permille_per_unit = static_cast<float>(static_cast<double>(kt) * 1e6 / static_cast<double>(rated_milli));
  s.limit = max_permille == 0 || max_permille > 32767 ? 32767.0F : static_cast<float>(max_permille);
  s.valid = true;
  return s;
}

std::int16_t force_to_permille(float u, const TorqueScale& s) noexcept {
  if (!s.valid || !std::isfinite(u) || u == 0.0F) return 0;  // u = 0 also keeps 0 * inf from making a NaN
  const float permille = u * s.permille_per_unit;
  if (!(permille < s.limit)) return static_cast<std::int16_t>(s.limit);  // also +inf from overflow
  if (!(permille > -s.limit)) return static_cast<std::int16_t>(-s.limit);
  return static_cast<std::int16_t>(std::round(permille));
}

std::int16_t force_to_permille(float u, float kt, std::uint32_t rated_milli, std::uint16_t max_permille) noexcept {
  return force_to_permille(u, torque_scale(kt, rated_milli, max_permille));
}

float permille_to_force_N(std::int16_t permille, std::uint32_t rated_milli) noexcept {
  return static_cast<float>(static_cast<double>(permille) * static_cast<double>(rated_milli) * 1e-6);
}

}  // namespace hal::cia402
