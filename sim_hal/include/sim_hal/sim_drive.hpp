// The simulated drive: the plant behind a hal::Drive, with an encoder, the drive's own torque limit and a
// zero-order hold. The runner alternates axis.tick() and advance(dt): the command of tick k acts over [t_k, t_k+1),
// with no transport delay (the in-process case).
#pragma once

#include <cstdint>

#include "hal/drive.hpp"
#include "sim_hal/plant.hpp"

namespace sim_hal {

// An incremental encoder read as an absolute count from the power-on position: counts = round(x / resolution),
// saturated to the 32-bit range. Rounding (edges half a count either side of zero) keeps x = 1 mm at exactly
// 1000 counts of 1 um, which truncation would miss by one through floating-point error.
std::int32_t encoder_counts(double x_m, double metres_per_count) noexcept;

struct SimDriveParams {
  double metres_per_count = 1e-6;  // encoder resolution
  double torque_limit = 100.0;     // the drive's own clamp on |command|, in command units
  // Ideal sensor: also report the plant's true velocity (velocity_valid), for the paper's continuous-time setting.
  bool report_velocity = false;
};

class SimDrive final : public hal::Drive {
 public:
  SimDrive(Plant& plant, const SimDriveParams& params) noexcept : plant_(plant), params_(params) {}

  hal::Feedback read_feedback() noexcept override;
  void command_torque(float command) noexcept override;

  // Advance the plant by dt with the held command.
  void advance(double dt_s) { plant_.advance(command_, dt_s); }
  [[nodiscard]] double command() const noexcept { return command_; }
  [[nodiscard]] const Plant& plant() const noexcept { return plant_; }

 private:
  Plant& plant_;
  SimDriveParams params_;
  double command_ = 0.0;
};

}  // namespace sim_hal
