// Everything one simulated run needs: plant, sensor, drive, controller and scenario, in SI units. Every field is a
// named parameter of axis-sim (see options.cpp for the names, units and help text).
#pragma once

#include <string>

#include "firmware/axis/friction_map.hpp"
#include "firmware/axis/params.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"

namespace axis_sim {

inline constexpr firmware::control::CompensatorParams<float> kFirmwareDefaults{};
// The firmware's observer zero band as written (its float default printed as a double would show float's rounding).
inline constexpr double kObserverZeroBandMps = 2.5e-4;
static_assert(static_cast<float>(kObserverZeroBandMps) == firmware::axis::VelocityObserverParams{}.zero_band_mps);

struct SimConfig {
  sim_hal::PlantParams plant{};
  // The plant model (8/10): rigid (Eq. 22, the default) or two-mass. The two-mass plant splits J, B and the friction
  // above between the motor (motor_share) and the load (the rest), joined by the transmission's resonance.
  std::string plant_model = "rigid";  // rigid | two-mass
  double motor_share = 0.2;           // the motor's share of J, B and the friction (sim_hal's default split)
  double resonance_hz = 60.0;
  double damping_ratio = 0.05;
  std::string encoder_side = "motor";         // motor | load
  sim_hal::DisturbanceParams disturbances{};  // cogging, torque noise, load force: all off by default, seeded
  // Sensor and drive.
  std::string sensor = "encoder";      // encoder | ideal (true position and velocity, as in the paper's simulation)
  double encoder_resolution_m = 1e-6;  // m per count; also the "count" of the metrics in both sensor modes
  double ideal_resolution_m = 1e-9;    // the ideal sensor's position quantum (far below the encoder's)
  double torque_limit = 100.0;         // N (command units with Kt = 1): drive and firmware clamp
  // The drive's transport delay d in ticks (sim_hal::SimDriveParams::delay_ticks): the command of tick k acts over
  // [t_{k+d}, t_{k+d+1}). 0 in process; 1 models a CiA 402 drive in cyclic synchronous torque mode over CAN.
  int drive_delay_ticks = 0;
  // The drive's torque unit (sim_hal::SimDriveParams::rated_torque_milli): > 0 rounds each command to per mille of
  // this rated torque in mN, as the CiA 402 master and drive do over CAN (sim-drive's 10000: 0.01 N); 0: exact.
  int drive_rated_torque_mN = 0;
  // Controller.
  double control_rate_hz = 1000.0;
  std::string numeric = "float";
  // The firmware's stability certificate (docs/stability.md); defaults are the firmware's.
  int stability_check = firmware::axis::StabilitySettings{}.check ? 1 : 0;
  int delay_ticks = firmware::axis::StabilitySettings{}.delay_ticks;
  double min_k2 =
      firmware::axis::StabilitySettings{}.min_k2;  // the control path's number type: float | fixed (Q15.16 / Q7.24)
  double kp = 2.825e4;
  double kd = 474.0;
  std::string compensator = "proposed";  // none | exact | conventional | kubo | proposed | proposed-sampled
  double f_hat_pos = 10.0;               // conventional and Kubo estimate, N
  double f_hat_neg = 10.0;
  double fo_pos = 19.5;  // Eq. (4), N
  double fo_neg = 19.5;
  double fu_pos = 5.0;
  double fu_neg = 5.0;
  double kubo_threshold_mps = 1e-3;
  // The velocity source with the encoder sensor: encoder (the count difference over velocity_window_ticks) or
  // observer (the firmware's velocity observer on the count, tuned by observer_accel_noise_mps2).
  std::string velocity_source = "encoder";
  double observer_accel_noise_mps2 = firmware::axis::VelocityObserverParams{}.accel_noise_mps2;
  // 1: the compensator's v sign from the observer (with observer_zero_band_mps), 0: from the count difference, whose
  // v = 0 also zeroes the PD's velocity (firmware::axis::VelocityObserverParams)
  int observer_sign = firmware::axis::VelocityObserverParams{}.sign_from_observer ? 1 : 0;
  double observer_zero_band_mps = kObserverZeroBandMps;
  int velocity_window_ticks = 1;
  int velocity_zero_band_counts = 0;
  double u_zero_band = 0.0;
  int target_band_counts = 0;  // proposed-sampled and others: |e| <= band means u = 0 (0: off)
  // proposed-sampled's refinements; defaults are the firmware's (firmware/control/compensators.hpp).
  double breakaway_ramp_Nps = kFirmwareDefaults.breakaway_ramp_Nps;
  double breakaway_ramp_delayed_Nps = kFirmwareDefaults.breakaway_ramp_delayed_Nps;  // at a delay >= 1 instead
  double breakaway_margin_N = kFirmwareDefaults.breakaway_margin_N;
  double breakaway_backoff_N = kFirmwareDefaults.breakaway_backoff_N;
  double breakaway_ceiling_ratio = kFirmwareDefaults.breakaway_ceiling_ratio;
  int breakaway_pulsed = kFirmwareDefaults.breakaway_pulsed ? 1 : 0;
  // The on-line Coulomb bound of proposed and proposed-sampled (9/10).
  int coulomb_online = kFirmwareDefaults.coulomb_online ? 1 : 0;
  double coulomb_margin_N = kFirmwareDefaults.coulomb_margin_N;
  double coulomb_rise_N = kFirmwareDefaults.coulomb_rise_N;
  // The friction table (9/10, Armstrong): off unless loaded (--friction-table FILE, written by axis-sim friction-map).
  firmware::control::FrictionTableParams friction_table{};
  // Where friction_table came from: none, a file, or "calibrate": the case first runs the calibration pass
  // (axis-sim friction-map's defaults) on its plant as it was before the drift below, and uses that table.
  std::string friction_table_file = "none";
  // friction-table calibrate: the measured table's margin and f_u fraction (FrictionTableParams).
  double table_margin_N = static_cast<double>(firmware::axis::FrictionMapConfig{}.margin_N);
  double table_fu_fraction = static_cast<double>(firmware::axis::FrictionMapConfig{}.fu_fraction);
  // The sweep's drift level of this case (GridSpec::drift_pos/neg): the friction was calibrated before it.
  double calibration_drift_pos = 0.0;
  double calibration_drift_neg = 0.0;
  // Scenario: a step from rest at 0.
  double step_m = 1e-3;
  double duration_s = 2.0;
};

// The simulator's plant model for this configuration (sim_hal::SimAxis takes it with `plant`).
sim_hal::PlantModelParams plant_model(const SimConfig& c);

// Empty when the configuration is usable, else a message naming the parameter and the rule it breaks.
std::string check(const SimConfig& c);

// The firmware's parameter set for this configuration (compensator "exact" maps to none: the plant cancels friction).
// The certificate's delay is max(delay_ticks, drive_delay_ticks): it is computed for at least the drive's delay.
firmware::axis::AxisParams to_axis_params(const SimConfig& c);

}  // namespace axis_sim
