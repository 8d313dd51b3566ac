// The tracking law (feedforward.hpp): control_law.hpp's PD -> compensator -> limit with the reference's velocity in
// the D term, the model's feed-forward added, and the compensator's u-sign from LawConfig::ff_sign_source. A function
// of its own, not a flag of control_law: the point-to-point law stays the code it was (docs/performance.md).
#pragma once

#include <cstdint>

#include "firmware/axis/control_law.hpp"
#include "firmware/axis/feedforward.hpp"

namespace firmware::axis {

template <typename N, bool kDelayed>
constexpr LawOutput<typename N::Value> control_law_ff(const LawConfig<N>& c, control::Compensator<N>& compensator,
                                                      std::int32_t error_counts, typename N::Value velocity_cpw,
                                                      int v_sign, const LawReference<typename N::Value>& ref) noexcept {
  using V = typename N::Value;
  LawOutput<V> o;
  // Eq. (11) in deviation variables: Kd acts on the velocity error v_ref - v (one saturation of the exact sum).
  o.u = control::pd_output(c.kp_per_count, c.kd_per_cpw, error_counts, velocity_cpw - ref.velocity_cpw);
  const V u_ff = control::mul(c.kv_ff_per_cpw, ref.velocity_cpw) + control::mul(c.ka_ff_per_cpt2, ref.accel_cpt2);
  const V u_total = o.u + u_ff;
  // Table 1's column: the PD output by default (the signal the sector argument is about, docs/tracking.md).
  const V sign_signal = c.ff_sign_source == FfSignSource::pd    ? o.u
                        : c.ff_sign_source == FfSignSource::sum ? u_total
                                                                : u_ff;
  const bool in_target_band =
      c.target_band_counts > 0 && error_counts <= c.target_band_counts && error_counts >= -c.target_band_counts;
  o.u_sign = in_target_band ? 0 : control::sign_with_band(sign_signal, c.u_zero_band, c.neg_u_zero_band);
  const control::CompensatorInput<V> in{sign_signal, o.u_sign, velocity_cpw, v_sign};
  if constexpr (kDelayed) {
    o.u_f = compensator.compensate_delayed(in);
  } else {
    o.u_f = compensator(in);
  }
  o.u_c = control::add_clamped(u_total, o.u_f, c.neg_torque_limit, c.torque_limit);
  o.saturated = !(o.u_c == u_total + o.u_f);
  return o;
}

// The sliding bracket (feedforward.hpp, LawConfig::slide_on) on control_law_ff's output, out of line: while the
// reference is fast and the axis moves its way, Table 1's force becomes the narrow bracket about f_hat (Eq. 4's rows
// 1, 2, 4, 5) and the command is formed again from the same u and u_ff. The compensator has run as always (its state
// follows the axis); a second call site of it would stop the compiler inlining it into the law (docs/tracking.md).
template <typename N>
[[gnu::noinline]] void apply_sliding_bracket(const LawConfig<N>& c, LawOutput<typename N::Value>& o, int v_sign,
                                             const LawReference<typename N::Value>& ref) noexcept {
  const auto v_ref = ref.velocity_cpw;
  if (v_sign > 0 && v_ref > c.slide_speed_cpw) {
    o.u_f = o.u_sign > 0 ? c.slide_fo_pos : c.slide_fu_pos;
  } else if (v_sign < 0 && v_ref < -c.slide_speed_cpw) {
    o.u_f = o.u_sign < 0 ? -c.slide_fo_neg : -c.slide_fu_neg;
  } else {
    return;
  }
  const auto u_total =
      o.u + (control::mul(c.kv_ff_per_cpw, ref.velocity_cpw) + control::mul(c.ka_ff_per_cpt2, ref.accel_cpt2));
  o.u_c = control::add_clamped(u_total, o.u_f, c.neg_torque_limit, c.torque_limit);
  o.saturated = !(o.u_c == u_total + o.u_f);
}

}  // namespace firmware::axis
