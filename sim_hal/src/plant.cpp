// The simulated plant: a mass with stick-slip (Stribeck) friction, integrated so that the results do not depend on the
// internal step. Sliding uses the smooth dynamics of the current direction (RK4, or the closed form where the friction
// is constant); every stop (v reaching zero) is located by root finding on the RK4 step length, and sticking is exact
// (v == 0.0, x frozen, no integration at all).
#include "sim_hal/plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace sim_hal {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// exp(-6^2) = 2.3e-16: beyond 6 Stribeck velocities the sliding friction is fc to double precision, so the closed-form
// constant-friction solution is as exact as the integration it replaces.
constexpr double kCoulombSpeedRatio = 6.0;
// exp(-q) for q > 800 is 0.0 in double precision: skipping the call does not change a single bit.
constexpr double kExpUnderflow = 800.0;
// Event location: stop times to 1e-13 s or |v| below 1e-15 m/s (x then moves by < 1e-28 m).
constexpr double kEventTimeTol_s = 1e-13;
constexpr double kStopSpeedTol_mps = 1e-15;
constexpr int kMaxRootIterations = 200;
// Safety net against a pathological cascade of mode changes (never reached with valid parameters): past this many
// events in one advance() the rest of the interval is skipped with the mass held where it is.
constexpr int kMaxEventsPerAdvance = 100000;
// Keeps the sub-step count representable; only an absurd duration/max_step ratio reaches it.
constexpr double kMaxSubsteps = 1e15;

constexpr double inv_factorial(int n) {
  double f = 1.0;
  for (int k = 2; k <= n; ++k) f *= k;  // exact in double up to 22!
  return 1.0 / f;
}

// Taylor coefficients (-1)^k / (k + m)!.
template <int m, int terms>
struct Series {
  double c[terms] = {};
  constexpr Series() {
    for (int k = 0; k < terms; ++k) c[k] = (k % 2 == 0 ? 1.0 : -1.0) * inv_factorial(k + m);
  }
  [[nodiscard]] double operator()(double z) const {
    double r = c[terms - 1];
    for (int k = terms - 2; k >= 0; --k) r = c[k] + z * r;
    return r;
  }
};

// The first-order response over T with z = B*T/J: p1 = (1 - e^-z)/z, p2 = (z - 1 + e^-z)/z^2, so that
// v(T) = v0 + a0*T*p1 and x(T) = x0 + v0*T + a0*T^2*p2 with a0 = (F - B*v0)/J. Written this way there is no division
// by B (B == 0 gives p1 = 1, p2 = 1/2: constant acceleration) and, through Taylor series for small z (a 1 ms tick of
// the paper's axis has z = 5e-4), no cancellation and no exp call.
void response_factors(double z, double& p1, double& p2) {
  static constexpr Series<1, 6> kP1Short;  // |z| < 2e-3: next term z^6/7! < 1.3e-20
  static constexpr Series<2, 6> kP2Short;
  static constexpr Series<1, 18> kP1;  // |z| < 1: next term z^18/20! < 4.2e-19
  static constexpr Series<2, 18> kP2;
  const double az = std::fabs(z);
  if (az < 2e-3) {
    p1 = kP1Short(z);
    p2 = kP2Short(z);
  } else if (az < 1.0) {  // below 1 the closed form would lose digits to cancellation in z - 1 + e^-z
    p1 = kP1(z);
    p2 = kP2(z);
  } else {
    const double em1 = std::expm1(-z);
    p1 = -em1 / z;
    p2 = (z + em1) / (z * z);
  }
}

inline int index_of(double dir) { return dir > 0.0 ? 0 : 1; }

}  // namespace

