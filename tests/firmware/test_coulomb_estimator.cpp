// The on-line Coulomb estimate (coulomb_estimator.hpp) against a rigid mass with Coulomb friction integrated finely
// here: random slides (a kick, then a braking or a pushing force below or above the friction), random sub-count
// start positions and frictions, delays 0, 1 and 3. The estimate must lie within its stated
// quantisation bound of the true friction for every slide it reports.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "firmware/control/compensators.hpp"
#include "firmware/control/coulomb_estimator.hpp"
#include "firmware/control/numeric.hpp"

using namespace firmware::control;

namespace {

constexpr double kJ = 2.0;        // kg
constexpr double kB = 1.0;        // kg/s
constexpr double kRate = 1000.0;  // Hz
constexpr double kMpc = 1e-6;     // m per count

// A rigid mass J dv/dt = P - F sgn(v) - B v, sticking while |P| <= fs at v = 0; 2000 sub-steps per tick.
struct Mass {
  double x = 0.0, v = 0.0, fc = 10.0, fs = 13.0;
  void tick(double p) {
    constexpr int kSub = 2000;
    const double h = 1.0 / kRate / kSub;
    for (int i = 0; i < kSub; ++i) {
      if (v == 0.0) {
        if (std::fabs(p) <= fs) continue;
        const double a = (p - std::copysign(fc, p)) / kJ;
        v = a * h;
        x += 0.5 * a * h * h;
        continue;
      }
      const double a = (p - std::copysign(fc, v) - kB * v) / kJ;
      const double nv = v + a * h;
      x += 0.5 * (v + nv) * h;
      v = (nv > 0.0) == (v > 0.0) ? nv : 0.0;  // a stop inside the sub-step: it sticks (if |p| <= fs)
    }
  }
  [[nodiscard]] std::int32_t counts() const { return static_cast<std::int32_t>(std::floor(x / kMpc)); }
};

struct Run {
  int reported = 0;
  double worst_error_over_bound = 0.0;  // |F_hat - fc| / uncertainty, largest
  double worst_error_N = 0.0;
};

Run random_slides(int delay, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  Run r;
  for (int slide = 0; slide < 300; ++slide) {
    Mass m;
    m.fc = 3.0 + 9.0 * uni(rng);
    m.fs = m.fc * (1.05 + 0.5 * uni(rng));
    m.x = uni(rng) * kMpc;  // anywhere inside a count
    CoulombEstimator e;
    e.configure(static_cast<float>(kB * kMpc * kRate), static_cast<float>(0.5 * kJ * kMpc * kRate * kRate), delay);
    const double dir = uni(rng) < 0.5 ? -1.0 : 1.0;
    const double kick = m.fs + 1.0 + 15.0 * uni(rng);
    const int kick_ticks = 1 + static_cast<int>(uni(rng) * 3.0);
    const double hold = m.fc * (0.2 + 0.7 * uni(rng));  // below the friction: the slide brakes to a stop
    std::int32_t ticks = 0;
    float f_hat = 0.0F, bound = 0.0F;
    bool got = false;
    double sent[400] = {};
    for (int k = 0; k < 400 && !got; ++k) {
      const double p = k < 2 ? 0.0 : (k < 2 + kick_ticks ? dir * kick : (k < 200 ? dir * hold : 0.0));
      sent[k] = p;
      if (e.update(m.counts(), static_cast<float>(p))) {
        const CoulombEstimate& est = e.estimate();
        CHECK(est.direction == static_cast<int>(dir));
        f_hat = est.friction_N;
        bound = est.uncertainty_N;
        ticks = est.ticks;
        got = true;
      }
      // The command of tick k acts over [k + delay, k + delay + 1): over [k, k + 1) the one of tick k - delay.
      m.tick(k >= delay ? sent[k - delay] : 0.0);
    }
    if (!got) continue;
    ++r.reported;
    const double err = std::fabs(static_cast<double>(f_hat) - m.fc);
    INFO("slide " << slide << " fc " << m.fc << " estimate " << f_hat << " bound " << bound << " over " << ticks
                  << " ticks, delay " << delay);
    // The quantisation bound, plus what float and the sub-step integration add (1e-3 N).
    CHECK(err <= static_cast<double>(bound) + 1e-3);
    if (err / static_cast<double>(bound) > r.worst_error_over_bound) {
      r.worst_error_over_bound = err / static_cast<double>(bound);
    }
    if (err > r.worst_error_N) r.worst_error_N = err;
  }
  return r;
}

}  // namespace

