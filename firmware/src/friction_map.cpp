#include "firmware/axis/friction_map.hpp"

#include <cmath>

#include "firmware/axis/run_checks.hpp"

namespace firmware::axis {
namespace {

using detail::in_range;
using detail::ticks_of;

bool config_ok(const FrictionMapConfig& c) noexcept {
  control::FrictionTableParams t;
  t.enabled = true;
  t.start_counts = c.start_counts;
  t.cell_counts = c.cell_counts;
  t.cells = c.cells;
  t.margin_N = c.margin_N;
  t.fu_fraction = c.fu_fraction;
  return control::friction_table_valid(t) && in_range(c.speed_mps, 1e-6F, 10.0F) && c.passes >= 1 && c.passes <= 8 &&
         in_range(c.accel_mps2, 1e-6F, 1e6F) && in_range(c.run_up_m, 0.0F, 1.0F) &&
         in_range(c.min_speed_fraction, 0.05F, 1.0F) && in_range(c.ramp_rate_Nps, 1e-3F, 1e6F) &&
         in_range(c.approach_speed_mps, 1e-6F, 10.0F) && c.motion_threshold_counts >= 1 &&
         c.motion_threshold_counts <= 1000000 && in_range(c.breakaway_lag_s, 0.0F, 1.0F) &&
         in_range(c.rest_time_s, 1e-6F, 100.0F) && in_range(c.velocity_loop_scale, 1e-6F, 100.0F) &&
         c.velocity_window_ticks >= 1 && c.velocity_window_ticks <= 15 && in_range(c.max_approach_m, 0.0F, 1e3F) &&
         in_range(c.brake_margin_m, 1e-12F, 1e3F) && in_range(c.max_command, 1e-6F, 1e6F) &&
         in_range(c.phase_timeout_s, 1e-3F, 1e4F);
}

}  // namespace

const char* to_string(MapPhase p) noexcept {
  switch (p) {
    case MapPhase::idle: return "idle";
    case MapPhase::positioning: return "positioning";
    case MapPhase::sliding_pos: return "sliding_pos";
    case MapPhase::sliding_neg: return "sliding_neg";
    case MapPhase::breakaway_pos: return "breakaway_pos";
    case MapPhase::breakaway_neg: return "breakaway_neg";
    case MapPhase::finished: return "finished";
  }
  return "unknown";
}

// --- HatFit -----------------------------------------------------------------------------------------------------

void HatFit::reset(std::int32_t start_counts, std::int32_t cell_counts, int cells) noexcept {
  start_ = start_counts;
  cell_ = cell_counts;
  cells_ = cells;
  diag_.fill(0.0);
  off_.fill(0.0);
  rhs_.fill(0.0);
  sol_.fill(0.0);
  ff_ = 0.0;
  n_ = 0;
}

void HatFit::add(std::int32_t x_counts, float f) noexcept {
  const double rel = static_cast<double>(std::int64_t{x_counts} - start_) / cell_;
  double cell = std::floor(rel);
  if (cell < 0.0) cell = 0.0;
  if (cell > cells_ - 1) cell = cells_ - 1;
  double t = rel - cell;
  if (t < 0.0) t = 0.0;  // beyond the ends: the end node's value
  if (t > 1.0) t = 1.0;
  const auto i = static_cast<std::size_t>(cell);
  const double w0 = 1.0 - t, w1 = t, fd = static_cast<double>(f);
  diag_[i] += w0 * w0;
  diag_[i + 1] += w1 * w1;
  off_[i] += w0 * w1;
  rhs_[i] += w0 * fd;
  rhs_[i + 1] += w1 * fd;
  ff_ += fd * fd;
  ++n_;
}

bool HatFit::solve(std::array<float, kMaxNodes>& out) noexcept {
  if (n_ == 0) return false;
  const int n = cells_ + 1;
  // The smoothness term lambda * sum (f_{i+1} - f_i)^2: 1e-6 of a node's mean weight, enough for a node without
  // samples, negligible beside one with them.
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += diag_[static_cast<std::size_t>(i)];
  const double lambda = 1e-6 * (mean / n > 1.0 ? mean / n : 1.0);
  std::array<double, kMaxNodes> a{}, b{}, c{}, d{};  // sub, main, super diagonal, right side
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double left = i > 0 ? lambda : 0.0, right = i < n - 1 ? lambda : 0.0;
    b[k] = diag_[k] + left + right;
    c[k] = i < n - 1 ? off_[k] - lambda : 0.0;
    a[k] = i > 0 ? off_[k - 1] - lambda : 0.0;
    d[k] = rhs_[k];
  }
  // Thomas algorithm: the system is symmetric positive definite (a sum of squares plus the smoothness term).
  for (int i = 1; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double m = a[k] / b[k - 1];
    b[k] -= m * c[k - 1];
    d[k] -= m * d[k - 1];
  }
  const auto last = static_cast<std::size_t>(n - 1);
  sol_[last] = d[last] / b[last];
  for (int i = n - 2; i >= 0; --i) {
    const auto k = static_cast<std::size_t>(i);
    sol_[k] = (d[k] - c[k] * sol_[k + 1]) / b[k];
  }
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    out[k] = static_cast<float>(sol_[k]);
  }
  return true;
}

