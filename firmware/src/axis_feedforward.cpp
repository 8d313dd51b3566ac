// The tick's tracking law (BasicAxis::feedforward_law), in a translation unit of its own: in axis.cpp its extra
// calls of the compensator changed what the compiler inlines into the point-to-point tick, which then cost 7
// instructions more per tick with feed-forward off (docs/tracking.md, "Cost").
#include "firmware/axis/axis.hpp"
#include "firmware/axis/control_law_ff.hpp"

namespace firmware::axis {
namespace {

// The sliding bracket (feedforward.hpp) on the law's result, out of line: Table 1's force replaced, the command formed
// again from the same u and u_ff. A second call site of the compensator here would stop the compiler inlining it into
// the law (docs/tracking.md "Cost"), so the law runs as it is and this only rewrites its output.
template <typename N>
[[gnu::noinline]] void apply_sliding(const LawConfig<N>& c, LawOutput<typename N::Value>& o, int v_sign,
                                     const LawReference<typename N::Value>& ref) noexcept {
  o.u_f = sliding_bracket(c, o.u_f, o.u_sign, v_sign, ref.velocity_cpw);
  const auto u_total =
      o.u + (control::mul(c.kv_ff_per_cpw, ref.velocity_cpw) + control::mul(c.ka_ff_per_cpt2, ref.accel_cpt2));
  o.u_c = control::add_clamped(u_total, o.u_f, c.neg_torque_limit, c.torque_limit);
  o.saturated = !(o.u_c == u_total + o.u_f);
}

}  // namespace

template <typename N>
LawOutput<typename N::Value> BasicAxis<N>::feedforward_law(std::int32_t e, V velocity, int v_sign) noexcept {
  LawOutput<V> o = delayed_ ? control_law_ff<N, true>(law_, compensator_, e, velocity, v_sign, ref_)
                            : control_law_ff<N, false>(law_, compensator_, e, velocity, v_sign, ref_);
  if (law_.slide_on) [[unlikely]]
    apply_sliding(law_, o, v_sign, ref_);
  return o;
}

template LawOutput<control::FloatNumeric::Value> BasicAxis<control::FloatNumeric>::feedforward_law(
    std::int32_t, control::FloatNumeric::Value, int) noexcept;
template LawOutput<control::FixedNumeric::Value> BasicAxis<control::FixedNumeric>::feedforward_law(
    std::int32_t, control::FixedNumeric::Value, int) noexcept;

}  // namespace firmware::axis
