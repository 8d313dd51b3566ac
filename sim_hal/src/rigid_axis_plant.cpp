#include "sim_hal/rigid_axis_plant.hpp"

#include <cmath>

namespace sim_hal {

RigidAxisPlant::RigidAxisPlant(const PlantParams& plant, const DisturbanceParams& disturbances)
    : plant_(plant), dist_(disturbances), disturbed_(any_disturbance(disturbances) && plant.Kt != 0.0) {}

void RigidAxisPlant::reset(double position_m) {
  plant_.reset(position_m);
  dist_.reset();
}

void RigidAxisPlant::advance(double command, double duration_s) {
  if (!disturbed_) {  // exactly today's plant, bit for bit
    plant_.advance(command, duration_s);
    return;
  }
  if (!std::isfinite(command) || !std::isfinite(duration_s) || !(duration_s > 0.0)) return;
  dist_.next(plant_.state().t_s, duration_s);
  const double extra_N = dist_.torque_noise_N() + dist_.load_force_N();
  plant_.advance(command + extra_N / plant_.params().Kt, duration_s);
}

}  // namespace sim_hal
