// Small checks shared by the routines that drive the axis themselves (identification.hpp, friction_map.hpp) and by
// the parameters' validation: a finite value in a range, and a time in whole ticks.
#pragma once

#include <cmath>
#include <cstdint>

namespace firmware::axis::detail {

inline bool in_range(float x, float lo, float hi) noexcept { return std::isfinite(x) && x >= lo && x <= hi; }

// At least the time asked, saturated: a conversion of an out-of-range float to an integer is undefined.
inline std::uint32_t ticks_of(float seconds, float rate_hz) noexcept {
  const float t = std::ceil(seconds * rate_hz);
  return t < 1.0e9F ? static_cast<std::uint32_t>(t) : 1000000000U;
}

}  // namespace firmware::axis::detail
