// The identification's resonance probe (firmware/axis/resonance_probe.hpp) on the certificate's sampled two-mass
// plant (firmware/stability/linear_plant.hpp, an independent coding of the same ZOH model): fed its own multisine
// through the plant's difference equation, it finds the mode; on the rigid plant it finds none.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "firmware/axis/resonance_probe.hpp"
#include "firmware/stability/linear_plant.hpp"
#include "firmware/stability/stability.hpp"

namespace st = firmware::stability;
using firmware::axis::ResonanceProbe;

namespace {

// Coefficients in z (ascending) of a polynomial given in w = z - 1 (ascending).
std::vector<double> w_to_z(const double* w, int degree) {
  std::vector<double> z(static_cast<std::size_t>(degree) + 1, 0.0);
  for (int i = 0; i <= degree; ++i) {
    double c = 1.0;
    for (int j = 0; j <= i; ++j) {
      if (j > 0) c = c * (i - j + 1) / j;
      z[static_cast<std::size_t>(j)] += w[i] * c * (((i - j) % 2 == 0) ? 1.0 : -1.0);
    }
  }
  return z;
}

// Runs the probe for `periods` periods on the sampled plant, the force its excitation plus a constant push, the
// positions quantised to 1 um counts as an encoder does.
// lower_at: the ticks at which the level is lowered (lower_level()), as the identification does when a slide stops.
ResonanceProbe::Result probe_plant(const st::LinearPlant& plant, float tone_N, int periods,
                                   const std::vector<int>& lower_at = {}) {
  st::PlantPolys polys;
  REQUIRE(st::sample(plant, 1e-3, polys));
  const auto den = w_to_z(polys.den, polys.degree);
  const auto num = w_to_z(polys.num_y, polys.degree);
  const int n = polys.degree;
  ResonanceProbe probe;
  REQUIRE(probe.configure(tone_N, 5.0F, 15.0F, 250.0F, 1000.0F));
  std::vector<double> u, y;
  long last_count = 0;
  const int ticks = 200 * periods + 201;
  for (int k = 0; k < ticks; ++k) {
    for (int at : lower_at) {
      if (k == at) probe.lower_level();
    }
    u.push_back(2.0 + static_cast<double>(probe.excitation()));
    // y[k] from u[0..k-1]: den_n y[k] = sum num_i u[k - n + i] - sum_{i<n} den_i y[k - n + i], with u[k] not yet in.
    double acc = 0.0;
    for (int i = 0; i <= n; ++i) {
      const int j = k - n + i;
      if (j < 0) continue;
      if (i < static_cast<int>(num.size()) && j < k)
        acc += num[static_cast<std::size_t>(i)] * u[static_cast<std::size_t>(j)];
      if (i < n) acc -= den[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(j)];
    }
    y.push_back(acc / den[static_cast<std::size_t>(n)]);
    const long count = std::lround(y.back() / 1e-6);
    // The force of tick k - 1 and the displacement it produced, once the first period of transients has passed.
    if (k > 200)
      probe.sample(static_cast<float>(u[static_cast<std::size_t>(k - 1)]),
                   static_cast<std::int32_t>(count - last_count), 0);
    last_count = count;
  }
  return probe.result();
}

}  // namespace

TEST_CASE("resonance probe: finds the two-mass mode on either encoder side", "[identification]") {
  for (double f : {30.0, 60.0, 120.0}) {
    for (auto side : {st::EncoderSide::motor, st::EncoderSide::load}) {
      CAPTURE(f, side == st::EncoderSide::motor ? "motor" : "load");
      const ResonanceProbe::Result r =
          probe_plant(st::two_mass_plant(st::two_mass_from_resonance(2.0, 0.8, f, 0.05, 1.0, 1.0, side)), 0.5F, 8);
      REQUIRE(r.found);
      CHECK(std::fabs(r.frequency_Hz - f) < 0.02 * f);
      CHECK(std::fabs(r.damping_ratio - 0.05F) < 0.02F);
      CHECK(r.periods >= 7);  // the first period waits for the multisine's start
    }
  }
}

TEST_CASE("resonance probe: a lowered level takes effect where a period begins and the periods still pool",
          "[identification]") {
  const auto plant =
      st::two_mass_plant(st::two_mass_from_resonance(2.0, 0.8, 60.0, 0.05, 1.0, 1.0, st::EncoderSide::motor));
  // Lowered in the periods of ticks 600..799 and 1000..1199: each takes effect from the next period on, never
  // inside a period (the multisine stays periodic over every period the lock-in sums).
  ResonanceProbe ref, low;
  REQUIRE(ref.configure(0.5F, 5.0F, 15.0F, 250.0F, 1000.0F));
  REQUIRE(low.configure(0.5F, 5.0F, 15.0F, 250.0F, 1000.0F));
  int wrong = 0;
  for (int k = 0; k < 1600; ++k) {
    if (k == 650 || k == 1130) low.lower_level();
    const float scale = k < 800 ? 1.0F : (k < 1200 ? ResonanceProbe::kLevelStep : 0.49F);
    const float e_ref = ref.excitation();
    wrong += std::fabs(low.excitation() - scale * e_ref) > 1e-5F * (1.0F + std::fabs(e_ref)) ? 1 : 0;
  }
  CHECK(wrong == 0);
  const ResonanceProbe::Result r = probe_plant(plant, 0.5F, 10, {650, 1130});
  REQUIRE(r.found);
  CHECK(std::fabs(r.frequency_Hz - 60.0F) < 0.02F * 60.0F);
  CHECK(std::fabs(r.damping_ratio - 0.05F) < 0.02F);
  // Never below kMinLevel of the configured amplitude.
  ResonanceProbe p;
  REQUIRE(p.configure(0.5F, 5.0F, 15.0F, 250.0F, 1000.0F));
  for (int i = 0; i < 20; ++i) p.lower_level();
  CHECK(p.level() == Approx(ResonanceProbe::kMinLevel));
}

TEST_CASE("resonance probe: a rigid axis has no mode", "[identification]") {
  const ResonanceProbe::Result r = probe_plant(st::rigid_plant(2.0, 1.0, 1.0), 0.5F, 8);
  CHECK_FALSE(r.found);
  CHECK(r.periods >= 7);
}

TEST_CASE("resonance probe: configuration it cannot run is refused", "[identification]") {
  ResonanceProbe p;
  CHECK_FALSE(p.configure(0.0F, 5.0F, 15.0F, 250.0F, 1000.0F));  // no amplitude
  CHECK_FALSE(p.configure(0.5F, 3.0F, 15.0F, 250.0F, 1000.0F));  // 1000 / 3 ticks: not whole periods
  CHECK_FALSE(p.configure(0.5F, 5.0F, 15.0F, 500.0F, 1000.0F));  // at Nyquist
  CHECK_FALSE(p.configure(0.5F, 5.0F, 15.0F, 20.0F, 1000.0F));   // two harmonics
  CHECK_FALSE(p.configure(NAN, 5.0F, 15.0F, 250.0F, 1000.0F));
  CHECK(p.configure(0.5F, 5.0F, 15.0F, 250.0F, 1000.0F));
  CHECK(p.excitation() != 0.0F);
}
