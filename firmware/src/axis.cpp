#include "firmware/axis/axis.hpp"

#include <cmath>
#include <limits>

namespace firmware::axis {

const char* to_string(AxisState s) noexcept {
  switch (s) {
    case AxisState::disabled: return "disabled";
    case AxisState::enabled: return "enabled";
    case AxisState::fault: return "fault";
    case AxisState::identifying: return "identifying";
  }
  return "unknown";
}

const char* to_string(Fault f) noexcept {
  switch (f) {
    case Fault::none: return "none";
    case Fault::feedback_invalid: return "feedback_invalid";
    case Fault::non_finite_output: return "non_finite_output";
  }
  return "unknown";
}

Axis::Axis(hal::Drive& drive) noexcept : drive_(drive) { configure(AxisParams{}); }

ParamError Axis::configure(const AxisParams& p) noexcept {
  const ParamError e = validate(p);
  if (e != ParamError::ok) return e;
  stop_identification(IdentAbort::reconfigured);  // it planned with the old scale, rate and limits
  params_ = p;
  law_.metres_per_count = p.metres_per_count;
  law_.gains = p.gains;
  law_.target_band_counts = p.target_band_counts;
  compensator_.configure(p.compensator, p.control_rate_hz);
  law_.u_zero_band = p.u_zero_band;
  law_.torque_limit = p.torque_limit;
  estimator_.configure(p.velocity, p.metres_per_count * p.control_rate_hz);
  return ParamError::ok;
}

bool Axis::enable() noexcept {
  if (state_ == AxisState::fault) return false;
  stop_identification(IdentAbort::commanded);
  if (state_ != AxisState::enabled) {
    hold_on_next_tick_ = true;
    compensator_.reset();
  }
  state_ = AxisState::enabled;
  return true;
}

void Axis::disable() noexcept {
  stop_identification(IdentAbort::commanded);
  if (state_ != AxisState::fault) state_ = AxisState::disabled;
}

bool Axis::start_identification(const IdentificationConfig& cfg) noexcept {
  if (state_ == AxisState::fault) {
    identifier_.refuse(IdentAbort::axis_fault);
    return false;
  }
  if (!identifier_.start(cfg, params_)) {
    if (state_ == AxisState::identifying) state_ = AxisState::disabled;
    return false;
  }
  state_ = AxisState::identifying;
  return true;
}

void Axis::abort_identification() noexcept { stop_identification(IdentAbort::commanded); }

void Axis::stop_identification(IdentAbort reason) noexcept {
  if (state_ != AxisState::identifying) return;
  identifier_.abort(reason);
  state_ = AxisState::disabled;
  drive_.command_torque(0.0F);
}

void Axis::clear_fault() noexcept {
  if (state_ != AxisState::fault) return;
  fault_ = Fault::none;
  state_ = AxisState::disabled;
  estimator_.reset();
}

ParamError Axis::set_target_m(float target_m) noexcept {
  if (!std::isfinite(target_m)) return ParamError::target;
  const float counts = std::nearbyint(target_m / params_.metres_per_count);
  // 2^31 is exactly representable; the largest float below it converts safely.
  if (!(counts > -2147483648.0F && counts < 2147483648.0F)) return ParamError::target;
  set_target_counts(static_cast<std::int32_t>(counts));
  return ParamError::ok;
}

void Axis::enter_fault(Fault f) noexcept {
  state_ = AxisState::fault;
  fault_ = f;
  drive_.command_torque(0.0F);
}

void Axis::tick() noexcept {
  const hal::Feedback fb = drive_.read_feedback();
  telemetry_.tick++;
  if (!fb.valid) {
    if (state_ == AxisState::identifying) identifier_.abort(IdentAbort::feedback_invalid);
    enter_fault(Fault::feedback_invalid);
    estimator_.reset();
    telemetry_.law = {};
    return;
  }
  telemetry_.position_counts = fb.position_counts;

  // Velocity estimate (tracked also while disabled, so enabling starts from a true estimate).
  control::VelocityEstimate<float> v = estimator_.update(fb.position_counts);
  if (params_.velocity_source == VelocitySource::drive && fb.velocity_valid) {
    v.velocity_mps = fb.velocity_mps;
    v.sign = control::sign_with_band(fb.velocity_mps, params_.velocity_zero_band_mps);
  }
  telemetry_.velocity_mps = v.velocity_mps;
  telemetry_.v_sign = v.sign;

  if (state_ == AxisState::identifying) {
    // The identifier limits its command to min(its maximum, torque_limit) and checks it is finite.
    const float c = identifier_.step(fb.position_counts);
    telemetry_.target_counts = target_counts_;
    telemetry_.law = {};
    telemetry_.law.u_c = c;
    if (!identifier_.running()) state_ = AxisState::disabled;  // done or aborted: c is 0
    drive_.command_torque(c);
    return;
  }
  if (state_ != AxisState::enabled) {
    drive_.command_torque(0.0F);
    telemetry_.target_counts = target_counts_;
    telemetry_.law = {};
    return;
  }
  if (hold_on_next_tick_) {
    target_counts_ = fb.position_counts;
    hold_on_next_tick_ = false;
  }
  telemetry_.target_counts = target_counts_;

  // Error in 64 bits, saturated to 32: targets and positions near the count range's ends must not wrap.
  std::int64_t e64 = static_cast<std::int64_t>(target_counts_) - fb.position_counts;
  if (e64 > std::numeric_limits<std::int32_t>::max()) e64 = std::numeric_limits<std::int32_t>::max();
  if (e64 < std::numeric_limits<std::int32_t>::min()) e64 = std::numeric_limits<std::int32_t>::min();

  const LawOutput<float> out = control_law(law_, compensator_, static_cast<std::int32_t>(e64), v);
  telemetry_.law = out;
  if (!std::isfinite(out.u_c)) {
    enter_fault(Fault::non_finite_output);
    return;
  }
  drive_.command_torque(out.u_c);
}

}  // namespace firmware::axis
