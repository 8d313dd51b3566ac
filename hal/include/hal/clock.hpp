// Monotonic time for the runners that call the tick (the axis itself never asks the time: its period is a parameter).
#pragma once

#include <cstdint>

namespace hal {

class Clock {
 public:
  Clock() = default;
  Clock(const Clock&) = delete;
  Clock& operator=(const Clock&) = delete;

  // Monotonic time in nanoseconds since an arbitrary origin.
  virtual std::uint64_t now_ns() noexcept = 0;

 protected:
  ~Clock() = default;
};

}  // namespace hal