Plant::Plant(const PlantParams& params) : params_(params) {
  const FrictionParams& f = params_.friction;
  inv_J_ = params_.J_kg > 0.0 ? 1.0 / params_.J_kg : 0.0;
  const double vs = f.stribeck_velocity_mps;
  inv_vs_ = vs > 0.0 ? 1.0 / vs : 0.0;
  inv_max_step_ = params_.max_step_s > 0.0 ? 1.0 / params_.max_step_s : 0.0;
  fs_[0] = f.fs_pos_N;
  fs_[1] = f.fs_neg_N;
  fc_[0] = f.fc_pos_N;
  fc_[1] = f.fc_neg_N;
  for (int i = 0; i < 2; ++i) {
    // vs <= 0 is read as no Stribeck effect: Coulomb friction as soon as the mass slides.
    stribeck_dF_[i] = vs > 0.0 ? fs_[i] - fc_[i] : 0.0;
    coulomb_above_mps_[i] = stribeck_dF_[i] != 0.0 ? kCoulombSpeedRatio * vs : 0.0;
  }
  stribeck_vs_ = vs > 0.0 ? vs : 0.0;
  if (f.position_ripple != 0.0 && f.position_period_m > 0.0) {
    pos_ripple_ = f.position_ripple;
    pos_wavenumber_ = kTwoPi / f.position_period_m;
  }
  if (f.time_variation != 0.0 && f.time_period_s > 0.0) {
    time_variation_ = f.time_variation;
    time_omega_ = kTwoPi / f.time_period_s;
  }
  constant_scale_ = pos_ripple_ == 0.0 && time_variation_ == 0.0;
  reset(0.0);
}

void Plant::reset(double x_m) {
  state_ = PlantState{};
  state_.x_m = x_m;
  friction_now_N_ = 0.0;
  stick_count_ = 0;
  reversal_count_ = 0;
  last_direction_ = 0;
}

double Plant::time_scale(double t_s) const {
  return time_variation_ == 0.0 ? 1.0 : 1.0 + time_variation_ * std::sin(time_omega_ * t_s);
}

double Plant::scale(double x_m, double t_s) const {
  const double sx = pos_ripple_ == 0.0 ? 1.0 : 1.0 + pos_ripple_ * std::sin(pos_wavenumber_ * x_m);
  return sx * time_scale(t_s);
}

double Plant::sliding_friction_N(int direction, double speed_mps) const {
  const int i = direction > 0 ? 0 : 1;
  const double q = speed_mps * inv_vs_;
  return scale(state_.x_m, state_.t_s) * (fc_[i] + stribeck_dF_[i] * std::exp(-(q * q)));
}

double Plant::breakaway_N(int direction) const { return scale(state_.x_m, state_.t_s) * fs_[direction > 0 ? 0 : 1]; }

// Acceleration in the sliding mode dir (+1/-1). The mode's own friction law is used even if v has just changed sign
// inside a trial step: the right-hand side stays smooth, which the stop location relies on.
inline double Plant::accel(double dir, double force_N, double t_s, double x_m, double v_mps) const {
  const int i = index_of(dir);
  double f = fc_[i];
  const double q = v_mps * inv_vs_;
  const double q2 = q * q;
  if (q2 < kExpUnderflow) f += stribeck_dF_[i] * std::exp(-q2);
  if (!constant_scale_) f *= scale(x_m, t_s);
  return (force_N - params_.B_Nspm * v_mps - dir * f) * inv_J_;
}

// One classical RK4 step of length tau_s from (x_m, v_mps) at t_s; a1 is the acceleration at the start (reused by the
// stop search, where only tau varies).
void Plant::rk4(double dir, double force_N, double t_s, double tau_s, double x_m, double v_mps, double a1, double& x1,
                double& v1) const {
  const double h2 = 0.5 * tau_s;
  const double v2 = v_mps + h2 * a1;
  const double a2 = accel(dir, force_N, t_s + h2, x_m + h2 * v_mps, v2);
  const double v3 = v_mps + h2 * a2;
  const double a3 = accel(dir, force_N, t_s + h2, x_m + h2 * v2, v3);
  const double v4 = v_mps + tau_s * a3;
  const double a4 = accel(dir, force_N, t_s + tau_s, x_m + tau_s * v3, v4);
  const double w = tau_s / 6.0;
  x1 = x_m + w * (v_mps + 2.0 * (v2 + v3) + v4);
  v1 = v_mps + w * (a1 + 2.0 * (a2 + a3) + a4);
}

// Closed-form step over tau_s with the constant Coulomb force fc (valid where the speed stays above the flat-curve
// threshold; the caller checks).
void Plant::coulomb_step(double dir, double force_N, double tau_s, double x_m, double v_mps, double& x1,
                         double& v1) const {
  const double a0 = (force_N - dir * fc_[index_of(dir)] - params_.B_Nspm * v_mps) * inv_J_;
  double p1 = 1.0;
  double p2 = 0.5;
  response_factors(params_.B_Nspm * tau_s * inv_J_, p1, p2);
  v1 = v_mps + a0 * tau_s * p1;
  x1 = x_m + v_mps * tau_s + a0 * tau_s * tau_s * p2;
}

