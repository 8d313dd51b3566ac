// axis-sim sweep: the grid, the verdicts and totals, determinism across thread counts, and one small real sweep.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "sweep.hpp"
#include "sweep_grid.hpp"
#include "sweep_run.hpp"
#include "sweep_stats.hpp"

using namespace axis_sim;

namespace {

constexpr double kCount = 1e-6;
constexpr double kInf = std::numeric_limits<double>::infinity();

Metrics settled(double final_error_m, double t_s) {
  Metrics m;
  m.final_error_m = final_error_m;
  m.settling_time_1count_s = t_s;
  return m;
}

int sweep(std::vector<std::string> args) {
  std::vector<char*> argv{const_cast<char*>("axis-sim"), const_cast<char*>("sweep")};
  for (auto& a : args) argv.push_back(a.data());
  return sweep_main(static_cast<int>(argv.size()), argv.data());
}

}  // namespace

TEST_CASE("sweep grid: counts, ranges, fs > fc, asymmetry variants", "[sweep]") {
  const GridSpec g;
  CHECK(default_steps_m().size() == 12);
  CHECK(friction_levels(0.2) == std::vector<double>{0.8, 0.9, 1.0, 1.1, 1.2});
  CHECK(friction_levels(0.0) == std::vector<double>{1.0});
  const auto sets = friction_sets(g);
  // 22 (fs+, fc+) pairs with fs+ > fc+, 3 variants each, less the two that clipping folds onto the symmetric one:
  // (10.4, 8) scaled by 0.9 and (15.6, 12) scaled by 1.1.
  CHECK(sets.size() == 64);
  bool symmetric = false, weaker = false, stronger = false;
  for (const auto& f : sets) {
    for (double fs : {f.fs_pos_N, f.fs_neg_N}) CHECK((fs >= 13.0 * 0.8 - 1e-12 && fs <= 13.0 * 1.2 + 1e-12));
    for (double fc : {f.fc_pos_N, f.fc_neg_N}) CHECK((fc >= 10.0 * 0.8 - 1e-12 && fc <= 10.0 * 1.2 + 1e-12));
    CHECK(f.fs_pos_N > f.fc_pos_N);
    CHECK(f.fs_neg_N > f.fc_neg_N);
    symmetric = symmetric || (f.fs_neg_N == f.fs_pos_N && f.fc_neg_N == f.fc_pos_N);
    weaker = weaker || f.fs_neg_N < f.fs_pos_N;
    stronger = stronger || f.fs_neg_N > f.fs_pos_N;
  }
  CHECK(symmetric);
  CHECK(weaker);
  CHECK(stronger);
  for (std::size_t i = 0; i < sets.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) CHECK_FALSE(sets[i] == sets[j]);
  }

  const SimConfig base;
  const auto cases = build_cases(g, base);
  CHECK(cases.size() == 5 * 12 * 64 * 2);
  // The default design values satisfy Eqs. (5)/(6) over the whole default grid: 19.5 >= 15.6, 5 <= 8.
  CHECK(std::all_of(cases.begin(), cases.end(), [](const SweepCase& c) { return c.eq5_eq6_hold; }));
  const SimConfig cfg = case_config(base, cases[7]);
  CHECK(cfg.compensator == cases[7].compensator);
  CHECK(cfg.step_m == cases[7].step_m);
  CHECK(cfg.plant.friction.fs_neg_N == cases[7].friction.fs_neg_N);
  CHECK(cfg.plant.friction.stribeck_velocity_mps == cases[7].stribeck_mps);
}

