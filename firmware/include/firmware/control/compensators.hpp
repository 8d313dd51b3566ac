// The friction compensators, one type each, and the parameter that selects one. All return u_f, the value added to
// the PD output: u_c = u + u_f (Eq. 3). Signs are the loop's sampled-data signs (see sign.hpp, velocity_estimator.hpp):
// v_sign == 0 means "v = 0", u_sign == 0 means "u = 0".
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/control/coulomb_estimator.hpp"
#include "firmware/control/friction_table.hpp"
#include "firmware/control/numeric.hpp"

namespace firmware::control {

enum class CompensatorKind : std::uint8_t {
  none = 0,
  conventional = 1,
  kubo = 2,
  proposed = 3,          // plain Eq. (4)
  proposed_sampled = 4,  // Eq. (4) with the sampled-data refinements (SampledProposedCompensator)
};

template <typename T>
struct CompensatorInput {
  T u{};           // PD output
  int u_sign = 0;  // sampled sign of u: -1, 0 or +1
  T velocity{};    // velocity estimate (in the loop: counts per velocity window)
  int v_sign = 0;  // sampled sign of v: -1, 0 or +1
};

template <typename T>
struct NoCompensator {
  constexpr T operator()(const CompensatorInput<T>& /*in*/) const noexcept { return T{}; }
};

// Eq. (1): u_c = u + f_hat * sgn(v), with sgn(0) = 0. Separate estimates per direction (f_pos for v > 0).
template <typename T>
struct ConventionalCompensator {
  T f_pos{};
  T f_neg{};
  constexpr T operator()(const CompensatorInput<T>& in) const noexcept {
    if (in.v_sign > 0) return f_pos;   // Eq. (1), v > 0
    if (in.v_sign < 0) return -f_neg;  // Eq. (1), v < 0
    return T{};                        // Eq. (1) with sgn(0) = 0
  }
};

// Kubo, Anwar and Tomizuka (1986): the sign of v above a threshold speed, the sign of the controller output u at
// or below it.
template <typename T>
struct KuboCompensator {
  T f_pos{};
  T f_neg{};
  T threshold{};      // in the units of CompensatorInput::velocity
  T neg_threshold{};  // -threshold, precomputed
  constexpr T operator()(const CompensatorInput<T>& in) const noexcept {
    const bool fast = in.velocity > threshold || in.velocity < neg_threshold;
    const int s = fast ? in.v_sign : in.u_sign;
    if (s > 0) return f_pos;
    if (s < 0) return -f_neg;
    return T{};
  }
};

// The paper's law, Eq. (4) and Table 1: over-compensate (f_o) when u pushes the way the axis moves or starts from
// rest, under-compensate (f_u) when u opposes the motion, so that the friction block's gain stays in [1, inf).
// The boundary cases are exactly as printed in Eq. (4).
template <typename T>
struct ProposedCompensator {
  T fo_pos{};
  T fo_neg{};
  T fu_pos{};
  T fu_neg{};
  constexpr T operator()(const CompensatorInput<T>& in) const noexcept {
    const int v = in.v_sign;
    const int u = in.u_sign;
    if (v >= 0 && u > 0) return fo_pos;   // Eq. (4) row 1: v >= 0 and u > 0 -> f_o+  (Table 1: OC)
    if (v > 0 && u <= 0) return fu_pos;   // Eq. (4) row 2: v > 0 and u <= 0 -> f_u+  (Table 1: UC)
    if (v == 0 && u == 0) return T{};     // Eq. (4) row 3: v = 0 and u = 0  -> 0
    if (v < 0 && u >= 0) return -fu_neg;  // Eq. (4) row 4: v < 0 and u >= 0 -> -f_u- (Table 1: UC)
    return -fo_neg;                       // Eq. (4) row 5: v <= 0 and u < 0 -> -f_o- (Table 1: OC)
  }
};

template <typename T>
struct CompensatorParams {
  CompensatorKind kind = CompensatorKind::none;
  T conventional_f_pos{};  // Eq. (1) / Kubo estimate, +x
  T conventional_f_neg{};  // Eq. (1) / Kubo estimate, -x (a magnitude)
  T kubo_threshold_mps{};
  T fo_pos{};  // Eq. (4) over-compensation, must satisfy Eq. (5): f_o >= f_s
  T fo_neg{};
  T fu_pos{};  // Eq. (4) under-compensation, must satisfy Eq. (6): f_u <= f_c
  T fu_neg{};
  // proposed_sampled (the defaults are the shipped tuning, docs/compensation.md): while stuck, the over-compensation
  // rises from f_u to f_o at this rate instead of stepping to f_o at once; 0 means plain Eq. 4.
  T breakaway_ramp_Nps = T(2000);
  T breakaway_margin_N = T(2);     // moving OC = min(f_o, learned break-away + margin); >= one ramp step keeps
                                   // the sector argument (docs/compensation.md)
  T breakaway_backoff_N = T(0.5);  // a new ramp starts this far below the learned break-away
  bool breakaway_pulsed = true;    // the ramp's levels as one-tick pulses with f_u between them
  // The ramp used instead of breakaway_ramp_Nps when the loop has a transport delay d >= 1 (a CiA 402 drive over
  // CAN), where proposed-sampled also holds off over the delay (SampledProposedCompensator, refinement 3). 0 means
  // plain Eq. 4 at d >= 1.
  T breakaway_ramp_delayed_Nps = T(1200);
  // The on-line break-away (9/10): while stuck, the ramp may rise past f_o up to this multiple of f_o (1: capped at
  // f_o, as before). The friction has then drifted above f_o (Eq. 5 no longer holds for the configured value); the
  // level that breaks the axis away is learned as before and, above f_o, sets the moving over-compensation to it
  // plus the margin: Eq. (5) is kept with the learned f_s in place of the configured f_o, up to the ceiling.
  T breakaway_ceiling_ratio = T(1.5);
  // The on-line Coulomb bound (9/10, coulomb_estimator.hpp): every rest-to-rest slide measures the direction's mean
  // sliding friction F, and f_u of proposed and proposed-sampled follows Eq. (6) with it: f_u <= F - its quantisation
  // - coulomb_margin_N, never above the configured f_u, never below 0. Down at once (the safe side of Eq. 6), up by
  // at most coulomb_rise_N per slide (the bounded adaptation rate).
  bool coulomb_online = true;
  T coulomb_margin_N = T(0.5);
  T coulomb_rise_N = T(0.25);
};

// Eq. (4) refined for a sampled, quantised loop ("proposed-sampled"). Refinements that keep Table 1's signs:
//
// 1. Rising, pulsed break-away. At rest with u != 0, plain Eq. (4) applies the full f_o at once, which at 1 kHz
//    throws the mass several counts past a nearby target. Here the compensation starts at f_u (below every f_c, so
//    below every f_s by Eq. 6) and rises by one ramp step per pulse while the axis stays stuck, up to f_o. Pulsed
//    (the default), each level is held for one tick with f_u between levels, so that a break-away, which the
//    encoder may only show a tick or two later, is already released when it is seen: a short hop, not a slide.
// 2. Learned break-away. The level before the one that broke the axis away is the direction's break-away force to
//    within a ramp step. It is remembered per direction: the next ramp starts backoff below it (a re-start takes a
//    few ticks, not (f_o - f_u)/step), and while moving with u pushing the motion (Table 1's OC cells) the
//    over-compensation is min(f_o, learned + margin) instead of f_o: with margin >= one step it still exceeds the
//    sliding friction F(v) <= f_s (the sector argument), while the excess that carries the mass past a near target
//    shrinks from f_o - f_s to about the margin.
// 3. Hold-off over the transport delay d (d >= 1 only; at d = 0 the tick does not run it). With d ticks of delay a
//    command acts d ticks after the feedback it was computed from, so an over-compensating kick (|u_f| > f_u: a
//    ramp level at rest or the moving OC) that the law would end at once lasts d + 1 ticks or more. While an
//    over-compensating command is still in flight (one of the last d commands sent), an over-compensating decision
//    sends f_u of the same sign instead, and a ramp level held so does not rise. Ticks, not decisions, are counted:
//    the state is the last d commands, as in the drive's own queue, so that two runs a count apart do not hold
//    different kicks after arbitrarily old history. Its own entry point, delayed(), which the axis calls instead of
//    the delay-0 tick (Compensator::compensate_delayed, control_law_delayed), so that the delay-0 code is as without
//    it.
// Where the sector argument holds and where it does not: docs/compensation.md.
template <typename T>
struct SampledProposedConfig {
  T ramp_per_tick{};    // rise of the break-away compensation per tick (0: plain Eq. 4)
  T margin{};           // learned break-away + margin caps the moving over-compensation
  T backoff{};          // a new ramp starts this far below the learned break-away
  bool pulsed = false;  // ramp levels only every other tick, f_u in between (impulsive break-away)
  T ceiling_pos{};      // the ramp's top while stuck, per direction, when above f_o (0 or below f_o: f_o)
  T ceiling_neg{};
};

template <typename N>
class Compensator;

template <typename T>
class SampledProposedCompensator {
 public:
  constexpr SampledProposedCompensator() = default;
  // delay_ticks: the loop's transport delay d (the hold-off's length; 0: no hold-off).
  constexpr SampledProposedCompensator(const ProposedCompensator<T>& law, const SampledProposedConfig<T>& cfg,
                                       int delay_ticks = 0) noexcept
      : law_(law), cfg_(cfg), holdoff_(delay_ticks > 0 ? delay_ticks : 0) {
    fu_[kPos] = law.fu_pos;
    fu_[kNeg] = law.fu_neg;
    fo_[kPos] = law.fo_pos;
    fo_[kNeg] = law.fo_neg;
    top_[kPos] = cfg.ceiling_pos > law.fo_pos ? cfg.ceiling_pos : law.fo_pos;
    top_[kNeg] = cfg.ceiling_neg > law.fo_neg ? cfg.ceiling_neg : law.fo_neg;
    fo_step_[kPos] = law.fo_pos + cfg.ramp_per_tick;
    fo_step_[kNeg] = law.fo_neg + cfg.ramp_per_tick;
    fu_command_[kPos] = law.fu_pos;   // Eq. (4) row 2
    fu_command_[kNeg] = -law.fu_neg;  // Eq. (4) row 4
    reset();
  }

