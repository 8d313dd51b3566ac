// The velocity observer (VelocitySource::observer) in the closed loop with the simulated plant: the shipped
// compensator settles steps from rest with it, in float and in fixed point, and the two number types agree. Its
// effect over the whole grid: docs/compensation.md "Velocity observer" (axis-sim sweep --velocity-source observer).
#include <catch2/catch.hpp>
#include <cmath>

#include "scenario.hpp"

using namespace axis_sim;

TEST_CASE("observer closed loop: proposed-sampled settles steps to one count in float and fixed",
          "[observer][closed-loop]") {
  for (double step : {1e-4, 1e-3, -3e-3, 2e-2}) {
    Metrics m[2];
    int i = 0;
    for (const char* numeric : {"float", "fixed"}) {
      SimConfig c;
      c.velocity_source = "observer";
      c.compensator = "proposed-sampled";
      c.numeric = numeric;
      c.step_m = step;
      REQUIRE(check(c).empty());
      m[i] = run_case(c, nullptr);
      INFO(numeric << ", step " << step * 1e3 << " mm: final error " << m[i].final_error_m * 1e6 << " um, overshoot "
                   << m[i].overshoot_m * 1e6 << " um, fault " << m[i].fault);
      CHECK(m[i].fault == 0);
      CHECK(std::fabs(m[i].final_error_m) <= 1e-6);
      CHECK_FALSE(m[i].limit_cycle);
      CHECK(m[i].settling_time_1count_s.has_value());
      CHECK(m[i].overshoot_m <= 5e-6);
      ++i;
    }
    // Fixed point runs the same law to its resolution: the same outcome, within a count.
    CHECK(std::fabs(m[0].final_error_m - m[1].final_error_m) <= 1e-6);
  }
}
