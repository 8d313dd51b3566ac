// The identification's least squares (firmware/axis/ident_regression.hpp) on synthetic rows: it recovers the
// parameters, its intervals cover them at about their nominal rate, and it refuses what it cannot solve.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "firmware/axis/ident_regression.hpp"

using firmware::axis::MotionRegression;
using firmware::axis::student_t95;

namespace {

constexpr MotionRegression::Vector kTruth{2.0, 10.0, 9.0, 1.0, 1.5};  // J, fc+, fc-, B+, B-

// Rows in the work-energy form of identification.cpp: kinetic energy change, sum v^2 T, distance. The regressors
// carry measurement noise that the instruments (the noise-free values) do not; y carries equation noise.
void fill(MotionRegression& reg, std::mt19937_64& rng, int segments, bool both_directions, double noise) {
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int s = 0; s < segments; ++s) {
    const bool pos = both_directions ? s % 2 == 0 : true;
    const double v0 = (s / 2) % 2 == 0 ? 0.03 : 0.06;
    for (int k = 0; k < 40; ++k) {
      const double v_a = v0 * (1.0 + 0.25 * std::sin(0.6 * k));
      const double v_b = v0 * (1.0 + 0.25 * std::sin(0.6 * (k + 1)));
      MotionRegression::Vector z{};
      z[MotionRegression::kJ] = 0.5 * (v_b * v_b - v_a * v_a);
      z[pos ? MotionRegression::kBPos : MotionRegression::kBNeg] = 0.5 * (v_a + v_b) * 0.5 * (v_a + v_b) * 0.02;
      z[pos ? MotionRegression::kFcPos : MotionRegression::kFcNeg] = 0.5 * (v_a + v_b) * 0.02;
      double y = 0.0;
      for (int i = 0; i < MotionRegression::kParams; ++i)
        y += z[static_cast<std::size_t>(i)] * kTruth[static_cast<std::size_t>(i)];
      MotionRegression::Vector phi = z;
      phi[MotionRegression::kJ] += 1e-6 * n01(rng);
      reg.add(phi, z, y + noise * n01(rng));
    }
    reg.end_batch();
  }
}

}  // namespace

TEST_CASE("ident regression: recovers the parameters, and the intervals cover them", "[identification]") {
  std::mt19937_64 rng(5);
  int trials = 0, covered_all = 0;
  for (int t = 0; t < 200; ++t) {
    MotionRegression reg;
    fill(reg, rng, 16, true, 2e-4);
    const MotionRegression::Fit f = reg.solve();
    REQUIRE(f.ok);
    CHECK(f.batches == 16);
    CHECK(f.windows == 16 * 40);
    bool all = true;
    for (int i : {MotionRegression::kJ, MotionRegression::kFcPos, MotionRegression::kFcNeg}) {
      const auto k = static_cast<std::size_t>(i);
      CHECK(std::fabs(f.theta[k] - kTruth[k]) < 0.05 * kTruth[k]);
      CHECK(f.half_width[k] > 0.0);
      all = all && std::fabs(f.theta[k] - kTruth[k]) <= f.half_width[k];
    }
    ++trials;
    covered_all += all ? 1 : 0;
  }
  // Three intervals at 95 % each, jointly at least 0.95^3 = 86 % if independent; the jackknife errs wide.
  CHECK(covered_all >= 0.85 * trials);
  CHECK(covered_all < trials);  // not so wide that nothing could fall outside
}

TEST_CASE("ident regression: no solution without both directions or with too few batches", "[identification]") {
  std::mt19937_64 rng(1);
  MotionRegression one_way;
  fill(one_way, rng, 16, false, 1e-3);  // fc- and B- have no data
  CHECK_FALSE(one_way.solve().ok);
  MotionRegression short_run;
  fill(short_run, rng, 2, true, 1e-3);
  CHECK_FALSE(short_run.solve().ok);
  MotionRegression empty;
  CHECK_FALSE(empty.solve().ok);
  // Non-finite rows are dropped, not summed.
  MotionRegression r;
  r.add(MotionRegression::Vector{NAN, 0, 0, 0, 0}, MotionRegression::Vector{1, 0, 0, 0, 0}, 1.0);
  r.add(MotionRegression::Vector{1, 0, 0, 0, 0}, MotionRegression::Vector{1, 0, 0, 0, 0}, INFINITY);
  CHECK(r.windows() == 0);
}

TEST_CASE("ident regression: Student's t quantiles", "[identification]") {
  CHECK(student_t95(1) == Approx(12.706));
  CHECK(student_t95(3) == Approx(3.182));
  CHECK(student_t95(30) == Approx(2.042));
  CHECK(student_t95(31) == Approx(2.040).margin(1e-3));
  CHECK(student_t95(1000) == Approx(1.962).margin(1e-3));
  CHECK(student_t95(0) == Approx(12.706));  // no interval narrower for fewer than one degree of freedom
}

TEST_CASE("ident regression: the solve takes one LU per step, and gives what solve() gives", "[identification]") {
  std::mt19937_64 rng(9);
  MotionRegression a;
  fill(a, rng, 8, true, 2e-4);
  MotionRegression b = a;
  a.begin_solve();
  int steps = 1;
  while (!a.solve_step()) ++steps;
  // Per fit (five parameters, then the common slope): the fit and one per batch left out.
  CHECK(steps == 2 * (8 + 1));
  const MotionRegression::Fit f = b.solve();
  REQUIRE(a.fit().ok);
  for (std::size_t i = 0; i < MotionRegression::kParams; ++i) {
    CHECK(a.fit().theta[i] == f.theta[i]);
    CHECK(a.fit().half_width[i] == f.half_width[i]);
  }
  CHECK(a.solve_step());  // done stays done
}

TEST_CASE("ident regression: the mean and its Student's t half-width", "[identification]") {
  const float x[] = {1.0F, 2.0F, 3.0F};
  const auto m = firmware::axis::mean_t95(x, 3);
  CHECK(m.mean == Approx(2.0));
  CHECK(m.half_width == Approx(4.303 / std::sqrt(3.0)));
  CHECK(firmware::axis::mean_t95(x, 1).half_width == 0.0);  // one value: no spread
  CHECK(firmware::axis::mean_t95(x, 0).mean == 0.0);
}