  // Forget the stop, what was learned and the commands in flight (on enable, after a fault, when parameters change).
  constexpr void reset() noexcept {
    ramp_ = T{};
    ramp_sign_ = 0;
    learn(+1, T{});
    learn(-1, T{});
    in_flight_ = 0;
  }

  constexpr T operator()(const CompensatorInput<T>& in) noexcept {
    if (cfg_.ramp_per_tick <= T{}) return law_(in);
    return holdoff_ > 0 ? delayed(in) : ramped(in);
  }

  // Refinement 3: the tick at d >= 1. Requires cfg_.ramp_per_tick > 0 and holdoff() > 0. Out of line: the tick at
  // d >= 1 calls it through its own entry point, and the delay-0 code never does.
  [[gnu::noinline]] constexpr T delayed(const CompensatorInput<T>& in) noexcept {
    const bool busy = in_flight_ > 0;  // an over-compensating command sent in the last d ticks still acts
    if (busy) --in_flight_;
    if (in.v_sign != 0) {  // moving: no ramp level to hold (the stop's state is only kept at rest, below)
      const T uf = moving(in);
      if (!(uf > fu_[kPos] || uf < fu_command_[kNeg])) return uf;  // UC: unchanged
      if (!busy) {
        in_flight_ = holdoff_;
        return uf;
      }
      return uf > T{} ? fu_command_[kPos] : fu_command_[kNeg];
    }
    const T ramp = ramp_;
    const T last_u = last_u_;
    const bool risen = risen_;
    const int stop = ramp_sign_;
    const T uf = ramped(in);
    if (!(uf > fu_[kPos] || uf < fu_command_[kNeg])) return uf;  // u = 0 or the ramp at f_u: unchanged
    if (!busy) {
      in_flight_ = holdoff_;
      return uf;
    }
    if (stop == ramp_sign_) {  // a level of the same stop, held: it does not rise
      ramp_ = ramp;
      last_u_ = last_u;
      risen_ = risen;
    }
    return uf > T{} ? fu_command_[kPos] : fu_command_[kNeg];
  }

