// The XY stage as it is built: Y rides on X, so X's load is its own carriage plus everything of Y (Y's frame, rail,
// motor and its moving carriage), while Y's load is only its carriage. One helper builds both axes' plants from the
// stage's masses, rigid and two-mass, so that the two never disagree about what X carries.
#pragma once

#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"

namespace sim_hal {

struct XYStageParams {
  // X: what X's motor drives.
  double x_motor_kg = 0.4;     // X's rotor, coupling and pulley or screw, reflected to X's coordinate
  double x_carriage_kg = 1.6;  // X's own carriage, without Y
  // Y: what Y's motor drives, and what of Y rides on X without moving along Y.
  double y_motor_kg = 0.2;     // Y's rotor etc. reflected to Y's coordinate (a rotary inertia: it does not add to X)
  double y_carriage_kg = 0.8;  // Y's carriage and tool: Y's load, carried by X as well
  double y_fixed_kg = 1.5;     // Y's frame, rail, motor body and cable chain: moves with X only
  // Viscous damping per axis, split between motor and load like the masses of that axis (kg/s).
  double x_damping_Nspm = 1.0;
  double y_damping_Nspm = 0.5;
  // Friction per axis and contact (bearings of the motor, guides of the load).
  FrictionParams x_motor_friction{2.6, 2.6, 2.0, 2.0};
  FrictionParams x_load_friction{10.4, 10.4, 8.0, 8.0};
  FrictionParams y_motor_friction{1.3, 1.3, 1.0, 1.0};
  FrictionParams y_load_friction{5.2, 5.2, 4.0, 4.0};
  // Transmission of each axis (a belt resonates at tens of Hz, a ball screw at one to a few hundred).
  double x_resonance_Hz = 40.0;
  double y_resonance_Hz = 80.0;
  double damping_ratio = 0.05;
};

struct AxisPlantSetup {
  PlantParams plant;       // the rigid plant: J = motor + load, B, friction = both contacts summed
  PlantModelParams model;  // model = two_mass with the split; set model.model = rigid for the rigid plant
};

struct XYStagePlants {
  AxisPlantSetup x;
  AxisPlantSetup y;
};

// X's load mass = x_carriage + y_fixed + y_carriage; Y's load mass = y_carriage. Y's rotor inertia is Y's motor mass
// only: its mass, as a body riding on X, belongs in y_fixed_kg. The rigid plants are the sums (J = Jm + Jl,
// B = Bm + Bl, fs and fc summed per direction, the Stribeck velocity and the ripple of the load's guides).
[[nodiscard]] XYStagePlants xy_stage_plants(const XYStageParams& p);

}  // namespace sim_hal
