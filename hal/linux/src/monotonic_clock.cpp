#include "hal/linux/monotonic_clock.hpp"

#include <ctime>

namespace hal::posix {

namespace {

std::uint64_t read_ns(clockid_t clock) noexcept {
  timespec ts{};
  // Fails only for an unknown clock id; both ids used here exist on every Linux.
  clock_gettime(clock, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace

std::uint64_t MonotonicClock::monotonic_ns() noexcept { return read_ns(CLOCK_MONOTONIC); }
std::uint64_t MonotonicClock::realtime_ns() noexcept { return read_ns(CLOCK_REALTIME); }

}  // namespace hal::posix
