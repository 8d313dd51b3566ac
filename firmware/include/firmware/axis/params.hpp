// The axis parameters, their units and their validation. Every parameter is named once, here; tools and the later
// setpoint protocol refer to these fields. Defaults are the paper's (see docs/architecture.md).
#pragma once

#include <cstdint>

#include "firmware/axis/feedforward.hpp"
#include "firmware/control/compensators.hpp"
#include "firmware/control/friction_table.hpp"
#include "firmware/control/pd.hpp"
#include "firmware/control/velocity_estimator.hpp"

namespace firmware::axis {

enum class VelocitySource : std::uint8_t {
  encoder_difference = 0,  // backward difference of encoder counts (the firmware's default)
  drive = 1,               // the drive's own velocity (hal::Feedback::velocity_mps), e.g. an ideal sensor
  observer = 2,            // the velocity observer on the encoder count (control/velocity_observer.hpp)
};

// The velocity observer (VelocitySource::observer; docs/compensation.md "Velocity observer"): a steady-state Kalman
// filter on the count, its gain computed at configure time from accel_noise_mps2.
struct VelocityObserverParams {
  // sigma_a: the standard deviation of the model's white-noise acceleration, held over each tick, in m/s^2; in
  // (0, 1e6], and (with VelocitySource::observer) giving a tracking index sigma_a*T^2/(metres_per_count*sqrt(1/12))
  // in [1e-4, 1e3]. Larger: a faster, noisier estimate; smaller: smoother, with more lag (the certificate refuses
  // the paper's loop below about 0.1 m/s^2 at 1 um/count and 1 kHz).
  float accel_noise_mps2 = 1.5F;
  // Where the compensator's sign of v (and "v = 0") comes from: false (shipped), the count difference (velocity
  // window and zero_band_counts, as with encoder_difference), whose "v = 0" also sets the PD's velocity to 0 (the
  // observer's estimate is used only while the count moves); true, the observer's estimate with zero_band_mps.
  bool sign_from_observer = false;
  float zero_band_mps = 2.5e-4F;  // with sign_from_observer: |v_hat| <= this means v = 0; m/s, in [0, 1e6]
};

// The nominal plant J*dv/dt = Kt*u_n - B*v that the stability certificate is computed for (docs/stability.md).
// Defaults: the paper's. Only the certificate uses it; the tick does not.
struct PlantModel {
  float J_kg = 2.0F;    // kg, in (0, 1e9]
  float B_Nspm = 1.0F;  // kg/s, in [0, 1e9]
  float Kt = 1.0F;      // drive force per command unit, in (0, 1e9]
};

// The stability certificate that validate() applies (firmware/stability/stability.hpp, docs/stability.md).
struct StabilitySettings {
  static constexpr int kMaxDelayTicks = 8;
  bool check = true;    // false: skip the certificate (experiments only; the range checks still apply)
  int delay_ticks = 0;  // d: 0 in process (SimDrive), 1 over CAN in cyclic synchronous mode; [0, kMaxDelayTicks]
  float min_k2 = 2.0F;  // the sampled loop must be certified for the sector [1, k2] with k2 >= this; [1, 1e6]
};

// Faults the axis finds itself (docs/architecture.md "Faults the axis finds"). Each trips enter_fault: command 0, drive
// disabled, latched until clear_fault(). Times are rounded to ticks once, in prepare(); the tick compares integers.
// The defaults are generous for the shipped tuning: none trips on the paper's cases or the sweep's steps.
struct FaultLimits {
  // |target - position| above this for following_error_time_ms while enabled (CiA 402 0x6065/0x6066); 0 = off.
  std::int32_t following_error_limit_counts = 5000;  // [0, 1e9]
  std::int32_t following_error_time_ms = 100;        // [0, 60000]; 0 = at the first tick over the limit
  // Command saturated at the torque limit and velocity estimate 0 for this long while enabled; 0 = off. On
  // hal::Feedback (no sample counter) a frozen encoder under full command looks the same: this covers both.
  std::int32_t stall_time_ms = 500;  // [0, 60000]
  // A position change between two consecutive samples larger than the plant can move in one tick, while enabled or
  // identifying; 0 = off. 2000 counts/tick = 2 m/s at 1 um/count and 1 kHz.
  std::int32_t max_counts_per_tick = 2000;  // [0, 1e9]
};

struct AxisParams {
  float control_rate_hz = 1000.0F;
  float metres_per_count = 1e-6F;  // encoder resolution
  control::PdGains<float> gains{2.825e4F, 474.0F};
  control::CompensatorParams<float> compensator{};
  // The friction table (Armstrong; control/friction_table.hpp, filled by the calibration pass axis/friction_map.hpp):
  // when enabled, every compensator's estimate at the current position instead of the configured f_o, f_u, f_hat.
  control::FrictionTableParams friction_table{};
  VelocitySource velocity_source = VelocitySource::encoder_difference;
  control::VelocityEstimatorConfig velocity{};
  VelocityObserverParams observer{};
  float velocity_zero_band_mps = 0.0F;  // with VelocitySource::drive: |v| <= band means v = 0
  float u_zero_band = 0.0F;             // |u| <= band means u = 0 (controller units)
  // Sampled-data target band: with |e| <= target_band_counts the compensator sees u = 0 (0: off). The PD term is
  // unchanged; only the compensator's branch is.
  std::int32_t target_band_counts = 0;
  float torque_limit = 100.0F;  // |u_c| is clamped to this (controller units; N with Kt = 1)
  PlantModel plant{};
  StabilitySettings stability{};
  FaultLimits faults{};
  FeedForwardParams feedforward{};  // tracking (issue 14, feedforward.hpp): off by default
};

// Why a parameter set was refused. The previous parameters stay in force.
enum class ParamError : std::uint8_t {
  ok = 0,
  control_rate = 1,         // not finite or outside [10, 1e6] Hz
  metres_per_count = 2,     // not finite or outside (0, 1e-2] m
  gains = 3,                // Kp or Kd not finite, negative or above 1e9
  compensator_kind = 4,     // not one of CompensatorKind
  compensator_value = 5,    // an f_o, f_u, f_hat or the Kubo threshold not finite, negative or above 1e6
  velocity_window = 6,      // window_ticks outside [1, kMaxWindowTicks]
  velocity_zero_band = 7,   // zero_band_counts outside [0, 1e6] or velocity_zero_band_mps not finite/negative
  u_zero_band = 8,          // not finite, negative or above 1e6
  torque_limit = 9,         // not finite, not positive or above 1e6
  target = 10,              // a target position not finite or outside the 32-bit count range
  target_band = 11,         // target_band_counts outside [0, 1e6]
  breakaway_ramp = 12,      // either breakaway ramp outside [0, 1e9] N/s, or its margin or backoff outside [0, 1e6] N
  fixed_range = 13,         // fixed-point build: a scaled gain outside +-127 N/count or a force outside +-32000 N
  plant_model = 14,         // J or Kt not finite or outside (0, 1e9], B not finite or outside [0, 1e9]
  stability_settings = 15,  // delay_ticks outside [0, kMaxDelayTicks], min_k2 not finite or outside [1, 1e6]
  // The stability certificate (checked last; stability::format gives the figures):
  eq7_violated = 16,      // (J*Kp - B*Kd)/(Kt*Kd^2) > 1: the continuous loop is not certified (Eq. 7)
  sampled_unstable = 17,  // the sampled linear loop is unstable at the control rate (k = 1)
  sector_too_small = 18,  // the discrete circle criterion certifies [1, k2] with k2 < stability.min_k2
  // Appended (the values are on the wire: ERROR rejected's detail); checked with the range checks, before the
  // certificate:
  following_error_limits =
      19,           // following_error_limit_counts outside [0, 1e9] or following_error_time_ms outside [0, 60000]
  stall_time = 20,  // stall_time_ms outside [0, 60000]
  encoder_glitch_limit = 21,  // max_counts_per_tick outside [0, 1e9]
  velocity_observer = 22,     // observer.accel_noise_mps2 not finite or outside (0, 1e6], observer.zero_band_mps
                              // outside [0, 1e6], or (with the observer selected) the tracking index outside
                              // [1e-4, 1e3]
  coulomb_estimate = 23,      // coulomb_margin_N or coulomb_rise_N not finite or outside [0, 1e6] N
  friction_table = 24,        // enabled with cells outside [1, 64], cell_counts outside [1, 1e8], its end beyond the
                              // 32-bit count range, or a margin or used node's value not finite or outside [0, 1e6] N
  feedforward = 25,           // feedforward.viscous_Nspm or inertia_kg not finite or outside [0, 1e6], or an
                              // unknown sign_source
};

const char* to_string(ParamError e) noexcept;
// Range checks in field order, then (unless stability.check is false) the stability certificate.
ParamError validate(const AxisParams& p) noexcept;

}  // namespace firmware::axis
