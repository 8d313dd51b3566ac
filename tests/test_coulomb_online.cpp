// The on-line Coulomb bound in closed loop (9/10, docs/compensation.md "On-line Coulomb bound"): on the widened grid
// with the friction drifted down by 30 % (f_c down to 4.2 N, below the shipped f_u = 5 N, so that Eq. (6) fails for
// the configured value), proposed-sampled with the bound passes where the fixed f_u leaves limit cycles, in process
// and over CAN (one tick of delay); and with no drift the bound changes no case.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "scenario.hpp"
#include "sim_config.hpp"
#include "sweep_grid.hpp"
#include "sweep_stats.hpp"

using namespace axis_sim;

namespace {

struct Count {
  int cases = 0, passed = 0;
  double pass_fraction() const { return static_cast<double>(passed) / cases; }
};

Count run_grid(double drift, int delay, bool online, std::vector<double>* finals = nullptr) {
  GridSpec g;
  g.compensators = {"proposed-sampled"};
  g.fc_min_factor = 0.6;  // the widened grid (f_c down to 6 N before the drift)
  g.drift_pos = g.drift_neg = drift;
  g.drive_delays = {delay};
  SimConfig base;
  base.coulomb_online = online ? 1 : 0;
  Count n;
  for (const SweepCase& sc : build_cases(g, base)) {
    SimConfig c = case_config(base, sc);
    const Metrics m = run_case(c);
    const Metrics exact{};  // only the pass verdict is used here
    n.cases++;
    n.passed += outcome(m, exact, c.encoder_resolution_m).pass;
    if (finals) finals->push_back(m.final_error_m);
  }
  return n;
}

}  // namespace

TEST_CASE("on-line Coulomb bound: the widened grid at -30 % friction drift passes where the fixed f_u fails",
          "[coulomb][sweep]") {
  for (int delay : {0, 1}) {
    const Count fixed = run_grid(-0.3, delay, false);
    const Count online = run_grid(-0.3, delay, true);
    std::printf("-30 %% drift, delay %d: fixed f_u %d/%d pass, on-line bound %d/%d\n", delay, fixed.passed, fixed.cases,
                online.passed, online.cases);
    INFO("delay " << delay);
    CHECK(fixed.pass_fraction() < 0.99);     // the edge the bound is for (measured 98.8 % and 96.1 %)
    CHECK(online.pass_fraction() >= 0.995);  // measured 99.96 % and 100 %
  }
}

TEST_CASE("on-line Coulomb bound: with no drift it changes no case of the widened grid", "[coulomb][sweep]") {
  std::vector<double> with, without;
  run_grid(0.0, 0, true, &with);
  run_grid(0.0, 0, false, &without);
  REQUIRE(with.size() == without.size());
  int differ = 0;
  for (std::size_t i = 0; i < with.size(); ++i) differ += with[i] != without[i];
  CHECK(differ == 0);
}
