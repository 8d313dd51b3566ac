#include "firmware/stability/stability.hpp"

#include <cmath>
#include <limits>
#include <utility>

#include "firmware/control/velocity_observer.hpp"

namespace firmware::stability {
namespace {

using cplx = std::complex<double>;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

// The frequency grid over theta in (0, pi]: log-spaced below kThetaSplit (where the sampled curve follows the
// continuous one), linear above it (where sampling matters, and where the velocity window's ripple of period
// 2*pi/N lives: >= 12 points per period for N <= 31). Refinements: false position and golden section, fixed counts.
// 256 points reproduce a 20000-point brute-force search to 1e-4 (tests/firmware/test_stability.cpp).
constexpr int kLogPoints = 64;
constexpr int kLinPoints = 192;
constexpr double kThetaMin = 1e-6;
constexpr double kThetaSplit = 0.1;
constexpr double kLnSplitOverMin = 11.512925464970229;  // ln(kThetaSplit / kThetaMin)
constexpr int kRefinedCrossings = 3;  // crossings of the negative real axis refined (the lowest estimates)
constexpr int kCrossingSteps = 24;
constexpr int kGoldenSteps = 36;

// 1 - cos(t) from cos(t) and sin(t), without cancellation near t = 0.
double one_minus_cos(double c, double s) noexcept { return c > 0.0 ? s * s / (1.0 + c) : 1.0 - c; }

// a/b without libgcc's __divdc3 (its inf/nan recovery is not needed: b != 0 for theta in (0, pi] and w > 0).
cplx div(cplx a, cplx b) noexcept { return a * std::conj(b) / std::norm(b); }

// phi1(x) = (1 - e^-x)/x and phi2(x) = (e^-x - 1 + x)/x^2: the zero-order-hold integrals, exact for B = 0 too.
double phi1(double x) noexcept { return x < 1e-4 ? 1.0 - x / 2.0 + x * x / 6.0 : -std::expm1(-x) / x; }
double phi2(double x) noexcept {
  if (x >= 0.1) return (std::expm1(-x) + x) / (x * x);
  double term = 0.5, sum = 0.0;  // sum of (-x)^n/(n+2)!, n = 0..9
  for (int n = 0; n < 10; ++n) {
    sum += term;
    term *= -x / static_cast<double>(n + 3);
  }
  return sum;
}

// k2 allowed by one point L of the curve: Re{(1 + k2*L)/(1 + L)} > 0 is (1 + Re L) + k2*(Re L + |L|^2) > 0, a
// bound on k2 only inside the disk of the sector [1, inf), where Re L + |L|^2 < 0.
double k2_bound(cplx l) noexcept {
  const double b = l.real() + std::norm(l);
  return b < 0.0 ? (1.0 + l.real()) / -b : kInf;
}

double grid_theta(int i) noexcept {
  if (i < kLogPoints) return kThetaMin * std::exp(kLnSplitOverMin * static_cast<double>(i) / kLogPoints);
  const int j = i - kLogPoints + 1;  // 1..kLinPoints: the last is pi
  return kThetaSplit + (kPi - kThetaSplit) * static_cast<double>(j) / static_cast<double>(kLinPoints);
}

// Around a lightly damped mode (a general plant's resonance_theta): kModePoints more, linear over
// [kModeLo, kModeHi] * theta_r, which holds the resonance and, for any mass split down to 1:9, the anti-resonance
// the motor side sees (sqrt(Jm / (Jm + Jl)) * theta_r); merged into the grid in ascending order.
constexpr int kModePoints = 96;
constexpr double kModeLo = 0.3;
constexpr double kModeHi = 1.5;

class Grid {
 public:
  explicit Grid(double resonance_theta) noexcept {
    if (resonance_theta > 0.0 && resonance_theta * kModeLo < kPi) {
      lo_ = resonance_theta * kModeLo;
      hi_ = resonance_theta * kModeHi < kPi ? resonance_theta * kModeHi : kPi;
      extra_ = kModePoints;
    }
  }
  [[nodiscard]] int size() const noexcept { return kLogPoints + kLinPoints + extra_; }
  // Ascending; the last point is pi.
  double next() noexcept {
    const double b = base_ < kLogPoints + kLinPoints ? grid_theta(base_) : kInf;
    const double e = mode_ < extra_ ? lo_ + (hi_ - lo_) * static_cast<double>(mode_) / (extra_ - 1) : kInf;
    if (e < b) {
      ++mode_;
      return e;
    }
    ++base_;
    return b;
  }

