#include "sim_hal/sim_axis.hpp"

#include <stdexcept>
#include <string>

namespace sim_hal {

SimAxis::SimAxis(const PlantParams& plant, const PlantModelParams& model, const SimDriveParams& drive) {
  if (is_plain_rigid(model)) {
    rigid_.emplace(plant);
    drive_.emplace(*rigid_, drive);
    return;
  }
  const std::string why = validate(plant, model);
  if (!why.empty()) throw std::invalid_argument(why);
  model_ = make_axis_plant(plant, model);
  drive_.emplace(*model_, drive);
}

}  // namespace sim_hal
