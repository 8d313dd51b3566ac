// The verdict of one sweep case and the per-compensator totals of `axis-sim sweep`.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "scenario.hpp"
#include "sweep_grid.hpp"

namespace axis_sim {

struct Outcome {
  bool pass = false;           // |final error| <= one count and no limit cycle over the last 0.5 s
  double final_error_m = 0.0;  // signed
  double overshoot_m = 0.0;
  double settling_ratio = 0.0;  // t_1count / exact's t_1count on the same step; +inf if either does not settle
};

Outcome outcome(const Metrics& m, const Metrics& exact, double count_m);

// Ratios are +inf for unsettled cases; the median sorts them last. NaN where there are no cases.
struct Totals {
  std::size_t cases = 0, passed = 0, unsettled = 0;
  double worst_final_error_m = 0.0;  // largest |final error|
  double worst_overshoot_m = 0.0;
  double median_settling_ratio = 0.0;
  double worst_settling_ratio = 0.0;
  double pass_fraction() const;
};

Totals totals(const std::vector<Outcome>& outcomes);
double median(std::vector<double> x);  // mean of the middle two for an even count; NaN if empty

struct CompensatorSummary {
  std::string name;
  int drive_delay_ticks = 0;
  Totals holding;    // cases where Eqs. (5)/(6) hold for the real plant: the headline figures
  Totals violating;  // cases where they do not
  Totals all;
};

// One summary per compensator and drive delay, compensators in the given order, each one's delays in order of
// first appearance among the cases (a compensator without cases gets one empty summary at delay 0).
std::vector<CompensatorSummary> summarize(const std::vector<std::string>& compensators,
                                          const std::vector<SweepCase>& cases, const std::vector<Outcome>& outcomes);

}  // namespace axis_sim
