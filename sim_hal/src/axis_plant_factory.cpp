// The host's factory: every model. (The emulator image links axis_plant_factory_rigid_only.cpp instead.)
#include "sim_hal/axis_plant.hpp"
#include "sim_hal/rigid_axis_plant.hpp"
#include "sim_hal/state_space_plant.hpp"

namespace sim_hal {

void AxisPlantDeleter::operator()(AxisPlant* p) const noexcept { delete p; }

StateSpacePlant<1>::Params rigid_state_space_params(const PlantParams& plant, const PlantModelParams& model) {
  StateSpacePlant<1>::Params p;
  p.bodies[0] = {plant.J_kg, plant.B_Nspm, plant.friction};
  p.Kt = plant.Kt;
  p.friction_enabled = plant.friction_enabled;
  p.encoder_body = 0;
  p.disturbances = model.disturbances;
  p.step_s = model.state_space_step_s;
  return p;
}

StateSpacePlant<2>::Params two_mass_state_space_params(const PlantParams& plant, const PlantModelParams& model) {
  const TwoMassParams& t = model.two_mass;
  StateSpacePlant<2>::Params p;
  p.bodies[0] = {t.Jm_kg, t.Bm_Nspm, t.motor_friction};
  p.bodies[1] = {t.Jl_kg, t.Bl_Nspm, t.load_friction};
  p.k_Npm = two_mass_stiffness_Npm(t);
  p.c_Nspm = two_mass_damping_Nspm(t);
  p.Kt = plant.Kt;
  p.friction_enabled = plant.friction_enabled;
  p.encoder_body = model.encoder_side == EncoderSide::load ? 1 : 0;
  p.disturbances = model.disturbances;
  p.step_s = model.state_space_step_s;
  return p;
}

AxisPlantPtr make_axis_plant(const PlantParams& plant, const PlantModelParams& model) {
  if (!validate(plant, model).empty()) return nullptr;
  if (model.model == PlantModel::two_mass) {
    return AxisPlantPtr(new StateSpacePlant<2>(two_mass_state_space_params(plant, model)));
  }
  if (model.disturbances.cogging_N != 0.0) {
    return AxisPlantPtr(new StateSpacePlant<1>(rigid_state_space_params(plant, model)));
  }
  return AxisPlantPtr(new RigidAxisPlant(plant, model.disturbances));
}

}  // namespace sim_hal
