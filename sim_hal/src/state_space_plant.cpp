#include "sim_hal/state_space_plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sim_hal {
namespace {

// Event location: to 1e-13 s, or |v| below 1e-15 m/s, or a holding force within 1e-12 N of the band's edge.
constexpr double kEventTimeTol_s = 1e-13;
constexpr double kStopSpeedTol_mps = 1e-15;
constexpr double kForceTol_N = 1e-12;
constexpr int kMaxRootIterations = 200;
// Against a pathological cascade of mode changes (never reached with valid parameters).
constexpr int kMaxEventsPerAdvance = 10000;
// Step limits where the held inputs vary: a velocity change of a tenth of the Stribeck velocity, a 32nd of a cogging
// or ripple period of travel, a 256th of a time-variation period (tests/test_state_space_plant.cpp measures what they
// leave).
constexpr int kCollocationIterations = 4;
constexpr double kStribeckFraction = 0.1;
constexpr double kPeriodFraction = 1.0 / 32.0;
constexpr double kTimePeriodFraction = 1.0 / 256.0;

}  // namespace

template <int NB>
StateSpacePlant<NB>::StateSpacePlant(const Params& p) : p_(p), dist_(p.disturbances) {
  for (int i = 0; i < NB; ++i) {
    const Body& b = p_.bodies[static_cast<std::size_t>(i)];
    curves_[static_cast<std::size_t>(i)] = FrictionCurve(b.friction);
    const double inv_m = 1.0 / b.mass_kg;
    a_(2 * i, 2 * i + 1) = 1.0;
    a_(2 * i + 1, 2 * i + 1) = -b.damping_Nspm * inv_m;
    b_(2 * i + 1, i) = inv_m;
  }
  if constexpr (NB == 2) {
    // The spring and damper act on x_m - x_l and v_m - v_l, with opposite signs on the two masses.
    const double k = p_.k_Npm;
    const double c = p_.c_Nspm;
    const double im = 1.0 / p_.bodies[0].mass_kg;
    const double il = 1.0 / p_.bodies[1].mass_kg;
    a_(1, 0) -= k * im;
    a_(1, 2) += k * im;
    a_(1, 1) -= c * im;
    a_(1, 3) += c * im;
    a_(3, 0) += k * il;
    a_(3, 2) -= k * il;
    a_(3, 1) += c * il;
    a_(3, 3) -= c * il;
  }
  for (int m = 0; m < kModes; ++m) {
    MatA a = a_;
    MatB b = b_;
    for (int i = 0; i < NB; ++i) {
      if ((m >> i & 1) == 0) continue;
      a.row(2 * i).setZero();
      a.row(2 * i + 1).setZero();
      b.row(2 * i).setZero();
      b.row(2 * i + 1).setZero();
    }
    a_mode_[static_cast<std::size_t>(m)] = a;
    b_mode_[static_cast<std::size_t>(m)] = b;
  }
  constant_inputs_ = !dist_.cogging_on();
  time_varying_ = false;
  if (p_.friction_enabled) {
    for (const FrictionCurve& c : curves_) {
      constant_inputs_ = constant_inputs_ && c.constant_scale();
      time_varying_ = time_varying_ || c.time_varying();
    }
  }
  set_step(p_.step_s);
  reset(0.0);
}

template <int NB>
void StateSpacePlant<NB>::set_step(double step_s) {
  if (step_s == step_eff_) return;
  step_eff_ = step_s;
  for (auto& mode : tables_) {
    for (Table& t : mode) t.valid = false;
  }
  for (int m = 0; m < kModes; ++m) table(m, 0);  // the internal step's transition matrices, up front
}

template <int NB>
const Hold<StateSpacePlant<NB>::N, NB>& StateSpacePlant<NB>::table(int mode, int level) {
  Table& t = tables_[static_cast<std::size_t>(mode)][static_cast<std::size_t>(level)];
  if (!t.valid) {
    const auto m = static_cast<std::size_t>(mode);
    t.hold = hold<N, NB>(a_mode_[m], b_mode_[m], std::ldexp(step_eff_, -level));
    t.valid = true;
  }
  return t.hold;
}