  // The hold-off's length d, and for how many more ticks the last over-compensating command sent is in flight.
  [[nodiscard]] constexpr int holdoff() const noexcept { return holdoff_; }
  [[nodiscard]] constexpr int in_flight() const noexcept { return in_flight_; }

  // The learned break-away force of a direction (+1 / -1), 0 while unknown.
  [[nodiscard]] constexpr T learned(int direction) const noexcept { return learned_[direction > 0 ? kPos : kNeg]; }

  // The f_u of a direction (a magnitude) as the tick uses it from the next tick on: the on-line Coulomb bound
  // (Compensator::bound_fu). The stop in progress and what was learned stay.
  constexpr void set_fu(int direction, T fu) noexcept {
    const auto d = side(direction);
    fu_[d] = fu;
    fu_command_[d] = direction > 0 ? fu : -fu;  // Eq. (4) rows 2 and 4
  }

  // A direction's f_o, f_u and the stuck ramp's top (magnitudes) from the next tick on: the friction table's estimate
  // at the position (Compensator::set_table). What was learned stays, capped anew; a ramp above the new top drops to
  // it.
  constexpr void set_levels(int direction, T fo, T fu, T top) noexcept {
    const auto d = side(direction);
    const bool above = start_cap_[d] > fo_[d];  // the last break-away needed more than f_o (refinement 4)
    fo_[d] = fo;
    top_[d] = top > fo ? top : fo;
    fo_step_[d] = fo + cfg_.ramp_per_tick;
    set_fu(direction, fu);
    (direction > 0 ? law_.fo_pos : law_.fo_neg) = fo;
    (direction > 0 ? law_.fu_pos : law_.fu_neg) = fu;
    if (ramp_sign_ == direction && ramp_ > top_[d]) ramp_ = top_[d];
    learn(direction, learned_[d], above);
  }

