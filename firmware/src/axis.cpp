#include "firmware/axis/axis.hpp"

#include <cmath>
#include <limits>
#include <type_traits>

namespace firmware::axis {

const char* to_string(AxisState s) noexcept {
  switch (s) {
    case AxisState::disabled: return "disabled";
    case AxisState::enabled: return "enabled";
    case AxisState::fault: return "fault";
    case AxisState::identifying: return "identifying";
    case AxisState::enabling: return "enabling";
  }
  return "unknown";
}

const char* to_string(Fault f) noexcept {
  switch (f) {
    case Fault::none: return "none";
    case Fault::feedback_invalid: return "feedback_invalid";
    case Fault::non_finite_output: return "non_finite_output";
    case Fault::host_timeout: return "host_timeout";
    case Fault::drive_reported: return "drive_reported";
    case Fault::drive_heartbeat_lost: return "drive_heartbeat_lost";
    case Fault::drive_feedback_timeout: return "drive_feedback_timeout";
    case Fault::drive_boot_failed: return "drive_boot_failed";
    case Fault::drive_bus_off: return "drive_bus_off";
    case Fault::drive_enable_timeout: return "drive_enable_timeout";
    case Fault::drive_state_lost: return "drive_state_lost";
    case Fault::following_error: return "following_error";
    case Fault::stall: return "stall";
    case Fault::encoder_glitch: return "encoder_glitch";
    case Fault::stream_timeout: return "stream_timeout";
  }
  return "unknown";
}

Fault fault_of(hal::DriveFault f) noexcept {
  switch (f) {
    case hal::DriveFault::none: return Fault::none;
    case hal::DriveFault::drive_reported: return Fault::drive_reported;
    case hal::DriveFault::heartbeat_lost: return Fault::drive_heartbeat_lost;
    case hal::DriveFault::feedback_timeout: return Fault::drive_feedback_timeout;
    case hal::DriveFault::boot_failed: return Fault::drive_boot_failed;
    case hal::DriveFault::bus_off: return Fault::drive_bus_off;
    case hal::DriveFault::enable_timeout: return Fault::drive_enable_timeout;
    case hal::DriveFault::state_lost: return Fault::drive_state_lost;
  }
  return Fault::drive_reported;  // an unknown drive fault is still a fault
}

template <typename N>
BasicAxis<N>::BasicAxis(hal::Drive& drive) noexcept : drive_(drive) {
  configure(AxisParams{});
}

namespace {

// The law's velocity unit in ticks: counts per velocity window, or counts per tick with the observer.
float velocity_unit_ticks(const AxisParams& p) noexcept {
  return p.velocity_source == VelocitySource::observer ? 1.0F : static_cast<float>(p.velocity.window_ticks);
}

// The fixed-point formats' ranges (fixed.hpp): gains in Q7.24, forces in Q15.16. float has no such limit.
template <typename N>
bool fits_number_type(const AxisParams& p) noexcept {
  if constexpr (std::is_same_v<N, control::FloatNumeric>) {
    return true;
  } else {
    const float window = velocity_unit_ticks(p);
    const float kp = p.gains.kp * p.metres_per_count;
    const float kd = p.gains.kd * p.metres_per_count * p.control_rate_hz / window;
    const auto& c = p.compensator;
    const float kv_ff = p.feedforward.viscous_Nspm * p.metres_per_count * p.control_rate_hz / window;
    const float ka_ff = p.feedforward.inertia_kg * p.metres_per_count * p.control_rate_hz * p.control_rate_hz;
    if (p.feedforward.enabled && !(kv_ff < 127.0F && ka_ff < 127.0F)) return false;
    float largest_force = p.torque_limit;
    for (float f : {c.conventional_f_pos, c.conventional_f_neg, c.fo_pos, c.fo_neg, c.fu_pos, c.fu_neg, p.u_zero_band,
                    c.breakaway_margin_N, c.breakaway_backoff_N, c.breakaway_ceiling_ratio * c.fo_pos,
                    c.breakaway_ceiling_ratio * c.fo_neg, c.conventional_f_pos + p.feedforward.sliding_bracket_N,
                    c.conventional_f_neg + p.feedforward.sliding_bracket_N}) {
      if (f > largest_force) largest_force = f;
    }
    const auto& t = p.friction_table;
    if (t.enabled) {  // validated: cells in range. The table's f_o and the ramp's top above it must fit too.
      for (int i = 0; i <= t.cells; ++i) {
        const auto k = static_cast<std::size_t>(i);
        for (float f : {t.fs_pos_N[k], t.fs_neg_N[k], t.fc_pos_N[k], t.fc_neg_N[k]}) {
          const float top = (f + t.margin_N) * c.breakaway_ceiling_ratio;
          if (top > largest_force) largest_force = top;
        }
      }
    }
    return kp < 127.0F && kd < 127.0F && largest_force < 32000.0F;
  }
}

}  // namespace

template <typename N>
ParamError BasicAxis<N>::prepare(const AxisParams& requested, Prepared& out) const noexcept {
  // The certificate must hold for the delay the backend really adds (docs/cia402.md): never for less.
  AxisParams p = requested;
  const int backend_delay = drive_.transport_delay_ticks();
  // Only a delay in range is raised: a negative one raised to the backend's would be accepted here while validate()
  // refuses it (found by tests/fuzz/fuzz_params).
  if (p.stability.delay_ticks >= 0 && p.stability.delay_ticks < backend_delay) p.stability.delay_ticks = backend_delay;
  const ParamError e = validate(p);
  if (e != ParamError::ok) return e;
  if (!fits_number_type<N>(p)) return ParamError::fixed_range;
  out.params = p;
  // The law in counts and counts per velocity window (control_law.hpp): scale the SI gains once, here.
  const float window = velocity_unit_ticks(p);
  out.law.kp_per_count = N::gain(p.gains.kp * p.metres_per_count);
  out.law.kd_per_cpw = N::gain(p.gains.kd * p.metres_per_count * p.control_rate_hz / window);
  out.law.target_band_counts = p.target_band_counts;
  out.law.u_zero_band = N::value(p.u_zero_band);
  out.law.neg_u_zero_band = N::value(-p.u_zero_band);
  out.law.torque_limit = N::value(p.torque_limit);
  out.law.neg_torque_limit = N::value(-p.torque_limit);
  out.cpw_to_mps = p.metres_per_count * p.control_rate_hz / window;
  // Feed-forward (feedforward.hpp): the model's force per reference velocity and acceleration, in the law's units.
  out.feedforward = p.feedforward.enabled;
  out.law.kv_ff_per_cpw = N::gain(p.feedforward.viscous_Nspm * p.metres_per_count * p.control_rate_hz / window);
  out.law.ka_ff_per_cpt2 =
      N::gain(p.feedforward.inertia_kg * p.metres_per_count * p.control_rate_hz * p.control_rate_hz);
  out.law.ff_sign_source = p.feedforward.sign_source;
  {
    const auto& f = p.feedforward;
    const auto& k = p.compensator;
    const auto below = [](float fhat, float m) { return fhat > m ? fhat - m : 0.0F; };
    out.law.slide_on = f.enabled && f.sliding_bracket_N > 0.0F;
    out.law.slide_speed_cpw = N::value(f.sliding_speed_mps / out.cpw_to_mps);
    out.law.slide_fo_pos = N::value(k.conventional_f_pos + f.sliding_bracket_N);
    out.law.slide_fu_pos = N::value(below(k.conventional_f_pos, f.sliding_bracket_N));
    out.law.slide_fo_neg = N::value(k.conventional_f_neg + f.sliding_bracket_N);
    out.law.slide_fu_neg = N::value(below(k.conventional_f_neg, f.sliding_bracket_N));
  }
  out.cps_to_cpw = window / p.control_rate_hz;
  out.cps2_to_cpt2 = 1.0F / (p.control_rate_hz * p.control_rate_hz);
  out.compensator.configure(p.compensator, p.control_rate_hz, 1.0F / out.cpw_to_mps, p.stability.delay_ticks,
                            p.friction_table.enabled ? p.friction_table.margin_N : -1.0F, p.friction_table.fu_fraction);
  out.delayed = out.compensator.delayed();
  // The momentum balance of the on-line Coulomb estimate in command units (Kt = 1: N), with the backend's real delay.
  const float mpc_over_kt = p.metres_per_count / p.plant.Kt;
  out.coulomb.configure(p.plant.B_Nspm * mpc_over_kt * p.control_rate_hz,
                        0.5F * p.plant.J_kg * mpc_over_kt * p.control_rate_hz * p.control_rate_hz, backend_delay);
  if (p.velocity_source == VelocitySource::observer) {
    // validate() has checked that the gain exists (tracking index in range, the doubling converged).
    const control::ObserverGains g = control::observer_gains(
        control::tracking_index(static_cast<double>(p.observer.accel_noise_mps2),
                                static_cast<double>(p.metres_per_count), static_cast<double>(p.control_rate_hz)));
    out.observer_alpha = N::gain(static_cast<float>(g.alpha));
    out.observer_beta = N::gain(static_cast<float>(g.beta));
    out.observer_zero_band = N::value(p.observer.zero_band_mps / out.cpw_to_mps);
    out.observer_neg_zero_band = N::value(-p.observer.zero_band_mps / out.cpw_to_mps);
  }
  // The fault times in whole ticks, never shorter than asked.
  const auto ticks_of = [&p](std::int32_t ms) {
    return static_cast<std::int32_t>(std::ceil(static_cast<float>(ms) * p.control_rate_hz / 1000.0F));
  };
  out.faults.following_error_limit_counts = p.faults.following_error_limit_counts;
  out.faults.following_error_ticks = ticks_of(p.faults.following_error_time_ms);
  out.faults.stall_ticks = ticks_of(p.faults.stall_time_ms);
  out.faults.max_counts_per_tick = p.faults.max_counts_per_tick;
  return ParamError::ok;
}

template <typename N>
void BasicAxis<N>::apply(const Prepared& c) noexcept {
  stop_identification(IdentAbort::reconfigured);  // it planned with the old scale, rate and limits
  params_ = c.params;
  law_ = c.law;
  cpw_to_mps_ = c.cpw_to_mps;
  velocity_to_mps_raw_ = N::raw_scale(c.cpw_to_mps);
  compensator_ = c.compensator;  // configured and reset by prepare(): no state of the old law carries over
  coulomb_ = c.coulomb;
  coulomb_online_ = c.compensator.coulomb_online();
  delayed_ = c.delayed;
  table_on_ = c.params.friction_table.enabled;
  table_lo_ = std::numeric_limits<std::int32_t>::max();  // read at the first closed-loop tick
  table_hi_ = std::numeric_limits<std::int32_t>::min();
  feedforward_ = c.feedforward;
  delayed_point_ = delayed_ && !feedforward_;
  cps_to_cpw_ = c.cps_to_cpw;
  cps2_to_cpt2_ = c.cps2_to_cpt2;
  ref_ = {};
  fault_ticks_ = c.faults;
  following_error_ = {};
  stall_ = {};
  estimator_.configure(c.params.velocity);
  observer_.configure(c.observer_alpha, c.observer_beta);
  use_observer_ = c.params.velocity_source == VelocitySource::observer;
  observer_sign_ = use_observer_ && c.params.observer.sign_from_observer;
  // The count difference over one tick is the observer's count change: its sign needs no estimator of its own.
  observer_delta_sign_ = use_observer_ && !observer_sign_ && c.params.velocity.window_ticks == 1;
  observer_zero_band_ = c.observer_zero_band;
  observer_neg_zero_band_ = c.observer_neg_zero_band;
}

template <typename N>
ParamError BasicAxis<N>::configure(const AxisParams& p) noexcept {
  Prepared c;
  const ParamError e = prepare(p, c);
  if (e == ParamError::ok) apply(c);
  return e;
}

template <typename N>
bool BasicAxis<N>::enable() noexcept {
  if (state_ == AxisState::fault) return false;
  stop_identification(IdentAbort::commanded);
  if (state_ == AxisState::enabled || state_ == AxisState::enabling) return true;
  hold_on_next_tick_ = true;
  ref_ = {};  // the hold has no reference velocity
  compensator_.reset();
  coulomb_.reset();  // the loop was open: no slide continues across it
  following_error_ = {};
  stall_ = {};
  drive_.enable();
  state_ = drive_.status().state == hal::DriveState::enabled ? AxisState::enabled : AxisState::enabling;
  return true;
}

template <typename N>
void BasicAxis<N>::disable() noexcept {
  stop_identification(IdentAbort::commanded);
  if (state_ != AxisState::fault) state_ = AxisState::disabled;
  drive_.command_torque(0.0F);  // at once, as a fault does: not the last tick's command for one more period
  drive_.disable();
}

template <typename N>
bool BasicAxis<N>::start_identification(const IdentificationConfig& cfg) noexcept {
  if (state_ == AxisState::fault) {
    identifier_.refuse(IdentAbort::axis_fault);
    return false;
  }
  if (drive_.status().state != hal::DriveState::enabled) {
    identifier_.refuse(IdentAbort::drive_not_enabled);  // enable the axis first: the drive's power stage must be on
    return false;
  }
  stop_identification(IdentAbort::commanded);  // a running pass (or identification) ends: the axis is disabled
  mapping_ = false;
  if (!identifier_.start(cfg, params_)) return false;
  state_ = AxisState::identifying;
  return true;
}

template <typename N>
bool BasicAxis<N>::start_friction_map(const FrictionMapConfig& cfg) noexcept {
  if (state_ == AxisState::fault) {
    mapper_.refuse(IdentAbort::axis_fault);
    return false;
  }
  if (drive_.status().state != hal::DriveState::enabled) {
    mapper_.refuse(IdentAbort::drive_not_enabled);
    return false;
  }
  stop_identification(IdentAbort::commanded);
  if (!mapper_.start(cfg, params_, telemetry_.position_counts)) return false;
  mapping_ = true;
  state_ = AxisState::identifying;
  return true;
}

template <typename N>
void BasicAxis<N>::abort_running(IdentAbort reason) noexcept {
  if (mapping_) {
    mapper_.abort(reason);
  } else {
    identifier_.abort(reason);
  }
}

template <typename N>
void BasicAxis<N>::abort_identification() noexcept {
  stop_identification(IdentAbort::commanded);
}

template <typename N>
void BasicAxis<N>::stop_identification(IdentAbort reason) noexcept {
  if (state_ != AxisState::identifying) return;
  abort_running(reason);
  state_ = AxisState::disabled;
  drive_.command_torque(0.0F);
}

template <typename N>
void BasicAxis<N>::clear_fault() noexcept {
  if (state_ != AxisState::fault) return;
  fault_ = Fault::none;
  state_ = AxisState::disabled;
  estimator_.reset();
  observer_.reset();
  have_last_position_ = false;  // a glitch that faulted the axis is not compared against again
  drive_.reset_fault();
}

template <typename N>
void BasicAxis<N>::raise_fault(Fault f) noexcept {
  stop_identification(IdentAbort::commanded);
  enter_fault(f);
}

template <typename N>
ParamError BasicAxis<N>::set_target_m(float target_m) noexcept {
  if (!std::isfinite(target_m)) return ParamError::target;
  const float counts = std::nearbyint(target_m / params_.metres_per_count);
  // 2^31 is exactly representable; the largest float below it converts safely.
  if (!(counts > -2147483648.0F && counts < 2147483648.0F)) return ParamError::target;
  set_target_counts(static_cast<std::int32_t>(counts));
  return ParamError::ok;
}

template <typename N>
void BasicAxis<N>::enter_fault(Fault f) noexcept {
  state_ = AxisState::fault;
  fault_ = f;
  coulomb_.reset();
  drive_.command_torque(0.0F);
  drive_.disable();  // power stage off; a drive-side fault has already taken the master's configured reaction
}

template <typename N>
void BasicAxis<N>::tick() noexcept {
  const hal::Feedback fb = drive_.read_feedback();
  const hal::DriveStatus ds = drive_.status();
  telemetry_.tick++;
  if (state_ != AxisState::fault) telemetry_.drive = ds;
  if (ds.state == hal::DriveState::fault && state_ != AxisState::fault) {
    if (state_ == AxisState::identifying) abort_running(IdentAbort::axis_fault);
    enter_fault(fault_of(ds.fault));
    telemetry_.law = {};
    if (fb.valid) telemetry_.position_counts = fb.position_counts;
    return;
  }
  // A drive that is still booting, or that has booted but sent no sample yet (the MCU's tick reads before its first
  // SYNC), has nothing to run on: wait (an enable() waits with it), commanding 0. The drive's own feedback timeout
  // faults it if the samples never come.
  if (ds.state == hal::DriveState::not_ready) awaiting_sample_ = true;
  if (fb.valid) awaiting_sample_ = false;
  const bool booting = awaiting_sample_ &&
                       (state_ == AxisState::disabled || state_ == AxisState::enabling || state_ == AxisState::fault);
  if (!fb.valid && booting) {
    drive_.command_torque(0.0F);
    estimator_.reset();
    observer_.reset();
    have_last_position_ = false;
    telemetry_.law = {};
    return;
  }
  if (!fb.valid) {
    if (state_ == AxisState::identifying) abort_running(IdentAbort::feedback_invalid);
    enter_fault(Fault::feedback_invalid);
    estimator_.reset();
    observer_.reset();
    have_last_position_ = false;
    telemetry_.law = {};
    return;
  }
  telemetry_.position_counts = fb.position_counts;

  // Encoder glitch: a jump between two consecutive samples that no motion of the plant makes in one tick. Checked
  // where the axis acts on the position (enabled, identifying); while disabled or enabling a jump (a drive that
  // re-homes or reports its absolute position after boot) only re-bases the estimate.
  // In 32 bits (the tick's budget): the difference modulo 2^32 is the true one for any jump below 2^31 counts, and
  // |jump| > max reads as (jump + max) mod 2^32 > 2 max, with max <= 1e9 (validated).
  const auto max_jump = static_cast<std::uint32_t>(fault_ticks_.max_counts_per_tick);
  const std::uint32_t jump_plus_max =
      static_cast<std::uint32_t>(fb.position_counts) - static_cast<std::uint32_t>(last_position_counts_) + max_jump;
  const bool glitch = have_last_position_ && max_jump > 0 && jump_plus_max > 2U * max_jump;
  last_position_counts_ = fb.position_counts;
  have_last_position_ = true;
  if (glitch && (state_ == AxisState::enabled || state_ == AxisState::identifying)) {
    if (state_ == AxisState::identifying) abort_running(IdentAbort::axis_fault);
    enter_fault(Fault::encoder_glitch);
    estimator_.reset();
    observer_.reset();
    telemetry_.law = {};
    return;
  }
  if (glitch) observer_.reset();  // disabled or enabling: a re-based count starts the observer afresh

  // Velocity estimate (tracked also while disabled, so enabling starts from a true estimate), in counts per window
  // (per tick with the observer). With the observer the count difference runs only for a sign over a longer window.
  V velocity;
  int v_sign;
  if (use_observer_) {
    velocity = observer_.update(fb.position_counts);
    if (observer_sign_) {
      v_sign = control::sign_with_band(velocity, observer_zero_band_, observer_neg_zero_band_);
    } else {
      // The count difference's sign, and its "v = 0" is a zero velocity for the PD too, as the count difference's
      // own estimate is: the observer's decaying tail after a stop does not reach the law while stuck.
      v_sign = observer_delta_sign_
                   ? control::sign_with_band<std::int32_t>(observer_.delta_counts(), params_.velocity.zero_band_counts)
                   : estimator_.update(fb.position_counts).sign;
      if (v_sign == 0) velocity = V(0);
    }
  } else {
    const control::CountVelocity cv = estimator_.update(fb.position_counts);
    velocity = N::from_counts(cv.delta_counts);
    v_sign = cv.sign;
    if (params_.velocity_source == VelocitySource::drive && fb.velocity_valid) {
      velocity = N::value(fb.velocity_mps / cpw_to_mps_);
      v_sign = control::sign_with_band(fb.velocity_mps, params_.velocity_zero_band_mps);
    }
  }
  telemetry_.velocity_mps = N::scaled(velocity, velocity_to_mps_raw_);
  telemetry_.v_sign = v_sign;

  if (state_ == AxisState::identifying && ds.state != hal::DriveState::enabled) {
    stop_identification(IdentAbort::drive_not_enabled);
    telemetry_.law = {};
    return;
  }
  if (state_ == AxisState::identifying) {
    // The identifier limits its command to min(its maximum, torque_limit) and checks it is finite.
    const float c = mapping_ ? mapper_.step(fb.position_counts) : identifier_.step(fb.position_counts);
    telemetry_.target_counts = target_counts_;
    telemetry_.law = {};
    telemetry_.law.u_c = c;
    if (!(mapping_ ? mapper_.running() : identifier_.running())) state_ = AxisState::disabled;  // done or aborted: 0
    drive_.command_torque(c);
    return;
  }
  // Enabling: wait for the drive's enable sequence; then hold where the drive reports the axis (below).
  if (state_ == AxisState::enabling && ds.state == hal::DriveState::enabled) state_ = AxisState::enabled;
  if (state_ == AxisState::enabled && ds.state != hal::DriveState::enabled) {
    enter_fault(Fault::drive_state_lost);  // the drive stopped applying commands without a fault of its own
    telemetry_.law = {};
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

  // The error saturated to 32 bits: targets and positions near the count range's ends must not wrap. On overflow the
  // true difference has the target's sign.
  std::int32_t e;
  if (__builtin_sub_overflow(target_counts_, fb.position_counts, &e)) [[unlikely]] {
    e = target_counts_ >= 0 ? std::numeric_limits<std::int32_t>::max() : std::numeric_limits<std::int32_t>::min();
  }

  // Following error (as a drive's 0x6065/0x6066): before the law, so that the tick that trips commands 0.
  const std::int32_t fe_limit = fault_ticks_.following_error_limit_counts;
  const auto fe_limit_u = static_cast<std::uint32_t>(fe_limit);  // <= 1e9 (validated): the same trick as above
  const bool over = fe_limit > 0 && static_cast<std::uint32_t>(e) + fe_limit_u > 2U * fe_limit_u;
  if (following_error_.update(over, fault_ticks_.following_error_ticks)) {
    enter_fault(Fault::following_error);
    telemetry_.law = {};
    return;
  }

  // d >= 1 with proposed-sampled (configure): the delayed law, its own entry point, so that the delay-0 law keeps its
  // code. Each path ends in the same command step, so that the law's output stays in registers on either.
  const auto command = [this, v_sign](const LawOutput<V>& out) {
    telemetry_.law = {N::to_float(out.u), N::to_float(out.u_f), N::to_float(out.u_c), out.u_sign, out.saturated};
    if constexpr (!std::is_same_v<N, control::FixedNumeric>) {  // fixed point saturates: always finite
      if (!std::isfinite(telemetry_.law.u_c)) {
        enter_fault(Fault::non_finite_output);
        return;
      }
    }
    // Stall: full command and no motion. Position is all hal::Feedback has, so a frozen encoder under full command is
    // the same observable, and calls for the same reaction.
    const std::int32_t stall_ticks = fault_ticks_.stall_ticks;
    if (stall_.update(stall_ticks > 0 && out.saturated && v_sign == 0, stall_ticks)) {
      enter_fault(Fault::stall);
      telemetry_.law.u_c = 0.0F;  // what the drive got
      return;
    }
    drive_.command_torque(telemetry_.law.u_c);
    // After the command: the on-line Coulomb bound (9/10) acts from the next tick on.
  };
  // The friction table (9/10): read again once the position has left the window of the last reading.
  if (table_on_ && (fb.position_counts < table_lo_ || fb.position_counts > table_hi_)) [[unlikely]] {
    refresh_table(fb.position_counts);
  }
  // One test on the CAN path (delayed, no feed-forward), two on the others.
  if (delayed_point_) [[unlikely]] {
    command(control_law_delayed(law_, compensator_, e, velocity, v_sign));
  } else if (feedforward_) [[unlikely]] {  // tracking (feedforward.hpp): out of line, the point-to-point law unchanged
    command(feedforward_law(e, velocity, v_sign));
  } else {
    command(control_law(law_, compensator_, e, velocity, v_sign));
  }
  // After the command, with it as the drive got it: the on-line Coulomb bound (9/10) acts from the next tick on. A
  // tick that faulted instead reset the estimator (enter_fault): the sample it takes here only primes it again, and
  // enable() resets it once more.
  if (coulomb_online_ && coulomb_.update(telemetry_.position_counts, telemetry_.law.u_c)) [[unlikely]] {
    const control::CoulombEstimate& est = coulomb_.estimate();
    // rare: once per slide, out of line. With the table, the bound scales its shape: its mean over the slide.
    compensator_.bound_fu(
        est,
        table_on_ ? control::mean_fc(params_.friction_table, est.direction, est.from_counts, est.to_counts) : 0.0F);
  }
}

template <typename N>
void BasicAxis<N>::refresh_table(std::int32_t position_counts) noexcept {
  const auto& t = params_.friction_table;
  compensator_.set_table(control::friction_at(t, position_counts));
  const std::int32_t w = control::table_window_counts(t, position_counts, kTableTolerance_N);
  const std::int64_t lo = std::int64_t{position_counts} - w;
  const std::int64_t hi = std::int64_t{position_counts} + w;
  table_lo_ = lo < std::numeric_limits<std::int32_t>::min() ? std::numeric_limits<std::int32_t>::min()
                                                            : static_cast<std::int32_t>(lo);
  table_hi_ = hi > std::numeric_limits<std::int32_t>::max() ? std::numeric_limits<std::int32_t>::max()
                                                            : static_cast<std::int32_t>(hi);
}

// The two instantiations: the firmware image uses DefaultNumeric (build option AXIS_NUMERIC), axis-sim either.
template class BasicAxis<control::FloatNumeric>;
template class BasicAxis<control::FixedNumeric>;

}  // namespace firmware::axis
