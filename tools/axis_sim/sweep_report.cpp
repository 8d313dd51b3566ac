#include "sweep_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace axis_sim {
namespace {

// JSON has no infinity or NaN: both print as null.
std::string num(double x) {
  if (!std::isfinite(x)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", x);
  return b;
}

std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

std::string totals_json(const Totals& t) {
  std::ostringstream s;
  s << "\"cases\": " << t.cases << ", \"pass_fraction\": " << num(t.pass_fraction())
    << ", \"worst_final_error_m\": " << (t.cases ? num(t.worst_final_error_m) : "null")
    << ", \"worst_overshoot_m\": " << (t.cases ? num(t.worst_overshoot_m) : "null")
    << ", \"median_settling_ratio\": " << num(t.median_settling_ratio)
    << ", \"worst_settling_ratio\": " << num(t.worst_settling_ratio) << ", \"unsettled\": " << t.unsettled;
  return s.str();
}

std::string ratio(double x) {
  if (std::isnan(x)) return "-";
  if (std::isinf(x)) return "inf";
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", x);
  return b;
}

void table_rows(std::ostringstream& s, const SweepResult& r, Totals CompensatorSummary::*which) {
  const double count = r.base.encoder_resolution_m;
  char line[256];
  std::snprintf(line, sizeof line, "%-17s %6s %7s %10s %10s %11s %11s %9s\n", "compensator", "cases", "pass",
                "worst |e|", "worst os", "median t/te", "worst t/te", "unsettled");
  s << line;
  std::snprintf(line, sizeof line, "%-17s %6s %7s %10s %10s %11s %11s %9s\n", "", "", "[%]", "[counts]", "[counts]", "",
                "", "");
  s << line;
  for (const auto& c : r.summary) {
    const Totals& t = c.*which;
    if (t.cases == 0) {
      std::snprintf(line, sizeof line, "%-17s %6d\n", c.name.c_str(), 0);
    } else {
      std::snprintf(line, sizeof line, "%-17s %6zu %7.1f %10.2f %10.2f %11s %11s %9zu\n", c.name.c_str(), t.cases,
                    100.0 * t.pass_fraction(), t.worst_final_error_m / count, t.worst_overshoot_m / count,
                    ratio(t.median_settling_ratio).c_str(), ratio(t.worst_settling_ratio).c_str(), t.unsettled);
    }
    s << line;
  }
}

}  // namespace

std::string sweep_table(const SweepResult& r) {
  std::ostringstream s;
  const auto& b = r.base;
  char wall[32];
  std::snprintf(wall, sizeof wall, "%.1f", r.run.wall_time_s);
  s << "axis-sim sweep: " << r.run.simulations << " runs of " << b.duration_s << " s (" << r.cases.size() << " cases), "
    << b.sensor << " sensor, " << b.control_rate_hz << " Hz, 1 count = " << b.encoder_resolution_m * 1e6
    << " um; wall time " << wall << " s on " << r.threads << " thread(s)\n";
  s << "grid per compensator: " << (r.cases.empty() ? 0 : r.cases.size() / r.summary.size())
    << " cases = " << (r.grid.steps_m.empty() ? default_steps_m().size() : r.grid.steps_m.size()) << " steps x "
    << r.friction_sets.size() << " friction sets (spread " << r.grid.friction_spread
    << " around fs = " << r.grid.fs_nominal_N << " N, fc = " << r.grid.fc_nominal_N << " N) x "
    << r.grid.stribeck_mps.size() << " Stribeck velocities\n";
  s << "design: f_o = " << b.fo_pos << "/" << b.fo_neg << " N, f_u = " << b.fu_pos << "/" << b.fu_neg
    << " N, f_hat = " << b.f_hat_pos << "/" << b.f_hat_neg << " N (+x/-x)\n";
  s << "pass: |final error| <= 1 count and no limit cycle; t/te: settling time to 1 count over exact's on the same "
       "step\n\n";
  std::size_t violating = 0;
  for (const auto& c : r.summary) violating += c.violating.cases;
  s << (violating ? "cases where Eqs. (5)/(6) hold for the real plant:\n" : "");
  table_rows(s, r, &CompensatorSummary::holding);
  if (violating) {
    s << "\ncases violating Eq. (5) f_o >= f_s or Eq. (6) f_u <= f_c for the real plant:\n";
    table_rows(s, r, &CompensatorSummary::violating);
  }
  return s.str();
}

std::string sweep_json(const SweepResult& r) {
  const auto& g = r.grid;
  const auto& b = r.base;
  std::vector<double> asym(std::begin(kAsymmetries), std::end(kAsymmetries));
  std::ostringstream s;
  s << "{\"runs\": " << r.run.simulations << ", \"cases\": " << r.cases.size()
    << ", \"duration_s\": " << num(b.duration_s) << ", \"wall_time_s\": " << num(r.run.wall_time_s)
    << ", \"threads\": " << r.threads
    << ",\n \"grid\": {\"steps_m\": " << list(g.steps_m.empty() ? default_steps_m() : g.steps_m)
    << ", \"friction_spread\": " << num(g.friction_spread) << ", \"fs_nominal_N\": " << num(g.fs_nominal_N)
    << ", \"fc_nominal_N\": " << num(g.fc_nominal_N)
    << ", \"friction_levels\": " << list(friction_levels(g.friction_spread)) << ", \"asymmetries\": " << list(asym)
    << ", \"friction_sets\": " << r.friction_sets.size() << ", \"stribeck_velocities_mps\": " << list(g.stribeck_mps)
    << ", \"sensor\": \"" << b.sensor << "\", \"control_rate_hz\": " << num(b.control_rate_hz)
    << ", \"encoder_resolution_m\": " << num(b.encoder_resolution_m) << ", \"fo_pos\": " << num(b.fo_pos)
    << ", \"fo_neg\": " << num(b.fo_neg) << ", \"fu_pos\": " << num(b.fu_pos) << ", \"fu_neg\": " << num(b.fu_neg)
    << ", \"f_hat_pos\": " << num(b.f_hat_pos) << ", \"f_hat_neg\": " << num(b.f_hat_neg)
    << ", \"kubo_threshold_mps\": " << num(b.kubo_threshold_mps) << "},\n \"compensators\": [";
  for (std::size_t i = 0; i < r.summary.size(); ++i) {
    const auto& c = r.summary[i];
    s << (i ? ",\n  " : "\n  ") << "{\"name\": \"" << c.name << "\", " << totals_json(c.holding)
      << ",\n   \"violating_eq5_eq6\": {" << totals_json(c.violating) << "},\n   \"all\": {" << totals_json(c.all)
      << "}}";
  }
  s << "\n]}\n";
  return s.str();
}

std::string write_sweep_csv(const std::string& path, const SweepResult& r) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return "cannot write '" + path + "'";
  std::fputs(
      "compensator,step_m,fs_pos,fs_neg,fc_pos,fc_neg,stribeck_velocity,eq5_eq6_hold,pass,overshoot_m,final_error_m,"
      "peak_to_peak_m,velocity_reversals,limit_cycle,settling_time_1count_s,settling_ratio\n",
      f);
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SweepCase& c = r.cases[i];
    const Metrics& m = r.run.metrics[i];
    const Outcome& o = r.outcomes[i];
    char t1[32] = "";
    if (m.settling_time_1count_s) std::snprintf(t1, sizeof t1, "%.9g", *m.settling_time_1count_s);
    char rt[32] = "inf";
    if (std::isfinite(o.settling_ratio)) std::snprintf(rt, sizeof rt, "%.6g", o.settling_ratio);
    std::fprintf(f, "%s,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%d,%d,%.9g,%.9g,%.9g,%d,%d,%s,%s\n", c.compensator.c_str(),
                 c.step_m, c.friction.fs_pos_N, c.friction.fs_neg_N, c.friction.fc_pos_N, c.friction.fc_neg_N,
                 c.stribeck_mps, c.eq5_eq6_hold ? 1 : 0, o.pass ? 1 : 0, m.overshoot_m, m.final_error_m,
                 m.peak_to_peak_m, m.velocity_reversals, m.limit_cycle ? 1 : 0, t1, rt);
  }
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  return std::fclose(f) == 0 && ok ? std::string() : "error writing '" + path + "'";
}

}  // namespace axis_sim
