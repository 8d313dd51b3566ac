#include "firmware/axis/identification.hpp"

#include <cmath>
#include <cstdint>

namespace firmware::axis {
namespace {

bool in_range(float x, float lo, float hi) noexcept { return std::isfinite(x) && x >= lo && x <= hi; }

// Saturated: a conversion of an out-of-range float to an integer is undefined.
std::uint32_t ticks_of(float seconds, float rate_hz) noexcept {
  const float t = std::ceil(seconds * rate_hz);
  return t < 1.0e9F ? static_cast<std::uint32_t>(t) : 1000000000U;
}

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
  steps_ = 2 + 1 + 2 * cfg.speed_count * cfg.repeats + 1;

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
  if (step == 0) return IdentPhase::breakaway_pos;
  if (step == 1) return IdentPhase::breakaway_neg;
  if (step == 2) return IdentPhase::positioning;
  if (step >= steps_ - 1) return IdentPhase::returning;
  return (step - 3) % 2 == 0 ? IdentPhase::sliding_pos : IdentPhase::sliding_neg;
}

float Identifier::step(std::int32_t position_counts) noexcept {
  if (r_.status != IdentStatus::running) return 0.0F;
  ++r_.ticks;
  if (first_tick_) {
    first_tick_ = false;
    start_counts_ = last_counts_ = position_counts;
    history_.fill(position_counts);
  }
  const std::int32_t rel = diff_counts(position_counts, start_counts_);
  if (rel < r_.travel_min_counts) r_.travel_min_counts = rel;
  if (rel > r_.travel_max_counts) r_.travel_max_counts = rel;
  if (rel > abort_counts_ || rel < -abort_counts_) {
    abort(IdentAbort::left_window);
    return 0.0F;
  }
  head_ = (head_ + 1) & (kHistory - 1);
  history_[static_cast<std::size_t>(head_)] = position_counts;
  still_ticks_ = position_counts == last_counts_ ? still_ticks_ + 1 : 0;
  last_counts_ = position_counts;
  ++stage_ticks_;

  switch (stage_) {
    case Stage::wait_rest:
      command_ = 0.0F;
      if (still_ticks_ >= rest_ticks_) {
        if (step_ >= steps_) {
          finish();
          return 0.0F;
        }
        begin_step();
      } else if (stage_ticks_ > timeout_ticks_) {
        abort(IdentAbort::timeout);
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
  if (step_ < 2) {
    stage_ = Stage::ramp;
    dir_ = step_ == 0 ? 1 : -1;
    ramp_from_counts_ = diff_counts(last_counts_, start_counts_);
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
  speed_mps_ = v_min;
  if (step_ == 2) {
    target_m = -turn_m_;
  } else if (step_ < steps_ - 1) {
    const int j = step_ - 3;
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
  at_speed_ticks_ = 0;
  averaging_ = false;
  planned_ticks_ = ticks_of(distance_m_ / v + v / cfg_.accel_mps2, 1.0F / dt_s_);
}

float Identifier::step_ramp(std::int32_t rel_counts) noexcept {
  const std::int32_t moved = diff_counts(rel_counts, ramp_from_counts_);
  if (moved >= cfg_.motion_threshold_counts || moved <= -cfg_.motion_threshold_counts) {
    // command_ is what acted over the last tick; the mass broke away about breakaway_lag_s earlier.
    float fs = std::fabs(command_) - cfg_.ramp_rate_Nps * cfg_.breakaway_lag_s;
    if (fs < 0.0F) fs = 0.0F;
    (dir_ > 0 ? r_.fs_pos_N : r_.fs_neg_N) = fs;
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
  if (averaging_) accumulate(pos_counts);
  if (averaging_ && (decelerating_ || along >= gate_to_counts_)) end_measurement();
  if (decelerating_) {
    v_ref_mps_ = v_ref_mps_ > a_dt ? v_ref_mps_ - a_dt : 0.0F;
  } else {
    v_ref_mps_ = v_ref_mps_ + a_dt < speed_mps_ ? v_ref_mps_ + a_dt : speed_mps_;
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
  const float command = limit(s * (kp_v_ * (v_ref_mps_ - v_mps) + ki_v_ * (x_ref_m_ - moved_m)));

  // Settled: settle_time_s in a row with the measured speed inside the band around the constant reference (the
  // mass may still be stuck, or swinging after its break-away, long after the reference reached its speed).
  const bool in_band = std::fabs(v_mps - speed_mps_) <= cfg_.settle_band * speed_mps_;
  at_speed_ticks_ = in_band && v_ref_mps_ == speed_mps_ ? at_speed_ticks_ + 1 : 0;
  if (measured_ && !decelerating_ && !averaging_ && along >= gate_from_counts_ && along < gate_to_counts_) {
    if (at_speed_ticks_ >= settle_ticks_) {  // normally long before the gate; if not, the stretch is shorter
      averaging_ = true;
      last_avg_counts_ = pos_counts;
      avg_ticks_ = 0;
      sum_dx_ = sum_dx2_ = 0;
      sum_Fdx_ = sum_c_ = 0.0F;
    }
  }
  if (averaging_) {
    if (command >= command_limit_ || command <= -command_limit_) {
      abort(IdentAbort::command_limit);  // a saturated loop does not hold the speed: the mean would be wrong
      return 0.0F;
    }
    avg_command_ = s * command;
  }
  if (x_ref_m_ >= distance_m_) {  // reference arrived: command 0, friction stops the mass within a few um
    ++step_;
    stage_ = Stage::wait_rest;
    stage_ticks_ = 0;
    return 0.0F;
  }
  if (stage_ticks_ > planned_ticks_ && stage_ticks_ - planned_ticks_ > timeout_ticks_) abort(IdentAbort::timeout);
  return command;
}

// The command of the last tick over the displacement it produced. Weighting by displacement averages the command
// over the gate's stretch of travel, not its time: where position-dependent friction slows the mass it would weigh
// more in a time average, by an amount that depends on the speed and so would bias B.
void Identifier::accumulate(std::int32_t pos_counts) noexcept {
  const std::int32_t d =
      dir_ > 0 ? diff_counts(pos_counts, last_avg_counts_) : diff_counts(last_avg_counts_, pos_counts);
  last_avg_counts_ = pos_counts;
  const float y = avg_command_ * static_cast<float>(d) - sum_c_;  // Kahan: thousands of ~300 N*count terms
  const float t = sum_Fdx_ + y;
  sum_c_ = (t - sum_Fdx_) - y;
  sum_Fdx_ = t;
  sum_dx_ += d;
  sum_dx2_ += static_cast<std::int64_t>(d) * d;
  ++avg_ticks_;
}

void Identifier::end_measurement() noexcept {
  averaging_ = false;
  measured_ = false;  // one stretch per segment
  if (avg_ticks_ == 0 || sum_dx_ <= 0) return;
  Points& pts = dir_ > 0 ? pos_ : neg_;
  if (pts.n >= kMaxPoints) return;
  const auto dx = static_cast<float>(sum_dx_);
  // F = fc + B*v averaged over distance has B times sum(v^2 dt) / sum(v dt): the speed weighted the same way.
  pts.v_mps[static_cast<std::size_t>(pts.n)] = static_cast<float>(sum_dx2_) * metres_per_count_ / (dt_s_ * dx);
  pts.F_N[static_cast<std::size_t>(pts.n)] = sum_Fdx_ / dx;
  ++pts.n;
}

namespace {

struct Line {
  float fc = 0.0F;
  float B = 0.0F;
  float Svv = 0.0F;  // sum of squared speed deviations
  float SvF = 0.0F;
  bool ok = false;
};

// Least squares F = fc + B*v over n points (n <= kMaxPoints: a bounded loop, run once).
template <std::size_t N>
Line fit(const std::array<float, N>& v, const std::array<float, N>& F, int n) noexcept {
  Line l;
  if (n < 2) return l;
  float mv = 0.0F;
  float mF = 0.0F;
  for (int i = 0; i < n; ++i) {
    mv += v[static_cast<std::size_t>(i)];
    mF += F[static_cast<std::size_t>(i)];
  }
  mv /= static_cast<float>(n);
  mF /= static_cast<float>(n);
  for (int i = 0; i < n; ++i) {
    const float dv = v[static_cast<std::size_t>(i)] - mv;
    l.Svv += dv * dv;
    l.SvF += dv * (F[static_cast<std::size_t>(i)] - mF);
  }
  if (!(l.Svv > 0.0F)) return l;
  l.B = l.SvF / l.Svv;
  l.fc = mF - l.B * mv;
  l.ok = std::isfinite(l.fc) && std::isfinite(l.B);
  return l;
}

}  // namespace

void Identifier::finish() noexcept {
  const Line p = fit(pos_.v_mps, pos_.F_N, pos_.n);
  const Line n = fit(neg_.v_mps, neg_.F_N, neg_.n);
  if (!p.ok || !n.ok || !(p.fc > 0.0F) || !(n.fc > 0.0F)) {
    abort(IdentAbort::fit_failed);
    return;
  }
  r_.fc_pos_N = p.fc;
  r_.fc_neg_N = n.fc;
  r_.B_pos_Nspm = p.B;
  r_.B_neg_Nspm = n.B;
  r_.B_Nspm = (p.SvF + n.SvF) / (p.Svv + n.Svv);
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
  if (!std::isfinite(r_.B_Nspm)) {
    abort(IdentAbort::non_finite);
    return;
  }
  r_.status = IdentStatus::done;
  r_.phase = IdentPhase::finished;
  r_.progress = 1.0F;
  command_ = 0.0F;
}

}  // namespace firmware::axis
