// The certificate for any linear plant (firmware/stability/linear_plant.hpp): (A, B, C) under zero-order hold into the
// sampled loop. The rigid plant must give the closed form's loop and figures to 1e-9; the two-mass plant's poles must
// sit where the physics puts them, and its certified limits must hold against a time-domain simulation of the
// continuous two-mass loop (fine-step RK4, no ZOH formula shared with the library).
#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <deque>

#include "firmware/stability/linear_plant.hpp"

namespace st = firmware::stability;

namespace {

constexpr double kPi = 3.14159265358979323846;

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

st::LoopModel model(int window, int delay, bool measured, double B = 1.0) {
  st::LoopModel m;
  m.velocity_window = window;
  m.delay_ticks = delay;
  m.measured_velocity = measured;
  m.B_Nspm = B;
  return m;
}

st::PlantPolys sampled(const st::LinearPlant& p, double rate_hz = 1000.0) {
  st::PlantPolys out;
  REQUIRE(st::sample(p, 1.0 / rate_hz, out));
  return out;
}

// The continuous two-mass loop in the time domain: RK4 at 1/sub of a tick, the PD on the encoder side's position
// (backward difference over N ticks, or the true velocity), u_n = k*u held over the tick, applied d ticks late.
// Returns max |y| over the last 300 ticks relative to the initial offset.
double simulate_two_mass(const st::TwoMassParams& q, const st::LoopModel& m, double k, int ticks) {
  const double T = 1.0 / m.control_rate_hz;
  constexpr int sub = 200;
  const double h = T / sub;
  double x[4] = {1e-3, 0.0, 1e-3, 0.0};  // both masses 1 mm off, at rest, the spring relaxed
  const int side = q.encoder == st::EncoderSide::motor ? 0 : 2;
  std::deque<double> past(static_cast<std::size_t>(m.velocity_window), x[side]);
  std::deque<double> pending(static_cast<std::size_t>(m.delay_ticks), 0.0);
  auto f = [&](const double* s, double u, double* d) {
    const double spring = q.k_Npm * (s[0] - s[2]) + q.c_Nspm * (s[1] - s[3]);
    d[0] = s[1];
    d[1] = (q.Kt * u - spring - q.Bm_Nspm * s[1]) / q.Jm_kg;
    d[2] = s[3];
    d[3] = (spring - q.Bl_Nspm * s[3]) / q.Jl_kg;
  };
  double late = 0.0;
  for (int i = 0; i < ticks; ++i) {
    const double y = x[side];
    if (std::fabs(y) > 1.0) return std::fabs(y) / 1e-3;
    const double v = m.measured_velocity ? x[side + 1] : (y - past.front()) / (m.velocity_window * T);
    past.pop_front();
    past.push_back(y);
    pending.push_back(k * (-m.Kp * y - m.Kd * v));
    const double u = pending.front();
    pending.pop_front();
    for (int j = 0; j < sub; ++j) {
      double k1[4], k2[4], k3[4], k4[4], t[4];
      f(x, u, k1);
      for (int n = 0; n < 4; ++n) t[n] = x[n] + 0.5 * h * k1[n];
      f(t, u, k2);
      for (int n = 0; n < 4; ++n) t[n] = x[n] + 0.5 * h * k2[n];
      f(t, u, k3);
      for (int n = 0; n < 4; ++n) t[n] = x[n] + h * k3[n];
      f(t, u, k4);
      for (int n = 0; n < 4; ++n) x[n] += h / 6.0 * (k1[n] + 2.0 * k2[n] + 2.0 * k3[n] + k4[n]);
    }
    if (i >= ticks - 300) late = std::max(late, std::fabs(y));
  }
  return late / 1e-3;
}

}  // namespace

TEST_CASE("linear plant: the rigid plant by (A, B, C) gives the closed form's loop to 1e-9", "[stability][linear]") {
  for (double B : {1.0, 0.0, 40.0}) {
    for (bool measured : {false, true}) {
      for (int window : {1, 3, 8}) {
        for (int delay : {0, 1, 3}) {
          const st::LoopModel m = model(window, delay, measured, B);
          const st::SampledLoop closed = st::discretise(m);
          const st::SampledLoop general = st::discretise(m, sampled(st::rigid_plant(m.J_kg, m.B_Nspm, m.Kt)));
          INFO("B " << B << " measured " << measured << " N " << window << " d " << delay);
          for (int i = 0; i <= 400; ++i) {
            const double theta = 1e-6 * std::pow(kPi / 1e-6, i / 400.0);
            const auto a = st::loop_response(general, theta), b = st::loop_response(closed, theta);
            INFO("theta " << theta);
            CHECK(std::abs(a - b) <= 1e-9 * std::abs(b));
          }
          const auto ra = st::analyse(m, general.plant, 2.0), rb = st::analyse(m, 2.0);
          CHECK(ra.sampled_stable == rb.sampled_stable);
          CHECK(ra.verdict == rb.verdict);
          if (std::isfinite(rb.k_limit)) CHECK(rel(ra.k_limit, rb.k_limit) <= 1e-9);
          if (std::isfinite(rb.k2)) CHECK(rel(ra.k2, rb.k2) <= 1e-9);
          for (double k : {1.0, 0.5 * rb.k_limit, 0.999 * rb.k_limit, 1.001 * rb.k_limit}) {
            if (std::isfinite(k)) CHECK(st::sampled_stable(general, k) == st::sampled_stable(closed, k));
          }
        }
      }
    }
  }
}

