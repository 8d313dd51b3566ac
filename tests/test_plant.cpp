// The simulated plant: sticking, break-away, sliding against closed forms and an independent integration, exact stop
// location, and results that do not depend on the internal integration step.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <limits>
#include <numbers>
#include <vector>

#include "sim_hal/plant.hpp"

using sim_hal::Motion;
using sim_hal::Plant;
using sim_hal::PlantParams;

namespace {

constexpr double kTick_s = 1e-3;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

struct Run {
  std::vector<double> x;  // position after every tick
  sim_hal::PlantState end;
  std::uint64_t sticks = 0;
  std::uint64_t reversals = 0;
};

// Open loop: command(t) sampled at the start of every 1 ms tick and held (zero-order hold), as the firmware does.
Run run_open_loop(PlantParams p, double max_step_s, double duration_s, const std::function<double(double)>& command) {
  p.max_step_s = max_step_s;
  Plant plant(p);
  Run r;
  const auto n = static_cast<int>(std::lround(duration_s / kTick_s));
  for (int k = 0; k < n; ++k) {
    plant.advance(command(k * kTick_s), kTick_s);
    r.x.push_back(plant.state().x_m);
  }
  r.end = plant.state();
  r.sticks = plant.stick_count();
  r.reversals = plant.reversal_count();
  return r;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

void require_unchanged(const Plant& plant, const sim_hal::PlantState& s, double friction, std::uint64_t sticks,
                       std::uint64_t reversals) {
  REQUIRE(plant.state().t_s == s.t_s);
  REQUIRE(plant.state().x_m == s.x_m);
  REQUIRE(plant.state().v_mps == s.v_mps);
  REQUIRE(plant.state().motion == s.motion);
  REQUIRE(plant.friction_force_N() == friction);
  REQUIRE(plant.stick_count() == sticks);
  REQUIRE(plant.reversal_count() == reversals);
}

}  // namespace

TEST_CASE("stick: exactly at rest inside the asymmetric stick band, breaks away just above it", "[plant]") {
  PlantParams p;
  p.friction.fs_pos_N = 13.0;
  p.friction.fc_pos_N = 10.0;
  p.friction.fs_neg_N = 8.0;
  p.friction.fc_neg_N = 6.0;
  Plant plant(p);
  plant.reset(0.25);
  REQUIRE(plant.breakaway_N(+1) == 13.0);
  REQUIRE(plant.breakaway_N(-1) == 8.0);

  SECTION("+x: up to fs_pos holds, just above slides") {
    for (double f : {0.0, 5.0, 12.999, 13.0}) {
      plant.advance(f, kTick_s);
      REQUIRE(plant.state().x_m == 0.25);
      REQUIRE(plant.state().v_mps == 0.0);
      REQUIRE(plant.state().motion == Motion::stuck);
      REQUIRE(plant.friction_force_N() == -f);
    }
    plant.advance(13.0 * (1.0 + 1e-12), kTick_s);
    REQUIRE(plant.state().motion == Motion::sliding_pos);
    REQUIRE(plant.state().v_mps > 0.0);
    plant.advance(13.001, 0.1);  // (13 + 1.3e-11 N moves x by less than an ulp of 0.25 m in a step)
    REQUIRE(plant.state().x_m > 0.25);
  }
  SECTION("-x: down to -fs_neg holds, just beyond slides") {
    for (double f : {-1.0, -7.999, -8.0}) {
      plant.advance(f, kTick_s);
      REQUIRE(plant.state().x_m == 0.25);
      REQUIRE(plant.state().v_mps == 0.0);
      REQUIRE(plant.state().motion == Motion::stuck);
      REQUIRE(plant.friction_force_N() == -f);
    }
    plant.advance(-8.0 * (1.0 + 1e-12), kTick_s);
    REQUIRE(plant.state().motion == Motion::sliding_neg);
    REQUIRE(plant.state().v_mps < 0.0);
    plant.advance(-8.001, 0.1);
    REQUIRE(plant.state().x_m < 0.25);
  }
  SECTION("-12 N breaks away in -x although it is inside the +x band") {
    plant.advance(-12.0, kTick_s);
    REQUIRE(plant.state().motion == Motion::sliding_neg);
  }
  SECTION("a stop under exactly -fs_neg sticks: the band is closed at the stop as well") {
    plant.advance(20.0, 0.01);
    REQUIRE(plant.state().motion == Motion::sliding_pos);
    for (int k = 0; k < 50; ++k) plant.advance(-8.0, kTick_s);
    REQUIRE(plant.state().motion == Motion::stuck);
    REQUIRE(plant.state().v_mps == 0.0);
    REQUIRE(plant.stick_count() == 1);
    REQUIRE(plant.reversal_count() == 0);
    REQUIRE(plant.friction_force_N() == 8.0);
  }
  SECTION("a long hold at the band edge does not creep") {
    plant.advance(13.0, 100.0);
    REQUIRE(plant.state().t_s == 100.0);
    REQUIRE(plant.state().x_m == 0.25);
    REQUIRE(plant.state().v_mps == 0.0);
    REQUIRE(plant.stick_count() == 0);
  }
}

TEST_CASE("linear plant (friction disabled) matches the closed-form response", "[plant]") {
  PlantParams p;
  p.friction_enabled = false;
  SECTION("step response from rest, 1 ms ticks, against x(t), v(t) from t = 0") {
    Plant plant(p);
    const double F = 4.0;
    const double tau = p.J_kg / p.B_Nspm;
    const double v_inf = F / p.B_Nspm;
    for (int k = 1; k <= 1000; ++k) {
      plant.advance(F / p.Kt, kTick_s);
      const double t = k * kTick_s;
      const double e = std::exp(-t / tau);
      REQUIRE(plant.state().v_mps == Approx(v_inf * (1.0 - e)).epsilon(1e-12).margin(1e-12));
      REQUIRE(plant.state().x_m == Approx(v_inf * (t - tau * (1.0 - e))).epsilon(1e-12).margin(1e-12));
      REQUIRE(plant.friction_force_N() == 0.0);
    }
    REQUIRE(plant.state().t_s == Approx(1.0).epsilon(1e-15));
  }
  SECTION("long intervals (large B*T/J) and a sign change of the velocity") {
    Plant plant(p);
    const double tau = p.J_kg / p.B_Nspm;
    double x = 0.0;
    double v = 0.0;
    const auto expect = [&](double F, double T) {
      const double v_inf = F / p.B_Nspm;
      const double e = std::exp(-T / tau);
      x += v_inf * T + (v - v_inf) * tau * (1.0 - e);
      v = v_inf + (v - v_inf) * e;
    };
    plant.advance(3.0, 0.7);
    expect(3.0, 0.7);
    REQUIRE(plant.state().v_mps == Approx(v).epsilon(1e-13));
    REQUIRE(plant.state().x_m == Approx(x).epsilon(1e-13));
    plant.advance(-5.0, 2.5);  // v crosses zero inside this interval
    expect(-5.0, 2.5);
    REQUIRE(plant.state().v_mps == Approx(v).epsilon(1e-13));
    REQUIRE(plant.state().x_m == Approx(x).epsilon(1e-13));
    REQUIRE(plant.state().motion == Motion::sliding_neg);
    REQUIRE(plant.reversal_count() == 1);
  }
  SECTION("B == 0: constant acceleration") {
    p.B_Nspm = 0.0;
    Plant plant(p);
    plant.advance(4.0, 0.5);
    REQUIRE(plant.state().v_mps == Approx(4.0 / p.J_kg * 0.5).epsilon(1e-15));
    REQUIRE(plant.state().x_m == Approx(0.5 * 4.0 / p.J_kg * 0.25).epsilon(1e-15));
  }
}

TEST_CASE("sliding under a constant force above fs: independent integration, (F - fc)/B asymptote", "[plant]") {
  const PlantParams p;  // the paper's plant, default max_step_s
  const double F = 30.0;
  const double t1 = 0.05;

  // Independent reference: fine fixed-step RK4 of J v' = F - B v - F_+(v), which is smooth for v >= 0.
  const auto& f = p.friction;
  const auto acc = [&](double v) {
    const double q = v / f.stribeck_velocity_mps;
    return (F - p.B_Nspm * v - (f.fc_pos_N + (f.fs_pos_N - f.fc_pos_N) * std::exp(-q * q))) / p.J_kg;
  };
  double x = 0.0;
  double v = 0.0;
  const double h = 1e-7;
  for (int k = 0; k < static_cast<int>(std::lround(t1 / h)); ++k) {
    const double k1 = acc(v);
    const double k2 = acc(v + 0.5 * h * k1);
    const double k3 = acc(v + 0.5 * h * k2);
    const double k4 = acc(v + h * k3);
    x += h / 6.0 * (v + 2.0 * (v + 0.5 * h * k1) + 2.0 * (v + 0.5 * h * k2) + (v + h * k3));
    v += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  SECTION("fine internal step: agrees to rounding") {
    PlantParams fine = p;
    fine.max_step_s = 1e-6;
    Plant plant(fine);
    plant.advance(F, t1);
    REQUIRE(plant.state().v_mps == Approx(v).epsilon(1e-13));
    REQUIRE(plant.state().x_m == Approx(x).epsilon(1e-13));
  }
  // The Stribeck transit after break-away lasts vs / a ~ 0.1 ms, about 6 steps of the default 2e-5 s: RK4 there
  // leaves a relative error of a few 1e-10 (2.5e-11 m of 25 mm here, far below a count).
  Plant plant(p);
  plant.advance(F, t1);
  REQUIRE(plant.state().motion == Motion::sliding_pos);
  REQUIRE(plant.state().v_mps == Approx(v).epsilon(1e-9));
  REQUIRE(plant.state().x_m == Approx(x).epsilon(1e-9));

  // Far above the Stribeck velocity the friction is fc: the exponential approach to (F - fc)/B.
  const double v_inf = (F - f.fc_pos_N) / p.B_Nspm;
  const double tau = p.J_kg / p.B_Nspm;
  const double v1 = plant.state().v_mps;
  const double x1 = plant.state().x_m;
  const double T = 30.0;
  for (int k = 0; k < static_cast<int>(std::lround(T / kTick_s)); ++k) plant.advance(F, kTick_s);
  const double e = std::exp(-T / tau);
  REQUIRE(plant.state().v_mps == Approx(v_inf + (v1 - v_inf) * e).epsilon(1e-12));
  REQUIRE(plant.state().x_m == Approx(x1 + v_inf * T + (v1 - v_inf) * tau * (1.0 - e)).epsilon(1e-12));
  REQUIRE(plant.state().v_mps == Approx(v_inf).epsilon(1e-5));
  REQUIRE(plant.friction_force_N() == -f.fc_pos_N);
  REQUIRE(plant.stick_count() == 0);
  REQUIRE(plant.reversal_count() == 0);
}

TEST_CASE("stick-slip: results do not depend on the integration step", "[plant]") {
  PlantParams p;  // the paper's plant
  const auto compare = [](const Run& coarse, const Run& fine) {
    REQUIRE(coarse.x.size() == fine.x.size());
    REQUIRE(max_abs_diff(coarse.x, fine.x) < 1e-8);  // an encoder count is 1e-6 m
    REQUIRE(coarse.sticks == fine.sticks);
    REQUIRE(coarse.reversals == fine.reversals);
    REQUIRE(coarse.end.motion == fine.end.motion);
  };

  SECTION("sinusoidal force, 20 N at 5 Hz: slides, sticks, breaks away the other way") {
    const auto u = [](double t) { return 20.0 * std::sin(kTwoPi * 5.0 * t); };
    const Run coarse = run_open_loop(p, 1e-4, 1.0, u);
    const Run fine = run_open_loop(p, 1e-6, 1.0, u);
    compare(coarse, fine);
    REQUIRE(fine.sticks >= 9);
    REQUIRE(fine.reversals >= 8);
  }
  SECTION("square wave, +-20 N at 25 Hz: direct reversals without sticking") {
    const auto u = [](double t) { return std::fmod(t + 1e-9, 0.04) < 0.02 ? 20.0 : -20.0; };
    const Run coarse = run_open_loop(p, 1e-4, 1.0, u);
    const Run fine = run_open_loop(p, 1e-6, 1.0, u);
    compare(coarse, fine);
    REQUIRE(fine.sticks == 0);
    REQUIRE(fine.reversals == 49);  // every flip after the first push reverses the motion
  }
  SECTION("small bang-bang force: the whole cycle inside the Stribeck region") {
    const auto u = [](double t) { return std::fmod(t + 1e-9, 0.004) < 0.002 ? 15.0 : -15.0; };
    const Run coarse = run_open_loop(p, 1e-4, 0.5, u);
    const Run fine = run_open_loop(p, 1e-6, 0.5, u);
    compare(coarse, fine);
    REQUIRE(fine.reversals > 100);
  }
  SECTION("position ripple and time-varying friction") {
    // A short ripple period makes stick-slip chaotic (stop positions feed back into the next break-away force):
    // differences then grow with every stick, whatever the integrator. This one is long enough not to.
    p.friction.position_ripple = 0.2;
    p.friction.position_period_m = 1e-2;
    p.friction.time_variation = 0.2;
    p.friction.time_period_s = 0.3;
    const auto u = [](double t) { return 18.0 * std::sin(kTwoPi * 7.0 * t); };
    const Run coarse = run_open_loop(p, 1e-4, 1.0, u);
    const Run fine = run_open_loop(p, 1e-6, 1.0, u);
    compare(coarse, fine);
    REQUIRE(fine.sticks > 5);
  }
  SECTION("decelerating to a stop: same stop position, v exactly zero") {
    const auto u = [](double t) { return t < 0.05 ? 20.0 : 5.0; };
    const Run coarse = run_open_loop(p, 1e-4, 0.2, u);
    const Run fine = run_open_loop(p, 1e-6, 0.2, u);
    compare(coarse, fine);
    REQUIRE(std::fabs(coarse.end.x_m - fine.end.x_m) < 1e-8);
    REQUIRE(fine.end.motion == Motion::stuck);
    REQUIRE(coarse.end.v_mps == 0.0);
    REQUIRE(fine.end.v_mps == 0.0);
    REQUIRE(fine.sticks == 1);
    REQUIRE(fine.reversals == 0);
  }
}

TEST_CASE("stop: the zero crossing of v is located exactly (no Stribeck effect: closed form)", "[plant]") {
  PlantParams p;
  p.friction.fs_pos_N = p.friction.fc_pos_N = 10.0;
  p.friction.fs_neg_N = p.friction.fc_neg_N = 10.0;
  const double fc = 10.0;
  const double tau = p.J_kg / p.B_Nspm;
  // Phase 1 from rest: 30 N for 0.2 s (breaks away at once since fs == fc < 30 N).
  const double F1 = 30.0;
  const double T1 = 0.2;
  const double vi1 = (F1 - fc) / p.B_Nspm;
  const double v1 = vi1 * (1.0 - std::exp(-T1 / tau));
  const double x1 = vi1 * (T1 - tau * (1.0 - std::exp(-T1 / tau)));
  // Response of J v' = F_eff - B v over s from (x0, v0).
  const auto vel = [&](double F_eff, double v0, double s) {
    const double vi = F_eff / p.B_Nspm;
    return vi + (v0 - vi) * std::exp(-s / tau);
  };
  const auto pos = [&](double F_eff, double x0, double v0, double s) {
    const double vi = F_eff / p.B_Nspm;
    return x0 + vi * s + (v0 - vi) * tau * (1.0 - std::exp(-s / tau));
  };

  SECTION("reversal under -20 N: stop time from the velocity after the reversal") {
    const double F2 = -20.0;
    const double vi2 = (F2 - fc) / p.B_Nspm;  // decelerating in +x: friction -fc
    const double t_stop = tau * std::log((v1 - vi2) / -vi2);
    const double x_stop = pos(F2 - fc, x1, v1, t_stop);
    Plant plant(p);
    plant.advance(F1, T1);
    REQUIRE(plant.state().v_mps == Approx(v1).epsilon(1e-13));
    REQUIRE(plant.state().x_m == Approx(x1).epsilon(1e-13));

    SECTION("just before the stop: still sliding in +x") {
      plant.advance(F2, t_stop - 1e-6);
      REQUIRE(plant.state().motion == Motion::sliding_pos);
      REQUIRE(plant.state().v_mps == Approx(vel(F2 - fc, v1, t_stop - 1e-6)).epsilon(1e-9));
    }
    SECTION("1 ms after the stop, in one interval: v and x after the reversal") {
      const double s = 1e-3;
      plant.advance(F2, t_stop + s);
      REQUIRE(plant.state().motion == Motion::sliding_neg);
      REQUIRE(plant.reversal_count() == 1);
      REQUIRE(plant.stick_count() == 0);
      // dv/dt is 5 m/s^2 after the reversal, so 1e-12 m/s of velocity pins the stop time to 2e-13 s.
      REQUIRE(std::fabs(plant.state().v_mps - vel(F2 + fc, 0.0, s)) < 1e-12);
      REQUIRE(std::fabs(plant.state().x_m - pos(F2 + fc, x_stop, 0.0, s)) < 1e-13);
    }
    SECTION("1 ms ticks, the stop inside a tick") {
      const int n = static_cast<int>(std::ceil(t_stop / kTick_s)) + 50;
      for (int k = 0; k < n; ++k) plant.advance(F2, kTick_s);
      const double s = n * kTick_s - t_stop;
      REQUIRE(std::fabs(plant.state().v_mps - vel(F2 + fc, 0.0, s)) < 1e-12);
      REQUIRE(std::fabs(plant.state().x_m - pos(F2 + fc, x_stop, 0.0, s)) < 1e-13);
    }
  }
  SECTION("stick under -5 N: stop position, v exactly zero, static friction holds the force") {
    const double F2 = -5.0;
    const double t_stop = tau * std::log((v1 - (F2 - fc)) / (fc - F2));
    Plant plant(p);
    plant.advance(F1, T1);
    for (int k = 0; k < 300; ++k) plant.advance(F2, kTick_s);
    REQUIRE(t_stop < 0.3);
    REQUIRE(plant.state().motion == Motion::stuck);
    REQUIRE(plant.state().v_mps == 0.0);
    REQUIRE(std::fabs(plant.state().x_m - pos(F2 - fc, x1, v1, t_stop)) < 1e-13);
    REQUIRE(plant.friction_force_N() == -F2);
    REQUIRE(plant.stick_count() == 1);
  }
}

TEST_CASE("friction curve: position ripple and time variation scale the break-away force", "[plant]") {
  PlantParams p;
  p.friction.fs_neg_N = 11.0;
  SECTION("position ripple") {
    p.friction.position_ripple = 0.2;
    p.friction.position_period_m = 1e-3;
    Plant plant(p);
    plant.reset(0.25e-3);  // sin = 1: friction x 1.2
    REQUIRE(plant.breakaway_N(+1) == Approx(13.0 * 1.2).epsilon(1e-15));
    REQUIRE(plant.breakaway_N(-1) == Approx(11.0 * 1.2).epsilon(1e-15));
    REQUIRE(plant.sliding_friction_N(+1, 0.0) == Approx(13.0 * 1.2).epsilon(1e-15));
    REQUIRE(plant.sliding_friction_N(+1, 1.0) == Approx(10.0 * 1.2).epsilon(1e-15));
    plant.advance(15.59, kTick_s);
    REQUIRE(plant.state().motion == Motion::stuck);
    plant.advance(-13.19, kTick_s);
    REQUIRE(plant.state().motion == Motion::stuck);
    plant.advance(15.61, kTick_s);
    REQUIRE(plant.state().motion == Motion::sliding_pos);

    plant.reset(0.75e-3);  // sin = -1: friction x 0.8
    REQUIRE(plant.breakaway_N(+1) == Approx(13.0 * 0.8).epsilon(1e-15));
    plant.advance(10.39, kTick_s);
    REQUIRE(plant.state().motion == Motion::stuck);
    plant.advance(10.41, kTick_s);
    REQUIRE(plant.state().motion == Motion::sliding_pos);
  }
  SECTION("time variation") {
    p.friction.time_variation = 0.3;
    p.friction.time_period_s = 10.0;
    Plant plant(p);
    plant.advance(0.0, 2.5);  // sin = 1: friction x 1.3
    REQUIRE(plant.breakaway_N(+1) == Approx(13.0 * 1.3).epsilon(1e-14));
    plant.advance(16.89, kTick_s);
    REQUIRE(plant.state().motion == Motion::stuck);
    plant.advance(16.92, kTick_s);
    REQUIRE(plant.state().motion == Motion::sliding_pos);
  }
  SECTION("time variation: break-away inside an interval, at the exact time") {
    p.friction.time_variation = 0.3;
    p.friction.time_period_s = 10.0;
    // 12 N against 13 N * (1 + 0.3 sin(2 pi t / 10)): breaks away when sin(...) drops below -1/3.9.
    const double t_b = (std::numbers::pi + std::asin(1.0 / 3.9)) / (kTwoPi / 10.0);
    Plant before(p);
    before.advance(12.0, t_b - 1e-9);
    REQUIRE(before.state().motion == Motion::stuck);
    Plant after(p);
    after.advance(12.0, t_b + 1e-9);
    REQUIRE(after.state().motion == Motion::sliding_pos);
    // The slide that follows does not depend on how time is cut into intervals.
    Plant ticks(p);
    const int n = static_cast<int>(std::lround(5.6 / kTick_s));
    for (int k = 0; k < n; ++k) ticks.advance(12.0, kTick_s);
    Plant one(p);
    one.advance(12.0, n * kTick_s);
    REQUIRE(ticks.state().motion == Motion::sliding_pos);
    REQUIRE(ticks.state().x_m > 1e-5);
    REQUIRE(std::fabs(ticks.state().x_m - one.state().x_m) < 1e-10);
  }
}

TEST_CASE("invalid inputs leave the state unchanged", "[plant]") {
  PlantParams p;
  p.Kt = 10.0;
  Plant plant(p);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const auto check_all = [&] {
    const sim_hal::PlantState s = plant.state();
    const double fr = plant.friction_force_N();
    const std::uint64_t sticks = plant.stick_count();
    const std::uint64_t revs = plant.reversal_count();
    for (double u : {nan, inf, -inf}) {
      plant.advance(u, kTick_s);
      require_unchanged(plant, s, fr, sticks, revs);
    }
    for (double d : {0.0, -1e-3, nan, inf, -inf}) {
      plant.advance(5.0, d);
      require_unchanged(plant, s, fr, sticks, revs);
    }
    plant.advance(1e308, kTick_s);  // finite command, but Kt * command is not a force
    require_unchanged(plant, s, fr, sticks, revs);
  };
  SECTION("stuck") {
    plant.advance(5.0, kTick_s);
    check_all();
  }
  SECTION("sliding") {
    plant.advance(2.0, 0.1);
    REQUIRE(plant.state().motion == Motion::sliding_pos);
    check_all();
  }
}

TEST_CASE("counters: breaking away opposite to the last slide counts as a reversal", "[plant]") {
  const PlantParams p;
  Plant plant(p);
  plant.advance(20.0, 0.01);  // first motion: no reversal
  REQUIRE(plant.reversal_count() == 0);
  for (int k = 0; k < 100; ++k) plant.advance(0.0, kTick_s);
  REQUIRE(plant.state().motion == Motion::stuck);
  REQUIRE(plant.stick_count() == 1);
  plant.advance(20.0, 0.01);  // same direction again: no reversal
  REQUIRE(plant.reversal_count() == 0);
  for (int k = 0; k < 100; ++k) plant.advance(0.0, kTick_s);
  plant.advance(-20.0, 0.01);  // from rest, the other way
  REQUIRE(plant.state().motion == Motion::sliding_neg);
  REQUIRE(plant.reversal_count() == 1);
  REQUIRE(plant.stick_count() == 2);
  plant.reset(0.5);
  REQUIRE(plant.state().x_m == 0.5);
  REQUIRE(plant.state().t_s == 0.0);
  REQUIRE(plant.stick_count() == 0);
  REQUIRE(plant.reversal_count() == 0);
}
