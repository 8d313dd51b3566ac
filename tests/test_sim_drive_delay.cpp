// The simulated drive's transport delay (SimDriveParams::delay_ticks, axis-sim --drive-delay-ticks): the delay line,
// d = 0 unchanged, the option and the certificate at the drive's delay, the sweep's delay dimension, and a closed-loop
// step over one tick of delay (the CAN path's, docs/compensation.md "Over CAN: one tick of delay").
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "firmware/stability/stability.hpp"
#include "options.hpp"
#include "scenario.hpp"
#include "sim_hal/sim_drive.hpp"
#include "sweep.hpp"
#include "sweep_grid.hpp"
#include "sweep_report.hpp"
#include "sweep_run.hpp"
#include "sweep_stats.hpp"

using namespace axis_sim;

namespace {

sim_hal::PlantParams frictionless() {
  sim_hal::PlantParams p;
  p.friction_enabled = false;
  return p;
}

// A command sequence with steps, sign changes, values beyond the clamp and a non-finite one.
std::vector<float> commands() {
  std::vector<float> c;
  for (int k = 0; k < 40; ++k) c.push_back(static_cast<float>(std::sin(0.37 * k) * 30.0 + (k % 7 == 0 ? 15.0 : 0.0)));
  c[5] = 250.0F;  // clamped to the torque limit
  c[11] = -1e9F;  // clamped
  c[17] = NAN;    // treated as 0
  c[23] = 0.0F;
  return c;
}

int sweep(std::vector<std::string> args) {
  std::vector<char*> argv{const_cast<char*>("axis-sim"), const_cast<char*>("sweep")};
  for (auto& a : args) argv.push_back(a.data());
  return sweep_main(static_cast<int>(argv.size()), argv.data());
}

}  // namespace

TEST_CASE("sim drive delay: a step in command acts exactly d ticks later, zero before", "[sim_drive][delay]") {
  for (int d : {0, 1, 2, 3, 8}) {
    CAPTURE(d);
    sim_hal::Plant plant(frictionless());
    sim_hal::SimDriveParams dp;
    dp.delay_ticks = d;
    sim_hal::SimDrive drive(plant, dp);
    CHECK(drive.transport_delay_ticks() == d);
    const hal::Drive& as_hal = drive;
    CHECK(as_hal.transport_delay_ticks() == d);
    constexpr int kStepAt = 4;
    for (int k = 0; k < kStepAt + d + 5; ++k) {
      drive.command_torque(k >= kStepAt ? 5.0F : 0.0F);
      CHECK(drive.command() == (k >= kStepAt ? 5.0 : 0.0));  // the latest command, at once
      const double v_before = plant.state().v_mps;
      drive.advance(1e-3);
      // The command of tick k acts over [t_{k+d}, t_{k+d+1}): the first nonzero force over the period of tick 4 + d.
      CHECK(drive.applied_command() == (k >= kStepAt + d ? 5.0 : 0.0));
      if (k < kStepAt + d) {
        CHECK(plant.state().v_mps == 0.0);
      } else {
        CHECK(plant.state().v_mps > v_before);
      }
    }
  }
}

