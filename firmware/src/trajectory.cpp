#include "firmware/control/trajectory.hpp"

#include <cmath>

namespace firmware::control {
namespace {

// The fastest velocity this tick from which braking at a per tick (after each tick's move) still stops within d
// counts: braking from v covers v^2/(2a) + v/2 with this tick's move, so v = sqrt(a^2/4 + 2ad) - a/2.
float stopping_speed(float a, float d) noexcept { return std::sqrt(0.25F * a * a + 2.0F * a * d) - 0.5F * a; }

// A velocity v > 0 for this tick, capped so that the setpoint can still stop before the soft limit `room` counts
// ahead: at the move's acceleration amax when that suffices, else at the constant deceleration that stops at the
// limit from the current velocity (a replan to a lower acceleration cannot brake in time: the limit wins).
float within_limit(float v, float velocity, float amax, float room) noexcept {
  if (!(room > 0.0F)) return 0.0F;  // at the limit, or outside it: never further out
  float cap = room;
  if (amax > 0.0F) {
    const float vel = velocity > 0.0F ? velocity : 0.0F;
    // Braking from vel covers vel^2/(2a) - vel/2 after this tick: the least a that fits the room.
    float a = vel * vel / (2.0F * room + vel);
    if (a < amax) a = amax;
    const float s = stopping_speed(a, room);
    if (s < cap) cap = s;
  }
  return v < cap ? v : cap;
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

void TrapezoidalProfile::set_limits(std::int32_t min_counts, std::int32_t max_counts) noexcept {
  min_ = min_counts;
  max_ = max_counts;
}

void TrapezoidalProfile::retarget(std::int32_t target_counts) noexcept {
  // Rebase on the current setpoint so that the float offset stays small; keep its fraction and the velocity.
  const std::int32_t here = setpoint_counts();
  offset_ -= std::nearbyint(offset_);
  origin_ = here;
  target_ = target_counts;
  active_ = true;
}

void TrapezoidalProfile::move_to(std::int32_t target_counts, float max_velocity_mps,
                                 float max_acceleration_mps2) noexcept {
  retarget(target_counts < min_ ? min_ : (target_counts > max_ ? max_ : target_counts));
  vmax_ = max_velocity_mps > 0.0F ? max_velocity_mps * mps_to_cpt_ : 0.0F;
  amax_ = max_acceleration_mps2 > 0.0F ? max_acceleration_mps2 * mps2_to_cpt2_ : 0.0F;
}

void TrapezoidalProfile::stop() noexcept {
  if (!active_) return;
  const std::int32_t here = setpoint_counts();
  if (amax_ <= 0.0F || velocity_ == 0.0F) {
    reset(here);
    return;
  }
  // step()'s braking from v covers v^2/(2a) - v/2 (it brakes in whole ticks, each after its move): stopping over
  // v^2/(2a) instead ended v/2 past a target the move was already braking to.
  const float speed = std::fabs(velocity_);
  float brake = speed * speed / (2.0F * amax_) - 0.5F * speed;
  if (brake < 0.0F) brake = 0.0F;
  if (brake > 4.0e9F) brake = 4.0e9F;  // beyond any int32 distance: the clamps below decide
  // Whole counts, rounded away from here: a little more room than the braking needs keeps it within the limit.
  const bool up = velocity_ > 0.0F;
  const float stop_at = up ? std::ceil(offset_ + brake) : std::floor(offset_ - brake);
  std::int64_t stop = static_cast<std::int64_t>(origin_) + static_cast<std::int64_t>(stop_at);
  // Never past the target the move is heading for, nor outside the soft limits (nor further out than here).
  if (up) {
    if (target_ >= here && stop >= target_) return;  // the move already brakes to its target: it goes on
    const std::int32_t hi = here > max_ ? here : max_;
    if (stop > hi) stop = hi;
  } else {
    if (target_ <= here && stop <= target_) return;
    const std::int32_t lo = here < min_ ? here : min_;
    if (stop < lo) stop = lo;
  }
  retarget(static_cast<std::int32_t>(stop));  // between here and a limit: an int32
}

std::int32_t TrapezoidalProfile::step() noexcept {
  if (!active_) return setpoint_counts();
  const float remaining =
      static_cast<float>(static_cast<std::int64_t>(target_) - static_cast<std::int64_t>(origin_)) - offset_;
  const float dir = remaining > 0.0F ? 1.0F : (remaining < 0.0F ? -1.0F : 0.0F);
  // The fastest velocity from which the axis can still stop at the target in whole ticks: braking from v in steps of
  // amax covers v^2/(2*amax) + v/2, so v = sqrt(amax^2/4 + 2*amax*d) - amax/2. Capped by the velocity limit.
  float speed = amax_ > 0.0F ? stopping_speed(amax_, std::fabs(remaining)) : std::fabs(remaining);
  if (vmax_ > 0.0F && speed > vmax_) speed = vmax_;
  float v = dir * speed;
  if (amax_ > 0.0F) {  // the acceleration limit, also while braking from a replanned move
    if (v > velocity_ + amax_) v = velocity_ + amax_;
    if (v < velocity_ - amax_) v = velocity_ - amax_;
  }
  // The setpoint's path, not only the target, stays inside the soft limits.
  if (v > 0.0F) {
    v = within_limit(v, velocity_, amax_, static_cast<float>(static_cast<std::int64_t>(max_) - origin_) - offset_);
  } else if (v < 0.0F) {
    v = -within_limit(-v, -velocity_, amax_, offset_ - static_cast<float>(static_cast<std::int64_t>(min_) - origin_));
  }
  if (dir == 0.0F || (v * dir > 0.0F && std::fabs(v) >= std::fabs(remaining))) {
    // This tick reaches the target: land on it exactly (the last tick's deceleration is at most 2 * amax).
    reset(target_);
    return target_;
  }
  velocity_ = v;
  offset_ += v;
  // Float rounding (offsets beyond 2^24) must not carry it past the limit either: rebase on the limit.
  if ((v > 0.0F && setpoint_counts() > max_) || (v < 0.0F && setpoint_counts() < min_)) {
    origin_ = v > 0.0F ? max_ : min_;
    offset_ = 0.0F;
  }
  return setpoint_counts();
}

}  // namespace firmware::control