TEST_CASE("sweep grid: Eqs. (5)/(6) flags, and violations with a wider spread", "[sweep]") {
  // With f_o = 19.5, f_u = 5 and the -x variants clipped to the spread, Eq. (5) needs 13*(1+X) <= 19.5 and Eq. (6)
  // 10*(1-X) >= 5: both hold up to X = 0.5, so 0.4 still has no violation and 0.6 has some.
  const SimConfig base;
  for (double spread : {0.4, 0.6}) {
    GridSpec g;
    g.friction_spread = spread;
    g.steps_m = {1e-3};
    std::size_t violating = 0;
    for (const auto& c : build_cases(g, base)) {
      const auto& f = c.friction;
      for (double x : {f.fs_pos_N, f.fs_neg_N}) {
        CHECK((x >= 13.0 * (1 - spread) - 1e-12 && x <= 13.0 * (1 + spread) + 1e-12));
      }
      for (double x : {f.fc_pos_N, f.fc_neg_N}) {
        CHECK((x >= 10.0 * (1 - spread) - 1e-12 && x <= 10.0 * (1 + spread) + 1e-12));
      }
      CHECK(f.fs_pos_N > f.fc_pos_N);
      CHECK(f.fs_neg_N > f.fc_neg_N);
      const bool expect = 19.5 >= std::max(f.fs_pos_N, f.fs_neg_N) && 5.0 <= std::min(f.fc_pos_N, f.fc_neg_N);
      CHECK(c.eq5_eq6_hold == expect);
      violating += !c.eq5_eq6_hold;
    }
    if (spread < 0.5) CHECK(violating == 0);
    if (spread > 0.5) CHECK(violating > 0);
  }

  // Per direction: f_o+ is what breaks away in +x, f_o- in -x.
  SimConfig d;
  d.fo_pos = 16.0;
  d.fo_neg = 14.0;
  CHECK(eq5_eq6_hold(d, {15.0, 13.5, 10.0, 10.0}));
  CHECK_FALSE(eq5_eq6_hold(d, {15.0, 14.5, 10.0, 10.0}));
  CHECK_FALSE(eq5_eq6_hold(d, {15.0, 13.5, 10.0, 4.9}));
}

TEST_CASE("sweep verdicts and totals on synthetic results", "[sweep]") {
  const Metrics exact = settled(0.0, 0.1);
  SECTION("pass: |final error| <= one count and no limit cycle") {
    CHECK(outcome(settled(1.0 * kCount, 0.2), exact, kCount).pass);
    CHECK(outcome(settled(-1.0 * kCount, 0.2), exact, kCount).pass);
    CHECK_FALSE(outcome(settled(1.01 * kCount, 0.2), exact, kCount).pass);
    Metrics hop = settled(0.0, 0.2);
    hop.limit_cycle = true;
    CHECK_FALSE(outcome(hop, exact, kCount).pass);
    CHECK(outcome(settled(0.0, 0.2), exact, kCount).settling_ratio == Approx(2.0));
    CHECK(std::isinf(outcome(Metrics{}, exact, kCount).settling_ratio));  // never settled
    CHECK(std::isinf(outcome(settled(0.0, 0.2), Metrics{}, kCount).settling_ratio));
  }
  SECTION("fraction, worst values, median and worst ratio with unsettled runs as +inf") {
    const std::vector<Outcome> o{{true, 0.5e-6, 1e-6, 1.0},
                                 {true, -0.8e-6, 0.0, 3.0},
                                 {false, 5e-6, 2e-6, kInf},
                                 {false, -7e-6, 0.5e-6, 2.0},
                                 {true, 0.0, 0.0, 1.5}};
    const Totals t = totals(o);
    CHECK(t.cases == 5);
    CHECK(t.passed == 3);
    CHECK(t.pass_fraction() == Approx(0.6));
    CHECK(t.worst_final_error_m == Approx(7e-6));
    CHECK(t.worst_overshoot_m == Approx(2e-6));
    CHECK(t.unsettled == 1);
    CHECK(std::isinf(t.worst_settling_ratio));
    CHECK(t.median_settling_ratio == Approx(2.0));  // sorted: 1, 1.5, 2, 3, inf
    CHECK(median({1.0, 2.0, 3.0, 4.0}) == Approx(2.5));
    CHECK(std::isinf(median({1.0, kInf, kInf, kInf})));
    CHECK(std::isnan(median({})));
    const Totals none = totals({});
    CHECK(none.cases == 0);
    CHECK(std::isnan(none.pass_fraction()));
    CHECK(std::isnan(none.median_settling_ratio));
  }
  SECTION("violating cases are totalled apart") {
    std::vector<SweepCase> cases(4);
    for (auto& c : cases) c.compensator = "proposed";
    cases[3].compensator = "kubo";
    cases[1].eq5_eq6_hold = false;
    const std::vector<Outcome> o{{true, 0, 0, 1}, {false, 0, 0, kInf}, {true, 0, 0, 2}, {false, 0, 0, 1}};
    const auto s = summarize({"proposed", "kubo"}, cases, o);
    REQUIRE(s.size() == 2);
    CHECK(s[0].name == "proposed");
    CHECK(s[0].holding.cases == 2);
    CHECK(s[0].holding.pass_fraction() == 1.0);
    CHECK(s[0].violating.cases == 1);
    CHECK(s[0].violating.pass_fraction() == 0.0);
    CHECK(s[0].all.cases == 3);
    CHECK(s[1].holding.cases == 1);
    CHECK(s[1].violating.cases == 0);
  }
}

