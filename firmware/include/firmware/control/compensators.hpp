// The friction compensators, one type each, and the parameter that selects one. All return u_f, the value added to
// the PD output: u_c = u + u_f (Eq. 3). Signs are the loop's sampled-data signs (see sign.hpp, velocity_estimator.hpp):
// v_sign == 0 means "v = 0", u_sign == 0 means "u = 0".
#pragma once

#include <cstdint>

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
  T u{};             // PD output
  int u_sign = 0;    // sampled sign of u
  T velocity_mps{};  // velocity estimate
  int v_sign = 0;    // sampled sign of v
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
  T threshold_mps{};
  constexpr T operator()(const CompensatorInput<T>& in) const noexcept {
    const bool fast = in.velocity_mps > threshold_mps || in.velocity_mps < -threshold_mps;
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
  // proposed_sampled: while stuck, the over-compensation rises from f_u to f_o at this rate (N/s) instead of
  // stepping to f_o at once. 0 means no ramp (f_o at once, as plain Eq. 4).
  T breakaway_ramp_Nps{};
};

// Eq. (4) with a rising break-away, for a sampled loop. While the axis moves (v != 0) it is exactly Eq. (4). At rest
// with u != 0, Eq. (4) asks for the full f_o at once, which at 1 kHz throws the mass several counts past a nearby
// target. Here the compensation starts at f_u (below every f_c, so below every f_s by Eq. 6) and rises by
// ramp_per_tick each tick the axis stays stuck, up to f_o: the axis breaks away as soon as u + u_f exceeds the true
// f_s, with an excess of at most one ramp step. The sector argument holds again once the ramp reaches f_s; until then
// (at most (f_o - f_u)/ramp ticks per stop) the friction block's gain is 0, outside [1, inf): docs/compensation.md.
template <typename T>
class SampledProposedCompensator {
 public:
  constexpr SampledProposedCompensator() = default;
  constexpr SampledProposedCompensator(const ProposedCompensator<T>& law, T ramp_per_tick) noexcept
      : law_(law), ramp_per_tick_(ramp_per_tick) {}

  constexpr void reset() noexcept {
    ramp_ = T{};
    ramp_sign_ = 0;
  }

  constexpr T operator()(const CompensatorInput<T>& in) noexcept {
    if (in.v_sign != 0 || in.u_sign == 0 || ramp_per_tick_ <= T{}) {
      reset();
      return law_(in);  // moving, or at rest with u = 0 (row 3), or no ramp: Eq. (4) itself
    }
    const bool pos = in.u_sign > 0;
    const T start = pos ? law_.fu_pos : law_.fu_neg;
    const T full = pos ? law_.fo_pos : law_.fo_neg;
    if (ramp_sign_ != in.u_sign) {  // a new stop, or u changed sign while stuck: start from f_u again
      ramp_sign_ = in.u_sign;
      ramp_ = start;
    } else {
      ramp_ = ramp_ + ramp_per_tick_;
    }
    if (ramp_ > full) ramp_ = full;
    return pos ? ramp_ : -ramp_;  // Eq. (4) rows 1 and 5 (OC at rest), reached through the ramp
  }

 private:
  ProposedCompensator<T> law_{};
  T ramp_per_tick_{};
  T ramp_{};
  int ramp_sign_ = 0;
};

// The selected compensator: a switch on the kind, no virtual call, no heap. Holds the little state a sampled-data
// refinement needs.
template <typename T>
class Compensator {
 public:
  constexpr void configure(const CompensatorParams<T>& p, T control_rate_hz) noexcept {
    p_ = p;
    sampled_ = SampledProposedCompensator<T>(ProposedCompensator<T>{p.fo_pos, p.fo_neg, p.fu_pos, p.fu_neg},
                                             p.breakaway_ramp_Nps / control_rate_hz);
  }
  constexpr void reset() noexcept { sampled_.reset(); }
  [[nodiscard]] constexpr const CompensatorParams<T>& params() const noexcept { return p_; }

  constexpr T operator()(const CompensatorInput<T>& in) noexcept {
    switch (p_.kind) {
      case CompensatorKind::conventional:
        return ConventionalCompensator<T>{p_.conventional_f_pos, p_.conventional_f_neg}(in);
      case CompensatorKind::kubo:
        return KuboCompensator<T>{p_.conventional_f_pos, p_.conventional_f_neg, p_.kubo_threshold_mps}(in);
      case CompensatorKind::proposed: return ProposedCompensator<T>{p_.fo_pos, p_.fo_neg, p_.fu_pos, p_.fu_neg}(in);
      case CompensatorKind::proposed_sampled: return sampled_(in);
      case CompensatorKind::none: break;
    }
    return NoCompensator<T>{}(in);
  }

 private:
  CompensatorParams<T> p_{};
  SampledProposedCompensator<T> sampled_{};
};

// Stateless dispatch for the memoryless kinds (tests, analysis). proposed_sampled is evaluated without memory: as a
// stop's first tick.
template <typename T>
constexpr T compensate(const CompensatorParams<T>& p, const CompensatorInput<T>& in) noexcept {
  Compensator<T> c;
  c.configure(p, T{1});
  return c(in);
}

}  // namespace firmware::control
