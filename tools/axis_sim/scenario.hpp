// One scenario: the firmware's axis against the simulated plant, a step from rest, and the metrics of its response.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim_config.hpp"

namespace axis_sim {

// Per-tick samples: true plant position and velocity at t_k, and the firmware's u, u_f, u_c of tick k.
struct Series {
  std::vector<double> t, y, v, u, u_f, u_c;
};

struct Metrics {
  double overshoot_m = 0.0;                      // largest excursion past the target, in the step's direction (>= 0)
  double final_error_m = 0.0;                    // y(T) - y_r, signed
  double peak_to_peak_m = 0.0;                   // of y over the last 0.5 s
  int velocity_reversals = 0;                    // sign changes of the true velocity over the last 0.5 s
  bool limit_cycle = false;                      // >= 4 reversals with peak-to-peak >= 2 counts over the last 0.5 s
  std::optional<double> settling_time_2pct_s;    // last time |e| left 2 % of |step|; empty if outside at the end
  std::optional<double> settling_time_1count_s;  // the same with a band of one encoder count
  int fault = 0;                                 // firmware::axis::Fault at the end (latched: the first one), 0 none
};

// The metrics of a recorded response (y and v sampled at times t) to a step to target_m.
Metrics compute_metrics(const std::vector<double>& t, const std::vector<double>& y, const std::vector<double>& v,
                        double step_m, double count_m);

// Runs one scenario. Throws std::invalid_argument with check()'s message on a bad configuration.
Metrics run_case(const SimConfig& cfg, Series* series = nullptr);

}  // namespace axis_sim
