#include "firmware/control/trajectory.hpp"

#include <cmath>

namespace firmware::control {
namespace {

std::int32_t saturate_i32(float x) noexcept {
  if (!(x > -2147483520.0F)) return -2147483647 - 1;  // the float neighbours of +-2^31
  if (x > 2147483520.0F) return 2147483647;
  return static_cast<std::int32_t>(x);
}

}  // namespace

void TrapezoidalProfile::configure(float metres_per_count, float control_rate_hz) noexcept {
  mps_to_cpt_ = 1.0F / (metres_per_count * control_rate_hz);
  mps2_to_cpt2_ = mps_to_cpt_ / control_rate_hz;
}

void TrapezoidalProfile::reset(std::int32_t position_counts) noexcept {
  origin_ = position_counts;
  target_ = position_counts;
  offset_ = 0.0F;
  velocity_ = 0.0F;
  active_ = false;
}

std::int32_t TrapezoidalProfile::setpoint_counts() const noexcept {
  const std::int64_t p = static_cast<std::int64_t>(origin_) + static_cast<std::int64_t>(std::nearbyint(offset_));
  if (p > 2147483647) return 2147483647;
  if (p < -2147483647 - 1) return -2147483647 - 1;
  return static_cast<std::int32_t>(p);
}

void TrapezoidalProfile::move_to(std::int32_t target_counts, float max_velocity_mps,
                                 float max_acceleration_mps2) noexcept {
  // Rebase on the current setpoint so that the float offset stays small; keep its fraction and the velocity.
  const std::int32_t here = setpoint_counts();
  offset_ -= std::nearbyint(offset_);
  origin_ = here;
  target_ = target_counts;
  vmax_ = max_velocity_mps > 0.0F ? max_velocity_mps * mps_to_cpt_ : 0.0F;
  amax_ = max_acceleration_mps2 > 0.0F ? max_acceleration_mps2 * mps2_to_cpt2_ : 0.0F;
  active_ = true;
}

void TrapezoidalProfile::stop() noexcept {
  if (!active_) return;
  if (amax_ <= 0.0F) {
    const std::int32_t here = setpoint_counts();
    reset(here);
    return;
  }
  const float brake = velocity_ * velocity_ / (2.0F * amax_);
  const float stop_at = offset_ + (velocity_ > 0.0F ? brake : -brake);
  const std::int32_t stop_counts = saturate_i32(static_cast<float>(origin_) + std::nearbyint(stop_at));
  const float v = velocity_;
  move_to(stop_counts, vmax_ > 0.0F ? vmax_ / mps_to_cpt_ : 0.0F, amax_ / mps2_to_cpt2_);
  velocity_ = v;
}

std::int32_t TrapezoidalProfile::step() noexcept {
  if (!active_) return setpoint_counts();
  const float remaining =
      static_cast<float>(static_cast<std::int64_t>(target_) - static_cast<std::int64_t>(origin_)) - offset_;
  const float dir = remaining > 0.0F ? 1.0F : (remaining < 0.0F ? -1.0F : 0.0F);
  // The fastest velocity from which the axis can still stop at the target in whole ticks: braking from v in steps of
  // amax covers v^2/(2*amax) + v/2, so v = sqrt(amax^2/4 + 2*amax*d) - amax/2. Capped by the velocity limit.
  float speed = amax_ > 0.0F ? std::sqrt(0.25F * amax_ * amax_ + 2.0F * amax_ * std::fabs(remaining)) - 0.5F * amax_
                             : std::fabs(remaining);
  if (vmax_ > 0.0F && speed > vmax_) speed = vmax_;
  float v = dir * speed;
  if (amax_ > 0.0F) {  // the acceleration limit, also while braking from a replanned move
    if (v > velocity_ + amax_) v = velocity_ + amax_;
    if (v < velocity_ - amax_) v = velocity_ - amax_;
  }
  if (dir == 0.0F || (v * dir > 0.0F && std::fabs(v) >= std::fabs(remaining))) {
    // This tick reaches the target: land on it exactly (the last tick's deceleration is at most 2 * amax).
    reset(target_);
    return target_;
  }
  velocity_ = v;
  offset_ += v;
  return setpoint_counts();
}

}  // namespace firmware::control