template <int NB>
void StateSpacePlant<NB>::reset(double position_m) {
  x_.setZero();
  for (int i = 0; i < NB; ++i) x_(2 * i) = position_m;
  t_s_ = 0.0;
  mask_ = p_.friction_enabled ? kModes - 1 : 0;
  dir_.fill(1);
  last_dir_.fill(0);
  external_N_.setZero();
  sticks_ = 0;
  reversals_ = 0;
  events_ = 0;
  dist_.reset();
}

template <int NB>
typename StateSpacePlant<NB>::Input StateSpacePlant<NB>::inputs(const State& x, double t_s) const {
  Input w = external_N_;
  if (dist_.cogging_on()) w(0) += dist_.cogging_N(x(0));
  if (!p_.friction_enabled) return w;
  for (int i = 0; i < NB; ++i) {
    if ((mask_ >> i & 1) != 0) continue;  // a stuck body's rows are zero: its input does not matter
    const int d = dir_[static_cast<std::size_t>(i)];
    w(i) -= d * curves_[static_cast<std::size_t>(i)].sliding_N(d, x(2 * i + 1), x(2 * i), t_s);
  }
  return w;
}

template <int NB>
double StateSpacePlant<NB>::holding_force_N(int body, const State& x) const {
  // Everything on the body but its own friction, at v_body == 0: mass times the frictionless acceleration.
  double f = p_.bodies[static_cast<std::size_t>(body)].mass_kg * a_.row(2 * body + 1).dot(x) + external_N_(body);
  if (body == 0 && dist_.cogging_on()) f += dist_.cogging_N(x(0));
  return f;
}

template <int NB>
int StateSpacePlant<NB>::breakaway_direction(int body, const State& x, double t_s) const {
  const double f = holding_force_N(body, x);
  const FrictionCurve& c = curves_[static_cast<std::size_t>(body)];
  if (f > c.breakaway_N(+1, x(2 * body), t_s)) return 1;
  if (-f > c.breakaway_N(-1, x(2 * body), t_s)) return -1;
  return 0;
}

template <int NB>
bool StateSpacePlant<NB>::all_flat(const State& x) const {
  if (!p_.friction_enabled) return true;
  for (int i = 0; i < NB; ++i) {
    if ((mask_ >> i & 1) == 0 && !curves_[static_cast<std::size_t>(i)].flat(x(2 * i + 1))) return false;
  }
  return true;
}

template <int NB>
double StateSpacePlant<NB>::step_limit_s(const State& x, const Input& w) const {
  double limit = std::numeric_limits<double>::infinity();
  const auto m = static_cast<std::size_t>(mask_);
  if (dist_.cogging_on() && x(1) != 0.0) {
    limit = std::min(limit, kPeriodFraction * p_.disturbances.cogging_period_m / std::fabs(x(1)));
  }
  if (!p_.friction_enabled) return limit;
  for (int i = 0; i < NB; ++i) {
    if ((mask_ >> i & 1) != 0) continue;
    const FrictionCurve& c = curves_[static_cast<std::size_t>(i)];
    const double v = x(2 * i + 1);
    if (!c.flat(v)) {
      const double a = a_mode_[m].row(2 * i + 1).dot(x) + b_mode_[m].row(2 * i + 1).dot(w);
      if (a != 0.0) limit = std::min(limit, kStribeckFraction * c.stribeck_velocity_mps() / std::fabs(a));
    }
    if (c.ripple_period_m() > 0.0 && v != 0.0)
      limit = std::min(limit, kPeriodFraction * c.ripple_period_m() / std::fabs(v));
    if (c.variation_period_s() > 0.0) limit = std::min(limit, kTimePeriodFraction * c.variation_period_s());
  }
  return limit;
}