double HatFit::residual_rms() const noexcept {
  if (n_ == 0) return 0.0;
  // sum (f - w.s)^2 = ff - 2 s.rhs + s.A.s, with A the normal matrix.
  double srhs = 0.0, sas = 0.0;
  for (int i = 0; i <= cells_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    srhs += sol_[k] * rhs_[k];
    sas += sol_[k] * sol_[k] * diag_[k];
    if (i < cells_) sas += 2.0 * sol_[k] * sol_[k + 1] * off_[k];
  }
  const double ss = ff_ - 2.0 * srhs + sas;
  return ss > 0.0 ? std::sqrt(ss / n_) : 0.0;
}

// --- FrictionMapper ----------------------------------------------------------------------------------------------

bool FrictionMapper::start(const FrictionMapConfig& cfg, const AxisParams& axis, std::int32_t start_counts) noexcept {
  r_ = FrictionMapResult{};
  r_.status = IdentStatus::aborted;
  r_.reason = IdentAbort::invalid_config;
  if (!config_ok(cfg)) return false;
  cfg_ = cfg;
  mpc_ = axis.metres_per_count;
  rate_ = axis.control_rate_hz;
  dt_ = 1.0F / rate_;
  kp_v_ = cfg.velocity_loop_scale * axis.gains.kd;
  ki_v_ = cfg.velocity_loop_scale * cfg.velocity_loop_scale * axis.gains.kp;
  if (!(kp_v_ > 0.0F) || !(ki_v_ > 0.0F) || !std::isfinite(kp_v_) || !std::isfinite(ki_v_)) return false;
  command_limit_ = cfg.max_command < axis.torque_limit ? cfg.max_command : axis.torque_limit;
  const float kt = axis.plant.Kt;
  kJ_ = axis.plant.J_kg * mpc_ * rate_ * rate_ / kt;
  kB_ = axis.plant.B_Nspm * mpc_ * rate_ / kt;
  delay_ = axis.stability.delay_ticks;
  // The slides' turn points, the travel window and the way there.
  r_.reason = IdentAbort::window_too_small;
  const double run_up = std::nearbyint(static_cast<double>(cfg.run_up_m) / static_cast<double>(mpc_));
  const double brake = std::ceil(static_cast<double>(cfg.brake_margin_m) / static_cast<double>(mpc_));
  const double approach = std::floor(static_cast<double>(cfg.max_approach_m) / static_cast<double>(mpc_));
  const double lo = static_cast<double>(cfg.start_counts) - run_up;
  const double hi = static_cast<double>(cfg.start_counts) + static_cast<double>(cfg.cells) * cfg.cell_counts + run_up;
  if (lo - brake < -2.0e9 || hi + brake > 2.0e9) return false;
  const double from = start_counts;
  const double way = from < lo ? lo - from : (from > hi ? from - hi : 0.0);
  if (way > approach) return false;
  lo_counts_ = static_cast<std::int32_t>(lo);
  hi_counts_ = static_cast<std::int32_t>(hi);
  abort_lo_ = static_cast<std::int32_t>((from < lo ? from : lo) - brake);
  abort_hi_ = static_cast<std::int32_t>((from > hi ? from : hi) + brake);
  rest_ticks_ = ticks_of(cfg.rest_time_s, rate_);
  timeout_ticks_ = ticks_of(cfg.phase_timeout_s, rate_);
  lag_ticks_ = ticks_of(cfg.breakaway_lag_s, rate_);
  steps_ = 1 + 2 * cfg.passes + 2 * (cfg.cells + 1);
  step_ = -1;
  fit_pos_.reset(cfg.start_counts, cfg.cell_counts, cfg.cells);
  fit_neg_.reset(cfg.start_counts, cfg.cell_counts, cfg.cells);
  last_fs_N_ = 0.0F;
  history_.fill(start_counts);
  commands_.fill(0.0F);
  head_ = 0;
  primed_ = 0;
  r_.status = IdentStatus::running;
  r_.reason = IdentAbort::none;
  r_.travel_min_counts = r_.travel_max_counts = start_counts;
  last_counts_ = start_counts;
  next_step(start_counts);
  return true;
}

