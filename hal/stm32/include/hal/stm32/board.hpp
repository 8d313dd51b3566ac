// The axis controller board: the one source of its pin map and crystal. docs/hardware.md follows this file; change
// both together. STM32F405 (LQFP64 and up): CAN1 and CAN2 on AF9 of port B, SWD on its reset pins.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/stm32/gpio.hpp"

namespace hal::stm32::board {

// The crystal: clock_tree.cpp divides it to the PLL's 1 MHz input (PLLM = kHseHz / 1 MHz).
inline constexpr std::uint32_t kHseHz = 8'000'000;

// CAN1: the setpoint protocol bus to the host, shared by all axes (docs/protocol.md).
inline constexpr Pin kCan1Rx{1, 8};  // PB8
inline constexpr Pin kCan1Tx{1, 9};  // PB9
// CAN2: the axis's own CiA 402 drive bus (docs/cia402.md, "The bus plan").
inline constexpr Pin kCan2Rx{1, 12};       // PB12
inline constexpr Pin kCan2Tx{1, 13};       // PB13
inline constexpr std::uint8_t kCanAf = 9;  // AF9 is CAN1/CAN2 on all four (STM32F405 datasheet, alternate functions)

// The status LED, active high: PA10 is the Netduino Plus 2's; a board with its own LED changes it here only.
inline constexpr Pin kStatusLed = kNetduinoPlus2Led;

// SWD (the probe tools/flash uses): left in their reset state (AF0, SWDIO pull-up, SWCLK pull-down), never touched.
inline constexpr Pin kSwdio{0, 13};  // PA13
inline constexpr Pin kSwclk{0, 14};  // PA14

// A pin used twice would silently take the other function's configuration: check the map itself.
namespace detail {
inline constexpr Pin kAll[] = {kCan1Rx, kCan1Tx, kCan2Rx, kCan2Tx, kStatusLed, kSwdio, kSwclk};
constexpr bool all_distinct() noexcept {
  for (std::size_t i = 0; i < sizeof kAll / sizeof kAll[0]; ++i) {
    for (std::size_t j = i + 1; j < sizeof kAll / sizeof kAll[0]; ++j) {
      if (kAll[i] == kAll[j]) return false;
    }
  }
  return true;
}
}  // namespace detail
static_assert(detail::all_distinct(), "two board functions on one pin");
static_assert(kHseHz % 1'000'000U == 0 && kHseHz / 1'000'000U >= 2 && kHseHz / 1'000'000U <= 63,
              "PLLM = HSE / 1 MHz must be a whole 2..63");

// The CAN side of the board: RCC clocks (GPIOB; CAN1EN and CAN2EN: CAN2 needs CAN1's clock for the shared filter
// banks) and the four pins as AF9, push-pull, fast; RX with a pull-up, so that a missing transceiver reads recessive
// instead of floating. Before either controller's init.
void init_can() noexcept;

}  // namespace hal::stm32::board
