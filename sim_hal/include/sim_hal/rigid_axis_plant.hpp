// The rigid plant (today's Plant, Eq. 22) as an AxisPlant, with the drive's torque noise and the load force added to
// the commanded force. Cogging depends on position, which Plant's integrator does not know: a rigid plant with
// cogging is the state-space one (make_axis_plant chooses).
#pragma once

#include "sim_hal/axis_plant.hpp"
#include "sim_hal/disturbance.hpp"

namespace sim_hal {

class RigidAxisPlant final : public AxisPlant {
 public:
  RigidAxisPlant(const PlantParams& plant, const DisturbanceParams& disturbances);

  void reset(double position_m) override;
  void advance(double command, double duration_s) override;
  [[nodiscard]] PlantState sensed() const override { return plant_.state(); }
  [[nodiscard]] PlantState motor() const override { return plant_.state(); }
  [[nodiscard]] bool at_rest() const override { return plant_.state().motion == Motion::stuck; }
  [[nodiscard]] double total_mass_kg() const override { return plant_.params().J_kg; }
  [[nodiscard]] double sliding_friction_N(int direction, double speed_mps) const override {
    return plant_.sliding_friction_N(direction, speed_mps);
  }
  [[nodiscard]] double breakaway_N(int direction) const override { return plant_.breakaway_N(direction); }
  [[nodiscard]] std::uint64_t stick_count() const override { return plant_.stick_count(); }
  [[nodiscard]] std::uint64_t reversal_count() const override { return plant_.reversal_count(); }

  [[nodiscard]] const Plant& plant() const { return plant_; }

 private:
  Plant plant_;
  Disturbance dist_;
  bool disturbed_ = false;
};

}  // namespace sim_hal
