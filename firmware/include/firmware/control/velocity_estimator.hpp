// Velocity from integer encoder counts, and the sampled-data meaning of "v = 0".
//
// v_hat = (n[k] - n[k-N]) * metres_per_count / (N * dt): a backward difference over a window of N ticks.
// "v = 0" means |n[k] - n[k-N]| <= zero_band_counts: no (or at most that many) counts moved over the window.
// With the defaults (N = 1, band 0) the axis is "at rest" exactly when the encoder did not change in the last tick;
// at 1 kHz and 1 um/count the smallest non-zero estimate is then 1 mm/s. See docs/architecture.md.
#pragma once

#include <array>
#include <cstdint>

namespace firmware::control {

struct VelocityEstimatorConfig {
  static constexpr int kMaxWindowTicks = 31;  // history of 32: a power of two
  int window_ticks = 1;                       // N, 1..kMaxWindowTicks
  int zero_band_counts = 0;                   // |count change over the window| <= this means v = 0
};

template <typename T>
struct VelocityEstimate {
  T velocity_mps{};
  int sign = 0;  // sampled sign: 0 is "v = 0"
};

template <typename T>
class VelocityEstimator {
 public:
  // counts_to_mps = metres_per_count * control_rate_hz (the scale of one count per tick).
  void configure(const VelocityEstimatorConfig& cfg, T counts_to_mps) noexcept {
    cfg_ = cfg;
    scale_ = counts_to_mps / static_cast<T>(cfg.window_ticks);
    primed_ = false;
  }

  // Forget the history: the next sample counts as rest (used on enable and after a fault).
  void reset() noexcept { primed_ = false; }

  VelocityEstimate<T> update(std::int32_t counts) noexcept {
    if (!primed_) {
      history_.fill(counts);
      head_ = 0;
      primed_ = true;
    }
    // history_ holds the last kMaxWindowTicks + 1 samples; head_ is the newest.
    head_ = (head_ + 1) & (kSize - 1);
    history_[static_cast<std::size_t>(head_)] = counts;
    const int oldest = (head_ + kSize - cfg_.window_ticks) & (kSize - 1);
    // Difference in 64 bits: a wrap of the 32-bit count near its ends must not overflow.
    const std::int64_t delta = static_cast<std::int64_t>(counts) - history_[static_cast<std::size_t>(oldest)];
    VelocityEstimate<T> e;
    e.velocity_mps = static_cast<T>(delta) * scale_;
    e.sign = delta > cfg_.zero_band_counts ? 1 : (delta < -cfg_.zero_band_counts ? -1 : 0);
    if (e.sign == 0) e.velocity_mps = T{};  // "v = 0" is a zero estimate too, so PD and compensator agree
    return e;
  }

 private:
  static constexpr int kSize = VelocityEstimatorConfig::kMaxWindowTicks + 1;
  static_assert((kSize & (kSize - 1)) == 0, "ring index uses a mask");
  VelocityEstimatorConfig cfg_{};
  T scale_{};
  std::array<std::int32_t, kSize> history_{};
  int head_ = 0;
  bool primed_ = false;
};

}  // namespace firmware::control
