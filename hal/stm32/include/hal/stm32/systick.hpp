// The control tick in SysTick: an interrupt at rate_hz, reload from the core clock. The handler counts ticks and
// calls one hook; it samples SysTick VAL at its entry and just before its exit so that a runner can measure the
// handler's length in SysTick counts (instructions under QEMU -icount; see docs/performance.md). now_ns (the
// hal::Clock) is computed on demand, outside the tick: the tick only increments a 32-bit counter.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

namespace hal::stm32 {

using TickHook = void (*)();

inline constexpr std::uint8_t kSystickLowestPriority = 15;

// Starts SysTick at rate_hz from core_hz (reload = core_hz / rate_hz - 1, at most 2^24 - 1) with the exception
// priority given (0 highest .. 15 lowest, SCB SHPR3 PRI_15's top 4 bits), calling hook (may be null) from each
// interrupt. False if the reload does not fit.
bool systick_start(std::uint32_t core_hz, std::uint32_t rate_hz, TickHook hook,
                   std::uint8_t priority = kSystickLowestPriority) noexcept;

// Ticks since systick_start (wraps after 2^32).
std::uint32_t systick_ticks() noexcept;
// SysTick LOAD + 1: counts per tick.
std::uint32_t systick_period_counts() noexcept;

// The handler's own measurement of its last run: VAL at entry and just before exit (VAL counts down).
struct SystickSample {
  std::uint32_t entry = 0;
  std::uint32_t exit = 0;
};
SystickSample systick_last_sample() noexcept;

// Monotonic nanoseconds from the tick counter and SysTick VAL, 64-bit without a 64-bit division. Valid from thread
// mode and from interrupts of any priority (a wrap whose interrupt has not run yet is seen in ICSR PENDSTSET); one
// caller (it keeps the wrap count of the 32-bit tick counter), called at least once per 49 days.
class SystickClock final : public hal::Clock {
 public:
  // Call after systick_start.
  void init(std::uint32_t core_hz, std::uint32_t rate_hz) noexcept;
  std::uint64_t now_ns() noexcept override;

 private:
  std::uint32_t period_ns_ = 0;
  std::uint32_t reload_ = 0;
  std::uint32_t ns_per_count_q24_ = 0;  // 1e9 / core_hz in Q8.24
  std::uint32_t last_ticks_ = 0;
  std::uint32_t wraps_ = 0;
};

}  // namespace hal::stm32