 private:
  int base_ = 0, mode_ = 0, extra_ = 0;
  double lo_ = 0.0, hi_ = 0.0;
};

// The model's sizes within the arrays, and values the formulas can take (validate() checks ranges beforehand).
bool in_bounds(const LoopModel& m) noexcept {
  return m.velocity_window >= 1 && m.velocity_window <= control::VelocityEstimatorConfig::kMaxWindowTicks &&
         m.delay_ticks >= 0 && m.delay_ticks <= axis::StabilitySettings::kMaxDelayTicks && m.J_kg > 0.0 && m.Kt > 0.0 &&
         m.B_Nspm >= 0.0 && m.control_rate_hz > 0.0 &&
         std::isfinite(m.Kp + m.Kd + m.J_kg + m.B_Nspm + m.Kt + m.control_rate_hz) &&
         (!m.observer ||
          (m.observer_alpha > 0.0 && m.observer_alpha <= 1.0 && m.observer_beta > 0.0 && m.observer_beta < 2.0));
}

// The observer's V_hat/Y = beta*z*(z - 1)/(T*D(z)): D(z) = z^2 - (2 - alpha - beta)*z + 1 - alpha by ascending power.
void observer_den(const LoopModel& m, double* d) noexcept {
  d[0] = 1.0 - m.observer_alpha;
  d[1] = -(2.0 - m.observer_alpha - m.observer_beta);
  d[2] = 1.0;
}

// The characteristic polynomial with the observer, for a plant Y/U_n = ny/den (z, ascending, degree n) and delay d:
// T*D*z^d*den + k*(Kp*T*D + Kd*beta*z*(z - 1))*ny.
int observer_characteristic(const LoopModel& m, double T, double k, const double* den, const double* ny, int n,
                            double* c) noexcept {
  double od[3];
  observer_den(m, od);
  double ctrl[3];  // Kp*T*D + Kd*beta*(z^2 - z)
  const double kb = m.Kd * m.observer_beta;
  ctrl[0] = m.Kp * T * od[0];
  ctrl[1] = m.Kp * T * od[1] - kb;
  ctrl[2] = m.Kp * T * od[2] + kb;
  const int d = m.delay_ticks;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j < 3; ++j) {
      c[i + j + d] += T * od[j] * den[i];
      c[i + j] += k * ctrl[j] * ny[i];
    }
  }
  return n + 2 + d;
}

struct Sweep {
  double k_limit = kInf, theta_limit = 0.0;
  double k2 = kInf, theta_k2 = 0.0;
};

// A crossing of the negative real axis between two grid points, with the critical gain -1/Re L estimated by
// linear interpolation to Im L = 0.
struct Crossing {
  double lo = 0.0, hi = 0.0, k_estimate = kInf;
};

// Refines a crossing (Illinois false position on Im L) and keeps its critical gain -1/Re L if it is the lowest
// above 1.
void refine_crossing(const SampledLoop& s, const Crossing& c, Sweep& w) noexcept {
  double a = c.lo, b = c.hi;
  double fa = loop_response(s, a).imag(), fb = loop_response(s, b).imag();
  for (int n = 0; n < kCrossingSteps && fb != 0.0 && fa != fb; ++n) {
    const double t = b - fb * (b - a) / (fb - fa);
    const double ft = loop_response(s, t).imag();
    if ((ft < 0.0) != (fb < 0.0)) {
      a = b, fa = fb;
    } else {
      fa *= 0.5;  // a kept again: halve its weight (Illinois), so that the bracket shrinks from both ends
    }
    b = t, fb = ft;
  }
  const double re = loop_response(s, b).real();
  if (re < 0.0 && -1.0 / re > 1.0 && -1.0 / re < w.k_limit) w.k_limit = -1.0 / re, w.theta_limit = b;
}

