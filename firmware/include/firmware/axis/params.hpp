// The axis parameters, their units and their validation. Every parameter is named once, here; tools and the later
// setpoint protocol refer to these fields. Defaults are the paper's (see docs/architecture.md).
#pragma once

#include <cstdint>

#include "firmware/control/compensators.hpp"
#include "firmware/control/pd.hpp"
#include "firmware/control/velocity_estimator.hpp"

namespace firmware::axis {

enum class VelocitySource : std::uint8_t {
  encoder_difference = 0,  // backward difference of encoder counts (the firmware's default)
  drive = 1,               // the drive's own velocity (hal::Feedback::velocity_mps), e.g. an ideal sensor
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

struct AxisParams {
  float control_rate_hz = 1000.0F;
  float metres_per_count = 1e-6F;  // encoder resolution
  control::PdGains<float> gains{2.825e4F, 474.0F};
  control::CompensatorParams<float> compensator{};
  VelocitySource velocity_source = VelocitySource::encoder_difference;
  control::VelocityEstimatorConfig velocity{};
  float velocity_zero_band_mps = 0.0F;  // with VelocitySource::drive: |v| <= band means v = 0
  float u_zero_band = 0.0F;             // |u| <= band means u = 0 (controller units)
  // Sampled-data target band: with |e| <= target_band_counts the compensator sees u = 0 (0: off). The PD term is
  // unchanged; only the compensator's branch is.
  std::int32_t target_band_counts = 0;
  float torque_limit = 100.0F;  // |u_c| is clamped to this (controller units; N with Kt = 1)
  PlantModel plant{};
  StabilitySettings stability{};
};

// Why a parameter set was refused. The previous parameters stay in force.
enum class ParamError : std::uint8_t {
  ok = 0,
  control_rate,        // not finite or outside [10, 1e6] Hz
  metres_per_count,    // not finite or outside (0, 1e-2] m
  gains,               // Kp or Kd not finite, negative or above 1e9
  compensator_kind,    // not one of CompensatorKind
  compensator_value,   // an f_o, f_u, f_hat or the Kubo threshold not finite, negative or above 1e6
  velocity_window,     // window_ticks outside [1, kMaxWindowTicks]
  velocity_zero_band,  // zero_band_counts outside [0, 1e6] or velocity_zero_band_mps not finite/negative
  u_zero_band,         // not finite, negative or above 1e6
  torque_limit,        // not finite, not positive or above 1e6
  target,              // a target position not finite or outside the 32-bit count range
  target_band,         // target_band_counts outside [0, 1e6]
  breakaway_ramp,      // either breakaway ramp outside [0, 1e9] N/s, or its margin or backoff outside [0, 1e6] N
  fixed_range,         // fixed-point build: a scaled gain outside +-127 N/count or a force outside +-32000 N
  plant_model,         // J or Kt not finite or outside (0, 1e9], B not finite or outside [0, 1e9]
  stability_settings,  // delay_ticks outside [0, kMaxDelayTicks], min_k2 not finite or outside [1, 1e6]
  // The stability certificate (checked last; stability::format gives the figures):
  eq7_violated,      // (J*Kp - B*Kd)/(Kt*Kd^2) > 1: the continuous loop is not certified (Eq. 7)
  sampled_unstable,  // the sampled linear loop is unstable at the control rate (k = 1)
  sector_too_small,  // the discrete circle criterion certifies [1, k2] with k2 < stability.min_k2
};

const char* to_string(ParamError e) noexcept;
// Range checks in field order, then (unless stability.check is false) the stability certificate.
ParamError validate(const AxisParams& p) noexcept;

}  // namespace firmware::axis
