// `axis-sim track`'s run: the XY stage (sim_hal/xy_stage.hpp), each axis its own firmware instance with its own
// setpoint stream (firmware/axis/setpoint_stream.hpp), fed by a host side that samples the path once per stream
// period, both streams started on the same tick. docs/tracking.md.
#pragma once

#include <string>
#include <vector>

#include "firmware/axis/params.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "sim_config.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"
#include "sim_hal/sim_drive.hpp"
#include "track_metrics.hpp"
#include "track_path.hpp"

namespace axis_sim {

struct TrackConfig {
  SimConfig base;  // gains, compensator (values for X's friction; Y's scale with its friction), numeric
  PathSpec path;
  std::string plant = "rigid";     // rigid | two-mass (the XY stage's masses, friction and resonances)
  bool feedforward = true;         // Kd on v_ref - v, u_ff = B v_ref + J a_ref per axis (firmware/axis/feedforward.hpp)
  std::string ff_sign = "pd";      // pd | sum | ff: the compensator's u-sign while tracking
  double stream_rate_hz = 1000.0;  // setpoints per second; control_rate / stream_rate must be a whole number
  int lead_periods = 3;            // how many periods ahead of the tick the host sends (>= 2)
  int start_tick = 10;             // both streams start on this tick
  double settle_s = 0.2;           // run on after the path's end
  bool send_velocity = true;       // circle and square: velocities and accelerations with each setpoint
  bool mass_scaled_gains = true;   // Kp, Kd of base are for base.plant.J_kg: scaled to each axis's mass
  bool measure_motor = false;      // two-mass: measure the motor's position instead of the tool's (the load)
  bool fs_equals_fc = false;       // experiment: each axis's break-away friction set to its Coulomb friction
  // -1: setpoints as floats (velocity and acceleration). >= 0: as STREAM_POINT carries them over CAN (axisctl
  // track): position and a velocity rounded to an i16 in 2^velocity_shift counts/s, no acceleration.
  int can_velocity_shift = -1;
  // The sliding bracket (firmware/axis/feedforward.hpp): f_hat +- this (X's; Y's scaled with its friction) while the
  // reference is faster than sliding_speed_mps. 0: off.
  double sliding_bracket_N = 0.0;
  double sliding_speed_mps = 0.0;
};

// One axis of the XY stage as `axis-sim track` runs it: its plant (sim_hal::xy_stage_plants), the simulated drive's
// parameters and the firmware's parameters (gains scaled with the mass, the compensator's forces with the friction,
// the feed-forward from the axis's own J and B). axisd --stage-axis runs exactly this. Throws std::invalid_argument.
struct StageAxisSetup {
  sim_hal::PlantParams plant;
  sim_hal::PlantModelParams model;
  sim_hal::SimDriveParams drive;
  firmware::axis::AxisParams axis;
};
StageAxisSetup stage_axis_setup(const TrackConfig& tc, char axis);  // axis: 'x' or 'y'

// The velocity as a DLC-8 STREAM_POINT carries it: round(v / 2^shift), saturated to i16.
std::int16_t can_velocity_field(double velocity_cps, int shift);
// The smallest shift in [0, 15] for which |velocity| up to max_velocity_cps fits an i16.
int can_velocity_shift_for(double max_velocity_cps);

struct AxisSeries {
  std::vector<double> ref_m, pos_m, u, u_f, u_c;
};

struct TrackResult {
  std::vector<double> t;  // per tick (s, from tick 0)
  AxisSeries x, y;
  std::size_t measure_begin = 0, measure_end = 0;  // the samples the report measures
  CircleReport circle;                             // circle only
  ContourReport contour;                           // every path: distance to the reference polyline
  int fault_x = 0, fault_y = 0;                    // firmware::axis::Fault at the end
  firmware::axis::StreamCounters stream_x{}, stream_y{};
  std::uint32_t first_stream_tick_x = 0, first_stream_tick_y = 0;  // the ticks each stream first drove its axis
  double count_m = 1e-6;
  double centre_x_m = 0.0, centre_y_m = 0.0;
};

// Throws std::invalid_argument with a message naming the bad setting.
TrackResult run_track(const TrackConfig& cfg);
// The report (circle, or contour error) on the samples [res.measure_begin, res.measure_end) of res.x, res.y: the one
// computation for axis-sim track and axisctl track. false: fewer than 4 samples there (nothing computed).
bool report_measured(TrackResult& res, const Path& path, const PathSpec& spec);

}  // namespace axis_sim
