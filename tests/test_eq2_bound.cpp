// Where an undercompensating law can stick, per convention, over the sweep's whole widened grid (every friction
// set with f_s/f_c from just above 1 to 2.6, both Stribeck velocities, every step of both signs), with the
// estimate at 0.9 f_c per direction as a new user would set it (docs/paper-reproduction.md "Eq. (2) per
// convention").
//
// At rest the velocity estimate is 0 and u = Kp e, so the axis stays stuck while |u_c| <= f_s of the direction u
// points in:
//   - Kubo's convention (sgn(v) = sgn(u) at rest): u_c = u + f_hat sgn(u), stuck while Kp |e| <= f_s - f_hat:
//     Eq. (2), |e_ss| <= (f_s - f_hat) / Kp;
//   - sgn(0) = 0: the compensation vanishes at rest, u_c = u, stuck while Kp |e| <= f_s: only |e_ss| <= f_s / Kp.
// With the encoder the firmware sees e to one count, so each bound gets one count of slack.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <string>

#include "scenario.hpp"
#include "sim_config.hpp"
#include "sweep_grid.hpp"

using namespace axis_sim;

namespace {

struct Worst {
  double ratio_eq2 = 0.0;  // largest |e_ss| / ((f_s - f_hat) / Kp + 1 count)
  double ratio_fs = 0.0;   // largest |e_ss| / (f_s / Kp + 1 count)
  int cases = 0;
  int beyond_eq2 = 0;  // cases past Eq. (2)'s bound
  std::string where;   // the case of ratio_eq2
};

Worst run_grid(const char* compensator) {
  GridSpec g;
  g.compensators = {compensator};
  g.fc_min_factor = 0.6;  // the widened grid (docs/compensation.md "Large Stribeck drops")
  SimConfig base;
  Worst w;
  for (const SweepCase& sc : build_cases(g, base)) {
    SimConfig c = case_config(base, sc);
    c.f_hat_pos = 0.9 * sc.friction.fc_pos_N;
    c.f_hat_neg = 0.9 * sc.friction.fc_neg_N;
    const Metrics m = run_case(c);
    // The direction u points in at rest: towards the target, against the error's sign (e = target - y).
    const double e = -m.final_error_m;
    const bool pos = e > 0.0;
    const double fs = pos ? sc.friction.fs_pos_N : sc.friction.fs_neg_N;
    const double f_hat = pos ? c.f_hat_pos : c.f_hat_neg;
    const double count = c.encoder_resolution_m;
    const double eq2 = (fs - f_hat) / c.kp + count;
    const double fs_only = fs / c.kp + count;
    INFO(compensator << " step " << sc.step_m << " fs+ " << sc.friction.fs_pos_N << " fc+ " << sc.friction.fc_pos_N
                     << " fs- " << sc.friction.fs_neg_N << " fc- " << sc.friction.fc_neg_N << " vs " << sc.stribeck_mps
                     << " e_ss " << m.final_error_m);
    CHECK_FALSE(m.limit_cycle);  // undercompensation everywhere: it comes to rest
    if (std::fabs(e) / eq2 > w.ratio_eq2) {
      w.ratio_eq2 = std::fabs(e) / eq2;
      char buf[160];
      std::snprintf(buf, sizeof buf, "step %g mm, fs %g/%g N, fc %g/%g N, vs %g m/s: e_ss %.1f um", sc.step_m * 1e3,
                    sc.friction.fs_pos_N, sc.friction.fs_neg_N, sc.friction.fc_pos_N, sc.friction.fc_neg_N,
                    sc.stribeck_mps, e * 1e6);
      w.where = buf;
    }
    w.ratio_fs = std::max(w.ratio_fs, std::fabs(e) / fs_only);
    w.beyond_eq2 += std::fabs(e) > eq2 ? 1 : 0;
    ++w.cases;
    if (std::string(compensator) == "kubo") CHECK(std::fabs(e) <= eq2);
    CHECK(std::fabs(e) <= fs_only);
  }
  std::printf("%s: %d cases, |e_ss| up to %.2f x Eq. (2)'s bound (%d beyond it; at %s), up to %.2f x f_s/Kp\n",
              compensator, w.cases, w.ratio_eq2, w.beyond_eq2, w.where.c_str(), w.ratio_fs);
  return w;
}

}  // namespace

TEST_CASE("Eq. (2) holds over the widened grid with Kubo's sign of u at rest", "[paper][eq2][grid]") {
  const Worst w = run_grid("kubo");
  CHECK(w.cases > 1000);
  CHECK(w.beyond_eq2 == 0);
}

TEST_CASE("with sgn(0) = 0 only f_s / Kp bounds the rest error and Eq. (2) does not", "[paper][eq2][grid]") {
  const Worst w = run_grid("conventional");
  CHECK(w.cases > 1000);
  // The bound that holds is f_s / Kp (checked per case above); Eq. (2)'s is passed on this grid, by far: the
  // compensation is gone once the mass stops.
  CHECK(w.beyond_eq2 > 0);
  CHECK(w.ratio_eq2 > 1.5);
}

TEST_CASE("the shipped law rests only at the target count over the widened grid", "[paper][eq2][grid]") {
  // Eq. (4) over-compensates at rest whenever u != 0 (f_o >= f_s, Eq. 5), so the axis cannot stay stuck off the
  // target: a rest error is below one count (the counted error 0, the true position within the count). Plain
  // Eq. (4) sampled at 1 kHz does not come to rest on much of this grid (it hops: docs/compensation.md), so only
  // the shipped proposed-sampled law is held to it.
  for (const char* name : {"proposed-sampled"}) {
    GridSpec g;
    g.compensators = {name};
    g.fc_min_factor = 0.6;
    SimConfig base;  // the shipped f_o = 19.5 N, f_u = 5 N: Eqs. (5)/(6) hold on every set of this grid
    double worst = 0.0;
    int cycling = 0;
    for (const SweepCase& sc : build_cases(g, base)) {
      REQUIRE(sc.eq5_eq6_hold);
      const Metrics m = run_case(case_config(base, sc));
      cycling += m.limit_cycle ? 1 : 0;
      worst = std::max(worst, std::fabs(m.final_error_m) / base.encoder_resolution_m);
    }
    std::printf("%s: rest error up to %.3f counts, %d limit cycles\n", name, worst, cycling);
    CHECK(worst < 1.0);
    CHECK(cycling == 0);
  }
}