// The minimum of k2_bound over [lo, hi] near a grid minimum (golden section).
void refine_k2(const SampledLoop& s, double lo, double hi, Sweep& w) noexcept {
  constexpr double g = 0.6180339887498949;
  double a = lo, b = hi;
  double x1 = b - g * (b - a), x2 = a + g * (b - a);
  double f1 = k2_bound(loop_response(s, x1)), f2 = k2_bound(loop_response(s, x2));
  for (int n = 0; n < kGoldenSteps; ++n) {
    if (f1 <= f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - g * (b - a);
      f1 = k2_bound(loop_response(s, x1));
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + g * (b - a);
      f2 = k2_bound(loop_response(s, x2));
    }
  }
  const double t = f1 <= f2 ? x1 : x2;
  const double f = f1 <= f2 ? f1 : f2;
  if (f < w.k2) w.k2 = f, w.theta_k2 = t;
}

Sweep sweep(const SampledLoop& s) noexcept {
  Sweep w;
  Grid grid(s.general ? s.plant.resonance_theta : 0.0);
  const int points = grid.size();
  Crossing best[kRefinedCrossings];  // the lowest estimates, ascending
  double prev_t = 0.0;
  cplx prev;
  double k2_lo = 0.0, k2_hi = 0.0;  // the grid points around the lowest k2 bound
  bool k2_pending = false;          // the point after the lowest is still to come
  for (int i = 0; i < points; ++i) {
    const double t = grid.next();
    cplx l = loop_response(s, t);
    if (k2_pending) k2_hi = t, k2_pending = false;
    if (i == points - 1) {
      l = {l.real(), 0.0};  // z = -1: L is real
      if (l.real() < 0.0 && -1.0 / l.real() > 1.0 && -1.0 / l.real() < w.k_limit) {
        w.k_limit = -1.0 / l.real(), w.theta_limit = t;
      }
    } else if (i > 0 && (prev.imag() < 0.0) != (l.imag() < 0.0)) {
      const double re = prev.real() + (l.real() - prev.real()) * prev.imag() / (prev.imag() - l.imag());
      // Estimates down to 0.5 stay candidates: one just above 1 may be estimated just below it.
      Crossing c{prev_t, t, re < 0.0 && -1.0 / re > 0.5 ? -1.0 / re : kInf};
      for (Crossing& b : best) {
        if (c.k_estimate < b.k_estimate) std::swap(c, b);
      }
    }
    const double b = k2_bound(l);
    if (b < w.k2) {
      w.k2 = b, w.theta_k2 = t;
      k2_lo = i > 0 ? prev_t : 0.5 * t;
      k2_hi = kPi;
      k2_pending = i < points - 1;
    }
    prev_t = t, prev = l;
  }
  for (const Crossing& c : best) {
    if (std::isfinite(c.k_estimate)) refine_crossing(s, c, w);
  }
  if (std::isfinite(w.k2)) refine_k2(s, k2_lo, k2_hi, w);
  return w;
}

// The first gain above 1 where the loop is unstable, by bisection between a stable lo and an unstable hi.
double first_unstable(const SampledLoop& s, double lo, double hi) noexcept {
  for (int n = 0; n < 60; ++n) {
    const double mid = std::sqrt(lo * hi);
    (sampled_stable(s, mid) ? lo : hi) = mid;
  }
  return hi;
}

// From ascending powers of w = z - 1 to ascending powers of z: a(z) = sum a_i (z - 1)^i.
void w_to_z(const double* a, int degree, double* out) noexcept {
  for (int i = 0; i <= degree; ++i) out[i] = 0.0;
  double binom[kMaxPlantStates + 1] = {1.0};  // the coefficients of (z - 1)^i, ascending
  for (int i = 0; i <= degree; ++i) {
    if (i > 0) {
      for (int j = i; j > 0; --j) binom[j] = binom[j - 1] - binom[j];
      binom[0] = -binom[0];
    }
    for (int j = 0; j <= i; ++j) out[j] += a[i] * binom[j];
  }
}

