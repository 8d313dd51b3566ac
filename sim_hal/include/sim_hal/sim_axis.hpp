// A simulated axis from its configuration: the plant the model asks for and the SimDrive on it, owned together (the
// host's way for a runner to take the plant model from its config; heap-allocated, so not for the emulator image).
// The default model runs today's Plant through SimDrive's rigid constructor, so its results are today's, bit for bit.
#pragma once

#include <optional>

#include "sim_hal/axis_plant.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"
#include "sim_hal/sim_drive.hpp"

namespace sim_hal {

class SimAxis {
 public:
  // Throws std::invalid_argument with validate()'s message for parameters that make no plant.
  SimAxis(const PlantParams& plant, const PlantModelParams& model, const SimDriveParams& drive);
  SimAxis(const SimAxis&) = delete;
  SimAxis& operator=(const SimAxis&) = delete;

  [[nodiscard]] SimDrive& drive() { return *drive_; }
  [[nodiscard]] const SimDrive& drive() const { return *drive_; }
  [[nodiscard]] PlantState sensed() const { return drive_->sensed(); }
  // The plant model's plant; null for the default (the rigid Plant, rigid_plant()).
  [[nodiscard]] const AxisPlant* axis_plant() const { return model_.get(); }
  [[nodiscard]] const Plant* rigid_plant() const { return rigid_ ? &*rigid_ : nullptr; }

 private:
  std::optional<Plant> rigid_;
  AxisPlantPtr model_;
  std::optional<SimDrive> drive_;
};

}  // namespace sim_hal
