// hal::posix::MonotonicClock (hal/linux/): never goes back, counts nanoseconds (not micro- or milliseconds), and its
// realtime reading is on the epoch scale of SocketCAN's frame timestamps.
#include <catch2/catch.hpp>
#include <cstdint>
#include <ctime>

#include "hal/linux/monotonic_clock.hpp"

using hal::posix::MonotonicClock;

TEST_CASE("linux clock: monotonic through the hal::Clock interface", "[clock]") {
  MonotonicClock c;
  hal::Clock& clock = c;
  std::uint64_t prev = clock.now_ns();
  for (int i = 0; i < 100000; ++i) {
    const std::uint64_t t = clock.now_ns();
    REQUIRE(t >= prev);
    prev = t;
  }
  // The static reading is the same clock: it lies between two interface readings.
  const std::uint64_t a = clock.now_ns();
  const std::uint64_t b = MonotonicClock::monotonic_ns();
  const std::uint64_t c2 = clock.now_ns();
  CHECK(a <= b);
  CHECK(b <= c2);
}

TEST_CASE("linux clock: a 20 ms sleep reads as 20 ms in nanoseconds", "[clock]") {
  MonotonicClock c;
  const std::uint64_t start = c.now_ns();
  const timespec ts{0, 20'000'000L};
  // A relative sleep restarted on EINTR, so that at least 20 ms pass.
  timespec left = ts;
  while (clock_nanosleep(CLOCK_MONOTONIC, 0, &left, &left) != 0) {
  }
  const std::uint64_t elapsed = c.now_ns() - start;
  CHECK(elapsed >= 20'000'000ULL);
  // Microseconds or milliseconds would read 20'000 or 20; a loaded machine may oversleep, not by seconds.
  CHECK(elapsed < 2'000'000'000ULL);
}

TEST_CASE("linux clock: realtime is nanoseconds since the epoch", "[clock]") {
  const std::uint64_t rt = MonotonicClock::realtime_ns();
  const auto wall_s = static_cast<std::uint64_t>(std::time(nullptr));
  // Within a second of time(): the same epoch and the ns scale (SocketCAN timestamps are CLOCK_REALTIME in ns).
  CHECK(rt / 1'000'000'000ULL + 1 >= wall_s);
  CHECK(rt / 1'000'000'000ULL <= wall_s + 1);
}
