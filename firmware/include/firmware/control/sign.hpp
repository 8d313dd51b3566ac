// Sampled-data signs: what "v = 0" and "u = 0" mean in the loop. A value inside +/-band counts as zero.
#pragma once

namespace firmware::control {

// +1, 0 or -1. With band = 0 only an exact zero is zero (the paper's continuous-time meaning).
template <typename T>
constexpr int sign_with_band(T x, T band) noexcept {
  if (x > band) return 1;
  if (x < -band) return -1;
  return 0;
}

// The same with -band given (precomputed once: a saturating negation costs instructions in fixed point).
template <typename T>
constexpr int sign_with_band(T x, T band, T neg_band) noexcept {
  if (x > band) return 1;
  if (x < neg_band) return -1;
  return 0;
}

}  // namespace firmware::control
