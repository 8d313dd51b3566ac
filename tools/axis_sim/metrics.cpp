#include <algorithm>
#include <cmath>

#include "scenario.hpp"

namespace axis_sim {
namespace {

// Settling time: the time of the first sample after the last one outside the band; 0 if never outside; empty if the
// last sample is outside.
std::optional<double> settling_time(const std::vector<double>& t, const std::vector<double>& y, double target,
                                    double band) {
  for (std::size_t i = y.size(); i-- > 0;) {
    if (std::fabs(y[i] - target) > band) {
      if (i + 1 == y.size()) return std::nullopt;
      return t[i + 1];
    }
  }
  return 0.0;
}

}  // namespace

Metrics compute_metrics(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& v,
                        double step_m, double count_m) {
  Metrics m;
  if (y.empty()) return m;
  const double target = step_m;
  const double dir = step_m >= 0.0 ? 1.0 : -1.0;
  for (double yi : y) m.overshoot_m = std::max(m.overshoot_m, (yi - target) * dir);
  m.final_error_m = y.back() - target;

  const double window_start = t.back() - 0.5;
  double lo = y.back(), hi = y.back();
  int last_sign = 0;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (t[i] < window_start) continue;
    lo = std::min(lo, y[i]);
    hi = std::max(hi, y[i]);
    const int s = v[i] > 0.0 ? 1 : (v[i] < 0.0 ? -1 : 0);
    if (s != 0) {
      if (last_sign != 0 && s != last_sign) ++m.velocity_reversals;
      last_sign = s;
    }
  }
  m.peak_to_peak_m = hi - lo;
  // A small tolerance on the 2-count threshold: peak-to-peak is a difference of positions, not a count.
  m.limit_cycle = m.velocity_reversals >= 4 && m.peak_to_peak_m >= 2.0 * count_m * (1.0 - 1e-9);
  m.settling_time_2pct_s = settling_time(t, y, target, 0.02 * std::fabs(step_m));
  m.settling_time_1count_s = settling_time(t, y, target, count_m);
  return m;
}

}  // namespace axis_sim