void FrictionMapper::abort(IdentAbort reason) noexcept {
  if (r_.status != IdentStatus::running) return;
  r_.status = IdentStatus::aborted;
  r_.reason = reason;
}

void FrictionMapper::refuse(IdentAbort reason) noexcept {
  r_ = FrictionMapResult{};
  r_.status = IdentStatus::aborted;
  r_.reason = reason;
}

float FrictionMapper::limit(float c) const noexcept {
  if (c > command_limit_) return command_limit_;
  if (c < -command_limit_) return -command_limit_;
  return c;
}

float FrictionMapper::acting(int back) const noexcept {
  return commands_[static_cast<std::size_t>((head_ + kHistory - 1 - delay_ - back) & (kHistory - 1))];
}

void FrictionMapper::next_step(std::int32_t pos) noexcept {
  ++step_;
  stage_ticks_ = 0;
  still_ticks_ = 0;
  repeat_ = false;
  const int slides_end = 1 + 2 * cfg_.passes;
  const int nodes = cfg_.cells + 1;
  r_.progress = static_cast<float>(step_) / static_cast<float>(steps_);
  if (step_ == 0) {
    r_.phase = MapPhase::positioning;
    begin_move(pos, lo_counts_, false);
  } else if (step_ < slides_end) {
    const bool up = step_ % 2 == 1;
    r_.phase = up ? MapPhase::sliding_pos : MapPhase::sliding_neg;
    begin_move(pos, up ? hi_counts_ : lo_counts_, true);
  } else if (step_ < slides_end + 2 * nodes) {
    if (step_ == slides_end) end_slides();
    const int k = step_ - slides_end;
    const bool up = k < nodes;
    node_ = up ? k : 2 * nodes - 1 - k;
    r_.phase = up ? MapPhase::breakaway_pos : MapPhase::breakaway_neg;
    const std::int32_t target = node_counts(node_);
    dir_ = up ? 1 : -1;
    if ((up && pos >= target) || (!up && pos <= target)) {  // already there (past it the way of the ramp)
      rest(true);
    } else {
      begin_move(pos, target, false);
      approach_ = true;  // cut at the node, not stopped by the reference (the loop lags it by f/Ki_v)
      v_max_mps_ = cfg_.approach_speed_mps;
      // The reference runs on past the node by the lag the loop can have at full command: the mass reaches it.
      distance_m_ += command_limit_ / ki_v_;
    }
  } else {
    finish();
  }
}