TEST_CASE("linear plant: the two-mass plant's sampled poles are where the physics puts them", "[stability][linear]") {
  for (double f : {30.0, 60.0, 120.0, 400.0}) {
    for (double share : {0.2, 0.5, 0.8}) {
      const st::TwoMassParams q = st::two_mass_from_resonance(2.0, share, f, 0.0, 0.0, 1.0, st::EncoderSide::motor);
      // k = w^2 * mu with the reduced mass mu = Jm Jl / (Jm + Jl): w = sqrt(k / mu).
      const double mu = q.Jm_kg * q.Jl_kg / (q.Jm_kg + q.Jl_kg);
      CHECK(rel(std::sqrt(q.k_Npm / mu), 2.0 * kPi * f) <= 1e-12);
      CHECK(rel(std::sqrt(q.k_Npm * (1.0 / q.Jm_kg + 1.0 / q.Jl_kg)), 2.0 * kPi * f) <= 1e-12);
      CHECK(q.Jm_kg + q.Jl_kg == Approx(2.0));
      const st::PlantPolys p = sampled(st::two_mass_plant(q));
      REQUIRE(p.degree == 4);
      // Undamped: den(w) = w^2 * ((w + 1)^2 - 2 cos(wT) (w + 1) + 1), a double pole at z = 1 and z = exp(+-j w T).
      const double theta = 2.0 * kPi * f / 1000.0;
      const std::complex<double> w = std::polar(1.0, theta) - 1.0;
      std::complex<double> den = 0.0, den_far = 0.0;
      for (int i = 4; i >= 0; --i) den = den * w + p.den[i];
      const std::complex<double> w_far = std::polar(1.0, theta * 1.3) - 1.0;
      for (int i = 4; i >= 0; --i) den_far = den_far * w_far + p.den[i];
      INFO("f " << f << " share " << share);
      CHECK(std::abs(den) <= 1e-9 * std::abs(den_far));
      CHECK(p.den[0] == 0.0);
      CHECK(std::fabs(p.den[1]) <= 1e-12);  // the double pole at w = 0 (no damping at all)
      CHECK(p.resonance_theta == Approx(theta).epsilon(1e-12));
    }
  }
}

TEST_CASE("linear plant: a stiff two-mass plant is certified as the rigid one", "[stability][linear]") {
  const st::LoopModel m = model(1, 1, false);
  const auto rigid = st::analyse(m, 2.0);
  for (auto side : {st::EncoderSide::motor, st::EncoderSide::load}) {
    // 20 kHz, far above the loop's bandwidth and the Nyquist frequency: nothing of it is left at 1 kHz.
    const auto q = st::two_mass_from_resonance(m.J_kg, 0.5, 20000.0, 0.1, m.B_Nspm, m.Kt, side);
    const auto r = st::analyse(m, sampled(st::two_mass_plant(q)), 2.0);
    INFO("encoder on " << (side == st::EncoderSide::motor ? "motor" : "load"));
    CHECK(r.sampled_stable);
    CHECK(rel(r.k_limit, rigid.k_limit) <= 0.01);
    CHECK(rel(r.k2, rigid.k2) <= 0.01);
  }
}

TEST_CASE("linear plant: the two-mass plant's constant-gain limit holds in the time domain", "[stability][linear]") {
  struct Case {
    double f_hz, zeta;
    st::EncoderSide side;
  };
  int checked = 0;
  for (const Case c : {Case{60.0, 0.05, st::EncoderSide::motor}, Case{120.0, 0.05, st::EncoderSide::motor},
                       Case{120.0, 0.1, st::EncoderSide::load}, Case{250.0, 0.02, st::EncoderSide::load}}) {
    for (int delay : {0, 1}) {
      st::LoopModel m = model(1, delay, false);
      const auto q = st::two_mass_from_resonance(m.J_kg, 0.5, c.f_hz, c.zeta, m.B_Nspm, m.Kt, c.side);
      const auto r = st::analyse(m, sampled(st::two_mass_plant(q)), 2.0);
      INFO("f " << c.f_hz << " zeta " << c.zeta << " side " << static_cast<int>(c.side) << " d " << delay
                << ": k_limit " << r.k_limit << " k2 " << r.k2 << " stable " << r.sampled_stable);
      if (!r.sampled_stable) {
        CHECK(simulate_two_mass(q, m, 1.0, 4000) > 1.0);  // unstable at k = 1: it must grow
        ++checked;
        continue;
      }
      REQUIRE(std::isfinite(r.k_limit));
      CHECK(simulate_two_mass(q, m, 0.97 * r.k_limit, 6000) < 1.0);
      CHECK(simulate_two_mass(q, m, 1.03 * r.k_limit, 6000) > 1.0);
      CHECK(r.k2 <= r.k_limit);
      ++checked;
    }
  }
  CHECK(checked == 8);
}
