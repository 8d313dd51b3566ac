// The state-space plants (sim_hal/state_space_plant.hpp): the hold against closed forms, the rigid case against
// today's Plant, the two-mass resonance and steady state, stick-slip per contact, and independence of the internal
// step.
#include <Eigen/Core>
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "sim_hal/plant.hpp"
#include "sim_hal/state_space_plant.hpp"
#include "sim_hal/zoh.hpp"

using sim_hal::PlantModel;
using sim_hal::PlantModelParams;
using sim_hal::PlantParams;
using sim_hal::StateSpacePlant;

namespace {

constexpr double kTick_s = 1e-3;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

PlantModelParams two_mass_model(double step_s = 1e-4) {
  PlantModelParams m;
  m.model = PlantModel::two_mass;
  m.state_space_step_s = step_s;
  return m;
}

struct Trace {
  std::vector<double> xm;
  std::vector<double> xl;
  std::uint64_t sticks = 0;
  std::uint64_t reversals = 0;
};

template <int NB>
Trace run(const typename StateSpacePlant<NB>::Params& p, double duration_s, const std::function<double(double)>& u) {
  StateSpacePlant<NB> plant(p);
  Trace tr;
  const auto n = static_cast<int>(std::lround(duration_s / kTick_s));
  for (int k = 0; k < n; ++k) {
    plant.advance(u(k * kTick_s), kTick_s);
    tr.xm.push_back(plant.position_m(0));
    tr.xl.push_back(plant.position_m(NB - 1));
  }
  tr.sticks = plant.stick_count();
  tr.reversals = plant.reversal_count();
  return tr;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

}  // namespace

TEST_CASE("hold: the matrix exponential against closed forms", "[plant][state-space]") {
  SECTION("rotation: exp([[0, w], [-w, 0]] t) over many norms (scaling and squaring)") {
    for (double wt : {1e-6, 0.3, 2.0, 40.0, 900.0}) {
      Eigen::Matrix2d m;
      m << 0.0, wt, -wt, 0.0;
      const Eigen::Matrix2d e = sim_hal::expm<2>(m);
      CHECK(e(0, 0) == Approx(std::cos(wt)).margin(1e-12 * std::max(1.0, wt)));
      CHECK(e(0, 1) == Approx(std::sin(wt)).margin(1e-12 * std::max(1.0, wt)));
      CHECK(e(1, 0) == Approx(-std::sin(wt)).margin(1e-12 * std::max(1.0, wt)));
    }
  }
  SECTION("double integrator: phi, gamma0 and the first-order term gamma1") {
    Eigen::Matrix2d a;
    a << 0.0, 1.0, 0.0, 0.0;
    const Eigen::Vector2d b(0.0, 1.0);
    const double T = 0.37;
    const auto h = sim_hal::hold<2, 1>(a, b, T);
    CHECK(h.phi(0, 1) == Approx(T).epsilon(1e-15));
    CHECK(h.gamma0(0) == Approx(T * T / 2).epsilon(1e-15));
    CHECK(h.gamma0(1) == Approx(T).epsilon(1e-15));
    CHECK(h.gamma1(0) == Approx(T * T * T / 6).epsilon(1e-15));
    CHECK(h.gamma1(1) == Approx(T * T / 2).epsilon(1e-15));
    CHECK(h.gamma2(0) == Approx(T * T * T * T / 24).epsilon(1e-15));
    CHECK(h.gamma2(1) == Approx(T * T * T / 6).epsilon(1e-15));
  }
  SECTION("the rigid Eq. (22): J v' = F - B v") {
    const double J = 2.0;
    const double B = 1.0;
    Eigen::Matrix2d a;
    a << 0.0, 1.0, 0.0, -B / J;
    const Eigen::Vector2d b(0.0, 1.0 / J);
    for (double T : {1e-4, 1e-3, 0.5, 7.0}) {
      const auto h = sim_hal::hold<2, 1>(a, b, T);
      const double tau = J / B;
      const double one_minus_e = -std::expm1(-T / tau);
      CHECK(h.phi(0, 1) == Approx(tau * one_minus_e).epsilon(1e-14));
      CHECK(h.phi(1, 1) == Approx(std::exp(-T / tau)).epsilon(1e-14));
      CHECK(h.gamma0(1) == Approx(one_minus_e / B).epsilon(1e-14));
      // T - tau (1 - e) cancels to T^2 / (2 tau) for short T: the closed form itself keeps only ~1e-9 there.
      CHECK(h.gamma0(0) == Approx((T - tau * one_minus_e) / B).epsilon(T < 1e-3 ? 1e-7 : 1e-12));
    }
  }
}

TEST_CASE("two-mass free response: a force step on the motor against the closed form", "[plant][state-space]") {
  PlantParams pp;
  pp.friction_enabled = false;
  PlantModelParams m = two_mass_model();
  m.two_mass.Bm_Nspm = m.two_mass.Bl_Nspm = 0.0;
  m.two_mass.damping_ratio = 0.0;
  StateSpacePlant<2> plant(sim_hal::two_mass_state_space_params(pp, m));
  const double Jm = m.two_mass.Jm_kg;
  const double Jl = m.two_mass.Jl_kg;
  const double M = Jm + Jl;
  const double w = kTwoPi * m.two_mass.resonance_Hz;
  CHECK(sim_hal::two_mass_stiffness_Npm(m.two_mass) == Approx(Jm * Jl / M * w * w).epsilon(1e-15));
  const double F = 3.0;
  for (int k = 1; k <= 500; ++k) {
    plant.advance(F, kTick_s);
    const double t = k * kTick_s;
    const double xc = F * t * t / (2.0 * M);                      // the centre of mass
    const double e = F / (Jm * w * w) * (1.0 - std::cos(w * t));  // x_m - x_l
    REQUIRE(plant.position_m(0) == Approx(xc + Jl / M * e).epsilon(1e-11).margin(1e-15));
    REQUIRE(plant.position_m(1) == Approx(xc - Jm / M * e).epsilon(1e-11).margin(1e-15));
  }
}

TEST_CASE("two-mass: the free oscillation has the configured resonance", "[plant][state-space]") {
  PlantParams pp;
  pp.friction_enabled = false;
  for (double f_r : {30.0, 60.0, 120.0}) {
    PlantModelParams m = two_mass_model();
    m.two_mass.Bm_Nspm = m.two_mass.Bl_Nspm = 0.0;
    m.two_mass.resonance_Hz = f_r;
    m.two_mass.damping_ratio = 0.02;
    StateSpacePlant<2> plant(sim_hal::two_mass_state_space_params(pp, m));
    plant.advance(50.0, kTick_s);  // a pulse, then free
    std::vector<double> crossings;
    double e_prev = plant.position_m(0) - plant.position_m(1);
    for (int k = 2; k <= 1000; ++k) {
      plant.advance(0.0, kTick_s);
      const double e = plant.position_m(0) - plant.position_m(1);
      if ((e_prev > 0.0) != (e > 0.0)) crossings.push_back((k - 1 + e_prev / (e_prev - e)) * kTick_s);
      e_prev = e;
    }
    REQUIRE(crossings.size() > 10);
    const double f = 0.5 * static_cast<double>(crossings.size() - 1) / (crossings.back() - crossings.front());
    INFO("resonance " << f_r << " Hz: measured " << f << " Hz");
    // Damped: f_r sqrt(1 - zeta^2); linear interpolation of the crossings between 1 ms samples costs < 0.2 %.
    CHECK(f == Approx(f_r * std::sqrt(1.0 - 0.02 * 0.02)).epsilon(2e-3));
  }
}

TEST_CASE("constant force against viscous damping: the speed reaches F / B", "[plant][state-space]") {
  PlantParams pp;
  pp.friction_enabled = false;
  const double F = 4.0;
  SECTION("rigid") {
    StateSpacePlant<1> plant(sim_hal::rigid_state_space_params(pp, PlantModelParams{}));
    for (int k = 0; k < 40000; ++k) plant.advance(F, kTick_s);  // 20 time constants
    CHECK(plant.velocity_mps(0) == Approx(F / pp.B_Nspm).epsilon(1e-8));
  }
  SECTION("two-mass: both masses at F / (Bm + Bl), the spring holding the load's share") {
    const PlantModelParams m = two_mass_model();
    StateSpacePlant<2> plant(sim_hal::two_mass_state_space_params(pp, m));
    for (int k = 0; k < 40000; ++k) plant.advance(F, kTick_s);
    const double v = F / (m.two_mass.Bm_Nspm + m.two_mass.Bl_Nspm);
    CHECK(plant.velocity_mps(0) == Approx(v).epsilon(1e-8));
    CHECK(plant.velocity_mps(1) == Approx(v).epsilon(1e-8));
    const double k = sim_hal::two_mass_stiffness_Npm(m.two_mass);
    CHECK(k * (plant.position_m(0) - plant.position_m(1)) == Approx(m.two_mass.Bl_Nspm * v).epsilon(1e-6));
  }
}

TEST_CASE("rigid state-space plant agrees with today's Plant", "[plant][state-space]") {
  const PlantParams pp;  // the paper's plant, with stick-slip
  const auto compare = [&](const std::function<double(double)>& u, double duration_s) {
    sim_hal::Plant ref(pp);
    StateSpacePlant<1> ss(sim_hal::rigid_state_space_params(pp, PlantModelParams{}));
    double worst = 0.0;
    const auto n = static_cast<int>(std::lround(duration_s / kTick_s));
    for (int k = 0; k < n; ++k) {
      ref.advance(u(k * kTick_s), kTick_s);
      ss.advance(u(k * kTick_s), kTick_s);
      worst = std::max(worst, std::fabs(ref.state().x_m - ss.position_m(0)));
      REQUIRE((ref.state().motion == sim_hal::Motion::stuck) == ss.stuck(0));
    }
    INFO("max |dx| = " << worst << " m");
    CHECK(worst < 1e-9);  // measured 4e-11 m: Plant's RK4 and the collocation agree far below a count
    CHECK(ref.stick_count() == ss.stick_count());
    CHECK(ref.reversal_count() == ss.reversal_count());
  };
  SECTION("sinusoidal force: slides, sticks, breaks away the other way") {
    compare([](double t) { return 20.0 * std::sin(kTwoPi * 5.0 * t); }, 1.0);
  }
  SECTION("small bang-bang force inside the Stribeck region") {
    compare([](double t) { return std::fmod(t + 1e-9, 0.004) < 0.002 ? 15.0 : -15.0; }, 0.5);
  }
  SECTION("decelerating to a stop") {
    compare([](double t) { return t < 0.05 ? 20.0 : 5.0; }, 0.2);
  }
}

TEST_CASE("two-mass stick-slip per contact: the load sticks while the motor winds up the spring",
          "[plant][state-space]") {
  const PlantParams pp;
  const PlantModelParams m = two_mass_model();
  StateSpacePlant<2> plant(sim_hal::two_mass_state_space_params(pp, m));
  const double k = sim_hal::two_mass_stiffness_Npm(m.two_mass);
  const double fs_load = m.two_mass.load_friction.fs_pos_N;
  // A ramp: above the motor's break-away at once, the load's only once the spring has been wound up.
  int load_moved_at = -1;
  for (int i = 0; i < 1000 && load_moved_at < 0; ++i) {
    plant.advance(3.0 + 20.0 * i * kTick_s, kTick_s);
    if (plant.stuck(1)) {
      REQUIRE(plant.position_m(1) == 0.0);
      REQUIRE(plant.velocity_mps(1) == 0.0);
      // held within its band: the spring's force (the damper's is small at these speeds) below the break-away force
      REQUIRE(k * plant.position_m(0) <= fs_load * 1.01);
    } else {
      load_moved_at = i;
    }
  }
  REQUIRE(load_moved_at > 100);  // the wound-up spring needs about (10.4 - 3) / 20 s
  CHECK(plant.position_m(0) > 0.0);
  CHECK(k * plant.position_m(0) == Approx(fs_load).epsilon(0.05));
  for (int i = 0; i < 100; ++i) plant.advance(12.0, kTick_s);
  CHECK(plant.velocity_mps(1) > 0.0);
  CHECK_FALSE(plant.stuck(0));
  // Then a force inside both bands: each contact ends stuck at a stop of its own.
  for (int i = 0; i < 2000; ++i) plant.advance(0.0, kTick_s);
  CHECK(plant.stuck(0));
  CHECK(plant.stuck(1));
  CHECK(plant.velocity_mps(0) == 0.0);
  CHECK(plant.velocity_mps(1) == 0.0);
  CHECK(plant.stick_count() >= 2);
}

TEST_CASE("two-mass stick-slip: results do not depend on the internal step",
          "[plant][state-space][step-independence]") {
  const PlantParams pp;
  // tol: measured 4e-10 m and 6e-11 m with friction only, 1.7e-8 m with cogging (stop positions feed back into the
  // cogging force at the next break-away, which amplifies differences, as position ripple does in test_plant.cpp).
  const auto compare = [&](PlantModelParams m, const std::function<double(double)>& u, double duration_s,
                           double tol_m) {
    m.state_space_step_s = 1e-4;
    const Trace coarse = run<2>(sim_hal::two_mass_state_space_params(pp, m), duration_s, u);
    m.state_space_step_s = 1e-5;
    const Trace fine = run<2>(sim_hal::two_mass_state_space_params(pp, m), duration_s, u);
    const double dm = max_abs_diff(coarse.xm, fine.xm);
    const double dl = max_abs_diff(coarse.xl, fine.xl);
    INFO("max |dx_m| = " << dm << " m, max |dx_l| = " << dl << " m");
    CHECK(dm < tol_m);
    CHECK(dl < tol_m);
    CHECK(coarse.sticks == fine.sticks);
    CHECK(coarse.reversals == fine.reversals);
    CHECK(fine.sticks > 2);
  };
  SECTION("sinusoidal force, 20 N at 5 Hz, 60 Hz resonance") {
    compare(
        two_mass_model(), [](double t) { return 20.0 * std::sin(kTwoPi * 5.0 * t); }, 1.0, 2e-9);
  }
  SECTION("square wave, 120 Hz resonance, encoder on the load") {
    PlantModelParams m = two_mass_model();
    m.two_mass.resonance_Hz = 120.0;
    m.encoder_side = sim_hal::EncoderSide::load;
    compare(
        m, [](double t) { return std::fmod(t + 1e-9, 0.1) < 0.05 ? 16.0 : -16.0; }, 1.0, 2e-9);
  }
  SECTION("cogging on the motor") {
    PlantModelParams m = two_mass_model();
    m.disturbances.cogging_N = 1.5;
    m.disturbances.cogging_period_m = 2e-3;
    compare(
        m, [](double t) { return 18.0 * std::sin(kTwoPi * 3.0 * t); }, 1.0, 5e-8);  // 0.05 counts
  }
}
