// One tick's arithmetic, after feedback and before the command: PD (Eq. 11) -> compensator (Eq. 1 / Kubo / Eq. 4)
// -> torque limit. Written once over the number policy N (numeric.hpp): float and fixed point run this same code.
#pragma once

#include <cstdint>

#include "firmware/axis/feedforward.hpp"
#include "firmware/control/compensators.hpp"
#include "firmware/control/numeric.hpp"
#include "firmware/control/pd.hpp"
#include "firmware/control/sign.hpp"

namespace firmware::axis {

// The law's parameters in the loop's units (counts, counts per velocity window, N), converted once by configure.
template <typename N>
struct LawConfig {
  typename N::Gain kp_per_count{};  // Kp * metres_per_count
  typename N::Gain kd_per_cpw{};    // Kd * metres_per_count * control_rate / window_ticks
  typename N::Value u_zero_band{};
  typename N::Value neg_u_zero_band{};  // -u_zero_band
  std::int32_t target_band_counts = 0;  // > 0: |e| <= band counts as u = 0 for the compensator
  typename N::Value torque_limit{};
  typename N::Value neg_torque_limit{};  // -torque_limit
  // Feed-forward (feedforward.hpp; read only by control_law_ff): u_ff = kv_ff*v_ref + ka_ff*a_ref.
  typename N::Gain kv_ff_per_cpw{};   // viscous_Nspm * metres_per_count * control_rate / window_ticks
  typename N::Gain ka_ff_per_cpt2{};  // inertia_kg * metres_per_count * control_rate^2
  FfSignSource ff_sign_source = FfSignSource::pd;
  // The sliding bracket (feedforward.hpp): on when slide_on; forces per direction, speed in counts per window.
  bool slide_on = false;
  typename N::Value slide_speed_cpw{};
  typename N::Value slide_fo_pos{}, slide_fu_pos{}, slide_fo_neg{}, slide_fu_neg{};
};

template <typename V>
struct LawOutput {
  V u{};    // PD output
  V u_f{};  // friction compensation
  V u_c{};  // compensated, limited command
  int u_sign = 0;
  bool saturated = false;
};

// kDelayed: the law at a transport delay d >= 1 (control_law_delayed), which calls the compensator's own entry point
// for it; the default (false) is the delay-0 law, compiled as if the delayed one did not exist.
template <typename N, bool kDelayed = false>
constexpr LawOutput<typename N::Value> control_law(const LawConfig<N>& c, control::Compensator<N>& compensator,
                                                   std::int32_t error_counts, typename N::Value velocity_cpw,
                                                   int v_sign) noexcept {
  using V = typename N::Value;
  LawOutput<V> o;
  o.u = control::pd_output(c.kp_per_count, c.kd_per_cpw, error_counts, velocity_cpw);  // Eq. (11)
  const bool in_target_band =
      c.target_band_counts > 0 && error_counts <= c.target_band_counts && error_counts >= -c.target_band_counts;
  o.u_sign = in_target_band ? 0 : control::sign_with_band(o.u, c.u_zero_band, c.neg_u_zero_band);
  const control::CompensatorInput<V> in{o.u, o.u_sign, velocity_cpw, v_sign};
  if constexpr (kDelayed) {
    o.u_f = compensator.compensate_delayed(in);  // proposed-sampled with the hold-off over the delay
  } else {
    o.u_f = compensator(in);
  }
  // Eq. (3), limited. The sum is limited exactly (fixed point: no saturation of the sum first, which the limit makes
  // redundant); saturated compares with the sum as the number type forms it.
  o.u_c = control::add_clamped(o.u, o.u_f, c.neg_torque_limit, c.torque_limit);
  o.saturated = !(o.u_c == o.u + o.u_f);
  return o;
}

// The law at a transport delay d >= 1, for a compensator configured with d >= 1 whose delayed() is true
// (Compensator::configure): proposed-sampled with the hold-off over the delay (compensators.hpp, refinement 3).
template <typename N>
constexpr LawOutput<typename N::Value> control_law_delayed(const LawConfig<N>& c, control::Compensator<N>& compensator,
                                                           std::int32_t error_counts, typename N::Value velocity_cpw,
                                                           int v_sign) noexcept {
  return control_law<N, true>(c, compensator, error_counts, velocity_cpw, v_sign);
}

}  // namespace firmware::axis
