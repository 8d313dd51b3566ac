#include "sim_hal/sim_drive.hpp"

#include <algorithm>
#include <cmath>

namespace sim_hal {

std::int32_t encoder_counts(double x_m, double metres_per_count) noexcept {
  const double c = std::nearbyint(x_m / metres_per_count);
  if (!(c > -2147483648.0)) return INT32_MIN;
  if (!(c < 2147483647.0)) return INT32_MAX;
  return static_cast<std::int32_t>(c);
}

hal::Feedback SimDrive::read_feedback() noexcept {
  hal::Feedback fb;
  const PlantState& s = plant_.state();
  fb.position_counts = encoder_counts(s.x_m, params_.metres_per_count);
  fb.velocity_valid = params_.report_velocity;
  fb.velocity_mps = params_.report_velocity ? static_cast<float>(s.v_mps) : 0.0F;
  fb.valid = true;
  return fb;
}

void SimDrive::command_torque(float command) noexcept {
  // A real drive treats a non-finite command as zero (and the firmware never sends one).
  const double c = std::isfinite(command) ? static_cast<double>(command) : 0.0;
  command_ = std::clamp(c, -params_.torque_limit, params_.torque_limit);
}

}  // namespace sim_hal
