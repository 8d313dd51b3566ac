#include "firmware/axis/identification.hpp"

#include <cmath>
#include <cstdint>

#include "firmware/axis/run_checks.hpp"

namespace firmware::axis {
namespace {

using detail::in_range;
using detail::ticks_of;

// a - b in 64 bits, saturated to 32: positions near the ends of the count range must not wrap.
std::int32_t diff_counts(std::int32_t a, std::int32_t b) noexcept {
  std::int64_t d = static_cast<std::int64_t>(a) - b;
  if (d > INT32_MAX) d = INT32_MAX;
  if (d < INT32_MIN) d = INT32_MIN;
  return static_cast<std::int32_t>(d);
}

bool config_ok(const IdentificationConfig& c) noexcept {
  if (!in_range(c.ramp_rate_Nps, 1e-6F, 1e6F) || c.motion_threshold_counts < 1 || c.motion_threshold_counts > 1000000 ||
      !in_range(c.breakaway_lag_s, 0.0F, 10.0F) || !in_range(c.rest_time_s, 1e-6F, 100.0F)) {
    return false;
  }
  if (c.speed_count < 2 || c.speed_count > IdentificationConfig::kMaxSpeeds || c.repeats < 1 ||
      c.repeats > IdentificationConfig::kMaxRepeats) {
    return false;
  }
  bool distinct = false;
  for (int i = 0; i < c.speed_count; ++i) {
    const float v = c.speeds_mps[static_cast<std::size_t>(i)];
    if (!in_range(v, 1e-9F, 100.0F)) return false;
    if (v != c.speeds_mps[0]) distinct = true;
  }
  if (!distinct) return false;  // the line F = fc + B*v needs two speeds
  if (!in_range(c.accel_mps2, 1e-6F, 1e6F) || !in_range(c.settle_time_s, 0.0F, 100.0F) ||
      !in_range(c.settle_band, 1e-6F, 1.0F) || !in_range(c.min_measure_s, 1e-6F, 100.0F) ||
      !in_range(c.velocity_loop_scale, 1e-6F, 100.0F) || !in_range(c.velocity_window_s, 0.0F, 1.0F)) {
    return false;
  }
  if (c.breakaway_repeats < 1 || c.breakaway_repeats > IdentificationConfig::kMaxBreakaways ||
      !in_range(c.breakaway_preload, 0.0F, 0.99F) || c.ls_window_ticks < 2 || c.ls_window_ticks > 200 ||
      !in_range(c.ls_min_speed_fraction, 0.05F, 1.0F) || !in_range(c.excitation_fraction, 0.0F, 0.5F) ||
      !in_range(c.excitation_hz, 0.01F, 100.0F) || !in_range(c.stribeck_velocity_max_mps, 1e-6F, 10.0F) ||
      !in_range(c.resonance_tone_N, 0.0F, 1e3F) || !in_range(c.resonance_min_speed_mps, 0.0F, 100.0F) ||
      c.resonance_segments < 2 || c.resonance_segments > 8 || c.resonance_segments % 2 != 0) {
    return false;
  }
  if (!in_range(c.travel_window_m, 1e-9F, 1e3F) || !in_range(c.brake_margin_m, 1e-12F, c.travel_window_m) ||
      !in_range(c.max_command, 1e-6F, 1e6F) || !in_range(c.phase_timeout_s, 1e-3F, 1e4F)) {
    return false;
  }
  return in_range(c.margin_o, 0.0F, 10.0F) && in_range(c.margin_u, 0.0F, 0.99F);
}

}  // namespace

const char* to_string(IdentStatus s) noexcept {
  switch (s) {
    case IdentStatus::idle: return "idle";
    case IdentStatus::running: return "running";
    case IdentStatus::done: return "done";
    case IdentStatus::aborted: return "aborted";
  }
  return "unknown";
}

const char* to_string(IdentPhase p) noexcept {
  switch (p) {
    case IdentPhase::idle: return "idle";
    case IdentPhase::breakaway_pos: return "breakaway_pos";
    case IdentPhase::breakaway_neg: return "breakaway_neg";
    case IdentPhase::positioning: return "positioning";
    case IdentPhase::sliding_pos: return "sliding_pos";
    case IdentPhase::sliding_neg: return "sliding_neg";
    case IdentPhase::returning: return "returning";
    case IdentPhase::finished: return "finished";
  }
  return "unknown";
}

const char* to_string(IdentAbort a) noexcept {
  switch (a) {
    case IdentAbort::none: return "none";
    case IdentAbort::commanded: return "commanded";
    case IdentAbort::reconfigured: return "reconfigured";
    case IdentAbort::invalid_config: return "invalid_config";
    case IdentAbort::window_too_small: return "window_too_small";
    case IdentAbort::left_window: return "left_window";
    case IdentAbort::feedback_invalid: return "feedback_invalid";
    case IdentAbort::non_finite: return "non_finite";
    case IdentAbort::no_breakaway: return "no_breakaway";
    case IdentAbort::command_limit: return "command_limit";
    case IdentAbort::timeout: return "timeout";
    case IdentAbort::fit_failed: return "fit_failed";
    case IdentAbort::axis_fault: return "axis_fault";
    case IdentAbort::drive_not_enabled: return "drive_not_enabled";
    case IdentAbort::probe_unsupported: return "probe_unsupported";
  }
  return "unknown";
}

bool Identifier::start(const IdentificationConfig& cfg, const AxisParams& axis) noexcept {
  *this = Identifier{};
  r_.status = IdentStatus::aborted;
  r_.reason = IdentAbort::invalid_config;
  // The axis validated its parameters as a whole (configure()); only what is used here is checked again.
  if (!config_ok(cfg) || !in_range(axis.metres_per_count, 1e-15F, 1e-2F) ||
      !in_range(axis.control_rate_hz, 10.0F, 1e6F) || !in_range(axis.torque_limit, 1e-6F, 1e6F)) {
    return false;
  }
  cfg_ = cfg;
  metres_per_count_ = axis.metres_per_count;
  dt_s_ = 1.0F / axis.control_rate_hz;
  command_limit_ = cfg.max_command < axis.torque_limit ? cfg.max_command : axis.torque_limit;
  torque_limit_ = axis.torque_limit;
  // The axis's PD loop is tuned to its mass: J s^2 + Kd s + Kp. A velocity PI with Kp_v = s*Kd, Ki_v = s^2*Kp has
  // the characteristic polynomial J s^2 + s*Kd s + s^2*Kp: the same damping, poles slower by the factor s.
  kp_v_ = cfg.velocity_loop_scale * axis.gains.kd;
  ki_v_ = cfg.velocity_loop_scale * cfg.velocity_loop_scale * axis.gains.kp;
  if (!(kp_v_ > 0.0F) || !(ki_v_ > 0.0F) || !std::isfinite(kp_v_) || !std::isfinite(ki_v_)) return false;
  const float abort_counts = std::floor((cfg.travel_window_m - cfg.brake_margin_m) / metres_per_count_);
  if (!(abort_counts < 2.0e9F)) return false;
  abort_counts_ = static_cast<std::int32_t>(abort_counts);
  rest_ticks_ = ticks_of(cfg.rest_time_s, axis.control_rate_hz);
  settle_ticks_ = ticks_of(cfg.settle_time_s, axis.control_rate_hz);
  const float window_ticks = std::nearbyint(cfg.velocity_window_s * axis.control_rate_hz);
  velocity_window_ticks_ = window_ticks < 1.0F ? 1 : (window_ticks > 15.0F ? 15 : static_cast<int>(window_ticks));
  timeout_ticks_ = ticks_of(cfg.phase_timeout_s, axis.control_rate_hz);
  breakaway_steps_ = 2 * cfg.breakaway_repeats;
  measured_end_ = breakaway_steps_ + 1 + 2 * cfg.speed_count * cfg.repeats;
  resonance_on_ = cfg.resonance_tone_N > 0.0F;
  if (resonance_on_ && !kResonanceProbeInTick) {
    r_.reason = IdentAbort::probe_unsupported;
    return false;
  }
  if (resonance_on_ && !probe_.configure(cfg.resonance_tone_N, cfg.resonance_base_hz, cfg.resonance_min_hz,
                                         cfg.resonance_max_hz, axis.control_rate_hz)) {
    return false;  // invalid_config
  }
  steps_ = measured_end_ + (resonance_on_ ? cfg.resonance_segments : 0) + 1;
  // The boundary velocities' half-span L: a central difference over +-L ticks attenuates the excitation's velocity
  // swing by sinc(2 pi f L T), which biases J high by (2 pi f L T)^2 / 6 (0.8 % with L = 7 at 5 Hz, 0.07 % with 2);
  // its count quantisation does not bias J, the instruments take it out.
  smooth_ticks_ = 2;
  // The drive's delay, so that a row pairs each tick's motion with the force that caused it.
  delay_ticks_ = axis.stability.delay_ticks < 0 ? 0 : (axis.stability.delay_ticks > 8 ? 8 : axis.stability.delay_ticks);

  // Plan: every measured segment runs from one turn point to the other and averages over the same stretch of
  // travel, the gate: after the fastest speed's acceleration and settling, before its braking. With the same stretch
  // at every speed, friction that varies with position biases fc by its mean over the gate but not the slope B.
  r_.reason = IdentAbort::window_too_small;
  turn_m_ = cfg.travel_window_m - 2.0F * cfg.brake_margin_m;
  if (!(turn_m_ > 0.0F)) return false;
  float pre_m = 0.0F;
  float post_m = 0.0F;
  for (int i = 0; i < cfg.speed_count; ++i) {
    const float v = cfg.speeds_mps[static_cast<std::size_t>(i)];
    const float brake_m = v * v / (2.0F * cfg.accel_mps2);
    if (brake_m + v * cfg.settle_time_s > pre_m) pre_m = brake_m + v * cfg.settle_time_s;
    if (brake_m > post_m) post_m = brake_m;
  }
  // Slack: a move stops up to a loop following error short of its turn point, and breaks away late.
  pre_m += 2.0F * cfg.brake_margin_m;
  post_m += cfg.brake_margin_m;
  if (!(pre_m + post_m < 2.0F * turn_m_)) return false;
  gate_from_counts_ = static_cast<std::int32_t>(std::ceil((pre_m - turn_m_) / metres_per_count_));
  gate_to_counts_ = static_cast<std::int32_t>(std::floor((turn_m_ - post_m) / metres_per_count_));
  for (int i = 0; i < cfg.speed_count; ++i) {
    const float v = cfg.speeds_mps[static_cast<std::size_t>(i)];
    const float gate_m = static_cast<float>(gate_to_counts_ - gate_from_counts_) * metres_per_count_;
    if (!(gate_m >= v * cfg.min_measure_s)) return false;
  }
  r_.status = IdentStatus::running;
  r_.reason = IdentAbort::none;
  r_.phase = IdentPhase::breakaway_pos;
  r_.margin_o = cfg.margin_o;
  r_.margin_u = cfg.margin_u;
  return true;
}

void Identifier::abort(IdentAbort reason) noexcept {
  if (r_.status != IdentStatus::running) return;
  r_.status = IdentStatus::aborted;
  r_.reason = reason;
  command_ = 0.0F;
}

void Identifier::refuse(IdentAbort reason) noexcept {
  *this = Identifier{};
  r_.status = IdentStatus::aborted;
  r_.reason = reason;
}

float Identifier::limit(float command) const noexcept {
  if (command > command_limit_) return command_limit_;
  if (command < -command_limit_) return -command_limit_;
  return command;
}

IdentPhase Identifier::phase_of(int step) const noexcept {
  if (step < breakaway_steps_) return step % 2 == 0 ? IdentPhase::breakaway_pos : IdentPhase::breakaway_neg;
  if (step == breakaway_steps_) return IdentPhase::positioning;
  if (step >= steps_ - 1) return IdentPhase::returning;
  return (step - breakaway_steps_ - 1) % 2 == 0 ? IdentPhase::sliding_pos : IdentPhase::sliding_neg;
}

float Identifier::step(std::int32_t position_counts) noexcept {
  if (r_.status != IdentStatus::running) return 0.0F;
  const float c = step_running(position_counts);
  forces_[static_cast<std::size_t>(head_)] = c;  // what acts from this tick on (after delay_ticks_)
  prev_counts_ = position_counts;
  return c;
}

float Identifier::step_running(std::int32_t position_counts) noexcept {
  ++r_.ticks;
  if (first_tick_) {
    first_tick_ = false;
    start_counts_ = last_counts_ = prev_counts_ = position_counts;
    history_.fill(position_counts);
  }
  const std::int32_t rel = diff_counts(position_counts, start_counts_);
  if (rel < r_.travel_min_counts) r_.travel_min_counts = rel;
  if (rel > r_.travel_max_counts) r_.travel_max_counts = rel;
  head_ = (head_ + 1) & (kHistory - 1);
  history_[static_cast<std::size_t>(head_)] = position_counts;
  if (rel > abort_counts_ || rel < -abort_counts_) {
    abort(IdentAbort::left_window);
    return 0.0F;
  }
  still_ticks_ = position_counts == last_counts_ ? still_ticks_ + 1 : 0;
  last_counts_ = position_counts;
  ++stage_ticks_;

  switch (stage_) {
    case Stage::wait_rest:
      command_ = 0.0F;
      if (still_ticks_ >= rest_ticks_) {
        if (step_ >= steps_) {  // at rest after the last move: the fit, one LU solve per tick
          reg_.begin_solve();
          stage_ = Stage::solving;
          stage_ticks_ = 0;
          return 0.0F;
        }
        begin_step();
      } else if (stage_ticks_ > timeout_ticks_) {
        abort(IdentAbort::timeout);
      }
      break;
    case Stage::solving:
      command_ = 0.0F;
      if (reg_.solve_step()) {
        finish();
        return 0.0F;
      }
      break;
    case Stage::ramp: command_ = step_ramp(rel); break;
    case Stage::move: command_ = step_move(position_counts); break;
  }
  if (r_.status != IdentStatus::running) return 0.0F;
  if (!std::isfinite(command_)) {
    abort(IdentAbort::non_finite);
    return 0.0F;
  }
  r_.phase = phase_of(step_ < steps_ ? step_ : steps_ - 1);
  // Within a step: the ramp's command against the limit, a move's reference against its distance.
  float frac = 0.0F;
  if (stage_ == Stage::ramp) frac = std::fabs(command_) / command_limit_;
  if (stage_ == Stage::move && distance_m_ > 0.0F) frac = x_ref_m_ / distance_m_;
  const float p = (static_cast<float>(step_) + frac) / static_cast<float>(steps_);
  r_.progress = p < 1.0F ? p : 1.0F;
  return command_;
}

void Identifier::begin_step() noexcept {
  stage_ticks_ = 0;
  command_ = 0.0F;
  if (step_ < breakaway_steps_) {
    stage_ = Stage::ramp;
    dir_ = step_ % 2 == 0 ? 1 : -1;
    ramp_from_counts_ = diff_counts(last_counts_, start_counts_);
    // A later ramp of a direction starts from the preload: well below the first break-away force.
    if (step_ >= 2) command_ = static_cast<float>(dir_) * cfg_.breakaway_preload * (dir_ > 0 ? fs_pos_[0] : fs_neg_[0]);
    return;
  }
  // A move from here to a target relative to the start.
  const float here_m = static_cast<float>(diff_counts(last_counts_, start_counts_)) * metres_per_count_;
  float v_min = cfg_.speeds_mps[0];
  for (int i = 1; i < cfg_.speed_count; ++i) {
    const float v = cfg_.speeds_mps[static_cast<std::size_t>(i)];
    if (v < v_min) v_min = v;
  }
  float target_m = 0.0F;
  measured_ = false;
  resonating_ = probing_ = false;
  speed_mps_ = v_min;
  if (step_ == breakaway_steps_) {
    target_m = -turn_m_;
  } else if (step_ >= measured_end_ && step_ < steps_ - 1) {
    // The resonance probe at the fastest speed: on a compliant axis the motor can stick and slip at the slowest.
    resonating_ = true;
    for (int i = 0; i < cfg_.speed_count; ++i) {
      const float v = cfg_.speeds_mps[static_cast<std::size_t>(i)];
      if (v > speed_mps_) speed_mps_ = v;
    }
    target_m = (step_ - measured_end_) % 2 == 0 ? turn_m_ : -turn_m_;
  } else if (step_ < steps_ - 1) {
    const int j = step_ - breakaway_steps_ - 1;
    measured_ = true;
    // The second pass runs the speeds in reverse (A B B A): a friction drifting linearly in time cancels in B.
    const int pass = (j / 2) / cfg_.speed_count;
    int k = (j / 2) % cfg_.speed_count;
    if (pass % 2 == 1) k = cfg_.speed_count - 1 - k;
    speed_mps_ = cfg_.speeds_mps[static_cast<std::size_t>(k)];
    target_m = j % 2 == 0 ? turn_m_ : -turn_m_;
  }
  dir_ = target_m >= here_m ? 1 : -1;
  distance_m_ = static_cast<float>(dir_) * (target_m - here_m);
  const float v = speed_mps_;
  if (measured_ && static_cast<float>(dir_) * here_m > static_cast<float>(gate_from_counts_) * metres_per_count_) {
    abort(IdentAbort::window_too_small);  // the last move stopped so far short of its turn point that it is in the gate
    return;
  }
  stage_ = Stage::move;
  move_from_counts_ = last_counts_;
  x_ref_m_ = 0.0F;
  v_ref_mps_ = 0.0F;
  decelerating_ = false;
  cruising_ = false;
  modulated_ = v > v_min;  // the slowest speed's troughs would reach into the Stribeck region
  // The excitation's peak acceleration within the reference's.
  const float a_peak = cfg_.excitation_fraction * v * 6.2831853F * cfg_.excitation_hz;
  modulation_ =
      a_peak > cfg_.accel_mps2 ? cfg_.excitation_fraction * cfg_.accel_mps2 / a_peak : cfg_.excitation_fraction;
  cruise_ticks_ = 0;
  at_speed_ticks_ = 0;
  averaging_ = false;
  run_open_ = pending_open_ = have_last_ = false;
  const float step_counts = std::floor(cfg_.ls_min_speed_fraction * v * dt_s_ / metres_per_count_);
  min_step_counts_ = step_counts < 1.0F ? 1 : (step_counts > 1.0e6F ? 1000000 : static_cast<std::int32_t>(step_counts));
  const float probe_counts = std::floor(cfg_.resonance_min_speed_mps * dt_s_ / metres_per_count_);
  probe_min_counts_ =
      probe_counts < 1.0F ? 1 : (probe_counts > 1.0e6F ? 1000000 : static_cast<std::int32_t>(probe_counts));
  planned_ticks_ = ticks_of(distance_m_ / v + v / cfg_.accel_mps2, 1.0F / dt_s_);
}

float Identifier::step_ramp(std::int32_t rel_counts) noexcept {
  const std::int32_t moved = diff_counts(rel_counts, ramp_from_counts_);
  if (moved >= cfg_.motion_threshold_counts || moved <= -cfg_.motion_threshold_counts) {
    // command_ is what acted over the last tick; the mass broke away about breakaway_lag_s earlier.
    float fs = std::fabs(command_) - cfg_.ramp_rate_Nps * cfg_.breakaway_lag_s;
    if (fs < 0.0F) fs = 0.0F;
    std::uint8_t& n = dir_ > 0 ? r_.breakaways_pos : r_.breakaways_neg;
    (dir_ > 0 ? fs_pos_ : fs_neg_)[n] = fs;
    ++n;
    // The running mean (the figure so far; finish() adds the interval).
    float sum = 0.0F;
    for (int i = 0; i < n; ++i) sum += (dir_ > 0 ? fs_pos_ : fs_neg_)[static_cast<std::size_t>(i)];
    (dir_ > 0 ? r_.fs_pos_N : r_.fs_neg_N) = sum / static_cast<float>(n);
    ++step_;
    stage_ = Stage::wait_rest;
    stage_ticks_ = 0;
    return 0.0F;
  }
  if (std::fabs(command_) >= command_limit_) {
    abort(IdentAbort::no_breakaway);
    return 0.0F;
  }
  return limit(command_ + static_cast<float>(dir_) * cfg_.ramp_rate_Nps * dt_s_);
}

float Identifier::step_move(std::int32_t pos_counts) noexcept {
  const float a_dt = cfg_.accel_mps2 * dt_s_;
  // Trapezoidal reference: brake when the remaining distance is what braking from v_ref needs.
  if (!decelerating_ &&
      distance_m_ - x_ref_m_ <= v_ref_mps_ * v_ref_mps_ / (2.0F * cfg_.accel_mps2) + v_ref_mps_ * dt_s_) {
    decelerating_ = true;
  }
  const std::int32_t along = dir_ > 0 ? diff_counts(pos_counts, start_counts_) : diff_counts(start_counts_, pos_counts);
  if (measured_) regress(pos_counts);
  if (averaging_ && (decelerating_ || along >= gate_to_counts_)) averaging_ = false;
  if (decelerating_) {
    v_ref_mps_ = v_ref_mps_ > a_dt ? v_ref_mps_ - a_dt : 0.0F;
  } else if (!cruising_) {
    v_ref_mps_ = v_ref_mps_ + a_dt < speed_mps_ ? v_ref_mps_ + a_dt : speed_mps_;
    cruising_ = v_ref_mps_ == speed_mps_;
  } else if (measured_ && modulated_) {  // the excitation
    const float phase = 6.2831853F * cfg_.excitation_hz * static_cast<float>(++cruise_ticks_) * dt_s_;
    v_ref_mps_ = speed_mps_ * (1.0F + modulation_ * std::sin(phase));
  }
  x_ref_m_ += v_ref_mps_ * dt_s_;
  if (x_ref_m_ > distance_m_ || (decelerating_ && v_ref_mps_ == 0.0F)) x_ref_m_ = distance_m_;

  // Velocity PI along dir_; its integral is the position error against the reference, kept exactly in counts.
  const float s = static_cast<float>(dir_);
  const float moved_m = s * static_cast<float>(diff_counts(pos_counts, move_from_counts_)) * metres_per_count_;
  const int n = velocity_window_ticks_;
  const std::int32_t old = history_[static_cast<std::size_t>((head_ - n) & (kHistory - 1))];
  const float v_mps =
      s * static_cast<float>(diff_counts(pos_counts, old)) * metres_per_count_ / (static_cast<float>(n) * dt_s_);
  float excitation = 0.0F;
  if (resonating_) excitation = probe(pos_counts);
  const float command = limit(s * (kp_v_ * (v_ref_mps_ - v_mps) + ki_v_ * (x_ref_m_ - moved_m)) + excitation);

  // Settled: settle_time_s in a row with the measured speed inside the band around the constant reference (the
  // mass may still be stuck, or swinging after its break-away, long after the reference reached its speed).
  const bool in_band = std::fabs(v_mps - v_ref_mps_) <= cfg_.settle_band * speed_mps_;
  at_speed_ticks_ = in_band && cruising_ ? at_speed_ticks_ + 1 : 0;
  if (measured_ && !decelerating_ && !averaging_ && along >= gate_from_counts_ && along < gate_to_counts_) {
    if (at_speed_ticks_ >= settle_ticks_) averaging_ = true;  // normally long before the gate
  }
  if (averaging_) {
    if (command >= command_limit_ || command <= -command_limit_) {
      abort(IdentAbort::command_limit);  // a saturated loop does not hold the speed
      return 0.0F;
    }
  }
  if (x_ref_m_ >= distance_m_) {  // reference arrived: command 0, friction stops the mass within a few um
    if (measured_) reg_.end_batch();
    measured_ = false;
    ++step_;
    stage_ = Stage::wait_rest;
    stage_ticks_ = 0;
    return 0.0F;
  }
  if (stage_ticks_ > planned_ticks_ && stage_ticks_ - planned_ticks_ > timeout_ticks_) abort(IdentAbort::timeout);
  return command;
}

// One tick of the resonance probe: the lock-in pairs this tick's displacement with the force of the last tick while
// the reference cruises and the mass slides (friction a constant force), and the multisine for this tick.
float Identifier::probe(std::int32_t pos_counts) noexcept {
  const std::int32_t dp = diff_counts(pos_counts, prev_counts_);
  const std::int32_t along = dir_ > 0 ? dp : (dp == INT32_MIN ? INT32_MAX : -dp);
  const bool on = cruising_ && !decelerating_;
  // Sliding is all the probe needs (friction then a constant force), above the Stribeck region.
  if (!on || along < probe_min_counts_) {
    // The multisine stopped a slide that a period had begun on: less of it from the next period.
    if (on && probe_.period_open()) probe_.lower_level();
    if (probing_) probe_.discard_period();
    probing_ = on;
    return on ? probe_.excitation() : 0.0F;
  }
  if (probing_) {
    probe_.sample(forces_[static_cast<std::size_t>((head_ - 1 - delay_ticks_) & (kHistory - 1))], dp, delay_ticks_);
  }
  probing_ = true;
  return probe_.excitation();
}

// One tick of the rows. A row between two boundaries B' < B is the work-energy balance of the rigid mass,
//   sum F(j) dp(j) = J (v(B)^2 - v(B')^2) / 2 + B * sum dp(j)^2 / T + fc * |p(B) - p(B')| + sum cogging dp + ...,
// j = B' .. B-1, dp(j) = p(j+1) - p(j), F(j) the force over that tick (sent delay_ticks_ before). In this form a
// position-periodic force (cogging) integrates over distance to nearly nothing, where in a balance of momentum over
// time it would weigh more where it slows the mass, by an amount that depends on the speed, and bias fc and B. The
// velocities are central differences over +-L = smooth_ticks_ ticks: the count quantisation of v is 1 / (2L) counts per
// tick, its bias on J negligible. A tick whose displacement is below min_step_counts_ (sticking, the Stribeck region
// near a stop) ends the run.
void Identifier::regress(std::int32_t pos_counts) noexcept {
  // The reference position in counts, relative to the move's start (x_ref_m_ as of the last tick).
  const double ref = static_cast<double>(dir_) * static_cast<double>(x_ref_m_) / static_cast<double>(metres_per_count_);
  ref_history_[static_cast<std::size_t>(head_)] = ref;
  const std::int32_t dp = diff_counts(pos_counts, prev_counts_);
  const std::int32_t along = dir_ > 0 ? dp : (dp == INT32_MIN ? INT32_MAX : -dp);
  if (along < min_step_counts_) {
    run_open_ = pending_open_ = have_last_ = false;
    return;
  }
  if (!run_open_) {
    run_open_ = true;
    pending_open_ = have_last_ = false;
    run_ticks_ = 0;
    work_ = qr_ = 0.0;
    q_ = 0;
    prev_ref_ = ref;
    return;
  }
  const double F = static_cast<double>(forces_[static_cast<std::size_t>((head_ - 1 - delay_ticks_) & (kHistory - 1))]);
  work_ += F * dp;
  q_ += static_cast<std::int64_t>(dp) * dp;
  qr_ += (ref - prev_ref_) * (ref - prev_ref_);
  prev_ref_ = ref;
  ++run_ticks_;
  const auto L = static_cast<std::uint32_t>(smooth_ticks_);
  const auto M = static_cast<std::uint32_t>(cfg_.ls_window_ticks);
  const auto m = static_cast<double>(metres_per_count_);
  const auto T = static_cast<double>(dt_s_);
  if (pending_open_ && run_ticks_ == pending_tick_ + L) {
    const double v = static_cast<double>(diff_counts(pos_counts, pending_.p_before)) * m / (2.0 * L * T);
    const double vr = (ref - pending_.r_before) * m / (2.0 * L * T);
    const BoundaryValue bv{pending_, v * v, vr * vr};
    pending_open_ = false;
    if (have_last_) {
      const Boundary& a = last_.b;
      const Boundary& b = bv.b;
      const int kb = dir_ > 0 ? MotionRegression::kBPos : MotionRegression::kBNeg;
      const int kc = dir_ > 0 ? MotionRegression::kFcPos : MotionRegression::kFcNeg;
      MotionRegression::Vector phi{};
      MotionRegression::Vector z{};
      phi[MotionRegression::kJ] = 0.5 * (bv.v2 - last_.v2);
      z[MotionRegression::kJ] = 0.5 * (bv.vr2 - last_.vr2);
      phi[kb] = static_cast<double>(b.q - a.q) * m * m / T;
      z[kb] = (b.qr - a.qr) * m * m / T;
      phi[kc] = std::fabs(static_cast<double>(diff_counts(b.p, a.p))) * m;
      z[kc] = std::fabs(b.r - a.r) * m;
      reg_.add(phi, z, (b.work - a.work) * m);
      row_distance_m_ += phi[kc];
    }
    last_ = bv;
    have_last_ = true;
  }
  if (run_ticks_ >= L && (run_ticks_ - L) % M == 0) {
    pending_ = {pos_counts,
                ref,
                history_[static_cast<std::size_t>((head_ - static_cast<int>(L)) & (kHistory - 1))],
                ref_history_[static_cast<std::size_t>((head_ - static_cast<int>(L)) & (kHistory - 1))],
                work_,
                q_,
                qr_};
    pending_tick_ = run_ticks_;
    pending_open_ = true;
  }
}

namespace {

// Mean and 95 % half-width of n break-away forces: Student's t over their spread, plus the systematic part, the
// whole lag correction (the lag is estimated, not measured). n = 1 gives the systematic part only.
void mean_ci(const std::array<float, IdentificationConfig::kMaxBreakaways>& x, int n, float systematic, float& mean,
             float& half) noexcept {
  const MeanInterval m = mean_t95(x.data(), n);
  mean = static_cast<float>(m.mean);
  half = systematic + static_cast<float>(m.half_width);
}

}  // namespace

void Identifier::finish() noexcept {
  // The resonance first: it is reported even when the fit below fails (a compliant axis can starve it of rows).
  if (resonance_on_) {
    const ResonanceProbe::Result rp = probe_.result();
    r_.resonance_found = rp.found;
    r_.resonance_Hz = rp.frequency_Hz;
    r_.resonance_ci_Hz = rp.frequency_ci_Hz;
    r_.resonance_damping = rp.damping_ratio;
    r_.resonance_damping_ci = rp.damping_ci;
    r_.resonance_periods = rp.periods;
    r_.resonance_found_in = rp.found_in;
  }
  const MotionRegression::Fit& f = reg_.fit();
  using R = MotionRegression;
  const auto th = [&](int i) { return static_cast<float>(f.theta[static_cast<std::size_t>(i)]); };
  const auto hw = [&](int i) { return static_cast<float>(f.half_width[static_cast<std::size_t>(i)]); };
  r_.ls_rows = static_cast<std::uint16_t>(f.windows < 65535 ? f.windows : 65535);
  r_.ls_batches = static_cast<std::uint16_t>(f.batches);
  if (!f.ok || !(th(R::kFcPos) > 0.0F) || !(th(R::kFcNeg) > 0.0F) || !(th(R::kJ) > 0.0F)) {
    abort(IdentAbort::fit_failed);
    return;
  }
  r_.J_kg = th(R::kJ);
  r_.fc_pos_N = th(R::kFcPos);
  r_.fc_neg_N = th(R::kFcNeg);
  r_.B_pos_Nspm = th(R::kBPos);
  r_.B_neg_Nspm = th(R::kBNeg);
  r_.B_Nspm = static_cast<float>(f.B);
  const float lag_N = cfg_.ramp_rate_Nps * (cfg_.breakaway_lag_s + dt_s_);
  mean_ci(fs_pos_, r_.breakaways_pos, lag_N, r_.fs_pos_N, r_.fs_pos_ci_N);
  mean_ci(fs_neg_, r_.breakaways_neg, lag_N, r_.fs_neg_N, r_.fs_neg_ci_N);
  // The intervals: the fit's statistical half-width and a systematic allowance for what the rigid model leaves out,
  // combined in quadrature (as GUM combines type A and type B uncertainties). The allowances are the largest errors
  // measured on noise-free plants (`axis-sim identify --benchmark-random 100`, docs/compensation.md): the sampling of
  // the work-energy balance, 0.5 % of J and 0.1 % of fc; and the Stribeck term left at the slowest speed v1 for a
  // Stribeck velocity up to stribeck_velocity_max_mps, (fs - fc) exp(-(v1/vs)^2), which reads as a slope over the
  // speeds v1..v2 (on B) and extrapolates to v = 0 (on fc, times v2 / (v2 - v1)).
  float v1 = cfg_.speeds_mps[0];
  float v2 = v1;
  for (int i = 1; i < cfg_.speed_count; ++i) {
    const float v = cfg_.speeds_mps[static_cast<std::size_t>(i)];
    v1 = v < v1 ? v : v1;
    v2 = v > v2 ? v : v2;
  }
  const float ratio = v1 / cfg_.stribeck_velocity_max_mps;
  const float tail = std::exp(-ratio * ratio);
  const auto quad = [](float a, float b) { return std::sqrt(a * a + b * b); };
  const auto stribeck = [&](float fs, float fc) { return (fs > fc ? fs - fc : 0.0F) * tail; };
  const float str_pos = stribeck(r_.fs_pos_N, r_.fc_pos_N);
  const float str_neg = stribeck(r_.fs_neg_N, r_.fc_neg_N);
  r_.J_ci_kg = quad(hw(R::kJ), 0.005F * r_.J_kg);
  r_.fc_pos_ci_N = quad(hw(R::kFcPos), 0.001F * r_.fc_pos_N + str_pos * v2 / (v2 - v1));
  r_.fc_neg_ci_N = quad(hw(R::kFcNeg), 0.001F * r_.fc_neg_N + str_neg * v2 / (v2 - v1));
  r_.B_pos_ci_Nspm = quad(hw(R::kBPos), str_pos / (v2 - v1));
  r_.B_neg_ci_Nspm = quad(hw(R::kBNeg), str_neg / (v2 - v1));
  r_.B_ci_Nspm = quad(static_cast<float>(f.B_half_width), (str_pos > str_neg ? str_pos : str_neg) / (v2 - v1));
  r_.residual_rms_N = static_cast<float>(f.residual_rms * f.windows / row_distance_m_);
  // The recommendation; f_o cannot exceed what the axis can command in operation.
  const float mo = 1.0F + cfg_.margin_o;
  const float mu = 1.0F - cfg_.margin_u;
  r_.fo_pos_N = mo * r_.fs_pos_N < torque_limit_ ? mo * r_.fs_pos_N : torque_limit_;
  r_.fo_neg_N = mo * r_.fs_neg_N < torque_limit_ ? mo * r_.fs_neg_N : torque_limit_;
  r_.fu_pos_N = mu * r_.fc_pos_N;
  r_.fu_neg_N = mu * r_.fc_neg_N;
  r_.eq5_eq6_hold = r_.fo_pos_N >= mo * r_.fs_pos_N && r_.fo_neg_N >= mo * r_.fs_neg_N &&
                    r_.fu_pos_N <= mu * r_.fc_pos_N && r_.fu_neg_N <= mu * r_.fc_neg_N && r_.fu_pos_N >= 0.0F &&
                    r_.fu_neg_N >= 0.0F;
  if (!std::isfinite(r_.B_Nspm) || !std::isfinite(r_.J_kg)) {
    abort(IdentAbort::non_finite);
    return;
  }
  r_.status = IdentStatus::done;
  r_.phase = IdentPhase::finished;
  r_.progress = 1.0F;
  command_ = 0.0F;
}

}  // namespace firmware::axis