 private:
  template <typename N>
  friend class Compensator;  // calls ramped() directly: configure() has checked ramp_per_tick > 0

  // The per-direction values below are indexed by the direction's sign + 1, so that a sign indexes them directly.
  static constexpr int kNeg = 0;
  static constexpr int kPos = 2;
  // Widened before the + 1, so that the + 1 folds into the address.
  static constexpr std::ptrdiff_t side(int sign) noexcept { return static_cast<std::ptrdiff_t>(sign) + 1; }

  // Requires cfg_.ramp_per_tick > 0.
  [[gnu::always_inline]] constexpr T ramped(const CompensatorInput<T>& in) noexcept {
    if (in.v_sign != 0) return moving(in);
    if (in.u_sign == 0) {  // Eq. (4) row 3: at rest with u = 0
      ramp_sign_ = 0;
      return T{};
    }
    return at_rest(in);
  }

  constexpr T at_rest(const CompensatorInput<T>& in) noexcept {
    const auto d = side(in.u_sign);
    if (ramp_sign_ != in.u_sign) {  // a new stop, or u changed sign while stuck: start the ramp
      ramp_sign_ = in.u_sign;
      ramp_ = learned_[d] > T{} ? learned_[d] - cfg_.backoff - (in.u_sign > 0 ? in.u : -in.u) : fu_[d];
      if (ramp_ < fu_[d]) ramp_ = fu_[d];
      // A new stop starts at most at f_o unless the last break-away of this direction needed more (refinement 4):
      // a learned total that includes a large u is no evidence of friction above f_o.
      if (ramp_ > start_cap_[d]) ramp_ = start_cap_[d];
      risen_ = false;
      release_next_ = cfg_.pulsed;
    } else if (release_next_) {
      release_next_ = false;  // release after each level: a break-away ends in a short hop
      return fu_command_[d];
    } else {
      release_next_ = cfg_.pulsed;
      // ramp_ <= top here (it was capped when set, in this direction) and the step is > 0: the capped sum never
      // goes below ramp_, so only the cap is checked (add_capped, fixed.hpp). The top is f_o, or the ceiling above
      // it (refinement 4).
      ramp_ = add_capped(ramp_, cfg_.ramp_per_tick, top_[d]);
      risen_ = true;
    }
    last_u_ = in.u;
    return in.u_sign > 0 ? ramp_ : -ramp_;  // Eq. (4) rows 1 and 5 (OC at rest), reached through the ramp
  }

