// The friction table (control/friction_table.hpp), its least-squares fit (axis/friction_map.hpp, HatFit) and the
// compensator's estimate from it (Compensator::set_table).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "firmware/axis/friction_map.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/control/compensators.hpp"
#include "firmware/control/friction_table.hpp"
#include "firmware/control/numeric.hpp"

using namespace firmware::control;

namespace {

FrictionTableParams random_table(std::mt19937& rng, int cells) {
  std::uniform_real_distribution<float> f(2.0F, 20.0F);
  FrictionTableParams t;
  t.enabled = true;
  t.start_counts = std::uniform_int_distribution<std::int32_t>(-100000, 100000)(rng);
  t.cell_counts = std::uniform_int_distribution<std::int32_t>(1, 5000)(rng);
  t.cells = cells;
  for (int i = 0; i <= cells; ++i) {
    const auto k = static_cast<std::size_t>(i);
    t.fs_pos_N[k] = f(rng);
    t.fs_neg_N[k] = f(rng);
    t.fc_pos_N[k] = f(rng);
    t.fc_neg_N[k] = f(rng);
  }
  return t;
}

std::int32_t node(const FrictionTableParams& t, int i) { return t.start_counts + i * t.cell_counts; }

}  // namespace

TEST_CASE("friction table: interpolation is exact at the nodes linear between and flat beyond the ends", "[table]") {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const FrictionTableParams t = random_table(rng, 1 + trial % 64);
    REQUIRE(friction_table_valid(t));
    for (int i = 0; i <= t.cells; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const FrictionAt a = friction_at(t, node(t, i));
      CHECK(a.fs_pos_N == t.fs_pos_N[k]);
      CHECK(a.fc_neg_N == t.fc_neg_N[k]);
    }
    std::uniform_int_distribution<int> cell(0, t.cells - 1);
    for (int j = 0; j < 20; ++j) {
      const int i = cell(rng);
      const auto k = static_cast<std::size_t>(i);
      const std::int32_t off = std::uniform_int_distribution<std::int32_t>(0, t.cell_counts - 1)(rng);
      const float frac = static_cast<float>(off) / static_cast<float>(t.cell_counts);
      const FrictionAt a = friction_at(t, node(t, i) + off);
      CHECK(a.fs_neg_N == Approx(t.fs_neg_N[k] + frac * (t.fs_neg_N[k + 1] - t.fs_neg_N[k])).epsilon(1e-5));
      CHECK(a.fc_pos_N == Approx(t.fc_pos_N[k] + frac * (t.fc_pos_N[k + 1] - t.fc_pos_N[k])).epsilon(1e-5));
    }
    const auto last = static_cast<std::size_t>(t.cells);
    CHECK(friction_at(t, node(t, 0) - 12345).fs_pos_N == t.fs_pos_N[0]);
    CHECK(friction_at(t, node(t, t.cells) + 12345).fc_neg_N == t.fc_neg_N[last]);
  }
}

TEST_CASE("friction table: mean_fc is the mean of the interpolated curve over the stretch", "[table]") {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 40; ++trial) {
    FrictionTableParams t = random_table(rng, 1 + trial % 20);
    t.cell_counts = std::uniform_int_distribution<std::int32_t>(1, 300)(rng);
    const std::int32_t span = t.cells * t.cell_counts;
    std::uniform_int_distribution<std::int32_t> pos(t.start_counts - span / 2, t.start_counts + span + span / 2);
    for (int j = 0; j < 10; ++j) {
      const std::int32_t a = pos(rng), b = pos(rng);
      const int dir = j % 2 == 0 ? 1 : -1;
      // The mean by the trapezoid rule over every count: the curve is linear between counts.
      const std::int32_t lo = a < b ? a : b, hi = a < b ? b : a;
      double sum = 0.0;
      for (std::int32_t x = lo; x < hi; ++x) {
        const FrictionAt f0 = friction_at(t, x), f1 = friction_at(t, x + 1);
        sum += 0.5 * (dir > 0 ? static_cast<double>(f0.fc_pos_N) + f1.fc_pos_N
                              : static_cast<double>(f0.fc_neg_N) + f1.fc_neg_N);
      }
      const double want =
          hi > lo ? sum / (hi - lo)
                  : static_cast<double>(dir > 0 ? friction_at(t, lo).fc_pos_N : friction_at(t, lo).fc_neg_N);
      CHECK(static_cast<double>(mean_fc(t, dir, a, b)) == Approx(want).epsilon(1e-4));
    }
  }
}