template <int NB>
typename StateSpacePlant<NB>::State StateSpacePlant<NB>::solve(const Hold<N, NB>& h, const State& x0,
                                                               const Poly& w) const {
  State x = h.phi * x0 + h.gamma0 * w.w0;
  if (!w.w1.isZero(0.0) || !w.w2.isZero(0.0)) x += h.gamma1 * w.w1 + h.gamma2 * w.w2;
  return x;
}

// One step of tau_s from the current state in the current mode (half: the hold over tau_s / 2, null to compute it
// here if needed). Returns tau_s, or the time of the first event inside it (the state is then at the event, the mode
// changed), or 0 with `rejected` set when the step would carry a body from the flat part of its curve into the
// Stribeck region (the caller retries on a finer level).
template <int NB>
double StateSpacePlant<NB>::take_step(const Hold<N, NB>& h, const Hold<N, NB>* half, double tau_s, const Input& w0,
                                      bool& rejected, bool allow_reject) {
  rejected = false;
  const State x0 = x_;
  const double t0 = t_s_;
  if (p_.friction_enabled) {
    for (int i = 0; i < NB; ++i) {  // a stuck body whose band the forces already leave breaks away now
      if ((mask_ >> i & 1) != 0 && breakaway_direction(i, x0, t0) != 0) {
        handle_event(i, true, t0);
        ++events_;
        return 0.0;
      }
    }
  }
  Poly w;
  w.w0 = w0;
  State x1 = solve(h, x0, w);
  const bool flat0 = all_flat(x0);
  if (!constant_inputs_ || !flat0 || !all_flat(x1)) {
    if (allow_reject && flat0 && !all_flat(x1)) {
      rejected = true;
      return 0.0;
    }
    Hold<N, NB> own_half;
    if (half == nullptr) {
      const auto m = static_cast<std::size_t>(mask_);
      own_half = hold<N, NB>(a_mode_[m], b_mode_[m], 0.5 * tau_s);
      half = &own_half;
    }
    State xh = solve(*half, x0, w);
    for (int it = 0; it < kCollocationIterations; ++it) {
      const Input d1 = inputs(xh, t0 + 0.5 * tau_s) - w0;
      const Input d2 = inputs(x1, t0 + tau_s) - w0;
      w.w1 = (4.0 * d1 - d2) / tau_s;
      w.w2 = 4.0 * (d2 - 2.0 * d1) / (tau_s * tau_s);
      x1 = solve(h, x0, w);
      xh = solve(*half, x0, w);
    }
  }
  if (!p_.friction_enabled) {
    x_ = x1;
    return tau_s;
  }
  int body = -1;
  bool stuck_event = false;
  double s_best = tau_s;
  State x_best = x1;
  for (int i = 0; i < NB; ++i) {
    const bool st = (mask_ >> i & 1) != 0;
    const bool hit =
        st ? breakaway_direction(i, x1, t0 + tau_s) != 0 : dir_[static_cast<std::size_t>(i)] * x1(2 * i + 1) <= 0.0;
    if (!hit) continue;
    State xe = x1;
    const double s = locate(i, st, x0, w, tau_s, t0, xe);
    if (body < 0 || s < s_best) {
      body = i;
      stuck_event = st;
      s_best = s;
      x_best = xe;
    }
  }
  x_ = x_best;
  if (body < 0) return tau_s;
  handle_event(body, stuck_event, t0 + s_best);
  ++events_;
  return s_best;
}

