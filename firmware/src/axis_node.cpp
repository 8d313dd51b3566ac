#include "firmware/node/axis_node.hpp"

#include <cmath>

namespace firmware::node {

using protocol::Command;
using protocol::ErrorCode;
using protocol::Request;

AxisNode::AxisNode(axis::Axis& axis, hal::CanBus& bus, std::uint8_t node_id) noexcept
    : axis_(axis), bus_(bus), node_(node_id) {
  config_.axis = axis_.params();
  profile_.configure(config_.axis.metres_per_count, config_.axis.control_rate_hz);
  profile_.reset(axis_.telemetry().position_counts);
  apply_node_settings();
}

ErrorCode AxisNode::configure(const protocol::NodeConfig& c, axis::ParamError* detail) noexcept {
  if (detail != nullptr) *detail = axis::ParamError::ok;
  if (!protocol::node_settings_valid(c.node)) return ErrorCode::out_of_range;
  const axis::ParamError e = axis_.configure(c.axis);
  if (e != axis::ParamError::ok) {
    if (detail != nullptr) *detail = e;
    return ErrorCode::rejected;
  }
  config_ = c;
  profile_.configure(c.axis.metres_per_count, c.axis.control_rate_hz);
  apply_node_settings();
  return ErrorCode::none;
}

void AxisNode::apply_node_settings() noexcept {
  const float rate = config_.axis.control_rate_hz;
  const auto& n = config_.node;
  status_period_ticks_ = 0;
  if (n.status_rate_hz > 0) {
    const float period = std::nearbyint(rate / static_cast<float>(n.status_rate_hz));
    status_period_ticks_ = period < 1.0F ? 1U : static_cast<std::uint32_t>(period);
  }
  timeout_ticks_ =
      static_cast<std::uint32_t>(std::nearbyint(static_cast<float>(n.setpoint_timeout_ms) * rate / 1000.0F));
  if (n.setpoint_timeout_ms > 0 && timeout_ticks_ == 0) timeout_ticks_ = 1;
  // A soft limit that moved inside the current target takes effect now: the profile stops at the nearer limit.
  const std::int32_t t = profile_.target_counts();
  if (profile_.active() && (t < n.soft_limit_min_counts || t > n.soft_limit_max_counts)) {
    profile_.move_to(t < n.soft_limit_min_counts ? n.soft_limit_min_counts : n.soft_limit_max_counts,
                     n.profile_velocity_mps, n.profile_acceleration_mps2);
  }
}

void AxisNode::send(const hal::CanFrame& f) noexcept {
  if (bus_.send(f) != hal::CanStatus::ok) counters_.tx_dropped++;
}

void AxisNode::reply_error(ErrorCode e, std::uint8_t command, std::uint8_t param, std::uint8_t detail) noexcept {
  last_error_ = e;
  if (error_budget_ <= 0) {
    counters_.errors_suppressed++;
    suppressed_since_status_ = true;
    return;
  }
  error_budget_--;
  counters_.errors_sent++;
  send(protocol::encode_error(node_, e, command, param, detail));
}

std::uint16_t AxisNode::handle(const hal::CanFrame& f) noexcept {
  const Request r = protocol::decode(f, node_);
  switch (r.kind) {
    case Request::Kind::ignore: return 0;
    case Request::Kind::conflict:
      counters_.frames_handled++;
      counters_.conflicts++;
      conflict_seen_ = true;
      return 0;
    case Request::Kind::sync:
      counters_.frames_handled++;
      counters_.syncs++;
      return r.sync_ticks;
    case Request::Kind::invalid:
      counters_.frames_handled++;
      reply_error(r.error, r.raw_command, r.raw_param);
      return 0;
    case Request::Kind::command:
      counters_.frames_handled++;
      command(r, f);
      return 0;
  }
  return 0;
}

AxisNode::PollResult AxisNode::poll(int max_frames) noexcept {
  PollResult result;
  hal::CanFrame f;
  while (result.frames < max_frames && bus_.receive(f) == hal::CanStatus::ok) {
    result.frames++;
    const std::uint16_t sync = handle(f);
    if (sync > 0) {
      result.sync_ticks = sync;
      break;
    }
  }
  return result;
}

void AxisNode::command(const Request& r, const hal::CanFrame& f) noexcept {
  const auto cmd = static_cast<std::uint8_t>(r.command);
  switch (r.command) {
    case Command::enable:
      // Already enabled (or enabling): a running move goes on.
      if (axis_.state() == axis::AxisState::enabled || axis_.state() == axis::AxisState::enabling) break;
      if (!axis_.enable()) {
        reply_error(ErrorCode::in_fault, cmd);
        return;
      }
      // The axis holds the position the drive reports at its first enabled tick (whenever the ENABLE arrives,
      // before the first feedback too); the profile starts there (tick()).
      enable_pending_ = true;
      deferred_move_ = false;
      ticks_since_heartbeat_ = 0;  // the timeout counts from the enable: a pause while disabled is no timeout
      break;
    case Command::disable:
      axis_.disable();
      enable_pending_ = false;
      deferred_move_ = false;
      profile_.reset(axis_.telemetry().position_counts);
      break;
    case Command::clear_fault: axis_.clear_fault(); break;
    case Command::host_heartbeat:
      heartbeat_seen_ = true;
      ticks_since_heartbeat_ = 0;
      timed_out_ = false;
      return;  // a stream: never answered
    case Command::move: {
      if (axis_.state() != axis::AxisState::enabled && axis_.state() != axis::AxisState::enabling) {
        reply_error(ErrorCode::not_enabled, cmd);
        return;
      }
      const auto& n = config_.node;
      if (r.target_counts < n.soft_limit_min_counts || r.target_counts > n.soft_limit_max_counts) {
        reply_error(ErrorCode::outside_soft_limits, cmd);
        return;
      }
      const float v = r.max_velocity_mps > 0.0F ? r.max_velocity_mps : n.profile_velocity_mps;
      const float a = r.max_acceleration_mps2 > 0.0F ? r.max_acceleration_mps2 : n.profile_acceleration_mps2;
      if (enable_pending_) {  // planned from the hold position at the first enabled tick
        deferred_move_ = true;
        deferred_target_ = r.target_counts;
        deferred_v_ = v;
        deferred_a_ = a;
      } else {
        profile_.move_to(r.target_counts, v, a);
      }
      move_pending_ = true;
      move_pending_info_ = {true, f.timestamp_ns, 0, axis_.telemetry().tick};
      break;
    }
    case Command::get_param:
      send(protocol::encode_param_value(node_, r.param, protocol::get(config_, r.param)));
      return;
    case Command::set_param: set_param(r); return;
    default: reply_error(ErrorCode::unknown_command, cmd); return;
  }
  send(protocol::encode_ack(node_, cmd));
}

void AxisNode::set_param(const Request& r) noexcept {
  protocol::NodeConfig candidate = config_;
  protocol::set(candidate, r.param, r.value);
  axis::ParamError detail = axis::ParamError::ok;
  ErrorCode e = ErrorCode::none;
  if (protocol::is_node_setting(r.param)) {
    // Not the law's: reconfiguring the axis would reset its estimator and the learned break-away mid-move.
    if (protocol::node_settings_valid(candidate.node)) {
      config_.node = candidate.node;
      apply_node_settings();
    } else {
      e = ErrorCode::out_of_range;
    }
  } else {
    e = configure(candidate, &detail);
  }
  const auto cmd = static_cast<std::uint8_t>(Command::set_param);
  if (e != ErrorCode::none) {
    reply_error(e, cmd, static_cast<std::uint8_t>(r.param), static_cast<std::uint8_t>(detail));
    return;
  }
  send(protocol::encode_param_value(node_, r.param, protocol::get(config_, r.param)));
}

void AxisNode::fire_timeout() noexcept {
  timed_out_ = true;
  counters_.timeouts++;
  switch (config_.node.timeout_action) {
    case protocol::TimeoutAction::hold: profile_.stop(); break;
    case protocol::TimeoutAction::disable:
      axis_.disable();
      profile_.reset(axis_.telemetry().position_counts);
      break;
    case protocol::TimeoutAction::fault:
      axis_.raise_fault(axis::Fault::host_timeout);
      profile_.reset(axis_.telemetry().position_counts);
      break;
  }
}

void AxisNode::tick() noexcept {
  error_budget_ = kErrorRepliesPerTick;
  const bool enabled = axis_.state() == axis::AxisState::enabled;
  if (enabled && !enable_pending_ && profile_.active()) axis_.set_target_counts(profile_.step());
  axis_.tick();
  ticks_++;
  if (enable_pending_ && axis_.state() == axis::AxisState::enabled) {
    // The first enabled tick held the drive's position: the profile starts there.
    enable_pending_ = false;
    profile_.reset(axis_.telemetry().target_counts);
    if (deferred_move_) profile_.move_to(deferred_target_, deferred_v_, deferred_a_);
    deferred_move_ = false;
  }
  if (axis_.state() != axis::AxisState::enabling && axis_.state() != axis::AxisState::enabled) {
    enable_pending_ = false;
    deferred_move_ = false;
  }
  if (move_pending_) {
    move_pending_ = false;
    move_applied_ = move_pending_info_;
    move_applied_.tick = axis_.telemetry().tick;
  }
  if (axis_.state() != axis::AxisState::enabled && !deferred_move_) profile_.reset(axis_.telemetry().position_counts);
  send_drive_status_if_changed();

  // The setpoint timeout watches the host while the axis follows its setpoints: it counts only while enabled.
  if (heartbeat_seen_ && timeout_ticks_ > 0 && !timed_out_ && axis_.state() == axis::AxisState::enabled) {
    if (++ticks_since_heartbeat_ >= timeout_ticks_) fire_timeout();
  }
  if (status_period_ticks_ > 0 && ticks_ % status_period_ticks_ == 0) send_status();
  if (ticks_ % kHeartbeatPeriodTicks == 0) {
    send(protocol::encode_heartbeat(node_, static_cast<std::uint8_t>(axis_.state()), heartbeat_counter_++));
  }
}

void AxisNode::send_status() noexcept {
  if (axis_.state() == axis::AxisState::fault) {  // the drive's detail repeated while faulted, before the pair
    drive_sent_ = axis_.telemetry().drive;
    drive_sent_valid_ = true;
    send(protocol::encode_drive_status(node_, drive_sent_));
  }
  send(protocol::encode_status(node_, status()));
  send(protocol::encode_motion(node_, motion()));
  suppressed_since_status_ = false;
}

void AxisNode::send_drive_status_if_changed() noexcept {
  const hal::DriveStatus& d = axis_.telemetry().drive;
  if (drive_sent_valid_ && d.state == drive_sent_.state && d.fault == drive_sent_.fault &&
      d.error_code == drive_sent_.error_code && d.object == drive_sent_.object &&
      d.abort_code == drive_sent_.abort_code) {
    return;
  }
  drive_sent_ = d;
  drive_sent_valid_ = true;
  send(protocol::encode_drive_status(node_, d));
}

protocol::Status AxisNode::status() const noexcept {
  const auto& t = axis_.telemetry();
  std::uint8_t flags = 0;
  if (profile_.active()) flags |= protocol::kFlagProfileActive;
  const std::int64_t e = static_cast<std::int64_t>(t.target_counts) - t.position_counts;
  if (axis_.state() == axis::AxisState::enabled && !profile_.active() && e >= -1 && e <= 1 && t.v_sign == 0) {
    flags |= protocol::kFlagAtTarget;
  }
  if (timed_out_) flags |= protocol::kFlagHostTimeout;
  if (bus_.bus_state() != hal::BusState::error_active) flags |= protocol::kFlagBusWarning;
  if (conflict_seen_) flags |= protocol::kFlagNodeConflict;
  if (suppressed_since_status_) flags |= protocol::kFlagErrorsSuppressed;
  return {static_cast<std::uint8_t>(axis_.state()), static_cast<std::uint8_t>(axis_.fault()), flags, last_error_,
          t.position_counts};
}

protocol::Motion AxisNode::motion() const noexcept {
  const auto& t = axis_.telemetry();
  return {t.velocity_mps, t.law.u, t.law.u_c, static_cast<std::uint16_t>(t.tick & 0xFFFFU)};
}

MoveApplied AxisNode::take_move_applied() noexcept {
  const MoveApplied m = move_applied_;
  move_applied_.valid = false;
  return m;
}

}  // namespace firmware::node