TEST_CASE("sim drive delay: d = 0 is the held command, d ticks is the same sequence shifted by d",
          "[sim_drive][delay]") {
  const auto c = commands();
  const double dt = 1e-3;
  sim_hal::PlantParams pp;  // with friction: stick-slip makes any difference in the force history visible
  // d = 0 against the plant driven directly with the clamped command (what SimDrive did before the delay line).
  {
    sim_hal::Plant a(pp), b(pp);
    sim_hal::SimDrive drive(a, {});
    CHECK(drive.transport_delay_ticks() == 0);
    for (float x : c) {
      drive.command_torque(x);
      drive.advance(dt);
      const double held = std::isfinite(x) ? std::fmax(-100.0, std::fmin(100.0, static_cast<double>(x))) : 0.0;
      b.advance(held, dt);
      REQUIRE(a.state().x_m == b.state().x_m);  // bit for bit
      REQUIRE(a.state().v_mps == b.state().v_mps);
      CHECK(drive.applied_command() == drive.command());
    }
  }
  // d ticks against d = 0 fed d zeros first.
  for (int d : {1, 2, 5, 8}) {
    CAPTURE(d);
    sim_hal::Plant a(pp), b(pp);
    sim_hal::SimDriveParams dp;
    dp.delay_ticks = d;
    sim_hal::SimDrive delayed(a, dp);
    sim_hal::SimDrive direct(b, {});
    std::vector<float> shifted(static_cast<std::size_t>(d), 0.0F);
    shifted.insert(shifted.end(), c.begin(), c.end());
    for (std::size_t k = 0; k < c.size(); ++k) {
      delayed.command_torque(c[k]);
      direct.command_torque(shifted[k]);
      delayed.advance(dt);
      direct.advance(dt);
      REQUIRE(a.state().x_m == b.state().x_m);
      REQUIRE(a.state().v_mps == b.state().v_mps);
    }
  }
  // Out of range: clamped to [0, kMaxDelayTicks].
  sim_hal::Plant p(pp);
  sim_hal::SimDriveParams dp;
  dp.delay_ticks = 9;
  CHECK(sim_hal::SimDrive(p, dp).transport_delay_ticks() == sim_hal::SimDriveParams::kMaxDelayTicks);
  dp.delay_ticks = -1;
  CHECK(sim_hal::SimDrive(p, dp).transport_delay_ticks() == 0);
}

TEST_CASE("axis-sim --drive-delay-ticks: parsed, checked, in --help, and the certificate's delay", "[options][delay]") {
  auto parse = [](std::vector<std::string> args, Options& o) {
    std::vector<char*> argv{const_cast<char*>("axis-sim"), const_cast<char*>("run")};
    for (auto& a : args) argv.push_back(a.data());
    return parse_options(static_cast<int>(argv.size()), argv.data(), 2, o);
  };
  Options o;
  CHECK(o.cfg.drive_delay_ticks == 0);
  REQUIRE(parse({"--drive-delay-ticks", "1"}, o).empty());
  CHECK(o.cfg.drive_delay_ticks == 1);
  CHECK(check(o.cfg).empty());
  CHECK(dump_parameters(o.cfg).find("drive-delay-ticks = 1\n") != std::string::npos);
  Options o2;
  REQUIRE(parse({"--drive-delay-ticks=2"}, o2).empty());
  CHECK(o2.cfg.drive_delay_ticks == 2);
  Options bad;
  CHECK(parse({"--drive-delay-ticks", "1.5"}, bad).find("not an integer") != std::string::npos);
  CHECK(parse({"--drive-delay-ticks"}, bad).find("needs a value") != std::string::npos);
  const std::string help = parameter_help();
  const auto at = help.find("--drive-delay-ticks ticks");
  REQUIRE(at != std::string::npos);
  CHECK(help.find("[default 0]", at) < help.find('\n', at));

  SimConfig c;
  for (int d : {-1, 9}) {
    c.drive_delay_ticks = d;
    CHECK(check(c).find("drive-delay-ticks must be in [0, 8]") != std::string::npos);
  }
  // The certificate assumes max(delay-ticks, drive-delay-ticks).
  c = SimConfig{};
  c.drive_delay_ticks = 1;
  CHECK(to_axis_params(c).stability.delay_ticks == 1);
  c.delay_ticks = 3;
  CHECK(to_axis_params(c).stability.delay_ticks == 3);
  c = SimConfig{};
  c.delay_ticks = 1;
  CHECK(to_axis_params(c).stability.delay_ticks == 1);
  // At delay 1 the paper's gains are certified for [1, 2.74] (docs/stability.md); at 2 for [1, 1.83], below the
  // default min-k2 of 2: axis-sim refuses a 2-tick drive as the firmware's certificate does.
  c = SimConfig{};
  c.drive_delay_ticks = 1;
  const auto r1 = firmware::stability::analyse(to_axis_params(c));
  CHECK(r1.k2 == Approx(2.74).margin(0.01));
  CHECK(r1.k_limit == Approx(3.21).margin(0.01));
  c.drive_delay_ticks = 2;
  CHECK(check(c).find("stability certificate refuses") != std::string::npos);
  c.min_k2 = 1.5;
  CHECK(check(c).empty());
  Options o3;
  REQUIRE(parse({"--drive-delay-ticks", "2", "--delay-ticks", "0"}, o3).empty());
  CHECK_FALSE(check(o3.cfg).empty());  // the drive's delay wins over a smaller hand-set one
}