TEST_CASE("coulomb estimator: random slides of a rigid mass are measured within the stated bound", "[coulomb]") {
  for (int delay : {0, 1, 3}) {
    const auto r = random_slides(delay, 17U + static_cast<unsigned>(delay));
    INFO("delay " << delay << ": " << r.reported << " slides reported, worst error " << r.worst_error_N
                  << " N, worst error / bound " << r.worst_error_over_bound);
    CHECK(r.reported >= 120);  // about half are long enough (the short ones are refused: kMinTicks)
    CHECK(r.worst_error_over_bound <= 1.0);
    // The bound is not vacuous: the worst error uses a fair share of it.
    CHECK(r.worst_error_over_bound >= 0.05);
  }
}

TEST_CASE("coulomb estimator: a slide too short or a loop opened in between reports nothing", "[coulomb]") {
  CoulombEstimator e;
  e.configure(1e-3F, 1.0F, 0);
  // 5 moving ticks: b - a = 5 - 3 = 2 < kMinTicks.
  std::int32_t x = 0;
  e.update(x, 0.0F);
  for (int k = 0; k < 5; ++k) CHECK_FALSE(e.update(x += 3, 10.0F));
  CHECK_FALSE(e.update(x, 0.0F));
  // A long slide, reset in the middle: nothing from it.
  for (int k = 0; k < 20; ++k) CHECK_FALSE(e.update(x += 3, 10.0F));
  e.reset();
  CHECK_FALSE(e.update(x, 0.0F));
  CHECK_FALSE(e.update(x, 0.0F));
}

TEST_CASE("coulomb bound: f_u follows Eq. (6) with the measured friction, down at once and up at a bounded rate",
          "[coulomb]") {
  CompensatorParams<float> p;
  p.kind = CompensatorKind::proposed_sampled;
  p.fo_pos = p.fo_neg = 19.5F;
  p.fu_pos = p.fu_neg = 5.0F;
  p.coulomb_online = true;
  p.coulomb_margin_N = 0.5F;
  p.coulomb_rise_N = 0.25F;
  Compensator<FloatNumeric> c;
  c.configure(p, 1000.0F, 1.0F);
  CHECK(c.fu_in_force(+1) == 5.0F);
  // A slide in +x measured 4.2 N +- 0.1: f_u+ = 4.2 - 0.1 - 0.5 = 3.6 at once; -x unchanged.
  c.bound_fu({+1, 4.2F, 0.1F, 20});
  CHECK(c.fu_in_force(+1) == Approx(3.6F));
  CHECK(c.fu_in_force(-1) == 5.0F);
  CHECK(c.coulomb_estimate(+1) == Approx(4.2F));
  // The UC command while moving +x with u opposing it is the new f_u (Eq. 4 row 2).
  CHECK(c({-1.0F, -1, 1.0F, 1}) == Approx(3.6F));
  // Friction back up: f_u rises by at most 0.25 N per slide, and never above the configured 5 N.
  c.bound_fu({+1, 10.0F, 0.1F, 20});
  CHECK(c.fu_in_force(+1) == Approx(3.85F));
  for (int i = 0; i < 20; ++i) c.bound_fu({+1, 10.0F, 0.1F, 20});
  CHECK(c.fu_in_force(+1) == 5.0F);
  // Never below 0.
  c.bound_fu({-1, 0.2F, 0.1F, 20});
  CHECK(c.fu_in_force(-1) == 0.0F);
  CHECK(c({1.0F, 1, -1.0F, -1}) == 0.0F);
  // reset() (enable, fault) keeps it; configure() starts from the configured values again.
  c.reset();
  CHECK(c.fu_in_force(-1) == 0.0F);
  c.configure(p, 1000.0F, 1.0F);
  CHECK(c.fu_in_force(-1) == 5.0F);
}