// The first time in (0, tau_s] at which body's event happens, by the Illinois variant of regula falsi on the exact
// solution (the hold recomputed for each trial length): a stop is returned on the side not yet passed, a break-away on
// the broken-away side, each to kEventTimeTol_s.
template <int NB>
double StateSpacePlant<NB>::locate(int body, bool stuck_event, const State& x0, const Poly& w, double tau_s,
                                   double t0_s, State& x_event) const {
  const auto m = static_cast<std::size_t>(mask_);
  const FrictionCurve& c = curves_[static_cast<std::size_t>(body)];
  const int d_end = stuck_event ? breakaway_direction(body, x_event, t0_s + tau_s) : 0;
  const int dir = dir_[static_cast<std::size_t>(body)];
  // g > 0 before the event, <= 0 after it.
  const auto g = [&](double s, const State& x) {
    if (!stuck_event) return dir * x(2 * body + 1);
    const double f = holding_force_N(body, x);
    return d_end > 0 ? c.breakaway_N(+1, x(2 * body), t0_s + s) - f : f + c.breakaway_N(-1, x(2 * body), t0_s + s);
  };
  const double tol = stuck_event ? kForceTol_N : kStopSpeedTol_mps;
  double lo = 0.0;
  double f_lo = g(0.0, x0);
  State x_lo = x0;
  double hi = tau_s;
  double f_hi = g(tau_s, x_event);
  State x_hi = x_event;
  int side = 0;
  for (int it = 0; it < kMaxRootIterations && hi - lo > kEventTimeTol_s && f_hi != 0.0; ++it) {
    double s = f_lo != f_hi ? lo + f_lo * (hi - lo) / (f_lo - f_hi) : 0.5 * (lo + hi);
    if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
    const State xs = solve(hold<N, NB>(a_mode_[m], b_mode_[m], s), x0, w);
    const double fs = g(s, xs);
    if (std::fabs(fs) < tol) {
      x_event = xs;
      return s;
    }
    if (fs > 0.0) {
      lo = s;
      f_lo = fs;
      x_lo = xs;
      if (side == 1) f_hi *= 0.5;
      side = 1;
    } else {
      hi = s;
      f_hi = fs;
      x_hi = xs;
      if (side == -1) f_lo *= 0.5;
      side = -1;
    }
  }
  x_event = stuck_event ? x_hi : x_lo;
  return stuck_event ? hi : lo;
}

template <int NB>
void StateSpacePlant<NB>::handle_event(int body, bool stuck_event, double t_s) {
  const auto i = static_cast<std::size_t>(body);
  x_(2 * body + 1) = 0.0;
  int d = breakaway_direction(body, x_, t_s);
  if (!stuck_event) {
    if (d == 0) {  // the forces are inside the band: the body sticks
      mask_ |= 1 << body;
      ++sticks_;
      return;
    }
    if (d != dir_[i]) ++reversals_;
  } else {
    if (d == 0) d = holding_force_N(body, x_) >= 0.0 ? 1 : -1;  // at the band's edge to rounding
    mask_ &= ~(1 << body);
    if (last_dir_[i] != 0 && d != last_dir_[i]) ++reversals_;
  }
  dir_[i] = d;
  last_dir_[i] = d;
}

