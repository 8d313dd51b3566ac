// The PD law of the paper, Eq. (11): u = Kp*e - Kd*dy/dt, with e = y_r - y (Eq. 12).
#pragma once

namespace firmware::control {

template <typename T>
struct PdGains {
  T kp{};  // N/m (controller units per metre of error)
  T kd{};  // N/(m/s)
};

template <typename T>
constexpr T pd_output(const PdGains<T>& g, T error_m, T velocity_mps) noexcept {
  return g.kp * error_m - g.kd * velocity_mps;  // Eq. (11)
}

}  // namespace firmware::control
