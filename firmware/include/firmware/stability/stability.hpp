// The stability certificate of the axis loop (docs/stability.md). Two checks of the linear loop of Fig. 7, where
// the friction block u_n = phi(u, v) is replaced by a gain u_n = k*u:
//
// - continuous time (the paper, Sec. 3.2 and Appendix): G(s) = Kt*(Kd*s + Kp)/(s*(J*s + B)) stays outside the
//   circle-criterion disk of the sector [1, inf) when Eq. (7) holds: (J*Kp - B*Kd)/(Kt*Kd^2) <= 1;
// - sampled at the control rate (what the firmware runs): the plant J*dv/dt = Kt*u_n - B*v under zero-order hold,
//   the velocity estimate (backward difference over N ticks, the velocity observer, or the drive's velocity), the PD u
//   = -Kp*y - Kd*v_hat and d ticks of delay. Reported: stability at k = 1 (Schur-Cohn test of the characteristic
//   polynomial), the largest gain k_limit keeping it stable (Nyquist crossings of the negative real axis), and the
//   largest k2 for which the discrete circle criterion certifies the sector [1, k2].
//
// Firmware rules: no heap, no exceptions, no I/O, bounded work (fixed frequency grid, fixed iteration counts).
// Double precision, kept inside this library; it runs at configure time, never in the tick.
#pragma once

#include <complex>
#include <cstddef>
#include <cstdint>

#include "firmware/axis/params.hpp"

namespace firmware::stability {

// The linear loop, in SI units. Defaults: the paper's plant and gains at 1 kHz.
struct LoopModel {
  double J_kg = 2.0;
  double B_Nspm = 1.0;
  double Kt = 1.0;
  double Kp = 2.825e4;
  double Kd = 474.0;
  double control_rate_hz = 1000.0;
  int velocity_window = 1;         // N: v_hat_k = (y_k - y_{k-N}) / (N*T)
  bool measured_velocity = false;  // true: v_hat_k = v(t_k), the drive's velocity (VelocitySource::drive); N unused
  // true: the velocity observer (VelocitySource::observer, control/velocity_observer.hpp), N unused:
  // V_hat(z) = beta*z*(z - 1)/(T*(z^2 - (2 - alpha - beta)*z + 1 - alpha)) * Y(z); alpha in (0, 1], beta in (0, 2)
  bool observer = false;
  double observer_alpha = 1.0;
  double observer_beta = 1.0;
  int delay_ticks = 0;  // d: the command of tick k acts over [t_{k+d}, t_{k+d+1})
};

LoopModel loop_model(const axis::AxisParams& p) noexcept;

// Continuous time.
double eq7_value(const LoopModel& m) noexcept;  // (J*Kp - B*Kd)/(Kt*Kd^2); +inf for Kd = 0
std::complex<double> continuous_response(const LoopModel& m, double w_radps) noexcept;  // G(jw)
double circle_margin(const LoopModel& m, double w_radps) noexcept;                      // 1 + Re(1/G(jw))

// Any linear plant under zero-order hold (firmware/stability/linear_plant.hpp builds it from (A, B, C)): the
// position Y(z)/U_n(z) = num_y(w)/den(w) and the velocity V(z)/U_n(z) = num_v(w)/den(w), polynomials in w = z - 1
// by ascending power (w rather than z: near z = 1, where the integrator lives, no coefficient cancels).
inline constexpr int kMaxPlantStates = 4;
struct PlantPolys {
  int degree = 0;  // of den; the numerators' are lower
  double den[kMaxPlantStates + 1] = {};
  double num_y[kMaxPlantStates + 1] = {};
  double num_v[kMaxPlantStates + 1] = {};
  double resonance_theta = 0.0;  // a lightly damped mode at z = exp(j*theta) the grid must resolve (0: none)
};

// The plant under zero-order hold at T = 1/control_rate. The rigid plant of LoopModel in closed form:
// Y(z)/U_n(z) = (b1*z + b0)/((z - 1)*(z - p)), and the velocity V(z)/U_n(z) = g2/(z - p); or (general) any plant's
// PlantPolys, with LoopModel's J, B, Kt then only the rigid equivalent of Eq. (7).
struct SampledLoop {
  LoopModel m{};
  double T = 0.0;
  double p = 1.0;            // exp(-B*T/J)
  double one_minus_p = 0.0;  // 1 - p without cancellation
  double b1 = 0.0;
  double b0 = 0.0;
  double g2 = 0.0;
  bool general = false;
  PlantPolys plant{};
};

SampledLoop discretise(const LoopModel& m) noexcept;
SampledLoop discretise(const LoopModel& m, const PlantPolys& plant) noexcept;

// The loop transfer from u_n back to -u at z = exp(j*theta): L = C(z)*P(z)*z^-d.
std::complex<double> loop_response(const SampledLoop& s, double theta) noexcept;

// Characteristic polynomial of the loop with u_n = k*u, coefficients by ascending power into c[0..kMaxDegree];
// returns the degree, or -1 (c untouched) for a model outside the firmware's ranges (window, delay, J, Kt, B, rate),
// which the analysis then counts as unstable.
inline constexpr int kMaxDegree =
    control::VelocityEstimatorConfig::kMaxWindowTicks + axis::StabilitySettings::kMaxDelayTicks + kMaxPlantStates;
int characteristic_polynomial(const SampledLoop& s, double k, double* c) noexcept;
// All roots strictly inside the unit circle (Schur-Cohn reduction).
bool schur_stable(const double* c, int degree) noexcept;
bool sampled_stable(const SampledLoop& s, double k) noexcept;

struct StabilityReport {
  LoopModel model{};
  // Continuous loop.
  double eq7 = 0.0;               // Eq. (7) value, must be <= 1
  double margin_inf = 0.0;        // inf over w of 1 + Re(1/G(jw)) = 1 - eq7, reached as w -> inf
  bool continuous_stable = true;  // J*s^2 + (B + Kt*Kd)*s + Kt*Kp is Hurwitz (the criterion's loop at gain 1)
  // Sampled loop.
  bool sampled_stable = false;                      // at k = 1
  double k_limit = 0.0;                             // stable for 1 <= k < k_limit (+inf: no limit found)
  double k_limit_hz = 0.0;                          // where the Nyquist curve crosses -1/k_limit
  double k2 = 0.0;                                  // the discrete circle criterion certifies the sector [1, k2)
  double k2_hz = 0.0;                               // where the curve touches the [1, k2] disk
  double min_k2 = 0.0;                              // required k2 (AxisParams::stability.min_k2)
  axis::ParamError verdict = axis::ParamError::ok;  // ok, eq7_violated, sampled_unstable or sector_too_small
};

StabilityReport analyse(const LoopModel& m, double min_k2) noexcept;
// The same for any linear plant: the controller, rate, velocity source and delay from m, the plant from `plant`.
StabilityReport analyse(const LoopModel& m, const PlantPolys& plant, double min_k2) noexcept;
StabilityReport analyse(const axis::AxisParams& p) noexcept;

// The certificate's verdict for a parameter set that passed the range checks (validate() calls it).
axis::ParamError check(const axis::AxisParams& p) noexcept;

// The report as text with all figures, NUL-terminated and truncated to fit buf[0..size). Returns the length the
// full text needs (like snprintf).
std::size_t format(const StabilityReport& r, char* buf, std::size_t size) noexcept;

}  // namespace firmware::stability