TEST_CASE("sweep results do not depend on the thread count", "[sweep]") {
  const SimConfig base;
  std::vector<SweepCase> cases;
  for (const char* comp : {"exact", "proposed", "proposed-sampled"}) {
    for (double step : {1e-4, -1e-3}) {
      for (const FrictionSet& f : {FrictionSet{13, 13, 10, 10}, FrictionSet{14.3, 12.87, 9, 8.1}}) {
        cases.push_back({comp, step, f, 1e-3, eq5_eq6_hold(base, f)});
      }
    }
  }
  const SweepRun one = run_sweep(base, cases, 1, false);
  const SweepRun two = run_sweep(base, cases, 2, false);
  CHECK(one.simulations == 2 + 4 + 4);  // exact once per step
  CHECK(two.simulations == one.simulations);
  REQUIRE(one.metrics.size() == cases.size());
  REQUIRE(two.metrics.size() == cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Metrics& a = one.metrics[i];
    const Metrics& b = two.metrics[i];
    CHECK(a.final_error_m == b.final_error_m);
    CHECK(a.overshoot_m == b.overshoot_m);
    CHECK(a.peak_to_peak_m == b.peak_to_peak_m);
    CHECK(a.velocity_reversals == b.velocity_reversals);
    CHECK(a.limit_cycle == b.limit_cycle);
    CHECK(a.settling_time_1count_s == b.settling_time_1count_s);
    CHECK(one.exact[i].settling_time_1count_s == two.exact[i].settling_time_1count_s);
  }
}

TEST_CASE("a small real sweep: exact passes everything, plain Eq. (4) hops on small steps", "[sweep]") {
  GridSpec g;
  g.compensators = {"exact", "proposed"};
  g.steps_m = {1e-4, -1e-4, 3e-4, -3e-4};
  g.friction_spread = 0.1;
  g.stribeck_mps = {1e-3};
  const SimConfig base;
  const auto cases = build_cases(g, base);
  const SweepRun run = run_sweep(base, cases, 2, false);
  std::vector<Outcome> o;
  for (std::size_t i = 0; i < cases.size(); ++i) o.push_back(outcome(run.metrics[i], run.exact[i], kCount));
  const auto s = summarize(g.compensators, cases, o);
  CHECK(s[0].all.pass_fraction() == 1.0);
  CHECK(s[0].all.unsettled == 0);
  CHECK(s[0].all.median_settling_ratio == 1.0);
  CHECK(s[1].all.pass_fraction() < 1.0);  // docs/paper-reproduction.md: 1 kHz, 0.1 and 0.3 mm steps hop
  CHECK(s[1].all.unsettled > 0);
}

TEST_CASE("axis-sim sweep refuses bad usage with status 2", "[sweep]") {
  CHECK(sweep({"--steps", "1e-3,abc"}) == 2);
  CHECK(sweep({"--steps=0"}) == 2);
  CHECK(sweep({"--step", "1e-3"}) == 2);  // the grid sets the step
  CHECK(sweep({"--threads", "0"}) == 2);
  CHECK(sweep({"--friction-spread", "1"}) == 2);
  CHECK(sweep({"--compensators", "proposed,bogus"}) == 2);
  CHECK(sweep({"--no-such-flag", "1"}) == 2);
}

TEST_CASE("sweep: --fc-min widens f_c's factors below the spread for large Stribeck drops (8/10)", "[sweep]") {
  CHECK(fc_levels(0.2, 0.0) == friction_levels(0.2));
  const std::vector<double> l = fc_levels(0.2, 0.6);
  REQUIRE(l.size() == 7);
  CHECK(l.front() == Approx(0.6));
  CHECK(l[1] == Approx(0.7));
  CHECK(l.back() == Approx(1.2));
  GridSpec g;
  g.fc_min_factor = 0.6;
  double ratio_min = 1e9, ratio_max = 0.0;
  for (const FrictionSet& f : friction_sets(g)) {
    CHECK(f.fs_pos_N > f.fc_pos_N);
    CHECK(f.fs_neg_N > f.fc_neg_N);
    CHECK(f.fc_neg_N >= 0.6 * g.fc_nominal_N - 1e-9);
    ratio_min = std::min(ratio_min, f.fs_pos_N / f.fc_pos_N);
    ratio_max = std::max(ratio_max, f.fs_pos_N / f.fc_pos_N);
  }
  CHECK(ratio_min < 1.1);   // from just above 1
  CHECK(ratio_max >= 2.3);  // to at least 2.3 (the widened grid): 15.6 / 6 = 2.6
  CHECK(friction_sets(g).size() > friction_sets(GridSpec{}).size());
}

