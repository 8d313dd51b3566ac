// The shipped fault limits (AxisParams::faults) on the simulated stick-slip plant: none of them trips over the
// paper's cases (Table 2, both settings, the sweep's steps of 0.1 to 20 mm either way) nor along the trapezoidal
// profile at the shipped and at much faster limits; and each one's margin is measured, so that a tuning change that
// eats it shows here first. The faults' own behaviour on scripted drives: tests/firmware/test_axis_faults.cpp.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "firmware/axis/axis.hpp"
#include "firmware/control/trajectory.hpp"
#include "paper_cases.hpp"
#include "scenario.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_drive.hpp"
#include "sweep_grid.hpp"

using namespace axis_sim;
using firmware::axis::Fault;

namespace {

// The worst of what the fault checks look at, over one run, in the firmware's counts and ticks.
struct Margins {
  int over_limit_ticks = 0;    // longest run of |e| > following_error_limit_counts
  int stalled_ticks = 0;       // longest run of a saturated command at rest
  double max_jump_counts = 0;  // largest position change in one tick
  double max_error_counts = 0;

  void add(const Margins& m) {
    over_limit_ticks = std::max(over_limit_ticks, m.over_limit_ticks);
    stalled_ticks = std::max(stalled_ticks, m.stalled_ticks);
    max_jump_counts = std::max(max_jump_counts, m.max_jump_counts);
    max_error_counts = std::max(max_error_counts, m.max_error_counts);
  }
};

Margins margins(const Series& s, double target_m, const firmware::axis::AxisParams& p) {
  Margins m;
  int over = 0, stalled = 0;
  const double mpc = static_cast<double>(p.metres_per_count);
  for (std::size_t k = 0; k < s.y.size(); ++k) {
    const double e = std::fabs(target_m - s.y[k]) / mpc;
    m.max_error_counts = std::max(m.max_error_counts, e);
    over = e > p.faults.following_error_limit_counts ? over + 1 : 0;
    m.over_limit_ticks = std::max(m.over_limit_ticks, over);
    const bool saturated = std::fabs(s.u_c[k]) >= static_cast<double>(p.torque_limit);
    stalled = saturated && s.v[k] == 0.0 ? stalled + 1 : 0;
    m.stalled_ticks = std::max(m.stalled_ticks, stalled);
    if (k > 0) m.max_jump_counts = std::max(m.max_jump_counts, std::fabs(s.y[k] - s.y[k - 1]) / mpc);
  }
  return m;
}

SimConfig paper_setting() {
  SimConfig c;
  c.sensor = "ideal";
  c.control_rate_hz = 100000.0;
  return c;
}

}  // namespace

TEST_CASE("faults: the shipped limits never trip over the paper's cases and the sweep's steps", "[faults][paper]") {
  for (const SimConfig& base : {SimConfig{}, paper_setting()}) {
    Margins worst;
    for (double step : default_steps_m()) {
      SimConfig b = base;
      b.step_m = step;
      std::vector<PaperCase> cases = paper_cases(b);
      if (base.sensor == "encoder") {  // the firmware's setting: the shipped law too, in float and fixed point
        for (const char* numeric : {"float", "fixed"}) {
          PaperCase c{"proposed-sampled", b};
          c.cfg.compensator = "proposed-sampled";
          c.cfg.numeric = numeric;
          cases.push_back(c);
        }
      }
      for (const PaperCase& c : cases) {
        INFO("sensor " << base.sensor << " case " << c.name << " numeric " << c.cfg.numeric << " step " << step);
        Series s;
        const Metrics m = run_case(c.cfg, &s);
        CHECK(m.fault == static_cast<int>(Fault::none));
        const auto p = to_axis_params(c.cfg);
        const Margins g = margins(s, step, p);
        // Margins: at most half the time, half the stall time, half the jump limit (counts at this run's scale).
        CHECK(g.over_limit_ticks * 1000.0 / c.cfg.control_rate_hz <= 0.5 * p.faults.following_error_time_ms);
        CHECK(g.stalled_ticks * 1000.0 / c.cfg.control_rate_hz <= 0.5 * p.faults.stall_time_ms);
        CHECK(g.max_jump_counts <= 0.5 * p.faults.max_counts_per_tick);
        worst.add(g);
      }
    }
    WARN("sensor " << base.sensor << ": worst over the cases: |e| max " << worst.max_error_counts << " counts, "
                   << worst.over_limit_ticks << " ticks over the following-error limit, " << worst.stalled_ticks
                   << " ticks saturated at rest, largest jump " << worst.max_jump_counts << " counts/tick");
  }
}

TEST_CASE("faults: the trapezoidal profile's tracking error against the following-error limit", "[faults][profile]") {
  // The shipped law on the stick-slip plant, following the node's profile (firmware/control/trajectory.hpp) out and
  // back over 200 mm. PD without feedforward lags a ramp by about ((B + Kd)*v + f_c)/Kp: 1.7 mm at the shipped
  // 0.1 m/s, 5 mm (the limit) near 0.28 m/s. So the shipped limit leaves a factor 3 at the shipped profile, holds
  // at 0.25 m/s, and trips, as it must, on a profile the tuning cannot follow within 5 mm (0.5 m/s).
  struct Run {
    float v_mps, a_mps2;
    bool trips;
    double max_fraction;  // of the limit, when it does not trip
  };
  for (const Run r : {Run{0.1F, 2.0F, false, 0.4}, Run{0.25F, 5.0F, false, 1.0}, Run{0.5F, 10.0F, true, 0.0}}) {
    SimConfig sc;
    sc.compensator = "proposed-sampled";
    sim_hal::Plant plant{sc.plant};
    sim_hal::SimDrive drive{plant, {sc.encoder_resolution_m, sc.torque_limit, false}};
    firmware::axis::Axis axis{drive};
    const auto p = to_axis_params(sc);
    REQUIRE(axis.configure(p) == firmware::axis::ParamError::ok);
    firmware::control::TrapezoidalProfile profile;
    profile.configure(p.metres_per_count, p.control_rate_hz);
    profile.reset(0);
    REQUIRE(axis.enable());
    std::int64_t worst = 0;
    for (int leg = 0; leg < 2 && axis.state() == firmware::axis::AxisState::enabled; ++leg) {
      profile.move_to(leg == 0 ? 200000 : 0, r.v_mps, r.a_mps2);
      for (int k = 0; k < 3000 && axis.state() == firmware::axis::AxisState::enabled; ++k) {
        if (profile.active()) axis.set_target_counts(profile.step());
        axis.tick();
        drive.advance(1e-3);
        const auto& t = axis.telemetry();
        worst =
            std::max<std::int64_t>(worst, std::llabs(static_cast<std::int64_t>(t.target_counts) - t.position_counts));
      }
    }
    INFO("profile " << r.v_mps << " m/s, " << r.a_mps2 << " m/s^2: |e| max " << worst << " counts");
    if (r.trips) {
      CHECK(axis.fault() == Fault::following_error);
    } else {
      CHECK(axis.state() == firmware::axis::AxisState::enabled);
      CHECK(static_cast<double>(worst) <= r.max_fraction * p.faults.following_error_limit_counts);
    }
    WARN("profile " << r.v_mps << " m/s, " << r.a_mps2 << " m/s^2: tracking error max " << worst << " counts, "
                    << firmware::axis::to_string(axis.fault()));
  }
}
