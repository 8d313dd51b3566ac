// Output of `axis-sim sweep`: the per-compensator table, the JSON object and the per-run CSV.
#pragma once

#include <string>
#include <vector>

#include "firmware/stability/stability.hpp"
#include "sweep_grid.hpp"
#include "sweep_run.hpp"
#include "sweep_stats.hpp"

namespace axis_sim {

struct SweepResult {
  GridSpec grid;
  SimConfig base;
  std::vector<FrictionSet> friction_sets;
  std::vector<SweepCase> cases;
  SweepRun run;
  std::vector<Outcome> outcomes;  // per case
  std::vector<CompensatorSummary> summary;
  unsigned threads = 1;
};

// The firmware's stability certificate (firmware::stability::analyse) of the base configuration at each delay of the
// grid, in all_delays() order.
std::vector<firmware::stability::StabilityReport> certificates(const SweepResult& r);

std::string sweep_table(const SweepResult& r);
std::string sweep_json(const SweepResult& r);
// One row per case; returns an error message or empty. With label_delays (for the plot), a case at a delay other
// than the grid's first shows as compensator "NAME d=D".
std::string write_sweep_csv(const std::string& path, const SweepResult& r, bool label_delays = false);

}  // namespace axis_sim
