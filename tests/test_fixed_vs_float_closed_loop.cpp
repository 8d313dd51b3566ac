// The fixed-point control path against the float one in closed loop on the simulated plant: every paper case ends
// within a count of the float run (the per-tick bound and saturation are tests/firmware/test_fixed_vs_float.cpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "paper_cases.hpp"
#include "scenario.hpp"

TEST_CASE("fixed vs float, closed loop: every paper case ends within a count and agrees on its verdict",
          "[fixed][agreement][paper]") {
  for (const char* sensor : {"encoder", "ideal"}) {
    axis_sim::SimConfig base;
    base.sensor = sensor;
    base.control_rate_hz = std::string(sensor) == "ideal" ? 100000.0 : 1000.0;
    for (auto& pc : axis_sim::paper_cases(base)) {
      axis_sim::SimConfig f = pc.cfg, x = pc.cfg;
      f.numeric = "float";
      x.numeric = "fixed";
      const auto mf = axis_sim::run_case(f);
      const auto mx = axis_sim::run_case(x);
      INFO(pc.name << " " << sensor << ": float ends " << mf.final_error_m << ", fixed " << mx.final_error_m);
      CHECK(mf.limit_cycle == mx.limit_cycle);
      if (mf.limit_cycle) {
        // A limit cycle has no end point: where the run stops on it depends on every rounding (docs/fixed-point.md).
        // Its size must agree.
        CHECK(mx.peak_to_peak_m == Approx(mf.peak_to_peak_m).epsilon(0.05));
      } else {
        CHECK(std::fabs(mx.final_error_m - mf.final_error_m) <= 1e-6);
      }
    }
  }
}