// Time for the closed-form solution to slow from v_mps down to the flat-curve threshold, or 0 if it never does.
// From v(T) = v_inf + (v0 - v_inf) e^(-B T / J), written with log1p(w)/w so that B -> 0 gives (vt - v0) / a.
double Plant::coulomb_time_to_floor(double dir, double force_N, double v_mps) const {
  const int i = index_of(dir);
  const double vt = dir * coulomb_above_mps_[i];
  const double B = params_.B_Nspm;
  const double den = B * vt - (force_N - dir * fc_[i]);  // -J * acceleration at vt
  if (!(dir * den > 0.0)) return 0.0;
  const double w = B * (v_mps - vt) / den;  // (v0 - vt) / (vt - v_inf) > 0
  const double l = w == 0.0 ? 1.0 : std::log1p(w) / w;
  return params_.J_kg * (v_mps - vt) / den * l;
}

// Earliest time in [t_from, t_to] at which the held force exceeds the break-away force, or +inf. While stuck x is
// frozen, so only the time variation can move the threshold inside the interval.
double Plant::find_breakaway(double force_N, double x_m, double t_from, double t_to) const {
  constexpr double kNever = std::numeric_limits<double>::infinity();
  if (force_N == 0.0) return kNever;
  const int i = force_N > 0.0 ? 0 : 1;
  const double held = std::fabs(force_N);
  const double sx = pos_ripple_ == 0.0 ? 1.0 : 1.0 + pos_ripple_ * std::sin(pos_wavenumber_ * x_m);
  // Same expression as scale() and the stick test in slide(), so a stop and the next break-away check agree bitwise.
  const auto breaks = [&](double t) { return held > fs_[i] * (sx * time_scale(t)); };
  if (breaks(t_from)) return t_from;
  if (time_variation_ == 0.0) return kNever;
  // The threshold is monotonic between the extrema of sin(w t) (w t = pi/2 + k pi): check the end of each monotonic
  // piece and bisect the first one that ends broken away, so a mid-interval break-away is not delayed to a tick.
  double k = std::floor((time_omega_ * t_from - 0.5 * kPi) / kPi) + 1.0;
  double a = t_from;
  while (a < t_to) {
    const double b = std::min(t_to, (0.5 * kPi + k * kPi) / time_omega_);
    k += 1.0;
    if (!(b > a)) continue;
    if (breaks(b)) {
      double lo = a;
      double hi = b;
      for (int it = 0; it < kMaxRootIterations && hi - lo > kEventTimeTol_s; ++it) {
        const double mid = 0.5 * (lo + hi);
        if (!(mid > lo && mid < hi)) break;
        (breaks(mid) ? hi : lo) = mid;
      }
      return hi;  // the broken-away side: the slide starts with a (tiny) acceleration away from rest
    }
    a = b;
  }
  return kNever;
}

