// CiA 402 definitions: statusword decoding, controlword commands, the transitions of CiA 402 Figure 17, and the
// torque unit conversion (hal/cia402/cia402.hpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "hal/cia402/cia402.hpp"

using namespace hal::cia402;

TEST_CASE("cia402: statusword decode for every state", "[cia402]") {
  // The patterns of CiA 402 Table 30 (x = don't care), each with the don't-care bits clear and set.
  struct Case {
    std::uint16_t sw;
    State state;
  };
  const Case cases[] = {
      {0x0000, State::not_ready_to_switch_on},
      {0x0030, State::not_ready_to_switch_on},
      {0x0040, State::switch_on_disabled},
      {0x0070, State::switch_on_disabled},
      {0x0021, State::ready_to_switch_on},
      {0x0031, State::ready_to_switch_on},
      {0x0023, State::switched_on},
      {0x0033, State::switched_on},
      {0x0027, State::operation_enabled},
      {0x0037, State::operation_enabled},
      {0x0007, State::quick_stop_active},
      {0x0017, State::quick_stop_active},
      {0x000F, State::fault_reaction_active},
      {0x003F, State::fault_reaction_active},
      {0x0008, State::fault},
      {0x0038, State::fault},
  };
  for (const Case& c : cases) {
    INFO("statusword 0x" << std::hex << c.sw);
    CHECK(decode_state(c.sw) == c.state);
    // Bits 7 (warning), 8-15 (manufacturer, remote, target reached, internal limit) do not change the state.
    CHECK(decode_state(static_cast<std::uint16_t>(c.sw | 0xFF80U)) == c.state);
  }
  // Undefined combinations are "not ready".
  CHECK(decode_state(0x0001) == State::not_ready_to_switch_on);
  CHECK(decode_state(0x0041) == State::not_ready_to_switch_on);
  CHECK(decode_state(0x0025) == State::not_ready_to_switch_on);
  // What a drive reports decodes to its state.
  for (int i = 0; i <= 7; ++i) {
    const auto s = static_cast<State>(i);
    CHECK(decode_state(encode_state(s)) == s);
  }
  CHECK((encode_state(State::operation_enabled) & kSwQuickStop) != 0);
  CHECK((encode_state(State::quick_stop_active) & kSwQuickStop) == 0);
  CHECK((encode_state(State::fault) & kSwFault) != 0);
  CHECK(std::string(to_string(State::operation_enabled)) == "operation_enabled");
}

TEST_CASE("cia402: controlword commands", "[cia402]") {
  CHECK(decode_command(kCwShutdown) == ControlCommand::shutdown);
  CHECK(decode_command(0x000E) == ControlCommand::shutdown);  // bit 3 don't care
  CHECK(decode_command(kCwSwitchOn) == ControlCommand::switch_on);
  CHECK(decode_command(kCwDisableOperation) == ControlCommand::switch_on);  // the same pattern
  CHECK(decode_command(kCwEnableOperation) == ControlCommand::enable_operation);
  CHECK(decode_command(kCwDisableVoltage) == ControlCommand::disable_voltage);
  for (const int cw : {0x0000, 0x0001, 0x0004, 0x0005, 0x0008, 0x000D}) {
    CHECK(decode_command(static_cast<std::uint16_t>(cw)) == ControlCommand::disable_voltage);  // x x 0 x
  }
  CHECK(decode_command(kCwQuickStop) == ControlCommand::quick_stop);
  CHECK(decode_command(0x0003) == ControlCommand::quick_stop);  // x 0 1 x
  CHECK(decode_command(0x000B) == ControlCommand::quick_stop);
  CHECK(decode_command(kCwFaultReset) == ControlCommand::fault_reset);
  CHECK(decode_command(0x008F) == ControlCommand::fault_reset);  // bit 7 wins
  // Bits 4-6, 8 (halt) and up do not change the command.
  CHECK(decode_command(0x010F) == ControlCommand::enable_operation);
  CHECK(decode_command(0x0076) == ControlCommand::shutdown);
}