  constexpr T moving(const CompensatorInput<T>& in) noexcept {
    // First tick of motion after a ramp that rose (ramp_sign_ is cleared on every moving tick, so this is the
    // first): the previous commands bracket the break-away force.
    if (ramp_sign_ == in.v_sign && risen_) learn_break_away(in.v_sign);
    ramp_sign_ = 0;
    // Eq. (4) rows 1, 2, 4, 5 for v != 0: u pushing the motion (Table 1 OC) or not (UC).
    const auto d = side(in.v_sign);
    return in.u_sign == in.v_sign ? oc_moving_[d] : fu_command_[d];
  }

  // The count may change a tick after the mass broke away: take the lower of the last two ramp levels. The last
  // level's command u + u_f is formed here from its parts (ramp_ and last_u_ change only on a level's tick).
  constexpr void learn_break_away(int direction) noexcept {
    const bool pos = direction > 0;
    const T last_command = last_u_ + (pos ? ramp_ : -ramp_);
    // The level below the breaking one held the axis with u + level: above f_o, the friction is above f_o.
    learn(direction, (pos ? last_command : -last_command) - cfg_.ramp_per_tick, ramp_ > fo_step_[side(direction)]);
  }

  // Sets a direction's learned break-away and what follows from it (rare: once per stop, and on reset).
  // above_fo: the axis stayed stuck at a level above f_o (only with a ceiling), so the friction has drifted past
  // f_o; Eq. (5) is then kept with the learned value in place of f_o, up to the ceiling, and the next stop's ramp
  // may start above f_o.
  constexpr void learn(int direction, T known, bool above_fo = false) noexcept {
    const bool pos = direction > 0;
    const auto d = side(direction);
    learned_[d] = known;
    const T hi = above_fo ? top_[d] : fo_[d];
    start_cap_[d] = hi;
    // Eq. (4) rows 1 and 5, hi; once learned, Table 1 OC while moving is capped at the learned break-away plus the
    // margin.
    T oc = hi;
    if (known > T{}) {
      const T cap = known + cfg_.margin;
      if (oc > cap) oc = cap;
    }
    oc_moving_[d] = pos ? oc : -oc;
  }

  ProposedCompensator<T> law_{};
  SampledProposedConfig<T> cfg_{};
  // Per direction, kept in the form the tick reads them (no negation or cap on the tick).
  T fu_[3] = {};          // f_u, a magnitude
  T fo_[3] = {};          // f_o, a magnitude
  T top_[3] = {};         // the stuck ramp's top: f_o, or the ceiling above it
  T fo_step_[3] = {};     // f_o + one ramp step: a level above it had a level above f_o below it
  T fu_command_[3] = {};  // the signed UC command, +f_u+ or -f_u- (Eq. 4 rows 2 and 4; the pulses' off level)
  T oc_moving_[3] = {};   // the signed OC command while moving: +-f_o, capped at learned + margin once learned
  T learned_[3] = {};     // the break-away force (a magnitude), 0 while unknown
  T start_cap_[3] = {};   // a new stop's ramp starts at most here: f_o, or the ceiling once learned above f_o
  T ramp_{};              // the ramp's level, a magnitude, <= top_ of its direction
  T last_u_{};            // u on the last level's tick (not on the pulses' off ticks)
  int ramp_sign_ = 0;
  bool release_next_ = false;  // the next stuck tick is a pulse's off tick
  bool risen_ = false;         // the current ramp has risen at least once
  int holdoff_ = 0;            // d: ticks an over-compensating command is in flight (0: no hold-off)
  int in_flight_ = 0;          // ticks the last over-compensating command sent is still in flight
};

// The selected compensator: a switch on the kind, no virtual call, no heap. Holds the little state a sampled-data
// refinement needs. N is the number policy (numeric.hpp); the parameters are the user's, in float and SI units, and
// are converted here once, at configure time.
template <typename N>
class Compensator {
 public:
  using T = typename N::Value;