void FrictionMapper::rest(bool then_ramp) noexcept {
  stage_ = Stage::wait_rest;
  stage_ticks_ = 0;
  still_ticks_ = 0;
  reached_ = then_ramp;
}

void FrictionMapper::begin_move(std::int32_t pos, std::int32_t target_counts, bool measured) noexcept {
  stage_ = Stage::move;
  move_from_ = pos;
  move_to_ = target_counts;
  dir_ = target_counts >= pos ? 1 : -1;
  measured_ = measured;
  x_ref_m_ = 0.0F;
  v_ref_mps_ = 0.0F;
  distance_m_ = static_cast<float>(static_cast<double>(target_counts) - pos) * static_cast<float>(dir_) * mpc_;
  decelerating_ = false;
  reached_ = false;
  approach_ = false;
  v_max_mps_ = cfg_.speed_mps;
}

float FrictionMapper::step(std::int32_t position_counts) noexcept {
  if (r_.status != IdentStatus::running) return 0.0F;
  const std::int32_t pos = position_counts;
  ++r_.ticks;
  ++stage_ticks_;
  if (pos < r_.travel_min_counts) r_.travel_min_counts = pos;
  if (pos > r_.travel_max_counts) r_.travel_max_counts = pos;
  if (pos < abort_lo_ || pos > abort_hi_) {
    abort(IdentAbort::left_window);
    return 0.0F;
  }
  head_ = (head_ + 1) & (kHistory - 1);
  history_[static_cast<std::size_t>(head_)] = pos;
  if (primed_ < kHistory) ++primed_;
  still_ticks_ = pos == last_counts_ ? still_ticks_ + 1 : 0;
  last_counts_ = pos;
  float c = 0.0F;
  switch (stage_) {
    case Stage::move: c = step_move(pos); break;
    case Stage::wait_rest:
      if (still_ticks_ >= rest_ticks_) {
        if (reached_) {  // at the node: ramp (or ramp again)
          stage_ = Stage::ramp;
          stage_ticks_ = 0;
          ramp_from_ = pos;
          const std::array<float, HatFit::kMaxNodes>& fc = dir_ > 0 ? fc_pos_ : fc_neg_;
          const float base = 0.9F * fc[static_cast<std::size_t>(node_)];
          const float prev = 0.9F * last_fs_N_;
          ramp_start_N_ = (!repeat_ && prev > base) ? prev : base;
          if (ramp_start_N_ < 0.0F) ramp_start_N_ = 0.0F;
        } else {
          next_step(pos);  // after a break-away: the next node
        }
      } else if (stage_ticks_ > timeout_ticks_) {
        abort(IdentAbort::timeout);
      }
      break;
    case Stage::ramp: c = step_ramp(pos); break;
  }
  if (r_.status != IdentStatus::running) c = 0.0F;
  if (!std::isfinite(c)) {
    abort(IdentAbort::non_finite);
    c = 0.0F;
  }
  // The ring's head is now this tick's command: acting(back) at the next tick counts from it.
  commands_[static_cast<std::size_t>(head_)] = c;
  return c;
}