TEST_CASE("friction table: within its window the table's values change by at most the tolerance", "[table]") {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 40; ++trial) {
    const FrictionTableParams t = random_table(rng, 1 + trial % 30);
    const std::int32_t span = t.cells * t.cell_counts;
    std::uniform_int_distribution<std::int32_t> pos(t.start_counts, t.start_counts + span);
    for (int j = 0; j < 10; ++j) {
      const std::int32_t x = pos(rng);
      const float tol = 0.25F;
      const std::int32_t w = table_window_counts(t, x, tol);
      REQUIRE(w >= 1);
      const FrictionAt c = friction_at(t, x);
      for (std::int32_t y : {x - w, x + w}) {
        const FrictionAt e = friction_at(t, y);
        // The window is the cell's steepest slope's: a neighbouring cell can be steeper, so allow one cell's
        // worth beyond x's cell only where y left it (checked for y inside x's cell).
        const std::int64_t cell_x = (std::int64_t{x} - t.start_counts) / t.cell_counts;
        const std::int64_t cell_y = (std::int64_t{y} - t.start_counts) / t.cell_counts;
        // A window of 1 count is the floor: a table steeper than the tolerance per count changes more over it.
        if (cell_x != cell_y || y < t.start_counts || y > t.start_counts + span || w == 1) continue;
        CHECK(std::fabs(e.fs_pos_N - c.fs_pos_N) <= tol * 1.001F + 1e-5F);
        CHECK(std::fabs(e.fc_neg_N - c.fc_neg_N) <= tol * 1.001F + 1e-5F);
      }
    }
  }
}

TEST_CASE("friction table: validation refuses every out-of-range field and ignores a disabled table", "[table]") {
  FrictionTableParams t;
  t.cells = 0;
  t.fs_pos_N[0] = NAN;
  CHECK(friction_table_valid(t));  // disabled: not checked
  t = FrictionTableParams{};
  t.enabled = true;
  t.cells = 4;
  for (int i = 0; i <= 4; ++i) t.fs_pos_N[static_cast<std::size_t>(i)] = 1.0F;
  REQUIRE(friction_table_valid(t));
  auto refuses = [](FrictionTableParams x) { return !friction_table_valid(x); };
  FrictionTableParams u = t;
  u.cells = 0;
  CHECK(refuses(u));
  u.cells = FrictionTableParams::kMaxCells + 1;
  CHECK(refuses(u));
  u = t;
  u.cell_counts = 0;
  CHECK(refuses(u));
  u = t;
  u.start_counts = INT32_MAX - 3 * u.cell_counts;  // the last node beyond the count range
  CHECK(refuses(u));
  u = t;
  u.fc_neg_N[4] = -1.0F;
  CHECK(refuses(u));
  u = t;
  u.fs_neg_N[2] = INFINITY;
  CHECK(refuses(u));
  u = t;
  u.fs_neg_N[5] = NAN;  // beyond the used nodes: not checked
  CHECK(friction_table_valid(u));
  u = t;
  u.margin_N = -0.1F;
  CHECK(refuses(u));
  u = t;
  u.fu_fraction = 1.5F;
  CHECK(refuses(u));
  firmware::axis::AxisParams p;
  p.friction_table = t;
  p.friction_table.cells = 0;
  CHECK(firmware::axis::validate(p) == firmware::axis::ParamError::friction_table);
}

TEST_CASE("friction table: the hat-function fit recovers a piecewise-linear curve and bridges an empty node",
          "[table]") {
  std::mt19937 rng(17);
  firmware::axis::HatFit fit;
  const std::int32_t start = -5000, cell = 1000;
  const int cells = 10;
  std::array<float, firmware::axis::HatFit::kMaxNodes> truth{};
  for (int i = 0; i <= cells; ++i)
    truth[static_cast<std::size_t>(i)] = 5.0F + 3.0F * std::sin(0.7F * static_cast<float>(i));
  const auto at = [&](std::int32_t x) {
    const double rel = static_cast<double>(x - start) / cell;
    const int i = static_cast<int>(std::floor(rel));
    const double t = rel - i;
    return (1.0 - t) * truth[static_cast<std::size_t>(i)] + t * truth[static_cast<std::size_t>(i + 1)];
  };
  fit.reset(start, cell, cells);
  for (int k = 0; k < 4000; ++k) {
    const std::int32_t x = std::uniform_int_distribution<std::int32_t>(start, start + cells * cell - 1)(rng);
    fit.add(x, static_cast<float>(at(x)));
  }
  std::array<float, firmware::axis::HatFit::kMaxNodes> got{};
  REQUIRE(fit.solve(got));
  for (int i = 0; i <= cells; ++i)
    CHECK(got[static_cast<std::size_t>(i)] == Approx(truth[static_cast<std::size_t>(i)]).margin(2e-3));
  CHECK(fit.residual_rms() < 1e-3);
  // Samples only at the nodes but node 4: node 4 takes the line of its neighbours (the smoothness term).
  fit.reset(start, cell, cells);
  for (int i = 0; i <= cells; ++i) {
    if (i != 4) fit.add(start + i * cell, truth[static_cast<std::size_t>(i)]);
  }
  REQUIRE(fit.solve(got));
  CHECK(got[4] == Approx(0.5F * (truth[3] + truth[5])).margin(1e-2));
  CHECK(got[7] == Approx(truth[7]).margin(1e-2));
  fit.reset(start, cell, cells);
  CHECK_FALSE(fit.solve(got));  // no sample
}

