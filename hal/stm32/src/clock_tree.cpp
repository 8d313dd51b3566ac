#include "hal/stm32/clock_tree.hpp"

#include "hal/stm32/board.hpp"
#include "hal/stm32/regs.hpp"

namespace hal::stm32 {
namespace {

// HSE start-up is at most 2 ms on typical crystals and PLL lock about 0.1 ms; 200000 polls at 16 MHz (a few cycles
// each) is 25-50 ms, far above both, so a timeout means the source is absent, not slow.
constexpr std::uint32_t kPolls = 200000;

bool wait_set(volatile std::uint32_t& r, std::uint32_t mask, std::uint32_t value) noexcept {
  for (std::uint32_t i = 0; i < kPolls; ++i) {
    if ((r & mask) == value) return true;
  }
  return false;
}

}  // namespace

const char* to_string(ClockSource s) noexcept {
  switch (s) {
    case ClockSource::hse_pll: return "hse_pll";
    case ClockSource::hsi_pll: return "hsi_pll";
    case ClockSource::hsi: return "hsi";
    case ClockSource::emulated: return "emulated";
  }
  return "unknown";
}

ClockInfo clock_init(std::uint32_t emulated_core_hz) noexcept {
  ClockInfo info;
  if (!wait_set(rcc::CR(), rcc::HSIRDY, rcc::HSIRDY)) {
    // Silicon runs from the HSI out of reset with HSIRDY set: reading it clear means no RCC behind the address.
    info = {ClockSource::emulated, emulated_core_hz, emulated_core_hz / 4, emulated_core_hz / 2};
    return info;
  }
  rcc::CR() = rcc::CR() | rcc::HSEON;
  const bool hse = wait_set(rcc::CR(), rcc::HSERDY, rcc::HSERDY);
  if (!hse) rcc::CR() = rcc::CR() & ~rcc::HSEON;

  // Scale 1 and 5 wait states before the switch (RM0090 3.5.1: 150 < HCLK <= 168 MHz at 2.7-3.6 V).
  rcc::APB1ENR() = rcc::APB1ENR() | rcc::PWREN;
  pwr::CR() = pwr::CR() | pwr::VOS;
  flash::ACR() = (flash::ACR() & ~flash::LATENCY_Msk) | 5U | flash::PRFTEN | flash::ICEN | flash::DCEN;
  rcc::CFGR() = (rcc::CFGR() & ~(rcc::HPRE_Msk | rcc::PPRE1_Msk | rcc::PPRE2_Msk)) | rcc::PPRE1_DIV4 | rcc::PPRE2_DIV2;

  // VCO input 1 MHz (M = HSE/8 or HSI/16), VCO 336 MHz, SYSCLK /2 = 168 MHz, 48 MHz domain /7.
  const std::uint32_t m = hse ? board::kHseHz / 1'000'000U : 16U;
  rcc::PLLCFGR() = (m << rcc::PLLM_Pos) | (336U << rcc::PLLN_Pos) | (0U << rcc::PLLP_Pos) | (7U << rcc::PLLQ_Pos) |
                   (hse ? rcc::PLLSRC : 0U);
  rcc::CR() = rcc::CR() | rcc::PLLON;
  if (!wait_set(rcc::CR(), rcc::PLLRDY, rcc::PLLRDY)) {
    rcc::CR() = rcc::CR() & ~rcc::PLLON;
    // The APB prescalers stay /4 and /2: harmless at 16 MHz.
    info = {ClockSource::hsi, 16000000, 4000000, 8000000};
    return info;
  }
  rcc::CFGR() = (rcc::CFGR() & ~rcc::SW_Msk) | rcc::SW_PLL;
  if (!wait_set(rcc::CFGR(), rcc::SWS_Msk, rcc::SWS_PLL)) {
    rcc::CFGR() = rcc::CFGR() & ~rcc::SW_Msk;
    info = {ClockSource::hsi, 16000000, 4000000, 8000000};
    return info;
  }
  info = {hse ? ClockSource::hse_pll : ClockSource::hsi_pll, 168000000, 42000000, 84000000};
  return info;
}

}  // namespace hal::stm32
