// The tick's tracking law (BasicAxis::feedforward_law), in a translation unit of its own: in axis.cpp its extra
// calls of the compensator changed what the compiler inlines into the point-to-point tick, which then cost 7
// instructions more per tick with feed-forward off (docs/tracking.md, "Cost").
#include "firmware/axis/axis.hpp"
#include "firmware/axis/control_law_ff.hpp"

namespace firmware::axis {

template <typename N>
LawOutput<typename N::Value> BasicAxis<N>::feedforward_law(std::int32_t e, V velocity, int v_sign) noexcept {
  LawOutput<V> o = delayed_ ? control_law_ff<N, true>(law_, compensator_, e, velocity, v_sign, ref_)
                            : control_law_ff<N, false>(law_, compensator_, e, velocity, v_sign, ref_);
  if (law_.slide_on) [[unlikely]]
    apply_sliding_bracket(law_, o, v_sign, ref_);
  return o;
}

template LawOutput<control::FloatNumeric::Value> BasicAxis<control::FloatNumeric>::feedforward_law(
    std::int32_t, control::FloatNumeric::Value, int) noexcept;
template LawOutput<control::FixedNumeric::Value> BasicAxis<control::FixedNumeric>::feedforward_law(
    std::int32_t, control::FixedNumeric::Value, int) noexcept;

}  // namespace firmware::axis