TEMPLATE_TEST_CASE("friction table: a flat table runs the compensator exactly as the configured values do", "[table]",
                   FloatNumeric, FixedNumeric) {
  using N = TestType;
  using T = typename N::Value;
  CompensatorParams<float> p;
  p.fo_pos = p.fo_neg = 19.5F;
  p.fu_pos = p.fu_neg = 5.0F;
  p.conventional_f_pos = p.conventional_f_neg = 10.0F;
  FrictionAt flat{19.0F, 19.0F, 10.0F, 10.0F};  // f_o = 19 + 0.5, f_u = min(10 - 0.5, 0.5 * 10) = 5, f_hat = 10
  for (CompensatorKind kind : {CompensatorKind::conventional, CompensatorKind::kubo, CompensatorKind::proposed,
                               CompensatorKind::proposed_sampled}) {
    for (int delay : {0, 1}) {
      p.kind = kind;
      p.coulomb_online = false;
      Compensator<N> fixed, table;
      fixed.configure(p, 1000.0F, 1.0F, delay);
      table.configure(p, 1000.0F, 1.0F, delay, 0.5F, 0.5F);
      table.set_table(flat);
      std::mt19937 rng(static_cast<unsigned>(static_cast<int>(kind) * 10 + delay));
      std::uniform_int_distribution<int> sign(-1, 1);
      std::uniform_real_distribution<float> u(-30.0F, 30.0F);
      for (int k = 0; k < 5000; ++k) {
        const float uf = u(rng);
        const int us = uf > 1.0F ? 1 : (uf < -1.0F ? -1 : 0);
        const CompensatorInput<T> in{N::value(uf), us, N::value(static_cast<float>(sign(rng))), sign(rng)};
        const T a = fixed.delayed() ? fixed.compensate_delayed(in) : fixed(in);
        const T b = table.delayed() ? table.compensate_delayed(in) : table(in);
        REQUIRE(N::to_float(a) == N::to_float(b));
      }
    }
  }
}

TEST_CASE("friction table: the estimate at the position is f_s + margin and min(f_c - margin, fraction f_c)",
          "[table]") {
  CompensatorParams<float> p;
  p.kind = CompensatorKind::proposed;
  p.coulomb_online = false;
  Compensator<FloatNumeric> c;
  c.configure(p, 1000.0F, 1.0F, 0, 0.5F, 0.6F);
  c.set_table(FrictionAt{14.0F, 11.0F, 9.0F, 1.0F});
  using In = CompensatorInput<float>;
  CHECK(c(In{1.0F, 1, 0.0F, 0}) == 14.5F);           // Eq. (4) row 1: f_o+ = f_s+ + 0.5
  CHECK(c(In{-1.0F, -1, 0.0F, 0}) == -11.5F);        // row 5: -f_o- = -(f_s- + 0.5)
  CHECK(c(In{-1.0F, -1, 1.0F, 1}) == Approx(5.4F));  // row 2: f_u+ = min(9 - 0.5, 0.6 * 9) = 5.4
  CHECK(c(In{1.0F, 1, -1.0F, -1}) == -0.5F);         // row 4: f_u- = min(1 - 0.5, 0.6) = 0.5
  p.kind = CompensatorKind::conventional;
  c.configure(p, 1000.0F, 1.0F, 0, 0.5F, 0.6F);
  c.set_table(FrictionAt{14.0F, 11.0F, 9.0F, 1.0F});
  CHECK(c(In{0.0F, 0, 1.0F, 1}) == 9.0F);  // Eq. (1): f_hat = f_c(x)
  CHECK(c(In{0.0F, 0, -1.0F, -1}) == -1.0F);
}
