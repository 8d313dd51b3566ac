// The friction compensators, one type each, and the parameter that selects one. All return u_f, the value added to
// the PD output: u_c = u + u_f (Eq. 3). Signs are the loop's sampled-data signs (see sign.hpp, velocity_estimator.hpp):
// v_sign == 0 means "v = 0", u_sign == 0 means "u = 0".
#pragma once

#include <cstdint>

namespace firmware::control {

enum class CompensatorKind : std::uint8_t { none = 0, conventional = 1, kubo = 2, proposed = 3 };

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
};

// The selected compensator: a switch on the kind, no virtual call, no heap.
template <typename T>
constexpr T compensate(const CompensatorParams<T>& p, const CompensatorInput<T>& in) noexcept {
  switch (p.kind) {
    case CompensatorKind::conventional:
      return ConventionalCompensator<T>{p.conventional_f_pos, p.conventional_f_neg}(in);
    case CompensatorKind::kubo:
      return KuboCompensator<T>{p.conventional_f_pos, p.conventional_f_neg, p.kubo_threshold_mps}(in);
    case CompensatorKind::proposed: return ProposedCompensator<T>{p.fo_pos, p.fo_neg, p.fu_pos, p.fu_neg}(in);
    case CompensatorKind::none: break;
  }
  return NoCompensator<T>{}(in);
}

}  // namespace firmware::control
