#include "sweep_stats.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace axis_sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Outcome outcome(const Metrics& m, const Metrics& exact, double count_m) {
  Outcome o;
  o.pass = std::fabs(m.final_error_m) <= count_m && !m.limit_cycle;
  o.final_error_m = m.final_error_m;
  o.overshoot_m = m.overshoot_m;
  const auto& t = m.settling_time_1count_s;
  const auto& t_ref = exact.settling_time_1count_s;
  o.settling_ratio = (t && t_ref && *t_ref > 0.0) ? *t / *t_ref : kInf;
  return o;
}

double Totals::pass_fraction() const { return cases ? static_cast<double>(passed) / static_cast<double>(cases) : kNaN; }

double median(std::vector<double> x) {
  if (x.empty()) return kNaN;
  std::sort(x.begin(), x.end());
  const std::size_t n = x.size();
  return n % 2 ? x[n / 2] : (x[n / 2 - 1] + x[n / 2]) / 2.0;
}

Totals totals(const std::vector<Outcome>& outcomes) {
  Totals t;
  std::vector<double> ratios;
  ratios.reserve(outcomes.size());
  t.worst_settling_ratio = outcomes.empty() ? kNaN : 0.0;
  for (const auto& o : outcomes) {
    ++t.cases;
    t.passed += o.pass;
    t.unsettled += std::isinf(o.settling_ratio);
    t.worst_final_error_m = std::max(t.worst_final_error_m, std::fabs(o.final_error_m));
    t.worst_overshoot_m = std::max(t.worst_overshoot_m, o.overshoot_m);
    t.worst_settling_ratio = std::max(t.worst_settling_ratio, o.settling_ratio);
    ratios.push_back(o.settling_ratio);
  }
  t.median_settling_ratio = median(std::move(ratios));
  return t;
}

std::vector<CompensatorSummary> summarize(const std::vector<std::string>& compensators,
                                          const std::vector<SweepCase>& cases, const std::vector<Outcome>& outcomes) {
  std::vector<CompensatorSummary> out;
  for (const auto& name : compensators) {
    std::vector<int> delays;
    for (const auto& c : cases) {
      if (c.compensator == name && std::find(delays.begin(), delays.end(), c.drive_delay_ticks) == delays.end()) {
        delays.push_back(c.drive_delay_ticks);
      }
    }
    if (delays.empty()) delays.push_back(0);
    for (int d : delays) {
      std::vector<Outcome> hold, viol, all;
      for (std::size_t i = 0; i < cases.size(); ++i) {
        if (cases[i].compensator != name || cases[i].drive_delay_ticks != d) continue;
        (cases[i].eq5_eq6_hold ? hold : viol).push_back(outcomes[i]);
        all.push_back(outcomes[i]);
      }
      out.push_back({name, d, totals(hold), totals(viol), totals(all)});
    }
  }
  return out;
}

}  // namespace axis_sim