// The characteristic polynomial of a general plant's loop (the same forms as the rigid one's, with D, N_y, N_v):
// measured velocity z^d*D + k*(Kp*N_y + Kd*N_v); the backward difference over N ticks
// N*T*z^(N+d)*D + k*((Kp*N*T + Kd)*z^N - Kd)*N_y.
int general_characteristic(const SampledLoop& s, double k, double* c) noexcept {
  const LoopModel& m = s.m;
  const PlantPolys& p = s.plant;
  const int n = p.degree, d = m.delay_ticks;
  if (n < 1 || n > kMaxPlantStates) return -1;
  double den[kMaxPlantStates + 1], ny[kMaxPlantStates + 1], nv[kMaxPlantStates + 1];
  w_to_z(p.den, n, den);
  w_to_z(p.num_y, n, ny);
  w_to_z(p.num_v, n, nv);
  if (m.observer) return observer_characteristic(m, s.T, k, den, ny, n, c);
  if (m.measured_velocity) {
    for (int i = 0; i <= n; ++i) {
      c[i + d] += den[i];
      c[i] += k * (m.Kp * ny[i] + m.Kd * nv[i]);
    }
    return n + d;
  }
  const int w = m.velocity_window;
  const double nt = static_cast<double>(w) * s.T;
  const double kc = m.Kp * nt + m.Kd;
  for (int i = 0; i <= n; ++i) {
    c[i + w + d] += nt * den[i];
    c[i + w] += k * kc * ny[i];
    c[i] -= k * m.Kd * ny[i];
  }
  return n + w + d;
}

}  // namespace

LoopModel loop_model(const axis::AxisParams& p) noexcept {
  LoopModel m;
  m.J_kg = static_cast<double>(p.plant.J_kg);
  m.B_Nspm = static_cast<double>(p.plant.B_Nspm);
  m.Kt = static_cast<double>(p.plant.Kt);
  m.Kp = static_cast<double>(p.gains.kp);
  m.Kd = static_cast<double>(p.gains.kd);
  m.control_rate_hz = static_cast<double>(p.control_rate_hz);
  m.velocity_window = p.velocity.window_ticks;
  m.measured_velocity = p.velocity_source == axis::VelocitySource::drive;
  m.observer = p.velocity_source == axis::VelocitySource::observer;
  if (m.observer) {
    const control::ObserverGains g = control::observer_gains(
        control::tracking_index(static_cast<double>(p.observer.accel_noise_mps2),
                                static_cast<double>(p.metres_per_count), static_cast<double>(p.control_rate_hz)));
    m.observer_alpha = g.converged ? g.alpha : 0.0;  // not converged: out of bounds, counted as unstable
    m.observer_beta = g.converged ? g.beta : 0.0;
  }
  m.delay_ticks = p.stability.delay_ticks;
  return m;
}

double eq7_value(const LoopModel& m) noexcept {
  if (!(m.Kd > 0.0)) return kInf;
  return (m.J_kg * m.Kp - m.B_Nspm * m.Kd) / (m.Kt * m.Kd * m.Kd);  // Eq. (7)
}

cplx continuous_response(const LoopModel& m, double w) noexcept {
  return div(m.Kt * cplx(m.Kp, m.Kd * w), cplx(-m.J_kg * w * w, m.B_Nspm * w));  // Eq. (24), re-derived
}

double circle_margin(const LoopModel& m, double w) noexcept { return 1.0 + div(1.0, continuous_response(m, w)).real(); }

SampledLoop discretise(const LoopModel& m) noexcept {
  SampledLoop s;
  s.m = m;
  s.T = 1.0 / m.control_rate_hz;
  const double x = m.B_Nspm / m.J_kg * s.T;
  const double e1 = phi1(x), e2 = phi2(x);
  s.p = std::exp(-x);
  s.one_minus_p = x * e1;
  const double gain = m.Kt / m.J_kg;
  s.g2 = gain * s.T * e1;        // v_{k+1} = p*v_k + g2*u_n
  s.b1 = gain * s.T * s.T * e2;  // x_{k+1} = x_k + T*e1*v_k + b1*u_n
  s.b0 = gain * s.T * s.T * (e1 * e1 - s.p * e2);
  return s;
}

SampledLoop discretise(const LoopModel& m, const PlantPolys& plant) noexcept {
  SampledLoop s;
  s.m = m;
  s.T = 1.0 / m.control_rate_hz;
  s.general = true;
  s.plant = plant;
  return s;
}

namespace {

// Kp + Kd*V_hat/Y at z with the observer; its denominator in w = z - 1 (w^2 + (alpha + beta)*w + beta): no
// cancellation near z = 1.
cplx observer_ctrl(const LoopModel& m, double T, cplx z, cplx w) noexcept {
  const cplx d = w * w + (m.observer_alpha + m.observer_beta) * w + m.observer_beta;
  return m.Kp + div(m.Kd * m.observer_beta * z * w, T * d);
}

}  // namespace