float FrictionMapper::step_move(std::int32_t pos) noexcept {
  // The reference: accelerate, cruise at the speed, decelerate into the target.
  const float a = cfg_.accel_mps2, vmax = v_max_mps_;
  if (approach_ && static_cast<std::int32_t>(dir_) * (pos - move_to_) >= 0) {  // at the node: let the friction stop it
    rest(true);
    return 0.0F;
  }
  const float remaining = distance_m_ - x_ref_m_;
  if (!decelerating_ && v_ref_mps_ * v_ref_mps_ >= 2.0F * a * remaining) decelerating_ = true;
  if (decelerating_) {
    v_ref_mps_ -= a * dt_;
    if (v_ref_mps_ < 0.0F) v_ref_mps_ = 0.0F;
  } else if (v_ref_mps_ < vmax) {
    v_ref_mps_ += a * dt_;
    if (v_ref_mps_ > vmax) v_ref_mps_ = vmax;
  }
  x_ref_m_ += v_ref_mps_ * dt_;
  if (x_ref_m_ >= distance_m_ || (decelerating_ && v_ref_mps_ <= 0.0F)) {
    x_ref_m_ = distance_m_;
    v_ref_mps_ = 0.0F;
  }
  const bool ref_done = x_ref_m_ >= distance_m_;
  if (measured_ && !decelerating_ && v_ref_mps_ >= vmax) sample(pos);
  if (ref_done) {
    if (measured_ || r_.phase == MapPhase::positioning) {
      next_step(pos);  // a slide's turn point (the next slide starts from here), or at the first slide's start
    } else {
      rest(true);  // at a node: let the friction stop the mass, then ramp
    }
    return 0.0F;
  }
  if (stage_ticks_ > timeout_ticks_ + ticks_of(2.0F * distance_m_ / vmax + 2.0F * vmax / a, rate_)) {
    abort(IdentAbort::timeout);
    return 0.0F;
  }
  const int w = cfg_.velocity_window_ticks;
  const int back = static_cast<int>(primed_) - 1 < w ? static_cast<int>(primed_) - 1 : w;
  const std::int32_t old = history_[static_cast<std::size_t>((head_ + kHistory - back) & (kHistory - 1))];
  const float v =
      back > 0 ? static_cast<float>(dir_) * static_cast<float>(pos - old) * mpc_ * rate_ / static_cast<float>(back)
               : 0.0F;
  const float moved = static_cast<float>(dir_) * static_cast<float>(static_cast<double>(pos) - move_from_) * mpc_;
  return limit(static_cast<float>(dir_) * (kp_v_ * (v_ref_mps_ - v) + ki_v_ * (x_ref_m_ - moved)));
}

// One sample of the sliding friction at the previous tick's position (a central difference needs this tick's).
void FrictionMapper::sample(std::int32_t pos) noexcept {
  if (primed_ < 3) return;
  const std::int32_t h0 = pos;
  const std::int32_t h1 = history_[static_cast<std::size_t>((head_ + kHistory - 1) & (kHistory - 1))];
  const std::int32_t h2 = history_[static_cast<std::size_t>((head_ + kHistory - 2) & (kHistory - 1))];
  // Inside the table's span only: beyond it the table holds its end values, which a sample there would bias.
  if (h1 < cfg_.start_counts || h1 > node_counts(cfg_.cells)) return;
  const float min_step = cfg_.min_speed_fraction * cfg_.speed_mps / (mpc_ * rate_);
  if (static_cast<float>(dir_ * (h0 - h1)) < min_step || static_cast<float>(dir_ * (h1 - h2)) < min_step) return;
  // The commands acting over [m-1, m) and [m, m+1), m the previous tick: sent at m-1-d and m-d.
  const float P = 0.5F * (acting(1) + acting(0));
  const float acc = static_cast<float>(h0 - 2 * h1 + h2);
  const float vel = 0.5F * static_cast<float>(h0 - h2);
  const float f = static_cast<float>(dir_) * (P - kJ_ * acc - kB_ * vel);
  (dir_ > 0 ? fit_pos_ : fit_neg_).add(h1, f);
}