  // mps_to_velocity: the factor from m/s to the loop's velocity unit (counts per velocity window). delay_ticks: the
  // loop's transport delay d (the certificate's, AxisParams::stability.delay_ticks). At d >= 1 proposed-sampled
  // ramps at breakaway_ramp_delayed_Nps and holds off over the delay, and delayed() is true: the tick then calls
  // compensate_delayed() instead of operator(). At d = 0 everything is as without the delay.
  // table_margin_N >= 0: the friction table is in force (set_table gives the estimates at the position), with that
  // margin and f_u fraction (FrictionTableParams); below 0 (the default), the configured values are.
  constexpr void configure(const CompensatorParams<float>& p, float control_rate_hz, float mps_to_velocity,
                           int delay_ticks = 0, float table_margin_N = -1.0F, float table_fu_fraction = 1.0F) noexcept {
    const int d = delay_ticks > 0 ? delay_ticks : 0;
    kind_ = p.kind;
    conventional_ = {N::value(p.conventional_f_pos), N::value(p.conventional_f_neg)};
    kubo_ = {conventional_.f_pos, conventional_.f_neg, N::value(p.kubo_threshold_mps * mps_to_velocity),
             N::value(-p.kubo_threshold_mps * mps_to_velocity)};
    proposed_ = {N::value(p.fo_pos), N::value(p.fo_neg), N::value(p.fu_pos), N::value(p.fu_neg)};
    sampled_ = SampledProposedCompensator<T>(
        proposed_,
        SampledProposedConfig<T>{
            N::value((d > 0 ? p.breakaway_ramp_delayed_Nps : p.breakaway_ramp_Nps) / control_rate_hz),
            N::value(p.breakaway_margin_N), N::value(p.breakaway_backoff_N), p.breakaway_pulsed,
            N::value(p.breakaway_ceiling_ratio * p.fo_pos), N::value(p.breakaway_ceiling_ratio * p.fo_neg)},
        d);
    // Without a ramp proposed-sampled is plain Eq. (4) (SampledProposedCompensator::operator()): run it as that, so
    // that the tick's fast path below needs no second test.
    if (kind_ == CompensatorKind::proposed_sampled && sampled_.cfg_.ramp_per_tick <= T{}) {
      kind_ = CompensatorKind::proposed;
    }
    delayed_ = d > 0 && kind_ == CompensatorKind::proposed_sampled;
    coulomb_online_ = p.coulomb_online;
    coulomb_margin_N_ = p.coulomb_margin_N;
    coulomb_rise_N_ = p.coulomb_rise_N;
    fu_configured_[0] = fu_now_[0] = p.fu_neg;
    fu_configured_[1] = fu_now_[1] = p.fu_pos;
    fo_now_[0] = p.fo_neg;
    fo_now_[1] = p.fo_pos;
    estimate_[0] = estimate_[1] = 0.0F;
    table_ = table_margin_N >= 0.0F;
    table_margin_N_ = table_ ? table_margin_N : 0.0F;
    table_fu_fraction_ = table_fu_fraction;
    table_scale_[0] = table_scale_[1] = 1.0F;
    ceiling_ratio_ = p.breakaway_ceiling_ratio;
  }
  // Forgets the stop and the learned break-aways; the on-line Coulomb bound stays (the friction did not change
  // because the loop was opened): only configure() resets it.
  constexpr void reset() noexcept { sampled_.reset(); }

