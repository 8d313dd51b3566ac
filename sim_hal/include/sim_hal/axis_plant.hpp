// The plant as the simulated drives see it, whatever the model: a command in, the encoder side's position and velocity
// out. Implementations: the rigid Plant with the disturbances added (rigid_axis_plant.hpp) and the state-space plants
// (state_space_plant.hpp). No Eigen here: the emulator image's drives include this and run only the rigid Plant.
#pragma once

#include <cstdint>
#include <memory>

#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"

namespace sim_hal {

class AxisPlant {
 public:
  virtual ~AxisPlant() = default;
  // Back to rest at position_m (every mass there, the spring relaxed), time 0, disturbances restarted from the seed.
  virtual void reset(double position_m) = 0;
  // Advances by duration_s with the command held (the force Kt * command on the motor mass).
  virtual void advance(double command, double duration_s) = 0;
  // What the encoder reads: time, the encoder side's position and velocity, and its motion (stuck: v == 0 exactly).
  [[nodiscard]] virtual PlantState sensed() const = 0;
  // The motor mass's state (the rigid plant's one mass): what a drive's own motor feedback sees, whatever side the
  // encoder is on. A drive that brakes must brake on this one: braking on the load's velocity through a compliant
  // transmission can do positive work on the motor and drive the axis away (tests/test_cia402_drive_node.cpp).
  [[nodiscard]] virtual PlantState motor() const = 0;
  // True while every friction contact sticks.
  [[nodiscard]] virtual bool at_rest() const = 0;
  // The axis as a whole, for a drive's braking estimate: the total moving mass, and the friction of all contacts
  // summed (sliding at speed_mps in direction +1/-1, and break-away).
  [[nodiscard]] virtual double total_mass_kg() const = 0;
  [[nodiscard]] virtual double sliding_friction_N(int direction, double speed_mps) const = 0;
  [[nodiscard]] virtual double breakaway_N(int direction) const = 0;
  // Transitions into sticking and velocity reversals, summed over the contacts.
  [[nodiscard]] virtual std::uint64_t stick_count() const = 0;
  [[nodiscard]] virtual std::uint64_t reversal_count() const = 0;
};

// The deleter is defined beside the factory, so that a build without the state-space plants (the emulator image,
// which must not reference the heap) has none to call.
struct AxisPlantDeleter {
  void operator()(AxisPlant* p) const noexcept;
};
using AxisPlantPtr = std::unique_ptr<AxisPlant, AxisPlantDeleter>;

// The plant for (plant, model), validated first: null when validate() finds fault (or, in a build without the
// state-space plants, for any model but the rigid one).
[[nodiscard]] AxisPlantPtr make_axis_plant(const PlantParams& plant, const PlantModelParams& model);

}  // namespace sim_hal
