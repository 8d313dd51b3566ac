// The PD law of the paper, Eq. (11): u = Kp*e - Kd*dy/dt, with e = y_r - y (Eq. 12).
#pragma once

#include <cstdint>

namespace firmware::control {

// The gains as the user sets them, in SI units.
template <typename T>
struct PdGains {
  T kp{};  // N/m (controller units per metre of error)
  T kd{};  // N/(m/s)
};

// Eq. (11) in the loop's own units: e in counts, v in counts per velocity window, with the gains scaled to match
// (kp_per_count = Kp * metres_per_count, kd_per_cpw = Kd * metres_per_count * rate / N). mul_sub() is the number
// type's kp*e - kd*v (fixed.hpp: one saturation of the exact sum), so one line serves float and fixed point.
template <typename Gain, typename Value>
constexpr Value pd_output(Gain kp_per_count, Gain kd_per_cpw, std::int32_t error_counts, Value velocity_cpw) noexcept {
  return mul_sub(kp_per_count, error_counts, kd_per_cpw, velocity_cpw);  // Eq. (11)
}

}  // namespace firmware::control
