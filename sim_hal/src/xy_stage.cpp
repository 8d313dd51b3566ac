#include "sim_hal/xy_stage.hpp"

namespace sim_hal {
namespace {

FrictionParams summed(const FrictionParams& motor, const FrictionParams& load) {
  FrictionParams f = load;  // the guides' curve shape, ripple and variation
  f.fs_pos_N = motor.fs_pos_N + load.fs_pos_N;
  f.fs_neg_N = motor.fs_neg_N + load.fs_neg_N;
  f.fc_pos_N = motor.fc_pos_N + load.fc_pos_N;
  f.fc_neg_N = motor.fc_neg_N + load.fc_neg_N;
  return f;
}

AxisPlantSetup axis(double motor_kg, double load_kg, double damping_Nspm, const FrictionParams& motor_friction,
                    const FrictionParams& load_friction, double resonance_Hz, double damping_ratio) {
  AxisPlantSetup s;
  const double total = motor_kg + load_kg;
  s.plant.J_kg = total;
  s.plant.B_Nspm = damping_Nspm;
  s.plant.friction = summed(motor_friction, load_friction);
  TwoMassParams& t = s.model.two_mass;
  t.Jm_kg = motor_kg;
  t.Jl_kg = load_kg;
  t.Bm_Nspm = damping_Nspm * motor_kg / total;
  t.Bl_Nspm = damping_Nspm * load_kg / total;
  t.transmission = Transmission::resonance;
  t.resonance_Hz = resonance_Hz;
  t.damping_ratio = damping_ratio;
  t.motor_friction = motor_friction;
  t.load_friction = load_friction;
  s.model.model = PlantModel::two_mass;
  return s;
}

}  // namespace

XYStagePlants xy_stage_plants(const XYStageParams& p) {
  XYStagePlants s;
  s.x = axis(p.x_motor_kg, p.x_carriage_kg + p.y_fixed_kg + p.y_carriage_kg, p.x_damping_Nspm, p.x_motor_friction,
             p.x_load_friction, p.x_resonance_Hz, p.damping_ratio);
  s.y = axis(p.y_motor_kg, p.y_carriage_kg, p.y_damping_Nspm, p.y_motor_friction, p.y_load_friction, p.y_resonance_Hz,
             p.damping_ratio);
  return s;
}

}  // namespace sim_hal
