// The disturbances of DisturbanceParams as a per-tick source: the drive's torque noise and the load force, drawn
// from a generator of the simulator's own (splitmix64 and Box-Muller: the same numbers on every platform and standard
// library, which std::normal_distribution does not promise). Cogging depends on position, so the plants evaluate it.
#pragma once

#include <cstdint>

#include "sim_hal/plant_model.hpp"

namespace sim_hal {

class Disturbance {
 public:
  explicit Disturbance(const DisturbanceParams& p);
  void reset();
  // Draws the forces for the tick [t_s, t_s + duration_s): held over it.
  void next(double t_s, double duration_s);
  [[nodiscard]] double torque_noise_N() const { return noise_N_; }  // on the motor mass
  [[nodiscard]] double load_force_N() const { return load_N_; }     // on the load mass (the one mass when rigid)
  [[nodiscard]] double cogging_N(double motor_position_m) const;
  [[nodiscard]] bool cogging_on() const { return cogging_k_ != 0.0; }

 private:
  DisturbanceParams p_;
  std::uint64_t state_ = 0;
  double spare_ = 0.0;  // Box-Muller's second value
  bool has_spare_ = false;
  double random_N_ = 0.0;  // the low-pass random load force
  bool random_started_ = false;
  double noise_N_ = 0.0;
  double load_N_ = 0.0;
  double cogging_k_ = 0.0;  // 2 pi / period, 0 when off

  double uniform();   // (0, 1)
  double gaussian();  // N(0, 1)
};

}  // namespace sim_hal
