// The point-to-point setpoint generator for MOVE: a trapezoidal velocity profile (acceleration, cruise,
// deceleration) generated online at the control rate, in counts and ticks. A new target replans from the current
// setpoint and velocity, so moves may be changed mid-way. A limit of 0 means unlimited: no limits at all is a step
// (the paper's setpoint), velocity only is a constant-velocity ramp, acceleration only a triangular profile.
// Float arithmetic on the remaining distance from a per-move origin, so it keeps count accuracy for moves of up to
// 2^24 counts (16.7 m at 1 um per count) and lands exactly on the target count.
// The soft limits (set_limits) bound the setpoint itself, not only the targets: where the move's acceleration
// cannot brake in time (a replan), step() brakes harder, at the least constant deceleration that stops at the limit.
#pragma once

#include <cstdint>

namespace firmware::control {

class TrapezoidalProfile {
 public:
  // metres_per_count > 0, control_rate_hz > 0 (validated with the axis parameters).
  void configure(float metres_per_count, float control_rate_hz) noexcept;
  // The soft limits, min <= max (the full int32 range until set). Targets are clamped into them; a setpoint outside
  // them (the axis enabled outside, or the limits narrowed around it) only moves back towards them.
  void set_limits(std::int32_t min_counts, std::int32_t max_counts) noexcept;
  // At rest at this position, nothing to do.
  void reset(std::int32_t position_counts) noexcept;
  // Starts (or replans) a move to the target with these limits (m/s, m/s^2; 0 or less = unlimited).
  void move_to(std::int32_t target_counts, float max_velocity_mps, float max_acceleration_mps2) noexcept;
  // Brakes at the move's acceleration limit (at once when unlimited) and holds where it stops: over the per-tick
  // braking's own distance, never past the move's target in the direction of travel nor outside the soft limits.
  void stop() noexcept;
  // Advances one tick; returns the new setpoint.
  std::int32_t step() noexcept;

  [[nodiscard]] bool active() const noexcept { return active_; }
  [[nodiscard]] std::int32_t setpoint_counts() const noexcept;
  [[nodiscard]] std::int32_t target_counts() const noexcept { return target_; }
  [[nodiscard]] float velocity_counts_per_tick() const noexcept { return velocity_; }

 private:
  // Rebases on the current setpoint (the offset's fraction and the velocity kept) and aims at the target.
  void retarget(std::int32_t target_counts) noexcept;

  float mps_to_cpt_ = 1.0F;    // m/s -> counts per tick
  float mps2_to_cpt2_ = 1.0F;  // m/s^2 -> counts per tick^2
  std::int32_t origin_ = 0;    // the setpoint is origin_ + offset_
  float offset_ = 0.0F;
  float velocity_ = 0.0F;  // counts per tick
  float vmax_ = 0.0F;      // counts per tick, 0 = unlimited
  float amax_ = 0.0F;      // counts per tick^2, 0 = unlimited
  std::int32_t target_ = 0;
  std::int32_t min_ = -2147483647 - 1;  // the soft limits
  std::int32_t max_ = 2147483647;
  bool active_ = false;
};

}  // namespace firmware::control