TEST_CASE("axis-sim sweep: the plant and disturbance dimensions (8/10)", "[sweep][plant]") {
  CHECK(sweep({"--plants", "two-mass:60"}) == 2);
  CHECK(sweep({"--plants", "two-mass:60:middle"}) == 2);
  CHECK(sweep({"--plants", "three-mass"}) == 2);
  CHECK(sweep({"--disturbances", "wind"}) == 2);
  CHECK(sweep({"--plants", "rigid,two-mass:1000:motor", "--csv", "/tmp/axis_sweep_two.csv"}) == 2);
  // A small grid over both dimensions runs (each pair against its own exact references).
  CHECK(sweep({"--plants", "rigid,two-mass:1000:load", "--disturbances", "none,noise", "--compensators",
               "exact,proposed-sampled", "--steps", "1e-3", "--stribeck", "1e-3", "--friction-spread", "0",
               "--shipped-delay-ticks", "none", "--json"}) == 0);
}

TEST_CASE("sweep: the friction drift and position ripple dimensions (9/10)", "[sweep][drift]") {
  // The drift scales each direction's f_s and f_c after the levels and asymmetries; the design values stay.
  GridSpec g;
  const std::vector<FrictionSet> base = friction_sets(g);
  g.drift_pos = 0.3;
  g.drift_neg = -0.2;
  const std::vector<FrictionSet> drifted = friction_sets(g);
  REQUIRE(drifted.size() == base.size());
  for (std::size_t i = 0; i < base.size(); ++i) {
    CHECK(drifted[i].fs_pos_N == Approx(1.3 * base[i].fs_pos_N));
    CHECK(drifted[i].fc_pos_N == Approx(1.3 * base[i].fc_pos_N));
    CHECK(drifted[i].fs_neg_N == Approx(0.8 * base[i].fs_neg_N));
    CHECK(drifted[i].fc_neg_N == Approx(0.8 * base[i].fc_neg_N));
  }
  // Eqs. (5)/(6) are judged at the drifted friction, and with a ripple at its peak and trough.
  SimConfig d;
  d.fo_pos = d.fo_neg = 19.5;
  d.fu_pos = d.fu_neg = 5.0;
  const FrictionSet f{15.0, 15.0, 6.0, 6.0};
  CHECK(eq5_eq6_hold(d, f));
  d.plant.friction.position_ripple = 0.2;  // f_c 6 N reaches 4.8 N < f_u
  CHECK_FALSE(eq5_eq6_hold(d, f));
  d.plant.friction.position_ripple = 0.1;  // 5.4 N and 16.5 N: inside
  CHECK(eq5_eq6_hold(d, f));
  d.plant.friction.position_ripple = 0.0;
  CHECK(eq5_eq6_hold(d, FrictionSet{19.5, 15.0, 6.0, 6.0}));        // f_s = f_o: Eq. (5) holds with equality
  CHECK_FALSE(eq5_eq6_hold(d, FrictionSet{19.6, 15.0, 6.0, 6.0}));  // drifted past f_o in +x only
  CHECK_FALSE(eq5_eq6_hold(d, FrictionSet{15.0, 15.0, 6.0, 4.9}));  // drifted below f_u in -x only
  // The command line: bad levels are refused; a small grid over both dimensions runs.
  CHECK(sweep({"--drift", "1"}) == 2);
  CHECK(sweep({"--drift", "0.3/x"}) == 2);
  CHECK(sweep({"--drift", ""}) == 2);
  CHECK(sweep({"--ripple", "-0.1"}) == 2);
  CHECK(sweep({"--ripple", "0.95"}) == 2);
  CHECK(sweep({"--drift", "0.1,0.3", "--csv", "/tmp/axis_sweep_drift.csv"}) == 2);  // one variant at a time
  CHECK(sweep({"--drift", "0,0.3/-0.3", "--ripple", "0,0.2", "--compensators", "proposed-sampled", "--steps", "1e-3",
               "--stribeck", "1e-3", "--friction-spread", "0", "--shipped-delay-ticks", "none", "--json"}) == 0);
}
