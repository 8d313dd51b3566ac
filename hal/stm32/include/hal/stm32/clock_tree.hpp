// The clock tree: 168 MHz SYSCLK from the 8 MHz HSE through the main PLL (M = 8, N = 336, P = 2, Q = 7: 48 MHz for
// USB/SDIO), AHB 168 MHz, APB1 42 MHz, APB2 84 MHz, flash 5 wait states, regulator scale 1 (RM0090 sections 3.5,
// 5.1.4, 6). Every wait is bounded: without a crystal the PLL runs from the HSI 16 MHz instead (M = 16), and without
// a PLL lock SYSCLK stays on the HSI. QEMU does not model the RCC (its registers read 0, even HSIRDY, which silicon
// sets at reset): then nothing is configured and the core clock is the emulator's fixed one.
#pragma once

#include <cstdint>

namespace hal::stm32 {

enum class ClockSource : std::uint8_t {
  hse_pll = 0,   // 168 MHz from the crystal
  hsi_pll = 1,   // 168 MHz from the internal RC (HSE did not start)
  hsi = 2,       // 16 MHz internal RC (the PLL did not lock)
  emulated = 3,  // no RCC model (QEMU): the core clock is the machine's, not configured here
};

const char* to_string(ClockSource s) noexcept;

struct ClockInfo {
  ClockSource source = ClockSource::hsi;
  std::uint32_t core_hz = 16000000;  // SYSCLK = HCLK = the SysTick's processor clock
  std::uint32_t apb1_hz = 16000000;
  std::uint32_t apb2_hz = 16000000;
};

// Configures the tree as above and says what it got. emulated_core_hz: the core clock to assume when the RCC turns
// out not to be modelled (168 MHz on QEMU's netduinoplus2).
ClockInfo clock_init(std::uint32_t emulated_core_hz = 168000000) noexcept;

}  // namespace hal::stm32
