// The simulator's two-mass plant (sim_hal/plant_model.hpp, advanced by its own matrix exponential, zoh.hpp) and the
// certificate's (firmware/stability/linear_plant.hpp, sampled by its expm1) are two codings of one model: their
// TwoMassParams, EncoderSide and exponentials are kept apart because the firmware must not depend on a backend and
// the two exponentials serve different ends (docs/architecture.md). This test holds them to the same plant: with
// friction off, the same force sequence gives the same encoder positions and velocities through the simulator and
// through the certificate's sampled transfer functions, per resonance and encoder side.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "firmware/stability/linear_plant.hpp"
#include "firmware/stability/stability.hpp"
#include "sim_hal/axis_plant.hpp"
#include "sim_hal/plant_model.hpp"

namespace fs = firmware::stability;

namespace {

// Coefficients in z (ascending) of a polynomial given in w = z - 1 (ascending).
std::vector<double> w_to_z(const double* w, int degree) {
  std::vector<double> z(static_cast<std::size_t>(degree) + 1, 0.0);
  for (int i = 0; i <= degree; ++i) {
    // (z - 1)^i = sum_j C(i, j) z^j (-1)^(i - j)
    double c = 1.0;  // C(i, j), j from 0
    for (int j = 0; j <= i; ++j) {
      if (j > 0) c = c * (i - j + 1) / j;
      z[static_cast<std::size_t>(j)] += w[i] * c * (((i - j) % 2 == 0) ? 1.0 : -1.0);
    }
  }
  return z;
}

// y = num(z)/den(z) u from rest, by the difference equation.
std::vector<double> filter(const std::vector<double>& num, const std::vector<double>& den,
                           const std::vector<double>& u) {
  const int n = static_cast<int>(den.size()) - 1;
  std::vector<double> y(u.size(), 0.0);
  // den_n y[k] = sum_i num_i u[k - n + i] - sum_{i<n} den_i y[k - n + i]
  for (int k = 0; k < static_cast<int>(u.size()); ++k) {
    double acc = 0.0;
    for (int i = 0; i <= n; ++i) {
      const int j = k - n + i;
      if (j < 0) continue;
      if (i < static_cast<int>(num.size())) acc += num[static_cast<std::size_t>(i)] * u[static_cast<std::size_t>(j)];
      if (i < n) acc -= den[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(j)];
    }
    y[static_cast<std::size_t>(k)] = acc / den[static_cast<std::size_t>(n)];
  }
  return y;
}

}  // namespace

TEST_CASE("plant models: the simulator's two-mass plant and the certificate's agree tick for tick",
          "[plant_model][stability]") {
  constexpr double kT = 1e-3;
  for (double f_hz : {30.0, 60.0, 120.0}) {
    for (auto side : {sim_hal::EncoderSide::motor, sim_hal::EncoderSide::load}) {
      CAPTURE(f_hz, side == sim_hal::EncoderSide::motor ? "motor" : "load");
      sim_hal::PlantParams pp;  // J 2 kg, B 1 N*s/m, Kt 1
      pp.friction_enabled = false;
      sim_hal::PlantModelParams m;
      m.model = sim_hal::PlantModel::two_mass;
      m.two_mass.resonance_Hz = f_hz;
      m.two_mass.damping_ratio = 0.05;
      m.encoder_side = side;
      const sim_hal::AxisPlantPtr plant = sim_hal::make_axis_plant(pp, m);
      REQUIRE(plant != nullptr);

      // The same axis for the certificate: 20 % motor / 80 % load, B split like the mass (plant_model.hpp's defaults).
      const double share = m.two_mass.Jl_kg / (m.two_mass.Jm_kg + m.two_mass.Jl_kg);
      REQUIRE(m.two_mass.Bl_Nspm / (m.two_mass.Bm_Nspm + m.two_mass.Bl_Nspm) == Approx(share));
      const fs::TwoMassParams q = fs::two_mass_from_resonance(
          pp.J_kg, share, f_hz, 0.05, m.two_mass.Bm_Nspm + m.two_mass.Bl_Nspm, pp.Kt,
          side == sim_hal::EncoderSide::motor ? fs::EncoderSide::motor : fs::EncoderSide::load);
      fs::PlantPolys polys;
      REQUIRE(fs::sample(fs::two_mass_plant(q), kT, polys));
      const auto den = w_to_z(polys.den, polys.degree);
      const auto num_y = w_to_z(polys.num_y, polys.degree);
      const auto num_v = w_to_z(polys.num_v, polys.degree);

      std::mt19937_64 rng(3);
      std::normal_distribution<double> force(0.0, 5.0);
      std::vector<double> u, x, v;
      for (int k = 0; k < 3000; ++k) {
        u.push_back(force(rng));
        plant->advance(u.back(), kT);
        x.push_back(plant->sensed().x_m);
        v.push_back(plant->sensed().v_mps);
      }
      // The sampled transfer function gives y[k] from u[0..k]: y here is the position after tick k's force.
      std::vector<double> u_next(u.size() + 1, 0.0);
      for (std::size_t k = 0; k < u.size(); ++k) u_next[k] = u[k];
      const auto y = filter(num_y, den, u_next);
      const auto w = filter(num_v, den, u_next);
      double x_max = 0.0, v_max = 0.0, dx = 0.0, dv = 0.0;
      for (std::size_t k = 0; k < x.size(); ++k) {
        x_max = std::max(x_max, std::fabs(x[k]));
        v_max = std::max(v_max, std::fabs(v[k]));
        dx = std::max(dx, std::fabs(x[k] - y[k + 1]));
        dv = std::max(dv, std::fabs(v[k] - w[k + 1]));
      }
      CHECK(dx <= 1e-6 * x_max);
      CHECK(dv <= 1e-6 * v_max);
    }
  }
}
