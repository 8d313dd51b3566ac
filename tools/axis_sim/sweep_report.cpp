#include "sweep_report.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "json_out.hpp"

namespace axis_sim {
namespace {

using tools_common::Json;
using tools_common::json_number;

// JSON has no infinity or NaN: both print as null (json_number).
Json list(const std::vector<double>& v) {
  Json out = Json::array();
  for (double x : v) out.push_back(json_number(x));
  return out;
}

void add_totals(Json& j, const Totals& t) {
  j["cases"] = t.cases;
  j["pass_fraction"] = json_number(t.pass_fraction());
  j["worst_final_error_m"] = t.cases ? json_number(t.worst_final_error_m) : Json(nullptr);
  j["worst_overshoot_m"] = t.cases ? json_number(t.worst_overshoot_m) : Json(nullptr);
  j["median_settling_ratio"] = json_number(t.median_settling_ratio);
  j["worst_settling_ratio"] = json_number(t.worst_settling_ratio);
  j["unsettled"] = t.unsettled;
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
  std::snprintf(line, sizeof line, "%-17s %5s %6s %7s %10s %10s %11s %11s %9s\n", "compensator", "delay", "cases",
                "pass", "worst |e|", "worst os", "median t/te", "worst t/te", "unsettled");
  s << line;
  std::snprintf(line, sizeof line, "%-17s %5s %6s %7s %10s %10s %11s %11s %9s\n", "", "[tk]", "", "[%]", "[counts]",
                "[counts]", "", "", "");
  s << line;
  for (const auto& c : r.summary) {
    const Totals& t = c.*which;
    if (t.cases == 0) {
      std::snprintf(line, sizeof line, "%-17s %5d %6d\n", c.name.c_str(), c.drive_delay_ticks, 0);
    } else {
      std::snprintf(line, sizeof line, "%-17s %5d %6zu %7.1f %10.2f %10.2f %11s %11s %9zu\n", c.name.c_str(),
                    c.drive_delay_ticks, t.cases, 100.0 * t.pass_fraction(), t.worst_final_error_m / count,
                    t.worst_overshoot_m / count, ratio(t.median_settling_ratio).c_str(),
                    ratio(t.worst_settling_ratio).c_str(), t.unsettled);
    }
    s << line;
  }
}

Json summary_json(const CompensatorSummary& c) {
  Json j{{"name", c.name}, {"drive_delay_ticks", c.drive_delay_ticks}};
  add_totals(j, c.holding);
  Json violating = Json::object();
  add_totals(violating, c.violating);
  j["violating_eq5_eq6"] = violating;
  Json all = Json::object();
  add_totals(all, c.all);
  j["all"] = all;
  return j;
}

Json certificate_json(const firmware::stability::StabilityReport& c) {
  return Json{{"delay_ticks", c.model.delay_ticks},
              {"verdict", firmware::axis::to_string(c.verdict)},
              {"eq7", json_number(c.eq7)},
              {"sampled_stable", c.sampled_stable},
              {"k2", json_number(c.k2)},
              {"k2_hz", json_number(c.k2_hz)},
              {"k_limit", json_number(c.k_limit)},
              {"k_limit_hz", json_number(c.k_limit_hz)},
              {"min_k2", json_number(c.min_k2)}};
}

std::string fixed(double x, const char* f) {
  if (std::isinf(x)) return "inf";
  char b[32];
  std::snprintf(b, sizeof b, f, x);
  return b;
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
       "step at the same delay; delay: the drive's transport delay in ticks (1: CiA 402 over CAN)\n";
  for (const auto& c : certificates(r)) {
    s << "certificate at delay " << c.model.delay_ticks << ": ";
    if (!c.sampled_stable) {
      s << "the sampled loop is unstable at k = 1";
    } else {
      s << "sector [1, " << fixed(c.k2, "%.2f") << "] (circle criterion), constant gains stable for k < "
        << fixed(c.k_limit, "%.2f");
    }
    s << " (" << firmware::axis::to_string(c.verdict) << ")\n";
  }
  s << "\n";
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
  const std::vector<double> asym(std::begin(kAsymmetries), std::end(kAsymmetries));
  const Json grid{{"steps_m", list(g.steps_m.empty() ? default_steps_m() : g.steps_m)},
                  {"friction_spread", json_number(g.friction_spread)},
                  {"fs_nominal_N", json_number(g.fs_nominal_N)},
                  {"fc_nominal_N", json_number(g.fc_nominal_N)},
                  {"friction_levels", list(friction_levels(g.friction_spread))},
                  {"fc_levels", list(fc_levels(g.friction_spread, g.fc_min_factor))},
                  {"asymmetries", list(asym)},
                  {"friction_sets", r.friction_sets.size()},
                  {"stribeck_velocities_mps", list(g.stribeck_mps)},
                  {"sensor", b.sensor},
                  {"control_rate_hz", json_number(b.control_rate_hz)},
                  {"encoder_resolution_m", json_number(b.encoder_resolution_m)},
                  {"fo_pos", json_number(b.fo_pos)},
                  {"fo_neg", json_number(b.fo_neg)},
                  {"fu_pos", json_number(b.fu_pos)},
                  {"fu_neg", json_number(b.fu_neg)},
                  {"f_hat_pos", json_number(b.f_hat_pos)},
                  {"f_hat_neg", json_number(b.f_hat_neg)},
                  {"kubo_threshold_mps", json_number(b.kubo_threshold_mps)},
                  {"drive_delays_ticks", g.drive_delays},
                  {"shipped_compensator", kShippedCompensator},
                  {"shipped_delays_ticks", compensator_delays(g, kShippedCompensator)}};
  // "compensators": one entry per compensator at the grid's first delay (the figures of a sweep without delays);
  // "by_delay": every compensator at every delay it ran at.
  const int first = g.drive_delays.empty() ? 0 : g.drive_delays.front();
  Json compensators = Json::array();
  Json by_delay = Json::array();
  for (const auto& c : r.summary) {
    if (c.drive_delay_ticks == first) compensators.push_back(summary_json(c));
    by_delay.push_back(summary_json(c));
  }
  Json certs = Json::array();
  for (const auto& c : certificates(r)) certs.push_back(certificate_json(c));
  const Json j{{"runs", r.run.simulations},
               {"cases", r.cases.size()},
               {"duration_s", json_number(b.duration_s)},
               {"wall_time_s", json_number(r.run.wall_time_s)},
               {"threads", r.threads},
               {"grid", grid},
               {"compensators", compensators},
               {"by_delay", by_delay},
               {"certificates", certs}};
  return tools_common::json_text(j, 1) + "\n";
}

std::vector<firmware::stability::StabilityReport> certificates(const SweepResult& r) {
  std::vector<firmware::stability::StabilityReport> out;
  for (int d : all_delays(r.grid)) {
    SimConfig c = r.base;
    c.drive_delay_ticks = d;
    c.delay_ticks = d;  // the certificate at exactly this delay
    out.push_back(firmware::stability::analyse(to_axis_params(c)));
  }
  return out;
}

std::string write_sweep_csv(const std::string& path, const SweepResult& r, bool label_delays) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return "cannot write '" + path + "'";
  std::fputs(
      "compensator,step_m,fs_pos,fs_neg,fc_pos,fc_neg,stribeck_velocity,eq5_eq6_hold,pass,overshoot_m,final_error_m,"
      "peak_to_peak_m,velocity_reversals,limit_cycle,settling_time_1count_s,settling_ratio,drive_delay_ticks\n",
      f);
  const int first = r.grid.drive_delays.empty() ? 0 : r.grid.drive_delays.front();
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    const SweepCase& c = r.cases[i];
    const Metrics& m = r.run.metrics[i];
    const Outcome& o = r.outcomes[i];
    char t1[32] = "";
    if (m.settling_time_1count_s) std::snprintf(t1, sizeof t1, "%.9g", *m.settling_time_1count_s);
    char rt[32] = "inf";
    if (std::isfinite(o.settling_ratio)) std::snprintf(rt, sizeof rt, "%.6g", o.settling_ratio);
    std::string name = c.compensator;
    if (label_delays && c.drive_delay_ticks != first) name += " d=" + std::to_string(c.drive_delay_ticks);
    std::fprintf(f, "%s,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%d,%d,%.9g,%.9g,%.9g,%d,%d,%s,%s,%d\n", name.c_str(),
                 c.step_m, c.friction.fs_pos_N, c.friction.fs_neg_N, c.friction.fc_pos_N, c.friction.fc_neg_N,
                 c.stribeck_mps, c.eq5_eq6_hold ? 1 : 0, o.pass ? 1 : 0, m.overshoot_m, m.final_error_m,
                 m.peak_to_peak_m, m.velocity_reversals, m.limit_cycle ? 1 : 0, t1, rt, c.drive_delay_ticks);
  }
  const bool ok = std::fflush(f) == 0 && !std::ferror(f);
  return std::fclose(f) == 0 && ok ? std::string() : "error writing '" + path + "'";
}

}  // namespace axis_sim
