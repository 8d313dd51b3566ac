// The emulator image's factory: no state-space plants (no Eigen, no heap on the target). Its simulated drives run
// today's rigid Plant directly and ask for nothing else, so nothing here is ever made or deleted.
#include "sim_hal/axis_plant.hpp"

namespace sim_hal {

void AxisPlantDeleter::operator()(AxisPlant* /*p*/) const noexcept {}

AxisPlantPtr make_axis_plant(const PlantParams& /*plant*/, const PlantModelParams& /*model*/) { return nullptr; }

}  // namespace sim_hal