// Step length in (0, tau_s] at which the RK4 step from (t_s, x_m, v_mps) ends with v == 0: secant iterations on the
// latest two points, safeguarded by the bracket (bisection when a secant leaves it), from a quadratic first guess.
// Typically 3 RK4 evaluations. f_tau = dir * v1(tau_s) <= 0 and dir * v_mps >= 0.
double Plant::locate_stop(double dir, double force_N, double t_s, double x_m, double v_mps, double a1, double tau_s,
                          double x_tau, double f_tau, double& x_stop) const {
  x_stop = x_tau;
  double lo = 0.0;
  double f_lo = dir * v_mps;
  double hi = tau_s;
  double f_hi = f_tau;
  if (f_hi == 0.0) return hi;
  double x_lo = x_m;
  // Root nearest 0 of the quadratic through v(0), v'(0) = a1 and v(tau), in the cancellation-free form.
  const double g1 = dir * a1;
  const double g2 = (f_hi - f_lo - g1 * hi) / (hi * hi);
  const double disc = g1 * g1 - 4.0 * g2 * f_lo;
  const double q = disc >= 0.0 ? std::sqrt(disc) - g1 : 0.0;
  double c = q > 0.0 ? 2.0 * f_lo / q : -1.0;
  double c_prev = 0.0;
  double f_prev = 0.0;
  for (int it = 0; it < kMaxRootIterations && hi - lo > kEventTimeTol_s; ++it) {
    if (!(c > lo && c < hi)) c = 0.5 * (lo + hi);
    double xc = 0.0;
    double vc = 0.0;
    rk4(dir, force_N, t_s, c, x_m, v_mps, a1, xc, vc);
    const double fc = dir * vc;
    if (std::fabs(fc) < kStopSpeedTol_mps) {
      x_stop = xc;
      return c;
    }
    if (fc > 0.0) {
      lo = c;
      f_lo = fc;
      x_lo = xc;
    } else {
      hi = c;
      f_hi = fc;
      x_stop = xc;
    }
    // Secant partner: the opposite bracket end first (a regula falsi step), then the previous iterate.
    const double c_p = it == 0 ? (fc > 0.0 ? hi : lo) : c_prev;
    const double f_p = it == 0 ? (fc > 0.0 ? f_hi : f_lo) : f_prev;
    c_prev = c;
    f_prev = fc;
    c = f_p != fc ? c - fc * (c - c_p) / (fc - f_p) : -1.0;
  }
  // Bracket below the tolerance: either end is the stop to 1e-13 s; take the one that has not passed it.
  x_stop = x_lo;
  return lo;
}

// Slides from t_s to t_end in the current direction, handling stops. Returns at t_end, or earlier if the mass sticks
// (t_s is then the stop time and motion == stuck).
void Plant::slide(double force_N, double t_end, double& t_s, double& x_m, double& v_mps, Motion& motion, int& events) {
  double dir = motion == Motion::sliding_pos ? 1.0 : -1.0;
  const auto split = [&](double remaining, double& h) {
    const double n = std::clamp(std::ceil(remaining * inv_max_step_), 1.0, kMaxSubsteps);
    h = remaining / n;
    return static_cast<std::uint64_t>(n);
  };
  double h = 0.0;
  std::uint64_t n = 0;  // 0: (re)split the rest of the interval into equal steps before the next RK4 step
  std::uint64_t i = 0;
  bool closed_form_ok = constant_scale_;
  while (t_end - t_s > 0.0) {
    const double v_floor = coulomb_above_mps_[index_of(dir)];
    if (closed_form_ok && dir * v_mps > v_floor) {
      // On the flat part of a constant friction curve: the closed form for the rest of the interval, or up to where
      // the speed falls to the threshold (one evaluation instead of many RK4 steps), then RK4 from there.
      const double rest = t_end - t_s;
      double x1 = 0.0;
      double v1 = 0.0;
      coulomb_step(dir, force_N, rest, x_m, v_mps, x1, v1);
      if (dir * v1 > v_floor) {  // monotonic solution: above the threshold at both ends, so throughout
        x_m = x1;
        v_mps = v1;
        break;
      }
      const double tf = coulomb_time_to_floor(dir, force_N, v_mps);
      if (tf > 0.0 && tf < rest) {
        coulomb_step(dir, force_N, tf, x_m, v_mps, x1, v1);
        x_m = x1;
        v_mps = v1;
        t_s += tf;
        n = 0;
      }
      closed_form_ok = false;  // at least one RK4 step next: at the threshold, rounding must not make this loop
      continue;
    }
    closed_form_ok = constant_scale_;
    if (n == 0) {
      n = split(t_end - t_s, h);
      i = 0;
    }
    bool last = i + 1 == n;
    double tau = last ? t_end - t_s : h;
    const double a1 = accel(dir, force_N, t_s, x_m, v_mps);
    // Inside the Stribeck region the friction changes on the time scale vs/|a|, which a coarse max_step would not
    // resolve: there the step is also limited to a velocity change of about vs (the rest is re-split afterwards).
    if (dir * v_mps < v_floor && std::fabs(a1) * tau > stribeck_vs_) {
      tau = stribeck_vs_ / std::fabs(a1);
      last = false;
      n = 0;
    }
    double x1 = 0.0;
    double v1 = 0.0;
    rk4(dir, force_N, t_s, tau, x_m, v_mps, a1, x1, v1);
    if (dir * v1 > 0.0) {
      x_m = x1;
      v_mps = v1;
      t_s = last ? t_end : t_s + tau;
      ++i;
      continue;
    }
    // The mass stops inside this step: place it exactly at the stop, then decide stick / reverse / continue.
    double x_stop = x1;
    const double tc = locate_stop(dir, force_N, t_s, x_m, v_mps, a1, tau, x1, dir * v1, x_stop);
    x_m = x_stop;
    v_mps = 0.0;
    t_s = (last && tc == tau) ? t_end : t_s + tc;
    const double s = scale(x_m, t_s);
    if (-fs_[1] * s <= force_N && force_N <= fs_[0] * s) {
      motion = Motion::stuck;
      ++stick_count_;
      return;
    }
    const double new_dir = force_N > 0.0 ? 1.0 : -1.0;
    if (new_dir != dir) {
      ++reversal_count_;
      dir = new_dir;
      motion = dir > 0.0 ? Motion::sliding_pos : Motion::sliding_neg;
      last_direction_ = dir > 0.0 ? 1 : -1;
    }
    if (++events >= kMaxEventsPerAdvance) break;
    n = 0;
  }
  t_s = t_end;
}

