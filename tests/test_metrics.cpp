// The metric definitions of axis-sim on synthetic responses.
#include <catch2/catch.hpp>
#include <cmath>

#include "scenario.hpp"

using axis_sim::compute_metrics;

TEST_CASE("metrics: overshoot, final error, settling as the last exit from the band", "[metrics]") {
  // 1 mm step sampled at 1 kHz for 2 s: rises, overshoots by 30 um at 0.1 s, returns, ends 0.5 um short.
  std::vector<double> t, y, v;
  for (int k = 0; k <= 2000; ++k) {
    const double tk = k * 1e-3;
    double yk = tk < 0.1 ? 1.03e-3 * tk / 0.1 : (tk < 0.3 ? 1.03e-3 - 0.0305e-3 * (tk - 0.1) / 0.2 : 0.9995e-3);
    t.push_back(tk);
    y.push_back(yk);
    v.push_back(k == 0 ? 0.0 : (yk - y[y.size() - 2]) / 1e-3);
  }
  const auto m = compute_metrics(t, y, v, 1e-3, 1e-6);
  CHECK(m.overshoot_m == Approx(30e-6).margin(1e-9));
  CHECK(m.final_error_m == Approx(-0.5e-6).margin(1e-12));
  CHECK(m.peak_to_peak_m == 0.0);
  CHECK(m.velocity_reversals == 0);
  CHECK_FALSE(m.limit_cycle);
  // 2 % band (20 um): left it last on the way down from the overshoot, at about 0.1 + 0.2*10/30.5 s.
  REQUIRE(m.settling_time_2pct_s);
  CHECK(*m.settling_time_2pct_s == Approx(0.1 + 0.2 * 10.0 / 30.5).margin(1.5e-3));
  // 1 count band (1 um): entered on the way down when the error falls below 1 um, at 0.1 + 0.2*29/30.5 s.
  REQUIRE(m.settling_time_1count_s);
  CHECK(*m.settling_time_1count_s == Approx(0.1 + 0.2 * 29.0 / 30.5).margin(1.5e-3));
  // Outside the band at the end: null.
  const auto m2 = compute_metrics(t, y, v, 1.1e-3, 1e-6);
  CHECK_FALSE(m2.settling_time_1count_s);
}

TEST_CASE("metrics: a limit cycle needs 4 reversals and 2 counts peak-to-peak in the last 0.5 s", "[metrics]") {
  auto run = [](double amplitude, double freq) {
    std::vector<double> t, y, v;
    for (int k = 0; k <= 2000; ++k) {
      const double tk = k * 1e-3;
      t.push_back(tk);
      y.push_back(1e-3 + amplitude * std::sin(2 * M_PI * freq * tk));
      v.push_back(amplitude * 2 * M_PI * freq * std::cos(2 * M_PI * freq * tk));
    }
    return compute_metrics(t, y, v, 1e-3, 1e-6);
  };
  CHECK(run(5e-6, 10).limit_cycle);          // 10 reversals, 10 counts p-p
  CHECK_FALSE(run(0.4e-6, 10).limit_cycle);  // 0.8 counts p-p: quantisation dither, not a limit cycle
  CHECK_FALSE(run(5e-6, 3).limit_cycle);     // 3 reversals in 0.5 s
  CHECK(run(5e-6, 10).velocity_reversals == 10);
}
