// One tick's arithmetic, after feedback and before the command: PD (Eq. 11) -> compensator (Eq. 1 / Kubo / Eq. 4)
// -> torque limit. Written once over the number type T so that a fixed-point instantiation can follow.
#pragma once

#include <cstdint>

#include "firmware/control/compensators.hpp"
#include "firmware/control/pd.hpp"
#include "firmware/control/sign.hpp"
#include "firmware/control/velocity_estimator.hpp"

namespace firmware::axis {

template <typename T>
struct LawConfig {
  T metres_per_count{};
  control::PdGains<T> gains{};
  T u_zero_band{};
  std::int32_t target_band_counts = 0;  // > 0: |e| <= band counts as u = 0 for the compensator
  T torque_limit{};
};

template <typename T>
struct LawOutput {
  T error_m{};
  T u{};    // PD output
  T u_f{};  // friction compensation
  T u_c{};  // compensated, limited command
  int u_sign = 0;
  bool saturated = false;
};

template <typename T>
constexpr LawOutput<T> control_law(const LawConfig<T>& c, control::Compensator<T>& compensator,
                                   std::int32_t error_counts, const control::VelocityEstimate<T>& v) noexcept {
  LawOutput<T> o;
  o.error_m = static_cast<T>(error_counts) * c.metres_per_count;
  o.u = control::pd_output(c.gains, o.error_m, v.velocity_mps);
  const bool in_target_band =
      c.target_band_counts > 0 && error_counts <= c.target_band_counts && error_counts >= -c.target_band_counts;
  o.u_sign = in_target_band ? 0 : control::sign_with_band(o.u, c.u_zero_band);
  o.u_f = compensator(control::CompensatorInput<T>{o.u, o.u_sign, v.velocity_mps, v.sign});
  const T raw = o.u + o.u_f;  // Eq. (3)
  o.u_c = raw;
  if (raw > c.torque_limit) o.u_c = c.torque_limit;
  if (raw < -c.torque_limit) o.u_c = -c.torque_limit;
  o.saturated = o.u_c != raw;
  return o;
}

}  // namespace firmware::axis