void Plant::advance_frictionless(double force_N, double duration_s) {
  const double B = params_.B_Nspm;
  const double v0 = state_.v_mps;
  const double a0 = (force_N - B * v0) * inv_J_;
  double p1 = 1.0;
  double p2 = 0.5;
  response_factors(B * duration_s * inv_J_, p1, p2);
  state_.x_m += v0 * duration_s + a0 * duration_s * duration_s * p2;
  state_.v_mps = v0 + a0 * duration_s * p1;
  // v is monotonic over a constant-force interval, so comparing the ends catches every reversal.
  const int d = state_.v_mps > 0.0 ? 1 : (state_.v_mps < 0.0 ? -1 : 0);
  if (d != 0) {
    if (last_direction_ != 0 && d != last_direction_) ++reversal_count_;
    last_direction_ = d;
  }
  state_.motion = d > 0 ? Motion::sliding_pos : (d < 0 ? Motion::sliding_neg : Motion::stuck);
  friction_now_N_ = 0.0;
}

void Plant::update_friction_now(double force_N) {
  const double s = scale(state_.x_m, state_.t_s);
  if (state_.motion == Motion::stuck) {
    friction_now_N_ = std::clamp(-force_N, -fs_[0] * s, fs_[1] * s);
    return;
  }
  const double dir = state_.motion == Motion::sliding_pos ? 1.0 : -1.0;
  const int i = index_of(dir);
  const double q = state_.v_mps * inv_vs_;
  const double q2 = q * q;
  const double f = fc_[i] + (q2 < kExpUnderflow ? stribeck_dF_[i] * std::exp(-q2) : 0.0);
  friction_now_N_ = -dir * s * f;
}

void Plant::advance(double command, double duration_s) {
  if (!std::isfinite(command) || !std::isfinite(duration_s) || !(duration_s > 0.0)) return;
  const double force = params_.Kt * command;
  if (!std::isfinite(force)) return;
  const double t_end = state_.t_s + duration_s;
  if (!params_.friction_enabled) {
    advance_frictionless(force, duration_s);
    state_.t_s = t_end;
    return;
  }
  double t = state_.t_s;
  double x = state_.x_m;
  double v = state_.v_mps;
  Motion motion = state_.motion;
  int events = 0;
  for (;;) {
    if (motion == Motion::stuck) {
      const double tb = find_breakaway(force, x, t, t_end);
      if (!(tb <= t_end)) break;  // stays stuck: nothing to integrate
      t = tb;
      v = 0.0;
      const int d = force > 0.0 ? 1 : -1;
      motion = d > 0 ? Motion::sliding_pos : Motion::sliding_neg;
      if (last_direction_ != 0 && d != last_direction_) ++reversal_count_;
      last_direction_ = d;
      if (++events >= kMaxEventsPerAdvance) break;
    }
    slide(force, t_end, t, x, v, motion, events);
    if (motion != Motion::stuck || !(t < t_end)) break;
  }
  state_.t_s = t_end;
  state_.x_m = x;
  state_.v_mps = v;
  state_.motion = motion;
  update_friction_now(force);
}

}  // namespace sim_hal
