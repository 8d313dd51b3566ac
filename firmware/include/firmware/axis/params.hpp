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
  breakaway_ramp,      // breakaway ramp outside [0, 1e9] N/s, or its margin or backoff outside [0, 1e6] N
};

const char* to_string(ParamError e) noexcept;
ParamError validate(const AxisParams& p) noexcept;

}  // namespace firmware::axis
