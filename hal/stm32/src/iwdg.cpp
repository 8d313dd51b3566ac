#include "hal/stm32/iwdg.hpp"

#include "hal/stm32/regs.hpp"

namespace hal::stm32 {

void iwdg_start(std::uint32_t timeout_ms) noexcept {
  constexpr std::uint32_t kLsiHz = 32000;
  constexpr std::uint32_t kDiv = 4;  // PR = 0
  std::uint32_t reload = timeout_ms * (kLsiHz / kDiv) / 1000U;
  if (reload < 1U) reload = 1U;
  if (reload > 0xFFFU) reload = 0xFFFU;
  iwdg::KR() = iwdg::KEY_START;  // starts the LSI and the counter (RM0090 19.3.2), then PR/RLR are programmed
  iwdg::KR() = iwdg::KEY_ENABLE;
  iwdg::PR() = 0;
  iwdg::RLR() = reload;
  // Bounded: the update flags clear within 5 LSI periods on silicon, and never in an emulator without the block.
  for (std::uint32_t i = 0; i < 100000U && (iwdg::SR() & (iwdg::PVU | iwdg::RVU)) != 0; ++i) {
  }
  iwdg::KR() = iwdg::KEY_RELOAD;
}

void iwdg_feed() noexcept { iwdg::KR() = iwdg::KEY_RELOAD; }

}  // namespace hal::stm32