  // The on-line Coulomb bound is asked for and the kind has an f_u to bound (proposed, proposed-sampled).
  [[nodiscard]] constexpr bool coulomb_online() const noexcept {
    return coulomb_online_ && (kind_ == CompensatorKind::proposed || kind_ == CompensatorKind::proposed_sampled);
  }

  // The on-line Coulomb bound (9/10): a slide in e.direction (+1 / -1) measured the mean sliding friction e.friction_N.
  // Eq. (6) with it: f_u <= F - uncertainty - margin, in [0, configured f_u]; lowered at once, raised by at most the
  // rise per slide. Rare (once per slide): float. Applies to proposed and proposed-sampled (their f_u); the
  // conventional and Kubo estimates stay as configured.
  // With the friction table, table_mean_fc_N is the table's f_c of the direction averaged over the slide
  // (friction_table.hpp, mean_fc): the bound is then a factor on the table's shape, f_u(x) <= s f_c(x) with
  // s = (F - uncertainty - margin) / table mean, in [0, 1], raised by at most the rise (over the mean) per slide.
  [[gnu::noinline]] constexpr void bound_fu(const CoulombEstimate& e, float table_mean_fc_N = 0.0F) noexcept {
    const int i = e.direction > 0 ? 1 : 0;
    estimate_[i] = e.friction_N;
    if (table_) {
      if (!(table_mean_fc_N > 0.0F)) return;  // a table of f_c = 0 here: nothing to scale, f_u stays 0
      float s = (e.friction_N - e.uncertainty_N - coulomb_margin_N_) / table_mean_fc_N;
      if (s > 1.0F) s = 1.0F;
      const float rise = coulomb_rise_N_ / table_mean_fc_N;
      if (s > table_scale_[i] + rise) s = table_scale_[i] + rise;
      if (s < 0.0F) s = 0.0F;
      table_scale_[i] = s;
      apply_table(e.direction);
      return;
    }
    float fu = e.friction_N - e.uncertainty_N - coulomb_margin_N_;
    if (fu > fu_configured_[i]) fu = fu_configured_[i];
    if (fu > fu_now_[i] + coulomb_rise_N_) fu = fu_now_[i] + coulomb_rise_N_;
    if (fu < 0.0F) fu = 0.0F;
    fu_now_[i] = fu;
    const T v = N::value(fu);
    sampled_.set_fu(e.direction, v);
    (e.direction > 0 ? proposed_.fu_pos : proposed_.fu_neg) = v;
  }
  // The friction table's values at the position (friction_table.hpp), from the next tick on (rare: when the position
  // has left the window of the last reading; out of line). Eq. (4): f_o = f_s + margin, f_u = min(f_c - margin,
  // fraction f_c) (not below 0; with the on-line bound, not above s f_c either), the ramp's top the ceiling ratio
  // times f_o; Eq. (1) and Kubo: f_hat = f_c.
  [[gnu::noinline]] constexpr void set_table(const FrictionAt& a) noexcept {
    at_ = a;
    conventional_.f_pos = kubo_.f_pos = N::value(a.fc_pos_N);
    conventional_.f_neg = kubo_.f_neg = N::value(a.fc_neg_N);
    apply_table(+1);
    apply_table(-1);
  }
  // The f_o in force for a direction (+1 / -1): the configured one, or the table's at the last reading.
  [[nodiscard]] constexpr float fo_in_force(int direction) const noexcept { return fo_now_[direction > 0 ? 1 : 0]; }

