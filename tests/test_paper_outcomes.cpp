// The paper's qualitative outcomes (Section 4, Table 2), in its own setting (ideal sensor, 100 kHz: close to
// continuous time) and, where they hold, in the firmware's (1 kHz, 1 um encoder). Tolerances are stated per check.
#include <catch2/catch.hpp>
#include <cmath>

#include "paper_cases.hpp"
#include "scenario.hpp"

using namespace axis_sim;

namespace {

SimConfig paper_setting() {
  SimConfig c;
  c.sensor = "ideal";
  c.control_rate_hz = 100000.0;
  return c;
}

SimConfig firmware_setting() { return SimConfig{}; }  // 1 kHz, 1 um encoder

SimConfig case_cfg(const SimConfig& base, const std::string& name) {
  for (auto& c : paper_cases(base)) {
    if (c.name == name) return c.cfg;
  }
  FAIL("no case " << name);
  return {};
}

constexpr double kCount = 1e-6;

}  // namespace

TEST_CASE("exact compensation is linear and settles without overshoot", "[paper][exact]") {
  // The closed loop J*s^2 + (B + Kd)*s + Kp is critically damped with the paper's gains (zeta = 0.999): no overshoot.
  // Tolerance: the ideal sensor quantises position to 1 nm, so the response may cross the target by < 1 nm.
  SimConfig c = case_cfg(paper_setting(), "exact");
  Series s1, s2;
  const Metrics m = run_case(c, &s1);
  CHECK(m.overshoot_m < 1e-9);
  CHECK(std::fabs(m.final_error_m) < 1e-9);
  CHECK_FALSE(m.limit_cycle);
  REQUIRE(m.settling_time_2pct_s.has_value());
  // Linearity (superposition): a step three times as large gives three times the response, to the 1 nm quantum.
  c.step_m = 3e-3;
  run_case(c, &s2);
  double worst = 0.0;
  for (std::size_t i = 0; i < s1.y.size(); ++i) worst = std::max(worst, std::fabs(s2.y[i] - 3.0 * s1.y[i]));
  CHECK(worst < 3e-9);
}

TEST_CASE("undercompensation sticks short of the target within Eq. (2)'s bound", "[paper][under][eq2]") {
  // Eq. (2): |e_ss| <= (f_s - f_comp) / Kp. With the encoder, the firmware sees the error only to one count, and the
  // true position may sit up to half a count from the counted one: the bound gets one count of slack there.
  for (const auto& setting : {paper_setting(), firmware_setting()}) {
    for (const char* name : {"under", "under_kubo"}) {
      for (double step : {1e-3, -1e-3, 4e-3}) {
        for (double f : {9.0, 6.0}) {  // f <= fc: undercompensation in sliding and at rest
          SimConfig c = case_cfg(setting, name);
          c.step_m = step;
          c.f_hat_pos = c.f_hat_neg = f;
          const Metrics m = run_case(c);
          const double bound = (c.plant.friction.fs_pos_N - f) / c.kp + (c.sensor == "encoder" ? kCount : 0.0);
          INFO(name << " sensor " << c.sensor << " step " << step << " f " << f << " e_ss " << m.final_error_m);
          CHECK(std::fabs(m.final_error_m) <= bound);
          CHECK(std::fabs(m.final_error_m) > 2 * kCount);  // it does stick short: a real steady-state error
          CHECK(m.final_error_m * step < 0.0);             // short of the target, not past it
          CHECK(m.overshoot_m == 0.0);
          CHECK_FALSE(m.limit_cycle);
        }
      }
    }
  }
}

TEST_CASE("the proposed law has neither overshoot nor steady-state error in the paper's setting", "[paper][proposed]") {
  // Tolerance: 2 nm, twice the ideal sensor's quantum. The law kicks at any non-zero error (Eq. 4 row 1 / 5), so
  // the only rest point is the target count itself.
  for (double step : {1e-3, -1e-3, 0.2e-3, 5e-3}) {
    SimConfig c = case_cfg(paper_setting(), "proposed");
    c.step_m = step;
    const Metrics m = run_case(c);
    INFO("step " << step << " overshoot " << m.overshoot_m << " final error " << m.final_error_m);
    CHECK(m.overshoot_m < 2e-9);
    CHECK(std::fabs(m.final_error_m) < 2e-9);
    CHECK_FALSE(m.limit_cycle);
    CHECK(m.velocity_reversals == 0);
  }
}

TEST_CASE("the proposed law at 1 kHz with the encoder: the paper's 1 mm step settles to the target count",
          "[paper][proposed][sampled]") {
  // Measured, not guaranteed in general (issue 2/6 treats the sampled case): for the paper's step it ends within
  // one count with less than one count of overshoot.
  const Metrics m = run_case(case_cfg(firmware_setting(), "proposed"));
  CHECK(m.overshoot_m < kCount);
  CHECK(std::fabs(m.final_error_m) <= kCount);
  CHECK_FALSE(m.limit_cycle);
}

TEST_CASE("overcompensation: what each sign convention does, as measured", "[paper][over]") {
  for (const auto& setting : {paper_setting(), firmware_setting()}) {
    INFO("sensor " << setting.sensor);
    // Conventional with sgn(0) = 0: it overshoots, and once at rest the compensation is gone, so PD alone cannot
    // break the stiction: it sticks past the target (overshoot = final error), no limit cycle.
    const Metrics conv = run_case(case_cfg(setting, "over"));
    CHECK(conv.overshoot_m > 50 * kCount);
    CHECK(conv.final_error_m > 50 * kCount);
    CHECK(conv.final_error_m == Approx(conv.overshoot_m).epsilon(0.05));
    CHECK_FALSE(conv.limit_cycle);
    // Kubo's convention (sign of u below the threshold) keeps kicking at rest: the paper's limit cycle.
    const Metrics kubo = run_case(case_cfg(setting, "over_kubo"));
    CHECK(kubo.overshoot_m > 50 * kCount);
    CHECK(kubo.limit_cycle);
    CHECK(kubo.velocity_reversals >= 4);
    CHECK(kubo.peak_to_peak_m > 100 * kCount);
  }
}

TEST_CASE("plain Eq. (4) at 1 kHz with the encoder hops around the target for most steps, as measured",
          "[paper][proposed][sampled]") {
  // The sampled loop is not the paper's: at rest one sample of f_o = 19.5 N against f_s = 13 N accelerates 2 kg by
  // about 3 mm/s in 1 ms and carries the mass a few counts past the target, where the opposite kick follows. The
  // 1 mm step above happens to land on its target count; these do not. Issue 2/6 addresses this; the plain law stays
  // available, and this test records its behaviour.
  for (double step : {0.1e-3, 0.5e-3, 5e-3, -0.3e-3}) {
    SimConfig c = case_cfg(firmware_setting(), "proposed");
    c.step_m = step;
    const Metrics m = run_case(c);
    INFO("step " << step << " p-p " << m.peak_to_peak_m << " reversals " << m.velocity_reversals);
    CHECK(m.limit_cycle);
    CHECK(m.peak_to_peak_m > 3 * kCount);
    CHECK(m.peak_to_peak_m < 10 * kCount);  // bounded hops of a few counts, not a divergence
  }
}