template <int NB>
void StateSpacePlant<NB>::advance(double command, double duration_s) {
  if (!std::isfinite(command) || !std::isfinite(duration_s) || !(duration_s > 0.0)) return;
  const double force = p_.Kt * command;
  if (!std::isfinite(force)) return;
  dist_.next(t_s_, duration_s);
  external_N_.setZero();
  external_N_(0) = force + dist_.torque_noise_N();
  external_N_(NB - 1) += dist_.load_force_N();
  const double t0 = t_s_;
  const double t_end = t0 + duration_s;

  // The tick in n equal steps, on the precomputed tables when the tick is a whole number of internal steps.
  const double n = std::clamp(std::ceil(duration_s / p_.step_s * (1.0 - 1e-12)), 1.0, 1e9);
  double step = duration_s / n;
  if (std::fabs(step - p_.step_s) <= 1e-12 * p_.step_s) step = p_.step_s;
  set_step(step);
  constexpr int kFine = kFinest;
  const std::int64_t span0 = std::int64_t{1} << kFine;
  const std::int64_t grid_end = static_cast<std::int64_t>(n) * span0;
  const double unit = std::ldexp(step, -kFine);

  std::int64_t g = 0;     // the last grid point reached, in units of the finest level
  double t_rel = 0.0;     // time since the tick's start
  bool off_grid = false;  // after an event, until the next grid point
  int min_level = 0;
  int events = 0;
  for (;;) {
    if (!off_grid && g >= grid_end) break;
    if (p_.friction_enabled && mask_ == kModes - 1 && !time_varying_) {
      // Every body stuck, nothing varies within the tick: nothing moves unless something breaks away now.
      bool any = false;
      for (int i = 0; i < NB; ++i) any = any || breakaway_direction(i, x_, t_s_) != 0;
      if (!any) break;
    }
    const Input w0 = inputs(x_, t_s_);
    const double limit = step_limit_s(x_, w0);
    int k = min_level;
    while (k < kFine && std::ldexp(step, -k) > limit) ++k;
    std::int64_t target = 0;
    double tau = 0.0;
    bool rejected = false;
    double s = 0.0;
    if (!off_grid) {
      while (g % (span0 >> k) != 0) ++k;  // a step starts on its own level's grid
      target = g + (span0 >> k);
      tau = std::ldexp(step, -k);
      s = take_step(table(mask_, k), &table(mask_, k + 1), tau, w0, rejected, k < kFine);
    } else {
      const std::int64_t span = span0 >> k;
      target = std::min(grid_end, (static_cast<std::int64_t>(std::floor(t_rel / unit)) / span + 1) * span);
      tau = static_cast<double>(target) * unit - t_rel;
      const auto m = static_cast<std::size_t>(mask_);
      s = take_step(hold<N, NB>(a_mode_[m], b_mode_[m], tau), nullptr, tau, w0, rejected, k < kFine);
    }
    if (rejected) {
      min_level = k + 1;
      continue;
    }
    min_level = 0;
    if (s == tau) {
      g = target;
      t_rel = static_cast<double>(g) * unit;
      off_grid = false;
    } else {
      t_rel += s;
      off_grid = off_grid || s > 0.0;
      if (++events >= kMaxEventsPerAdvance) break;
    }
    t_s_ = t0 + t_rel;
  }
  t_s_ = t_end;
}

template <int NB>
PlantState StateSpacePlant<NB>::body_state(int i) const {
  PlantState s;
  s.t_s = t_s_;
  s.x_m = x_(2 * i);
  s.v_mps = x_(2 * i + 1);
  if (p_.friction_enabled) {
    s.motion =
        stuck(i) ? Motion::stuck : (dir_[static_cast<std::size_t>(i)] > 0 ? Motion::sliding_pos : Motion::sliding_neg);
  } else {
    s.motion = s.v_mps > 0.0 ? Motion::sliding_pos : (s.v_mps < 0.0 ? Motion::sliding_neg : Motion::stuck);
  }
  return s;
}

template <int NB>
double StateSpacePlant<NB>::total_mass_kg() const {
  double m = 0.0;
  for (const Body& b : p_.bodies) m += b.mass_kg;
  return m;
}

template <int NB>
double StateSpacePlant<NB>::sliding_friction_N(int direction, double speed_mps) const {
  if (!p_.friction_enabled) return 0.0;
  double f = 0.0;
  for (int i = 0; i < NB; ++i)
    f += curves_[static_cast<std::size_t>(i)].sliding_N(direction, speed_mps, x_(2 * i), t_s_);
  return f;
}

template <int NB>
double StateSpacePlant<NB>::breakaway_N(int direction) const {
  if (!p_.friction_enabled) return 0.0;
  double f = 0.0;
  for (int i = 0; i < NB; ++i) f += curves_[static_cast<std::size_t>(i)].breakaway_N(direction, x_(2 * i), t_s_);
  return f;
}

template class StateSpacePlant<1>;
template class StateSpacePlant<2>;

}  // namespace sim_hal