cplx loop_response(const SampledLoop& s, double theta) noexcept {
  const LoopModel& m = s.m;
  const double c = std::cos(theta), sn = std::sin(theta);
  const double omc = one_minus_cos(c, sn);
  const cplx z(c, sn);
  const cplx z_minus_1(-omc, sn);
  cplx l;
  if (s.general) {
    // P_y = num_y/den and P_v = num_v/den, by Horner in w = z - 1.
    const PlantPolys& p = s.plant;
    cplx den = p.den[p.degree], ny = p.num_y[p.degree], nv = p.num_v[p.degree];
    for (int i = p.degree - 1; i >= 0; --i) {
      den = den * z_minus_1 + p.den[i];
      ny = ny * z_minus_1 + p.num_y[i];
      nv = nv * z_minus_1 + p.num_v[i];
    }
    if (m.observer) {
      l = div(observer_ctrl(m, s.T, z, z_minus_1) * ny, den);
    } else if (m.measured_velocity) {
      l = div(m.Kp * ny + m.Kd * nv, den);
    } else {
      const double nt = static_cast<double>(m.velocity_window) * theta;
      const cplx one_minus_zn(one_minus_cos(std::cos(nt), std::sin(nt)), std::sin(nt));
      l = div((m.Kp + m.Kd / (static_cast<double>(m.velocity_window) * s.T) * one_minus_zn) * ny, den);
    }
  } else if (m.observer) {
    const cplx z_minus_p(s.one_minus_p - omc, sn);
    const cplx num = s.b1 * z + s.b0;
    l = div(observer_ctrl(m, s.T, z, z_minus_1) * num, z_minus_1 * z_minus_p);
  } else if (m.measured_velocity) {
    const cplx z_minus_p(s.one_minus_p - omc, sn);
    const cplx num = s.b1 * z + s.b0;
    l = div(m.Kp * num + m.Kd * s.g2 * z_minus_1, z_minus_1 * z_minus_p);
  } else {
    const cplx z_minus_p(s.one_minus_p - omc, sn);
    const cplx num = s.b1 * z + s.b0;
    const double nt = static_cast<double>(m.velocity_window) * theta;
    const double cn = m.velocity_window == 1 ? c : std::cos(nt), sn_n = m.velocity_window == 1 ? sn : std::sin(nt);
    const cplx one_minus_zn(one_minus_cos(cn, sn_n), sn_n);  // 1 - z^-N: the backward difference
    const cplx ctrl = m.Kp + m.Kd / (static_cast<double>(m.velocity_window) * s.T) * one_minus_zn;
    l = div(ctrl * num, z_minus_1 * z_minus_p);
  }
  if (m.delay_ticks > 0) {
    const double dt = static_cast<double>(m.delay_ticks) * theta;
    l *= cplx(std::cos(dt), -std::sin(dt));
  }
  return l;
}

int characteristic_polynomial(const SampledLoop& s, double k, double* c) noexcept {
  const LoopModel& m = s.m;
  const int d = m.delay_ticks;
  if (!in_bounds(m)) return -1;
  for (int i = 0; i <= kMaxDegree; ++i) c[i] = 0.0;
  if (s.general) return general_characteristic(s, k, c);
  if (m.observer) {
    // The rigid plant: den = (z - 1)*(z - p), ny = b1*z + b0.
    const double den[3] = {s.p, -(1.0 + s.p), 1.0};
    const double ny[3] = {s.b0, s.b1, 0.0};
    return observer_characteristic(m, s.T, k, den, ny, 2, c);
  }
  if (m.measured_velocity) {
    // z^d*(z - 1)*(z - p) + k*(Kp*(b1*z + b0) + Kd*g2*(z - 1))
    c[d + 2] += 1.0;
    c[d + 1] -= 1.0 + s.p;
    c[d] += s.p;
    c[1] += k * (m.Kp * s.b1 + m.Kd * s.g2);
    c[0] += k * (m.Kp * s.b0 - m.Kd * s.g2);
    return d + 2;
  }
  // N*T*z^(N+d)*(z - 1)*(z - p) + k*((Kp*N*T + Kd)*z^N - Kd)*(b1*z + b0)
  const int n = m.velocity_window;
  const double nt = static_cast<double>(n) * s.T;
  const double kc = m.Kp * nt + m.Kd;
  c[n + d + 2] += nt;
  c[n + d + 1] -= nt * (1.0 + s.p);
  c[n + d] += nt * s.p;
  c[n + 1] += k * kc * s.b1;
  c[n] += k * kc * s.b0;
  c[1] -= k * m.Kd * s.b1;
  c[0] -= k * m.Kd * s.b0;
  return n + d + 2;
}

