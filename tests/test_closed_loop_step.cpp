// Closed loop (firmware + plant): the integration step of the plant does not change the result. The firmware sees
// integer counts, so a difference would show as a count flipping at some tick and the runs parting ways.
#include <catch2/catch.hpp>
#include <cmath>

#include "paper_cases.hpp"
#include "scenario.hpp"

using namespace axis_sim;

TEST_CASE("closed loop: the same scenario at two integration steps agrees to well under one count",
          "[plant][step-independence]") {
  for (const char* sensor : {"encoder", "ideal"}) {
    SimConfig base;
    base.sensor = sensor;
    base.control_rate_hz = std::string(sensor) == "ideal" ? 10000.0 : 1000.0;
    base.duration_s = 1.0;
    for (const auto& pc : paper_cases(base)) {
      SimConfig coarse = pc.cfg, fine = pc.cfg;
      // the default step (2e-5 s) against one twenty times finer
      fine.plant.max_step_s = 1e-6;
      Series a, b;
      const Metrics ma = run_case(coarse, &a);
      const Metrics mb = run_case(fine, &b);
      double worst = 0.0;
      for (std::size_t i = 0; i < a.y.size(); ++i) worst = std::max(worst, std::fabs(a.y[i] - b.y[i]));
      INFO(pc.name << " sensor " << sensor << ": max |dy| = " << worst << " m");
      // A hundredth of a count, but for one case: with the ideal sensor the proposed law chatters along u = 0 (a
      // sampled sliding mode, see docs/paper-reproduction.md), where the sign of u at a sample is decided by
      // differences of 1e-12 m. Its runs part by up to ~0.3 counts during the transient whatever the two steps are
      // (1e-6 against 1e-7 s as well: it is the loop's sensitivity, not the integrator's error), and meet again at
      // rest. The plant alone agrees to 1e-8 counts (test_plant.cpp).
      const bool chattering = std::string(sensor) == "ideal" && pc.name == "proposed";
      // A limit cycle runs on for the whole run, and sooner or later passes within 1e-11 m of an encoder edge,
      // where a 1e-11 m difference flips a count and the runs part (measured: over_kubo at 2e-5 and 1e-5 s parts
      // from 1e-7 s where the position is 0.50002 counts). There the verdict and the cycle's size must agree.
      if (ma.limit_cycle) {
        CHECK(mb.limit_cycle);
        CHECK(ma.peak_to_peak_m == Approx(mb.peak_to_peak_m).epsilon(0.1));
        continue;
      }
      CHECK(worst < (chattering ? 0.5e-6 : 0.01e-6));
      CHECK(std::fabs(a.y.back() - b.y.back()) < 0.01e-6);
      CHECK(ma.limit_cycle == mb.limit_cycle);
      CHECK(ma.velocity_reversals == mb.velocity_reversals);
    }
  }
}
