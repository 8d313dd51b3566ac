// hal::Clock on Linux: CLOCK_MONOTONIC, the clock the runners schedule the tick on (their clock_nanosleep uses it
// too). The one place the host tools read the time.
#pragma once

#include <cstdint>

#include "hal/clock.hpp"

// Not hal::linux: `linux` is a predefined macro in the GNU dialects (-std=gnu++20).
namespace hal::posix {

class MonotonicClock final : public hal::Clock {
 public:
  std::uint64_t now_ns() noexcept override { return monotonic_ns(); }

  // The same reading without an instance, for code that has no Clock to hand.
  static std::uint64_t monotonic_ns() noexcept;
  // CLOCK_REALTIME: the clock of SocketCAN's receive timestamps (hal::CanFrame::timestamp_ns), so a frame's age is
  // realtime_ns() - timestamp_ns. Not monotonic (NTP and the administrator may step it).
  static std::uint64_t realtime_ns() noexcept;
};

}  // namespace hal::posix
