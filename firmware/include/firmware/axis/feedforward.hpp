// Feed-forward for tracking a moving reference (docs/tracking.md), the moteus / ODrive way:
//   u    = Kp*e + Kd*(v_ref - v)                   the PD term on the velocity error (Eq. 11 in deviation variables)
//   u_ff = viscous_Nspm*v_ref + inertia_kg*a_ref   the model's force for the reference (B*v_ref + J*a_ref, Kt = 1)
//   u_c  = limit(u + u_ff + u_f)                   with u_f the compensator's, from the sign of sign_source
// Off (the default), the law is Eq. (11) on a point target, unchanged, and the tick runs the same code as before.
#pragma once

#include <cstdint>

namespace firmware::axis {

// Which signal's sign the compensator's u-branch (Table 1's columns) follows while tracking. pd is the one the
// sector argument holds for (docs/tracking.md); the others are kept to measure against.
enum class FfSignSource : std::uint8_t {
  pd = 0,           // the PD output u (the Lur'e loop's feedback signal in error coordinates)
  sum = 1,          // u + u_ff: the whole force the controller asks for before friction
  feedforward = 2,  // u_ff alone: the reference's own force
};

struct FeedForwardParams {
  bool enabled = false;
  float viscous_Nspm = 0.0F;  // N per m/s of reference velocity (the plant's B / Kt); [0, 1e6]
  float inertia_kg = 0.0F;    // N per m/s^2 of reference acceleration (the plant's J / Kt); [0, 1e6]
  FfSignSource sign_source = FfSignSource::pd;
  // The sliding bracket (docs/tracking.md "The sliding bracket"): while the reference moves faster than
  // sliding_speed_mps and the axis moves its way, Table 1 runs with f_o = f_hat + sliding_bracket_N and
  // f_u = f_hat - sliding_bracket_N (f_hat: the conventional estimate, CompensatorParams::conventional_f_*) instead
  // of the configured f_o, f_u: Eqs. (5)/(6) for the friction at those speeds, F(v) in [f_c, f_c + (f_s - f_c)
  // exp(-(v/v_s)^2)], hold when the bracket covers it. 0: off (the default).
  float sliding_bracket_N = 0.0F;  // [0, 1e6]
  float sliding_speed_mps = 0.0F;  // [0, 100]
};

// The reference of one tick in the loop's units, as the law takes it (BasicAxis::set_reference converts).
template <typename V>
struct LawReference {
  V velocity_cpw{};  // reference velocity, counts per velocity window (the unit of the velocity estimate)
  V accel_cpt2{};    // reference acceleration, counts per tick^2
};

}  // namespace firmware::axis
