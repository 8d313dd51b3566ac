// The scenario grid of `axis-sim sweep`: steps, real-plant friction around the nominal design values (with direction
// asymmetry) and Stribeck velocities, per compensator and drive transport delay. The compensator's design values stay
// those of the base config.
#pragma once

#include <string>
#include <vector>

#include "sim_config.hpp"

namespace axis_sim {

struct FrictionSet {
  double fs_pos_N = 0.0, fs_neg_N = 0.0, fc_pos_N = 0.0, fc_neg_N = 0.0;
  bool operator==(const FrictionSet&) const = default;
};

// The compensator the firmware ships (docs/compensation.md), which the sweep also runs at extra delays.
inline constexpr const char* kShippedCompensator = "proposed-sampled";

struct GridSpec {
  std::vector<double> steps_m;  // empty: default_steps_m()
  std::vector<double> stribeck_mps{1e-3, 1e-2};
  std::vector<std::string> compensators{"exact", "conventional", "kubo", "proposed", "proposed-sampled"};
  double friction_spread = 0.2;  // friction factors {1-X, 1-X/2, 1, 1+X/2, 1+X}
  // f_c's factors reach down to this (in steps of X/2 below 1-X), so that the grid holds large Stribeck drops:
  // 0.6 gives fs/fc up to 15.6/6 = 2.6 (8/10). 0 (the default): f_c's factors are f_s's.
  double fc_min_factor = 0.0;
  double fs_nominal_N = 13.0;
  double fc_nominal_N = 10.0;
  // Drive transport delays in ticks (SimConfig::drive_delay_ticks): every compensator runs at each of these; the
  // first is the headline ("compensators" in the JSON).
  std::vector<int> drive_delays{0};
  // The shipped compensator also runs at these delays (those already in drive_delays are skipped). Empty here;
  // `axis-sim sweep` defaults to {1}, the CAN path's delay.
  std::vector<int> shipped_delays;
  // Friction drift (9/10): the level a slow drift of the real friction has reached, per direction. Every set's f_s
  // and f_c of +x are scaled by (1 + drift_pos), those of -x by (1 + drift_neg), after the grid's levels and
  // asymmetries; the design values stay as they are.
  double drift_pos = 0.0;
  double drift_neg = 0.0;
};

// +-{0.1, 0.3, 1, 3, 10, 20} mm.
std::vector<double> default_steps_m();
// {1-X, 1-X/2, 1, 1+X/2, 1+X}, ascending, without duplicates (X = 0 gives {1}).
std::vector<double> friction_levels(double spread);
// f_c's factors: friction_levels(spread), and below 1 - spread down to fc_min (in steps of spread/2) when it is lower.
std::vector<double> fc_levels(double spread, double fc_min);
// The -x direction's friction relative to +x: symmetric, both scaled by 0.9, both by 1.1.
inline constexpr double kAsymmetries[] = {1.0, 0.9, 1.1};

// Every (fs+, fc+) pair from the levels with fs+ > fc+, each with the asymmetry variants of -x clipped to the levels'
// range; variants with fs- <= fc- or equal to an earlier variant of the same pair (after clipping) are dropped.
std::vector<FrictionSet> friction_sets(const GridSpec& g);

// Eq. (5) f_o >= f_s and Eq. (6) f_u <= f_c, per direction, for the design values of cfg against the real plant f
// (with symmetric f_o, f_u: f_o >= max(fs+, fs-) and f_u <= min(fc+, fc-)). With a position ripple r on the plant
// (cfg.plant.friction.position_ripple) the friction reaches f_s (1 + r) and f_c (1 - r) somewhere on the travel:
// the conditions hold only if they hold there.
bool eq5_eq6_hold(const SimConfig& design, const FrictionSet& f);
// The same with the friction table calibrated before the grid's drift (friction-table calibrate): f_o(x) = f_s(x) + m,
// f_u(x) = min(f_c(x) - m, q f_c(x)) with the table's margin m and f_u fraction q.
bool table_eq5_eq6_hold(const SimConfig& design, const FrictionSet& f, const GridSpec& g);

struct SweepCase {
  std::string compensator;
  double step_m = 0.0;
  FrictionSet friction;
  double stribeck_mps = 0.0;
  bool eq5_eq6_hold = true;
  int drive_delay_ticks = 0;
  double drift_pos = 0.0;  // the grid's drift (GridSpec), for a friction table calibrated before it
  double drift_neg = 0.0;
};

// The delays compensator runs at: drive_delays, then for the shipped compensator the shipped_delays not among them.
std::vector<int> compensator_delays(const GridSpec& g, const std::string& compensator);
// Every delay of the grid, in order of first appearance (drive_delays, then the shipped compensator's extras).
std::vector<int> all_delays(const GridSpec& g);

// Compensator-major, then delay, step, friction set, Stribeck velocity.
std::vector<SweepCase> build_cases(const GridSpec& g, const SimConfig& base);
// The base config with the case's compensator, step, real-plant friction and drive delay.
SimConfig case_config(const SimConfig& base, const SweepCase& c);

}  // namespace axis_sim