bool schur_stable(const double* coeffs, int degree) noexcept {
  double a[kMaxDegree + 1], q[kMaxDegree + 1];
  if (degree < 0 || degree > kMaxDegree) return false;
  for (int i = 0; i <= degree; ++i) a[i] = coeffs[i];
  for (int n = degree; n > 0; --n) {
    // |p(0)| < |leading| and the reduced polynomial (p - r*p_reversed)/z is Schur stable (Schur-Cohn).
    if (!std::isfinite(a[n]) || a[n] == 0.0) return false;
    const double r = a[0] / a[n];
    if (!(std::fabs(r) < 1.0)) return false;
    double big = 0.0;
    for (int i = 0; i < n; ++i) {
      q[i] = a[i + 1] - r * a[n - 1 - i];
      big = std::fmax(big, std::fabs(q[i]));
    }
    if (!(big > 0.0)) return false;
    for (int i = 0; i < n; ++i) a[i] = q[i] / big;  // rescaled: no underflow over many steps
  }
  return true;
}

bool sampled_stable(const SampledLoop& s, double k) noexcept {
  // Kp = 0 leaves the integrator uncontrolled: a root at z = 1 exactly, which rounding could hide.
  if (!(s.m.Kp > 0.0) || !in_bounds(s.m)) return false;
  double c[kMaxDegree + 1];
  const int n = characteristic_polynomial(s, k, c);
  return schur_stable(c, n);
}

namespace {

StabilityReport analyse_sampled(const SampledLoop& s, double min_k2) noexcept {
  const LoopModel& m = s.m;
  StabilityReport r;
  r.model = m;
  r.min_k2 = min_k2;
  r.eq7 = eq7_value(m);
  r.margin_inf = 1.0 - r.eq7;
  r.continuous_stable = m.Kp > 0.0 && m.B_Nspm + m.Kt * m.Kd > 0.0;
  r.sampled_stable = sampled_stable(s, 1.0);
  if (r.sampled_stable) {
    const Sweep w = sweep(s);
    r.k_limit = w.k_limit;
    r.k_limit_hz = w.theta_limit / (2.0 * kPi * s.T);
    // A crossing the grid missed would show as instability below the limit found: then bisect on k.
    const double probe = std::isfinite(r.k_limit) ? r.k_limit * (1.0 - 1e-6) : 1e12;
    if (!sampled_stable(s, probe)) {
      r.k_limit = first_unstable(s, 1.0, probe);
      r.k_limit_hz = 0.0;  // unknown
    }
    r.k2 = w.k2 < r.k_limit ? w.k2 : r.k_limit;  // a crossing of (-1, 0) bounds k2 by -1/Re L too
    r.k2_hz = w.k2 < r.k_limit ? w.theta_k2 / (2.0 * kPi * s.T) : r.k_limit_hz;
  }
  if (!(r.eq7 <= 1.0)) {
    r.verdict = axis::ParamError::eq7_violated;
  } else if (!r.sampled_stable) {  // also Kp = 0, the one case Eq. (7) passes with the continuous loop unstable
    r.verdict = axis::ParamError::sampled_unstable;
  } else if (!(r.k2 >= min_k2)) {
    r.verdict = axis::ParamError::sector_too_small;
  }
  return r;
}

}  // namespace

StabilityReport analyse(const LoopModel& m, double min_k2) noexcept { return analyse_sampled(discretise(m), min_k2); }

StabilityReport analyse(const LoopModel& m, const PlantPolys& plant, double min_k2) noexcept {
  return analyse_sampled(discretise(m, plant), min_k2);
}

StabilityReport analyse(const axis::AxisParams& p) noexcept {
  return analyse(loop_model(p), static_cast<double>(p.stability.min_k2));
}

axis::ParamError check(const axis::AxisParams& p) noexcept { return analyse(p).verdict; }

}  // namespace firmware::stability
