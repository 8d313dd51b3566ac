#include "sim_hal/sim_drive.hpp"

#include <algorithm>
#include <cmath>

#include "hal/cia402/cia402.hpp"

namespace sim_hal {

std::int32_t encoder_counts(double x_m, double metres_per_count) noexcept {
  const double c = std::nearbyint(x_m / metres_per_count);
  if (!(c > -2147483648.0)) return INT32_MIN;
  if (!(c < 2147483647.0)) return INT32_MAX;
  return static_cast<std::int32_t>(c);
}

SimDrive::SimDrive(Plant& plant, const SimDriveParams& params) noexcept
    : plant_(&plant), params_(params), delay_(std::clamp(params.delay_ticks, 0, SimDriveParams::kMaxDelayTicks)) {}

SimDrive::SimDrive(AxisPlant& plant, const SimDriveParams& params) noexcept
    : model_(&plant), params_(params), delay_(std::clamp(params.delay_ticks, 0, SimDriveParams::kMaxDelayTicks)) {}

hal::Feedback SimDrive::read_feedback() noexcept {
  hal::Feedback fb;
  const PlantState s = sensed();
  fb.position_counts = encoder_counts(s.x_m, params_.metres_per_count);
  fb.velocity_valid = params_.report_velocity;
  fb.velocity_mps = params_.report_velocity ? static_cast<float>(s.v_mps) : 0.0F;
  fb.valid = true;
  return fb;
}

void SimDrive::command_torque(float command) noexcept {
  // A real drive treats a non-finite command as zero (and the firmware never sends one).
  double c = std::isfinite(command) ? static_cast<double>(command) : 0.0;
  if (params_.rated_torque_milli > 0) {  // as RPDO1 carries it: per mille, then the drive's force
    const std::int16_t permille =
        hal::cia402::force_to_permille(static_cast<float>(c), 1.0F, params_.rated_torque_milli, 0);
    c = static_cast<double>(hal::cia402::permille_to_force_N(permille, params_.rated_torque_milli));
  }
  command_ = std::clamp(c, -params_.torque_limit, params_.torque_limit);
}

void SimDrive::advance(double dt_s) {
  if (delay_ == 0) {
    applied_ = command_;
  } else {
    // The oldest entry was given delay_ periods ago; the latest command takes its slot and becomes the newest.
    const auto h = static_cast<std::size_t>(head_);
    applied_ = ring_[h];
    ring_[h] = command_;
    head_ = head_ + 1 == delay_ ? 0 : head_ + 1;
  }
  if (plant_ != nullptr) {
    plant_->advance(applied_, dt_s);
  } else {
    model_->advance(applied_, dt_s);
  }
}

}  // namespace sim_hal