TEST_CASE("sweep: the shipped compensator also at the extra delays, exact references per delay", "[sweep][delay]") {
  GridSpec g;
  g.compensators = {"exact", "proposed", kShippedCompensator};
  g.steps_m = {1e-3};
  g.friction_spread = 0.0;
  g.stribeck_mps = {1e-3};
  CHECK(compensator_delays(g, "proposed") == std::vector<int>{0});
  CHECK(all_delays(g) == std::vector<int>{0});
  g.shipped_delays = {1, 0};  // 0 is already in drive_delays
  CHECK(compensator_delays(g, "proposed") == std::vector<int>{0});
  CHECK(compensator_delays(g, kShippedCompensator) == std::vector<int>{0, 1});
  CHECK(all_delays(g) == std::vector<int>{0, 1});
  const SimConfig base;
  const auto cases = build_cases(g, base);
  REQUIRE(cases.size() == 4);  // one friction set, one step: exact, proposed, shipped at 0 and at 1
  CHECK(cases[3].compensator == kShippedCompensator);
  CHECK(cases[3].drive_delay_ticks == 1);
  CHECK(case_config(base, cases[3]).drive_delay_ticks == 1);

  const SweepRun run = run_sweep(base, cases, 2, false);
  CHECK(run.simulations == 2 + 1 + 2);  // exact at each delay, then proposed and the shipped compensator twice
  // The exact reference of the delay-1 case is exact compensation at delay 1, a different trajectory from delay 0.
  CHECK(run.exact[3].overshoot_m != run.exact[2].overshoot_m);
  CHECK(run.metrics[3].overshoot_m != run.metrics[2].overshoot_m);
  std::vector<Outcome> o;
  for (std::size_t i = 0; i < cases.size(); ++i) o.push_back(outcome(run.metrics[i], run.exact[i], 1e-6));
  const auto s = summarize(g.compensators, cases, o);
  REQUIRE(s.size() == 4);
  CHECK(s[2].name == kShippedCompensator);
  CHECK(s[2].drive_delay_ticks == 0);
  CHECK(s[3].name == kShippedCompensator);
  CHECK(s[3].drive_delay_ticks == 1);
  CHECK(s[3].all.cases == 1);

  CHECK(sweep({"--drive-delay-ticks", "9"}) == 2);
  CHECK(sweep({"--drive-delay-ticks", "0,0"}) == 2);
  CHECK(sweep({"--drive-delay-ticks", "none"}) == 2);
  CHECK(sweep({"--shipped-delay-ticks", "x"}) == 2);
  CHECK(sweep({"--drive-delay-ticks", "2"}) == 2);  // the certificate refuses the default gains at 2 ticks
}

TEST_CASE("closed loop over one tick of delay: proposed-sampled settles a 1 mm step", "[closed_loop][delay]") {
  SimConfig c;
  c.compensator = "proposed-sampled";
  c.step_m = 1e-3;
  Series s0, s1;
  const Metrics m0 = run_case(c, &s0);
  c.drive_delay_ticks = 1;
  const Metrics m1 = run_case(c, &s1);
  CHECK(std::fabs(m1.final_error_m) <= 1e-6);
  CHECK_FALSE(m1.limit_cycle);
  REQUIRE(m1.settling_time_1count_s.has_value());
  CHECK(*m1.settling_time_1count_s < 0.3);
  CHECK(m1.overshoot_m <= 5e-6);
  // The delay is really there: the first tick's command moves the mass one tick later than in process.
  REQUIRE(s0.y.size() > 3);
  CHECK(s0.y[1] != 0.0);
  CHECK(s1.y[1] == 0.0);
  CHECK(s1.y[2] != 0.0);
  CHECK(m0.settling_time_1count_s != m1.settling_time_1count_s);
  // The same over a -1 mm step and a 0.1 mm step.
  for (double step : {-1e-3, 1e-4}) {
    CAPTURE(step);
    c.step_m = step;
    const Metrics m = run_case(c);
    CHECK(std::fabs(m.final_error_m) <= 1e-6);
    CHECK_FALSE(m.limit_cycle);
    CHECK(m.settling_time_1count_s.has_value());
  }
}