TEST_CASE("cia402: the transitions of Figure 17", "[cia402]") {
  using C = ControlCommand;
  using S = State;
  struct Row {
    S from;
    C command;
    S to;
  };
  // Every state against every command (fault reset without its rising edge here); transition numbers of Figure 17.
  const Row rows[] = {
      // not ready to switch on: left only automatically (transition 1)
      {S::not_ready_to_switch_on, C::shutdown, S::not_ready_to_switch_on},
      {S::not_ready_to_switch_on, C::enable_operation, S::not_ready_to_switch_on},
      // switch on disabled
      {S::switch_on_disabled, C::shutdown, S::ready_to_switch_on},  // 2
      {S::switch_on_disabled, C::switch_on, S::switch_on_disabled},
      {S::switch_on_disabled, C::enable_operation, S::switch_on_disabled},
      {S::switch_on_disabled, C::disable_voltage, S::switch_on_disabled},
      {S::switch_on_disabled, C::quick_stop, S::switch_on_disabled},
      // ready to switch on
      {S::ready_to_switch_on, C::switch_on, S::switched_on},               // 3
      {S::ready_to_switch_on, C::enable_operation, S::switched_on},        // 3 (then 4)
      {S::ready_to_switch_on, C::disable_voltage, S::switch_on_disabled},  // 7
      {S::ready_to_switch_on, C::quick_stop, S::switch_on_disabled},       // 7
      {S::ready_to_switch_on, C::shutdown, S::ready_to_switch_on},
      // switched on
      {S::switched_on, C::enable_operation, S::operation_enabled},  // 4
      {S::switched_on, C::shutdown, S::ready_to_switch_on},         // 6
      {S::switched_on, C::disable_voltage, S::switch_on_disabled},  // 10
      {S::switched_on, C::quick_stop, S::switch_on_disabled},       // 10
      {S::switched_on, C::switch_on, S::switched_on},
      // operation enabled
      {S::operation_enabled, C::switch_on, S::switched_on},                // 5 disable operation
      {S::operation_enabled, C::disable_operation, S::operation_enabled},  // decode_command never gives it
      {S::operation_enabled, C::shutdown, S::ready_to_switch_on},          // 8
      {S::operation_enabled, C::disable_voltage, S::switch_on_disabled},   // 9
      {S::operation_enabled, C::quick_stop, S::quick_stop_active},         // 11
      {S::operation_enabled, C::enable_operation, S::operation_enabled},
      // quick stop active
      {S::quick_stop_active, C::disable_voltage, S::switch_on_disabled},  // 12
      {S::quick_stop_active, C::enable_operation, S::quick_stop_active},  // 16 not offered
      {S::quick_stop_active, C::shutdown, S::quick_stop_active},
      {S::quick_stop_active, C::quick_stop, S::quick_stop_active},
      // fault reaction active: left only automatically (14)
      {S::fault_reaction_active, C::disable_voltage, S::fault_reaction_active},
      {S::fault_reaction_active, C::shutdown, S::fault_reaction_active},
      // fault: only a fault reset's rising edge (15)
      {S::fault, C::shutdown, S::fault},
      {S::fault, C::enable_operation, S::fault},
      {S::fault, C::disable_voltage, S::fault},
      {S::fault, C::fault_reset, S::fault},  // bit 7 held high: no edge
  };
  for (const Row& r : rows) {
    INFO(to_string(r.from) << " + command " << static_cast<int>(r.command));
    CHECK(next_state(r.from, r.command, false) == r.to);
  }
  CHECK(next_state(S::fault, C::fault_reset, true) == S::switch_on_disabled);  // 15
  CHECK(next_state(S::fault_reaction_active, C::fault_reset, true) == S::fault_reaction_active);
  CHECK(next_state(S::operation_enabled, C::fault_reset, true) == S::operation_enabled);
  CHECK(next_state(S::switch_on_disabled, C::none, false) == S::switch_on_disabled);

  // The master's enable sequence walks 2, 3, 4 and its fault reset 15.
  S s = S::switch_on_disabled;
  s = next_state(s, decode_command(kCwShutdown), false);
  CHECK(s == S::ready_to_switch_on);
  s = next_state(s, decode_command(kCwSwitchOn), false);
  CHECK(s == S::switched_on);
  s = next_state(s, decode_command(kCwEnableOperation), false);
  CHECK(s == S::operation_enabled);
  s = next_state(s, decode_command(kCwQuickStop), false);
  CHECK(s == S::quick_stop_active);
}

