// Runs a sweep's cases on worker threads. Exact compensation runs once per distinct step and drive delay (the plant's
// friction is switched off for it, so it does not depend on the friction or the Stribeck velocity): it is both the
// reference of the settling ratio (at the case's own delay) and the result of every `exact` case.
#pragma once

#include <cstddef>
#include <vector>

#include "scenario.hpp"
#include "sweep_grid.hpp"

namespace axis_sim {

struct SweepRun {
  std::vector<Metrics> metrics;  // per case
  std::vector<Metrics> exact;    // per case: exact compensation on the same step at the same drive delay
  std::size_t simulations = 0;   // runs actually simulated
  double wall_time_s = 0.0;
};

// Results do not depend on `threads`. With `progress`, a single updating line on stderr. Throws
// std::invalid_argument on a configuration run_case refuses (the first such case in case order).
SweepRun run_sweep(const SimConfig& base, const std::vector<SweepCase>& cases, unsigned threads, bool progress);

}  // namespace axis_sim