TEST_CASE("sweep output: existing JSON fields kept, per-delay entries and certificates added, CSV delay column",
          "[sweep][delay]") {
  SweepResult r;
  r.grid.compensators = {"exact", kShippedCompensator};
  r.grid.steps_m = {3e-4};
  r.grid.friction_spread = 0.0;
  r.grid.stribeck_mps = {1e-3};
  r.grid.shipped_delays = {1};
  r.friction_sets = friction_sets(r.grid);
  r.cases = build_cases(r.grid, r.base);
  REQUIRE(r.cases.size() == 3);
  r.run = run_sweep(r.base, r.cases, 1, false);
  for (std::size_t i = 0; i < r.cases.size(); ++i)
    r.outcomes.push_back(outcome(r.run.metrics[i], r.run.exact[i], 1e-6));
  r.summary = summarize(r.grid.compensators, r.cases, r.outcomes);
  const std::string text = sweep_json(r);
  const auto j = nlohmann::json::parse(text);  // valid JSON, one object
  // "compensators" holds the first delay only, under the names it always had.
  const auto& comps = j.at("compensators");
  REQUIRE(comps.size() == 2);
  CHECK(comps[1].at("name") == "proposed-sampled");
  CHECK(comps[1].at("drive_delay_ticks") == 0);
  CHECK(comps[1].at("cases") == 1);
  for (const auto& c : comps) {
    CHECK(c.at("drive_delay_ticks") == 0);
    for (const char* f : {"pass_fraction", "worst_final_error_m", "worst_overshoot_m", "median_settling_ratio",
                          "worst_settling_ratio", "unsettled", "violating_eq5_eq6", "all"}) {
      CHECK(c.contains(f));
    }
  }
  const auto& by_delay = j.at("by_delay");
  REQUIRE(by_delay.size() == 3);
  CHECK(by_delay[2].at("name") == "proposed-sampled");
  CHECK(by_delay[2].at("drive_delay_ticks") == 1);
  const auto& certs = j.at("certificates");
  REQUIRE(certs.size() == 2);
  CHECK(certs[1].at("delay_ticks") == 1);
  CHECK(certs[1].at("verdict") == "ok");
  CHECK(j.at("grid").at("shipped_delays_ticks").get<std::vector<int>>() == std::vector<int>{0, 1});
  // The fields keep the order they always had (the first ones, and the summaries' name before its figures).
  CHECK(text.find("\"runs\"") < text.find("\"cases\""));
  CHECK(text.find("\"compensators\"") < text.find("\"by_delay\""));
  CHECK(text.find("\"by_delay\"") < text.find("\"certificates\""));
  const auto c = certificates(r);
  REQUIRE(c.size() == 2);
  CHECK(c[0].k2 == Approx(5.53).margin(0.01));
  CHECK(c[1].k2 == Approx(2.74).margin(0.01));
  CHECK(sweep_table(r).find("certificate at delay 1: sector [1, 2.74]") != std::string::npos);

  const std::string path = "/tmp/axis_sim_test_sweep_delay.csv";
  for (bool labelled : {false, true}) {
    REQUIRE(write_sweep_csv(path, r, labelled).empty());
    std::ifstream f(path);
    std::string header, row;
    std::getline(f, header);
    CHECK(header.size() > 18);
    CHECK(header.substr(header.size() - 18) == ",drive_delay_ticks");
    std::vector<std::string> rows;
    while (std::getline(f, row)) rows.push_back(row);
    REQUIRE(rows.size() == 3);
    CHECK(rows[2].back() == '1');
    CHECK(rows[2].rfind(labelled ? "proposed-sampled d=1," : "proposed-sampled,", 0) == 0);
    CHECK(rows[1].rfind("proposed-sampled,", 0) == 0);
  }
  std::remove(path.c_str());
}
