// The CiA 402 drive profile as pure definitions: the objects a cyclic-synchronous-torque master uses, the state
// machine's statusword decoding and controlword commands, and the torque unit conversion. Shared by the master
// (hal/cia402/master.hpp) and the simulated drive (sim_hal/). Portable: no OS, heap or exceptions.
#pragma once

#include <cstdint>

namespace hal::cia402 {

// ---- Objects ----------------------------------------------------------------------------------------------------
inline constexpr std::uint16_t kErrorCode = 0x603F;                // u16, the last error code
inline constexpr std::uint16_t kControlword = 0x6040;              // u16
inline constexpr std::uint16_t kStatusword = 0x6041;               // u16
inline constexpr std::uint16_t kQuickStopOptionCode = 0x605A;      // i16
inline constexpr std::uint16_t kModesOfOperation = 0x6060;         // i8
inline constexpr std::uint16_t kModesOfOperationDisplay = 0x6061;  // i8
inline constexpr std::uint16_t kPositionActualValue = 0x6064;      // i32, increments
inline constexpr std::uint16_t kVelocityActualValue = 0x606C;      // i32, increments per second
inline constexpr std::uint16_t kTargetTorque = 0x6071;             // i16, per mille of rated torque
inline constexpr std::uint16_t kMaxTorque = 0x6072;                // u16, per mille of rated torque
inline constexpr std::uint16_t kMotorRatedTorque = 0x6076;         // u32, mN*m (a linear motor: mN)
inline constexpr std::uint16_t kTorqueActualValue = 0x6077;        // i16, per mille of rated torque
inline constexpr std::uint16_t kPolarity = 0x607E;                 // u8: bit 7 position, bit 6 velocity
inline constexpr std::uint16_t kSupportedDriveModes = 0x6502;      // u32

inline constexpr std::int8_t kModeCyclicSynchronousTorque = 10;  // CST (8 CSP, 9 CSV)
inline constexpr std::uint32_t kSupportedModeCst = 1U << 9;      // 0x6502 bit 9
inline constexpr std::uint8_t kPolarityPosition = 1U << 7;
inline constexpr std::uint8_t kPolarityVelocity = 1U << 6;

// ---- State machine ----------------------------------------------------------------------------------------------
enum class State : std::uint8_t {
  not_ready_to_switch_on = 0,
  switch_on_disabled = 1,
  ready_to_switch_on = 2,
  switched_on = 3,
  operation_enabled = 4,
  quick_stop_active = 5,
  fault_reaction_active = 6,
  fault = 7,
};
const char* to_string(State s) noexcept;

// Statusword bits.
inline constexpr std::uint16_t kSwReadyToSwitchOn = 1U << 0;
inline constexpr std::uint16_t kSwSwitchedOn = 1U << 1;
inline constexpr std::uint16_t kSwOperationEnabled = 1U << 2;
inline constexpr std::uint16_t kSwFault = 1U << 3;
inline constexpr std::uint16_t kSwVoltageEnabled = 1U << 4;
inline constexpr std::uint16_t kSwQuickStop = 1U << 5;  // 0 = quick stop active
inline constexpr std::uint16_t kSwSwitchOnDisabled = 1U << 6;
inline constexpr std::uint16_t kSwWarning = 1U << 7;
inline constexpr std::uint16_t kSwRemote = 1U << 9;
inline constexpr std::uint16_t kSwTargetReached = 1U << 10;
inline constexpr std::uint16_t kSwInternalLimit = 1U << 11;

// The state a statusword reports (masks 0x4F / 0x6F of CiA 402 Table 30).
constexpr State decode_state(std::uint16_t sw) noexcept {
  if ((sw & 0x4FU) == 0x00U) return State::not_ready_to_switch_on;
  if ((sw & 0x4FU) == 0x40U) return State::switch_on_disabled;
  if ((sw & 0x6FU) == 0x21U) return State::ready_to_switch_on;
  if ((sw & 0x6FU) == 0x23U) return State::switched_on;
  if ((sw & 0x6FU) == 0x27U) return State::operation_enabled;
  if ((sw & 0x6FU) == 0x07U) return State::quick_stop_active;
  if ((sw & 0x4FU) == 0x0FU) return State::fault_reaction_active;
  if ((sw & 0x4FU) == 0x08U) return State::fault;
  return State::not_ready_to_switch_on;  // an undefined combination: treat as not ready
}
// The state bits of a statusword in `s` (the other bits 0, bit 5 "quick stop" set except in quick_stop_active and
// the fault states, bit 4 "voltage enabled" set from ready_to_switch_on on); what a drive reports.
constexpr std::uint16_t encode_state(State s) noexcept {
  switch (s) {
    case State::not_ready_to_switch_on: return 0x0000;
    case State::switch_on_disabled: return 0x0040;
    case State::ready_to_switch_on: return 0x0031;
    case State::switched_on: return 0x0033;
    case State::operation_enabled: return 0x0037;
    case State::quick_stop_active: return 0x0017;
    case State::fault_reaction_active: return 0x000F;
    case State::fault: return 0x0008;
  }
  return 0;
}

// Controlword commands (CiA 402 Table 28): the bits 0-3 and 7 patterns.
inline constexpr std::uint16_t kCwShutdown = 0x0006;          // -> ready to switch on
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;          // -> switched on
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;   // -> operation enabled
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;    // -> switch on disabled
inline constexpr std::uint16_t kCwQuickStop = 0x0002;         // -> quick stop active (from operation enabled)
inline constexpr std::uint16_t kCwDisableOperation = 0x0007;  // operation enabled -> switched on
inline constexpr std::uint16_t kCwFaultReset = 0x0080;        // rising edge of bit 7: fault -> switch on disabled

enum class ControlCommand : std::uint8_t {
  none = 0,  // no transition (a reserved pattern, or the one the state already has)
  shutdown,
  switch_on,
  enable_operation,
  disable_voltage,
  quick_stop,
  disable_operation,
  fault_reset,  // bit 7 set (its rising edge is the drive's business)
};
// The command a controlword gives, as the drive reads it (bits 0-3, 7; bit 7 wins).
ControlCommand decode_command(std::uint16_t cw) noexcept;

// The next state of a drive in `s` given the controlword's command (CiA 402 Figure 17 transitions 2-16, without
// the automatic ones 0, 1, 13, 14 which the drive takes by itself). fault_reset only matters on its rising edge:
// `reset_edge` says whether bit 7 rose in this controlword.
State next_state(State s, ControlCommand c, bool reset_edge) noexcept;

// ---- Units ------------------------------------------------------------------------------------------------------
// The law's command u (controller units: the drive applies the force Kt * u, N for a linear axis) as 0x6071 target
// torque, per mille of the rated torque 0x6076 (mN for a linear motor, mN*m for a rotary one: the same arithmetic).
// permille = round(Kt * u * 1e3 / rated_milli * 1e3), to nearest, half away from zero; saturated to
// +-max_permille (0x6072; 0 or above 32767: saturate at the int16 range only); a non-finite u or a rated torque of 0
// gives 0 (no torque).
// Two steps, so that the tick does float only: torque_scale() once (the master, when it has read 0x6076/0x6072 at
// boot; in double), then force_to_permille(u, scale) per command: round(u * float(Kt * 1e6 / rated_milli)).
struct TorqueScale {
  float permille_per_unit = 0.0F;  // Kt * 1e3 / rated_milli * 1e3, rounded to float (inf when it overflows)
  float limit = 32767.0F;
  bool valid = false;  // false: a non-finite Kt or a rated torque of 0 (every command gives 0)
};
TorqueScale torque_scale(float kt, std::uint32_t rated_milli, std::uint16_t max_permille) noexcept;
std::int16_t force_to_permille(float u, const TorqueScale& scale) noexcept;
// Both steps at once (the simulated drive, tests).
std::int16_t force_to_permille(float u, float kt, std::uint32_t rated_milli, std::uint16_t max_permille) noexcept;
// The inverse, for the drive side and for telemetry: the force in N (or torque in N*m) of a 0x6071 / 0x6077 value.
float permille_to_force_N(std::int16_t permille, std::uint32_t rated_milli) noexcept;

}  // namespace hal::cia402
