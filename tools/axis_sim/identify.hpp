// `axis-sim identify`: the firmware's friction identification (firmware/axis/identification.hpp) against the
// simulated plant, and its accuracy over the robustness benchmark's friction sets.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "sim_config.hpp"
#include "sim_hal/plant.hpp"

namespace axis_sim {

struct IdentifyRun {
  firmware::axis::IdentificationResult result;
  double duration_s = 0.0;
  double travel_min_m = 0.0;  // true plant position relative to the start, extremes
  double travel_max_m = 0.0;
  double max_abs_command = 0.0;  // largest |command| the firmware sent
};

// Called after every tick with the true state of the plant's motor mass (the rigid plant's one mass) before it
// advances, and the command just sent.
using TickObserver = std::function<void(const sim_hal::PlantState& truth, const firmware::axis::Axis&, double command)>;

// Runs the identification on the plant of cfg (sensor, drive and axis parameters as `axis-sim run` builds them),
// until it is done or aborted, or max_s of simulated time. Throws std::invalid_argument on a bad cfg.
IdentifyRun run_identification(const SimConfig& cfg, const firmware::axis::IdentificationConfig& id,
                               const TickObserver& observe = {}, double max_s = 120.0);

// Percent errors of the measurement against the plant (friction in command units: divided by Kt).
struct IdentifyErrors {
  double fs_pos = 0.0, fs_neg = 0.0, fc_pos = 0.0, fc_neg = 0.0, B_pos = 0.0, B_neg = 0.0, B = 0.0, J = 0.0;
};
IdentifyErrors identify_errors(const sim_hal::PlantParams& plant, const firmware::axis::IdentificationResult& r);

// Eqs. (5)/(6) with the recommendation against the true plant: f_o >= f_s and f_u <= f_c per direction.
bool recommendation_holds(const sim_hal::PlantParams& plant, const firmware::axis::IdentificationResult& r);

// The robustness benchmark's plants (sweep_grid.hpp's friction sets times its Stribeck velocities) on base's plant.
std::vector<sim_hal::PlantParams> benchmark_plants(const sim_hal::PlantParams& base);

// `--benchmark-random`'s plants: cfg with the mass, the damping, the friction per direction, its Stribeck velocity,
// the cogging period and the disturbances' seed drawn per plant (identify.cpp gives the ranges); the disturbance
// amplitudes are cfg's. The same seed gives the same plants.
std::vector<SimConfig> random_plants(const SimConfig& cfg, int n, std::uint64_t seed);

// argv[1] is "identify". Returns the exit status: 0 ok, 2 bad usage, 1 the identification failed.
int identify_main(int argc, char** argv);

}  // namespace axis_sim
