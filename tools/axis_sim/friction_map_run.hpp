// The friction table's calibration pass (firmware/axis/friction_map.hpp) against the simulated plant, and its error
// against the plant's true friction at every node (axis-sim friction-map, tests).
#pragma once

#include <vector>

#include "firmware/axis/friction_map.hpp"
#include "sim_config.hpp"

namespace axis_sim {

struct FrictionMapRun {
  firmware::axis::FrictionMapResult result{};
  double duration_s = 0.0;
  double travel_m = 0.0;  // max - min position over the run
};

// Runs the pass from rest at 0 on cfg's plant (disturbances included) for at most max_s.
FrictionMapRun run_friction_map(const SimConfig& cfg, const firmware::axis::FrictionMapConfig& m, double max_s = 600.0);

// The plant's true friction at a position, per direction (magnitudes, command units): the position ripple of
// cfg.plant.friction at time 0 (the calibration maps what is there; drift is what the on-line bound follows).
struct NodeTruth {
  double x_m = 0.0;
  double fs_pos = 0.0, fs_neg = 0.0, fc_pos = 0.0, fc_neg = 0.0;
};
NodeTruth true_friction_at(const SimConfig& cfg, double x_m);

// Per node of the measured table: the truth and the relative errors in %.
struct NodeError {
  NodeTruth truth{};
  double fs_pos_pct = 0.0, fs_neg_pct = 0.0, fc_pos_pct = 0.0, fc_neg_pct = 0.0;
};
std::vector<NodeError> table_errors(const SimConfig& cfg, const firmware::control::FrictionTableParams& t);
// The largest |error| in % over the nodes, per quantity: fs_pos, fs_neg, fc_pos, fc_neg.
struct WorstErrors {
  double fs_pos = 0.0, fs_neg = 0.0, fc_pos = 0.0, fc_neg = 0.0;
  [[nodiscard]] double worst() const;
};
WorstErrors worst_errors(const std::vector<NodeError>& e);

}  // namespace axis_sim
