// Velocity from integer encoder counts, and the sampled-data meaning of "v = 0".
//
// The estimate is the count difference over a window of N ticks, delta = n[k] - n[k-N] (so v = delta *
// metres_per_count / (N * dt)). "v = 0" means |delta| <= zero_band_counts: no (or at most that many) counts moved
// over the window. With the defaults (N = 1, band 0) the axis is "at rest" exactly when the encoder did not change in
// the last tick; at 1 kHz and 1 um/count the smallest non-zero estimate is then 1 mm/s. See docs/architecture.md.
// Integer only: the same estimator serves the float and the fixed-point control paths.
#pragma once

#include <array>
#include <cstdint>

namespace firmware::control {

struct VelocityEstimatorConfig {
  static constexpr int kMaxWindowTicks = 31;  // history of 32: a power of two
  int window_ticks = 1;                       // N, 1..kMaxWindowTicks
  int zero_band_counts = 0;                   // |count change over the window| <= this means v = 0
};

struct CountVelocity {
  std::int32_t delta_counts = 0;  // counts moved over the window (0 when the sign is 0)
  int sign = 0;                   // sampled sign: 0 is "v = 0"
};

class VelocityEstimator {
 public:
  void configure(const VelocityEstimatorConfig& cfg) noexcept {
    cfg_ = cfg;
    primed_ = false;
  }
  [[nodiscard]] const VelocityEstimatorConfig& config() const noexcept { return cfg_; }

  // Forget the history: the next sample counts as rest (used on enable and after a fault).
  void reset() noexcept { primed_ = false; }

  CountVelocity update(std::int32_t counts) noexcept {
    if (!primed_) {
      history_.fill(counts);
      head_ = 0;
      primed_ = true;
    }
    // history_ holds the last kMaxWindowTicks + 1 samples; head_ is the newest.
    head_ = (head_ + 1) & (kSize - 1);
    history_[static_cast<std::size_t>(head_)] = counts;
    const int oldest = (head_ + kSize - cfg_.window_ticks) & (kSize - 1);
    // The difference saturated to 32 bits: a wrap of the count near its ends must not overflow. On overflow the true
    // difference has the sign of counts (the newer sample is the larger one when counts >= 0).
    const std::int32_t old = history_[static_cast<std::size_t>(oldest)];
    std::int32_t d;
    if (__builtin_sub_overflow(counts, old, &d)) [[unlikely]]
      d = counts >= 0 ? INT32_MAX : INT32_MIN;
    CountVelocity v;
    v.sign = d > cfg_.zero_band_counts ? 1 : (d < -cfg_.zero_band_counts ? -1 : 0);
    v.delta_counts = v.sign == 0 ? 0 : d;  // "v = 0" is a zero estimate for PD too
    return v;
  }

 private:
  static constexpr int kSize = VelocityEstimatorConfig::kMaxWindowTicks + 1;
  static_assert((kSize & (kSize - 1)) == 0, "ring index uses a mask");
  VelocityEstimatorConfig cfg_{};
  std::array<std::int32_t, kSize> history_{};
  int head_ = 0;
  bool primed_ = false;
};

}  // namespace firmware::control
