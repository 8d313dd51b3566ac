#include "hal/stm32/systick.hpp"

#include "hal/stm32/regs.hpp"

namespace hal::stm32 {
namespace {

volatile std::uint32_t g_ticks = 0;
TickHook g_hook = nullptr;
volatile std::uint32_t g_entry = 0;
volatile std::uint32_t g_exit = 0;

}  // namespace

bool systick_start(std::uint32_t core_hz, std::uint32_t rate_hz, TickHook hook, std::uint8_t priority) noexcept {
  if (rate_hz == 0) return false;
  const std::uint32_t reload = core_hz / rate_hz - 1U;
  if (reload == 0 || reload > 0xFFFFFFU) return false;
  g_hook = hook;
  systick::CTRL() = 0;
  systick::LOAD() = reload;
  systick::VAL() = 0;
  // PRI_15 (SysTick) is SHPR3's top byte; the STM32F4 implements its top 4 bits.
  const std::uint32_t pri = static_cast<std::uint32_t>(priority & 0xFU) << (8U - nvic::kPriorityBits);
  scb::SHPR3() = (scb::SHPR3() & 0x00FFFFFFU) | (pri << 24);
  systick::CTRL() = systick::CLKSOURCE | systick::TICKINT | systick::ENABLE;
  return true;
}

std::uint32_t systick_ticks() noexcept { return g_ticks; }
std::uint32_t systick_period_counts() noexcept { return systick::LOAD() + 1U; }
SystickSample systick_last_sample() noexcept { return {g_entry, g_exit}; }

void SystickClock::init(std::uint32_t core_hz, std::uint32_t rate_hz) noexcept {
  period_ns_ = 1000000000U / rate_hz;
  reload_ = systick::LOAD();
  // 1e9 / core_hz by long division in 32 bits: integer part, then 24 fraction bits (rem < core_hz < 2^31).
  std::uint32_t q = 1000000000U / core_hz;
  std::uint32_t rem = 1000000000U % core_hz;
  for (int i = 0; i < 24; ++i) {
    rem <<= 1;
    q <<= 1;
    if (rem >= core_hz) {
      rem -= core_hz;
      q |= 1U;
    }
  }
  ns_per_count_q24_ = q;
}

std::uint64_t SystickClock::now_ns() noexcept {
  std::uint32_t ticks = 0;
  std::uint32_t val = 0;
  bool pending = false;
  for (;;) {  // a consistent (ticks, VAL) pair: the tick count did not change while VAL was read
    ticks = g_ticks;
    val = systick::VAL();
    pending = (scb::ICSR() & scb::ICSR_PENDSTSET) != 0;
    if (ticks == g_ticks) break;
  }
  // Wrapped but not yet counted (interrupts masked or a higher-priority caller): count it, and re-read VAL, which
  // may have been read before the wrap.
  if (pending) {
    ++ticks;
    val = systick::VAL();
  }
  const std::uint32_t elapsed = reload_ - val;  // counts into the current period, < 2^24
  const std::uint64_t sub = (static_cast<std::uint64_t>(elapsed) * ns_per_count_q24_) >> 24;
  // The 32-bit tick count wraps after 49.7 days at 1 kHz: extended here, which needs one call per wrap period.
  if (ticks < last_ticks_) ++wraps_;
  last_ticks_ = ticks;
  const std::uint64_t all = (static_cast<std::uint64_t>(wraps_) << 32) | ticks;
  return all * period_ns_ + sub;
}

}  // namespace hal::stm32

extern "C" void SysTick_Handler() {
  using namespace hal::stm32;
  g_entry = systick::VAL();
  g_ticks = g_ticks + 1U;
  if (g_hook != nullptr) g_hook();
  g_exit = systick::VAL();
}