  // The f_u in force for a direction (+1 / -1), and the last sliding friction measured there (0: none yet).
  [[nodiscard]] constexpr float fu_in_force(int direction) const noexcept { return fu_now_[direction > 0 ? 1 : 0]; }
  [[nodiscard]] constexpr float coulomb_estimate(int direction) const noexcept {
    return estimate_[direction > 0 ? 1 : 0];
  }
  [[nodiscard]] constexpr float learned_breakaway(int direction) const noexcept {
    return N::to_float(sampled_.learned(direction));
  }

  // True when configured for proposed-sampled with a ramp at d >= 1: the tick must then call compensate_delayed().
  [[nodiscard]] constexpr bool delayed() const noexcept { return delayed_; }

  // The tick at d >= 1 (requires delayed()): proposed-sampled with the hold-off over the delay (refinement 3).
  constexpr T compensate_delayed(const CompensatorInput<T>& in) noexcept { return sampled_.delayed(in); }

  constexpr T operator()(const CompensatorInput<T>& in) noexcept {
    if (kind_ == CompensatorKind::proposed_sampled) return sampled_.ramped(in);  // the shipped law: tested first
    switch (kind_) {
      case CompensatorKind::conventional: return conventional_(in);
      case CompensatorKind::kubo: return kubo_(in);
      case CompensatorKind::proposed: return proposed_(in);
      case CompensatorKind::proposed_sampled: return sampled_(in);  // not reached: configure() maps it
      case CompensatorKind::none: break;
    }
    return NoCompensator<T>{}(in);
  }

 private:
  constexpr void apply_table(int direction) noexcept {
    const bool pos = direction > 0;
    const int i = pos ? 1 : 0;
    const float fs = pos ? at_.fs_pos_N : at_.fs_neg_N;
    const float fc = pos ? at_.fc_pos_N : at_.fc_neg_N;
    const float fo = fs + table_margin_N_;
    float fu = fc - table_margin_N_;
    if (fu > table_fu_fraction_ * fc) fu = table_fu_fraction_ * fc;
    if (coulomb_online_ && fu > table_scale_[i] * fc) fu = table_scale_[i] * fc;
    if (fu < 0.0F) fu = 0.0F;
    fo_now_[i] = fo;
    fu_now_[i] = fu;
    const T fo_v = N::value(fo);
    const T fu_v = N::value(fu);
    sampled_.set_levels(direction, fo_v, fu_v, N::value(ceiling_ratio_ * fo));
    if (pos) {
      proposed_.fo_pos = fo_v;
      proposed_.fu_pos = fu_v;
    } else {
      proposed_.fo_neg = fo_v;
      proposed_.fu_neg = fu_v;
    }
  }

  CompensatorKind kind_ = CompensatorKind::none;
  ConventionalCompensator<T> conventional_{};
  KuboCompensator<T> kubo_{};
  ProposedCompensator<T> proposed_{};
  SampledProposedCompensator<T> sampled_{};
  bool delayed_ = false;  // proposed-sampled at d >= 1: compensate_delayed(), not operator()
  bool coulomb_online_ = false;
  float coulomb_margin_N_ = 0.0F;
  float coulomb_rise_N_ = 0.0F;
  float fu_configured_[2] = {};  // [0]: -x, [1]: +x
  float fu_now_[2] = {};
  float estimate_[2] = {};
  float fo_now_[2] = {};
  // The friction table (set_table): its values at the position, its margin, the on-line bound's factors on its f_c.
  bool table_ = false;
  float table_margin_N_ = 0.0F;
  float table_fu_fraction_ = 1.0F;
  float table_scale_[2] = {1.0F, 1.0F};
  float ceiling_ratio_ = 1.0F;
  FrictionAt at_{};
};

// Stateless dispatch in float for the memoryless kinds (tests, analysis), with the Kubo threshold in the input's
// velocity unit. proposed_sampled is evaluated without memory: as a stop's first tick.
template <typename N>
constexpr typename N::Value compensate(const CompensatorParams<float>& p,
                                       const CompensatorInput<typename N::Value>& in) noexcept {
  Compensator<N> c;
  c.configure(p, 1.0F, 1.0F);
  return c(in);
}

}  // namespace firmware::control