float FrictionMapper::step_ramp(std::int32_t pos) noexcept {
  const float t = static_cast<float>(stage_ticks_);
  const float level = ramp_start_N_ + cfg_.ramp_rate_Nps * dt_ * t;
  if (static_cast<std::int32_t>(dir_) * (pos - ramp_from_) >= cfg_.motion_threshold_counts) {
    // In force when the motion shows: the level sent d ticks before the last one, less the detection lag's ramp.
    const float in_force = ramp_start_N_ + cfg_.ramp_rate_Nps * dt_ * (t - 1.0F - static_cast<float>(delay_));
    const float fs = in_force - cfg_.ramp_rate_Nps * cfg_.breakaway_lag_s;
    const bool early = t - 1.0F - static_cast<float>(delay_) <= static_cast<float>(lag_ticks_) + 1.0F;
    const float base = 0.9F * (dir_ > 0 ? fc_pos_ : fc_neg_)[static_cast<std::size_t>(node_)];
    if (early && !repeat_ && ramp_start_N_ > base) {  // broke away at the start: again from 0.9 f_c
      repeat_ = true;
      ++r_.repeated;
      rest(true);
      return 0.0F;
    }
    (dir_ > 0 ? fit_pos_ : fit_neg_).add(ramp_from_, fs);
    last_fs_N_ = fs;
    ++r_.breakaways;
    rest(false);
    return 0.0F;
  }
  if (level >= command_limit_) {
    abort(IdentAbort::no_breakaway);
    return 0.0F;
  }
  if (stage_ticks_ > timeout_ticks_) {
    abort(IdentAbort::timeout);
    return 0.0F;
  }
  return static_cast<float>(dir_) * level;
}

void FrictionMapper::end_slides() noexcept {
  const bool ok = fit_pos_.solve(fc_pos_) && fit_neg_.solve(fc_neg_);
  r_.fc_samples = fit_pos_.samples() + fit_neg_.samples();
  const double np = fit_pos_.samples(), nn = fit_neg_.samples();
  const double rp = fit_pos_.residual_rms(), rn = fit_neg_.residual_rms();
  r_.fc_residual_rms_N = ok ? static_cast<float>(std::sqrt((rp * rp * np + rn * rn * nn) / (np + nn))) : 0.0F;
  if (!ok) {
    abort(IdentAbort::fit_failed);
    return;
  }
  fit_pos_.reset(cfg_.start_counts, cfg_.cell_counts, cfg_.cells);
  fit_neg_.reset(cfg_.start_counts, cfg_.cell_counts, cfg_.cells);
}

void FrictionMapper::finish() noexcept {
  auto& t = r_.table;
  t = control::FrictionTableParams{};
  const bool ok = fit_pos_.solve(t.fs_pos_N) && fit_neg_.solve(t.fs_neg_N);
  if (!ok) {
    abort(IdentAbort::fit_failed);
    return;
  }
  const double np = fit_pos_.samples(), nn = fit_neg_.samples();
  const double rp = fit_pos_.residual_rms(), rn = fit_neg_.residual_rms();
  r_.fs_residual_rms_N = static_cast<float>(std::sqrt((rp * rp * np + rn * rn * nn) / (np + nn)));
  t.fc_pos_N = fc_pos_;
  t.fc_neg_N = fc_neg_;
  t.enabled = true;
  t.start_counts = cfg_.start_counts;
  t.cell_counts = cfg_.cell_counts;
  t.cells = cfg_.cells;
  t.margin_N = cfg_.margin_N;
  t.fu_fraction = cfg_.fu_fraction;
  // A fit can dip below 0 where the friction is near 0; the table holds magnitudes.
  for (int i = 0; i <= t.cells; ++i) {
    const auto k = static_cast<std::size_t>(i);
    for (float* f : {&t.fs_pos_N[k], &t.fs_neg_N[k], &t.fc_pos_N[k], &t.fc_neg_N[k]}) {
      if (!(*f > 0.0F)) *f = 0.0F;
    }
  }
  if (!control::friction_table_valid(t)) {
    abort(IdentAbort::fit_failed);
    return;
  }
  r_.phase = MapPhase::finished;
  r_.progress = 1.0F;
  r_.status = IdentStatus::done;
}

}  // namespace firmware::axis
