// The benchmarks' drive: replays an encoder trace of a step response towards 1000 counts that ends hopping around
// its target (moving, stuck, both signs of u and v), so that every compensator branch is taken.
#pragma once

#include <array>
#include <cstdint>

#include "hal/drive.hpp"

namespace bench {

struct ReplayDrive final : hal::Drive {
  static constexpr int kTrace = 1024;  // a power of two: the index wraps with a mask
  std::array<std::int32_t, kTrace> trace{};
  unsigned i = 0;
  float sink = 0.0F;

  ReplayDrive() noexcept {
    for (int k = 0; k < kTrace; ++k) trace[static_cast<std::size_t>(k)] = k < 200 ? k * 5 : 1000 + ((k / 7) % 3) - 1;
  }
  hal::Feedback read_feedback() noexcept override {
    hal::Feedback fb;
    fb.position_counts = trace[i++ & (kTrace - 1)];
    return fb;
  }
  void command_torque(float c) noexcept override { sink += c; }
};

}  // namespace bench
