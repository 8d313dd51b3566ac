// proposed-sampled's hold-off over the transport delay in closed loop on the simulated stick-slip plant: at d = 1 the
// cases that overshot 23 and 12 counts without it stay within 5 (the law's command sequences are tested in
// tests/firmware/test_delay_holdoff.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "scenario.hpp"

TEST_CASE("hold-off in closed loop at d = 1: the cases that overshot 23 and 12 counts stay within 5",
          "[compensator][sampled][holdoff][closed-loop]") {
  struct Case {
    double step_m, fs_pos, fs_neg, fc_pos, fc_neg, before_counts;
  };
  // docs/compensation.md "Over CAN: one tick of delay": the shipped law without the hold-off at d = 1.
  const Case cases[] = {{-0.003, 11.7, 10.53, 9.0, 8.1, 23.45}, {0.0001, 11.7, 11.7, 8.0, 8.0, 12.22}};
  for (const Case& k : cases) {
    for (const char* numeric : {"float", "fixed"}) {
      axis_sim::SimConfig c;
      c.compensator = "proposed-sampled";
      c.numeric = numeric;
      c.step_m = k.step_m;
      c.plant.friction.fs_pos_N = k.fs_pos;
      c.plant.friction.fs_neg_N = k.fs_neg;
      c.plant.friction.fc_pos_N = k.fc_pos;
      c.plant.friction.fc_neg_N = k.fc_neg;
      c.plant.friction.stribeck_velocity_mps = 1e-3;
      c.drive_delay_ticks = 1;  // the axis configures the compensator with d = 1 (Axis::configure)
      const axis_sim::Metrics m = axis_sim::run_case(c);
      INFO(numeric << ", step " << k.step_m << ": overshoot " << m.overshoot_m * 1e6 << " counts (before "
                   << k.before_counts << "), final error " << m.final_error_m * 1e6);
      CHECK(m.overshoot_m <= 5e-6);
      CHECK(std::fabs(m.final_error_m) <= 1e-6);
      CHECK_FALSE(m.limit_cycle);
      // At d = 0 the case is as before: the delayed ramp and the hold-off are not used.
      c.drive_delay_ticks = 0;
      const axis_sim::Metrics m0 = axis_sim::run_case(c);
      c.breakaway_ramp_delayed_Nps = 777.0;
      const axis_sim::Metrics m0b = axis_sim::run_case(c);
      CHECK(m0.overshoot_m == m0b.overshoot_m);
      CHECK(m0.final_error_m == m0b.final_error_m);
      CHECK(m0.settling_time_1count_s == m0b.settling_time_1count_s);
      if (k.step_m < 0.0 && std::string(numeric) == "float") CHECK(m0.overshoot_m * 1e6 == Approx(1.66).margin(0.01));
    }
  }
}