TEST_CASE("cia402: force_to_permille rounding, saturation and refusals", "[cia402]") {
  // rated 1000 N (1e6 mN): one per mille is 1 N, so halves are exact in float and double.
  constexpr std::uint32_t kRated = 1000000;
  CHECK(force_to_permille(0.0F, 1.0F, kRated, 0) == 0);
  CHECK(force_to_permille(1.0F, 1.0F, kRated, 0) == 1);
  CHECK(force_to_permille(1.4F, 1.0F, kRated, 0) == 1);
  CHECK(force_to_permille(1.5F, 1.0F, kRated, 0) == 2);    // half away from zero
  CHECK(force_to_permille(2.5F, 1.0F, kRated, 0) == 3);    // not to even
  CHECK(force_to_permille(-2.5F, 1.0F, kRated, 0) == -3);  // symmetric
  CHECK(force_to_permille(-1.5F, 1.0F, kRated, 0) == -2);
  CHECK(force_to_permille(-0.4F, 1.0F, kRated, 0) == 0);
  CHECK(force_to_permille(0.5F, 1.0F, kRated, 0) == 1);
  CHECK(force_to_permille(-0.5F, 1.0F, kRated, 0) == -1);
  // Kt scales the command: Kt * u is the force.
  CHECK(force_to_permille(2.5F, 2.0F, kRated, 0) == 5);
  CHECK(force_to_permille(1.25F, -2.0F, kRated, 0) == -3);  // -2.5 -> -3
  // A typical linear motor: rated 50 N (50000 mN): 1 N is 20 per mille.
  CHECK(force_to_permille(1.0F, 1.0F, 50000, 0) == 20);
  CHECK(force_to_permille(-12.5F, 1.0F, 50000, 0) == -250);
  CHECK(force_to_permille(0.025F, 1.0F, 50000, 0) == 1);  // 0.5 in exact arithmetic, 0.50000001 in float

  // Saturation at 0x6072 (symmetric), at and around the limit.
  CHECK(force_to_permille(1500.0F, 1.0F, kRated, 1500) == 1500);
  CHECK(force_to_permille(1499.4F, 1.0F, kRated, 1500) == 1499);
  CHECK(force_to_permille(1499.5F, 1.0F, kRated, 1500) == 1500);
  CHECK(force_to_permille(1501.0F, 1.0F, kRated, 1500) == 1500);
  CHECK(force_to_permille(-1e6F, 1.0F, kRated, 1500) == -1500);
  // 0x6072 = 0 or beyond int16: the int16 range only (symmetric: -32767).
  CHECK(force_to_permille(40000.0F, 1.0F, kRated, 0) == 32767);
  CHECK(force_to_permille(-40000.0F, 1.0F, kRated, 0) == -32767);
  CHECK(force_to_permille(40000.0F, 1.0F, kRated, 40000) == 32767);
  CHECK(force_to_permille(32766.5F, 1.0F, kRated, 0) == 32767);
  CHECK(force_to_permille(32766.4F, 1.0F, kRated, 0) == 32766);
  // Huge values overflow to inf in the product: still saturated.
  CHECK(force_to_permille(std::numeric_limits<float>::max(), std::numeric_limits<float>::max(), 1, 0) == 32767);
  CHECK(force_to_permille(std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(), 1, 0) == -32767);

  // Non-finite input and a rated torque of 0: no torque.
  CHECK(force_to_permille(std::numeric_limits<float>::quiet_NaN(), 1.0F, kRated, 0) == 0);
  CHECK(force_to_permille(std::numeric_limits<float>::infinity(), 1.0F, kRated, 0) == 0);
  CHECK(force_to_permille(-std::numeric_limits<float>::infinity(), 1.0F, kRated, 0) == 0);
  CHECK(force_to_permille(1.0F, std::numeric_limits<float>::quiet_NaN(), kRated, 0) == 0);
  CHECK(force_to_permille(1.0F, std::numeric_limits<float>::infinity(), kRated, 0) == 0);
  CHECK(force_to_permille(10.0F, 1.0F, 0, 0) == 0);

  // The inverse.
  CHECK(permille_to_force_N(20, 50000) == Approx(1.0F));
  CHECK(permille_to_force_N(-1000, 50000) == Approx(-50.0F));
  CHECK(permille_to_force_N(0, 50000) == 0.0F);
}
