#include "firmware/node/axis_node.hpp"

#include <cmath>

namespace firmware::node {

using protocol::Command;
using protocol::ErrorCode;
using protocol::Request;

AxisNode::AxisNode(axis::Axis& axis, hal::CanBus& bus, std::uint8_t node_id) noexcept
    : axis_(axis), bus_(bus), node_(node_id) {
  // Construction is single-context: the axis's configuration as it is becomes the first one.
  config_.axis = axis_.params();
  settings_ = config_.node;
  profile_.configure(config_.axis.metres_per_count, config_.axis.control_rate_hz);
  profile_.reset(axis_.telemetry().position_counts);
  apply_node_settings();
  state_seen_.store(static_cast<std::uint8_t>(axis_.state()), std::memory_order_relaxed);
  axis_tick_seen_.store(axis_.telemetry().tick, std::memory_order_relaxed);
  predicted_ = axis_.state();
}

// ---- main loop ----

ErrorCode AxisNode::configure(const protocol::NodeConfig& c, axis::ParamError* detail) noexcept {
  if (detail != nullptr) *detail = axis::ParamError::ok;
  if (!protocol::node_settings_valid(c.node)) return ErrorCode::out_of_range;
  if (commands_.free_slots() == 0) return ErrorCode::busy;
  handoff::preemption_point(handoff::Point::before_prepare);
  // The spare buffer is the main loop's until publish(): the tick never reads it.
  PreparedNodeConfig& p = prepared_.write_buffer();
  const axis::ParamError e = axis_.prepare(c.axis, p.axis);
  if (e != axis::ParamError::ok) {
    if (detail != nullptr) *detail = e;
    return ErrorCode::rejected;
  }
  p.node = c.node;
  config_ = c;
  config_.axis = p.axis.params;  // as the axis will run it (the delay raised to the backend's)
  handoff::preemption_point(handoff::Point::prepared);
  prepared_.publish();
  handoff::preemption_point(handoff::Point::published);
  // The marker keeps the configuration in order with the commands around it (room was checked above).
  TickCommand marker;
  marker.kind = TickCommand::Kind::take_config;
  (void)post(marker);
  return ErrorCode::none;
}

bool AxisNode::post(const TickCommand& c) noexcept {
  if (!commands_.push(c)) return false;
  posted_++;
  handoff::preemption_point(handoff::Point::command_queued);
  return true;
}

axis::AxisState AxisNode::predicted_state() noexcept {
  // Once the tick has carried out everything queued, its state is the truth again (a fault it found included).
  if (commands_done_.load(std::memory_order_acquire) == posted_) {
    predicted_ = static_cast<axis::AxisState>(state_seen_.load(std::memory_order_relaxed));
  }
  return predicted_;
}

void AxisNode::reply(const hal::CanFrame& f) noexcept {
  if (bus_.send(f) != hal::CanStatus::ok) main_counters_.tx_dropped++;
  handoff::preemption_point(handoff::Point::replied);
}

void AxisNode::reply_error(ErrorCode e, std::uint8_t command, std::uint8_t param, std::uint8_t detail) noexcept {
  last_error_.store(static_cast<std::uint8_t>(e), std::memory_order_relaxed);
  // The budget is per tick: it refills when the main loop sees that a tick has run.
  const std::uint32_t t = ticks_seen_.load(std::memory_order_relaxed);
  if (t != budget_tick_) {
    budget_tick_ = t;
    error_budget_ = kErrorRepliesPerTick;
  }
  if (error_budget_ <= 0) {
    main_counters_.errors_suppressed++;
    errors_suppressed_.store(main_counters_.errors_suppressed, std::memory_order_relaxed);
    return;
  }
  error_budget_--;
  main_counters_.errors_sent++;
  reply(protocol::encode_error(node_, e, command, param, detail));
}

std::uint16_t AxisNode::handle(const hal::CanFrame& f) noexcept {
  const Request r = protocol::decode(f, node_);
  switch (r.kind) {
    case Request::Kind::ignore: return 0;
    case Request::Kind::conflict:
      main_counters_.frames_handled++;
      main_counters_.conflicts++;
      conflict_seen_.store(true, std::memory_order_relaxed);
      return 0;
    case Request::Kind::sync:
      main_counters_.frames_handled++;
      main_counters_.syncs++;
      // A stream begun with start_on_sync starts its offset after this SYNC: on the same tick on every node.
      if (stream_.awaiting_release()) {
        (void)stream_.release(axis_tick_seen_.load(std::memory_order_acquire) + stream_sync_offset_);
      }
      return r.sync_ticks;
    case Request::Kind::invalid:
      main_counters_.frames_handled++;
      reply_error(r.error, r.raw_command, r.raw_param);
      return 0;
    case Request::Kind::command:
      main_counters_.frames_handled++;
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
  if (r.command == Command::host_heartbeat) {
    heartbeats_.store(heartbeats_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    return;  // a stream: never answered
  }
  if (r.command == Command::get_param) {
    reply(protocol::encode_param_value(node_, r.param, protocol::get(config_, r.param)));
    return;
  }
  if (r.command == Command::set_param) {
    set_param(r);
    return;
  }
  if (r.command >= Command::stream_begin && r.command <= Command::stream_abort) {
    stream_command(r);
    return;
  }
  const axis::AxisState state = predicted_state();
  const bool enabled = state == axis::AxisState::enabled || state == axis::AxisState::enabling;
  TickCommand c;
  switch (r.command) {
    case Command::enable:
      if (enabled) break;  // already enabled (or enabling): a running move goes on
      if (state == axis::AxisState::fault) {
        reply_error(ErrorCode::in_fault, cmd);
        return;
      }
      c.kind = TickCommand::Kind::enable;
      break;
    case Command::disable: c.kind = TickCommand::Kind::disable; break;
    case Command::clear_fault: c.kind = TickCommand::Kind::clear_fault; break;
    case Command::move: {
      if (!enabled) {
        reply_error(ErrorCode::not_enabled, cmd);
        return;
      }
      const auto& n = config_.node;
      if (r.target_counts < n.soft_limit_min_counts || r.target_counts > n.soft_limit_max_counts) {
        reply_error(ErrorCode::outside_soft_limits, cmd);
        return;
      }
      c.kind = TickCommand::Kind::move;
      c.target_counts = r.target_counts;
      c.max_velocity_mps = r.max_velocity_mps > 0.0F ? r.max_velocity_mps : n.profile_velocity_mps;
      c.max_acceleration_mps2 = r.max_acceleration_mps2 > 0.0F ? r.max_acceleration_mps2 : n.profile_acceleration_mps2;
      c.frame_timestamp_ns = f.timestamp_ns;
      c.frame_tick = ticks_seen_.load(std::memory_order_relaxed);
      break;
    }
    default: reply_error(ErrorCode::unknown_command, cmd); return;
  }
  if (!(r.command == Command::enable && enabled)) {
    if (!post(c)) {
      reply_error(ErrorCode::busy, cmd);
      return;
    }
    // Any other command ends a stream: a MOVE, a disable, an enable, a fault cleared (the host's newest intent
    // wins; the reference holds where the stream left it until then).
    stream_.abort();
    // What the queued command will make of the state (the tick re-checks when it carries it out).
    switch (c.kind) {
      case TickCommand::Kind::enable: predicted_ = axis::AxisState::enabling; break;
      case TickCommand::Kind::disable:
        if (predicted_ != axis::AxisState::fault) predicted_ = axis::AxisState::disabled;
        break;
      case TickCommand::Kind::clear_fault:
        if (predicted_ == axis::AxisState::fault) predicted_ = axis::AxisState::disabled;
        break;
      default: break;
    }
  }
  reply(protocol::encode_ack(node_, cmd));
}

void AxisNode::set_param(const Request& r) noexcept {
  protocol::NodeConfig candidate = config_;
  protocol::set(candidate, r.param, r.value);
  axis::ParamError detail = axis::ParamError::ok;
  ErrorCode e = ErrorCode::none;
  if (protocol::is_node_setting(r.param)) {
    // Not the law's: reconfiguring the axis would reset its estimator and the learned break-away mid-move.
    if (!protocol::node_settings_valid(candidate.node)) {
      e = ErrorCode::out_of_range;
    } else {
      TickCommand c;
      c.kind = TickCommand::Kind::node_settings;
      c.settings = candidate.node;
      if (post(c)) {
        config_.node = candidate.node;
      } else {
        e = ErrorCode::busy;
      }
    }
  } else {
    e = configure(candidate, &detail);
  }
  const auto cmd = static_cast<std::uint8_t>(Command::set_param);
  if (e != ErrorCode::none) {
    reply_error(e, cmd, static_cast<std::uint8_t>(r.param), static_cast<std::uint8_t>(detail));
    return;
  }
  reply(protocol::encode_param_value(node_, r.param, protocol::get(config_, r.param)));
}

void AxisNode::stream_command(const Request& r) noexcept {
  const auto cmd = static_cast<std::uint8_t>(r.command);
  using axis::StreamPush;
  StreamPush result = StreamPush::ok;
  switch (r.command) {
    case Command::stream_abort:
      stream_.abort();
      reply(protocol::encode_ack(node_, cmd));
      return;
    case Command::stream_begin: {
      // Only an enabled axis (not one still enabling: its first reference would be lost to the enable sequence).
      if (predicted_state() != axis::AxisState::enabled) {
        reply_error(ErrorCode::not_enabled, cmd);
        return;
      }
      const protocol::StreamBegin& b = r.stream_begin;
      axis::StreamConfig c;
      c.start_tick = b.start;
      c.start_on_release = b.start_on_sync;
      c.period_ticks = b.period_ticks;
      c.timeout_ticks = static_cast<std::int32_t>(b.timeout_ticks());
      stream_.abort();  // a new stream replaces the old one
      stream_.set_tick_rate_hz(config_.axis.control_rate_hz);
      result = stream_.begin(c);
      if (result == StreamPush::ok) {
        stream_velocity_unit_cps_ = static_cast<float>(1U << b.velocity_shift);
        stream_sync_offset_ = b.start;
        reply(protocol::encode_ack(node_, cmd));
        return;
      }
      break;
    }
    default: {  // stream_point, stream_last
      axis::StreamSetpoint p;
      p.sequence = r.point.sequence;
      p.position_counts = r.point.position_counts;
      p.has_velocity = r.point.has_velocity;
      p.velocity_cps = static_cast<float>(r.point.velocity) * stream_velocity_unit_cps_;
      p.last = r.point.last;
      const auto& n = config_.node;
      if (p.position_counts < n.soft_limit_min_counts || p.position_counts > n.soft_limit_max_counts) {
        reply_error(ErrorCode::outside_soft_limits, cmd);
        return;
      }
      result = stream_.push(p);
      if (result == StreamPush::ok) return;  // a stream: accepted points are not answered
      break;
    }
  }
  reply_error(ErrorCode::stream_refused, cmd, 0, static_cast<std::uint8_t>(result));
}

MoveApplied AxisNode::take_move_applied() noexcept {
  MoveApplied m;
  if (!moves_applied_.pop(m)) m.valid = false;
  return m;
}

NodeCounters AxisNode::counters() const noexcept {
  NodeCounters c = main_counters_;
  c.timeouts = tick_counters_.timeouts;
  c.configs_taken = tick_counters_.configs_taken;
  c.commands_applied = tick_counters_.commands_applied;
  c.tx_dropped += tick_counters_.tx_dropped;
  return c;
}

// ---- tick ----

void AxisNode::send(const hal::CanFrame& f) noexcept {
  if (bus_.send(f) != hal::CanStatus::ok) tick_counters_.tx_dropped++;
}

void AxisNode::apply_node_settings() noexcept {
  const float rate = axis_.params().control_rate_hz;
  const auto& n = settings_;
  status_period_ticks_ = 0;
  if (n.status_rate_hz > 0) {
    const float period = std::nearbyint(rate / static_cast<float>(n.status_rate_hz));
    status_period_ticks_ = period < 1.0F ? 1U : static_cast<std::uint32_t>(period);
  }
  timeout_ticks_ =
      static_cast<std::uint32_t>(std::nearbyint(static_cast<float>(n.setpoint_timeout_ms) * rate / 1000.0F));
  if (n.setpoint_timeout_ms > 0 && timeout_ticks_ == 0) timeout_ticks_ = 1;
  profile_.set_limits(n.soft_limit_min_counts, n.soft_limit_max_counts);
  // A soft limit that moved inside the current target takes effect now: the profile stops at the nearer limit.
  const std::int32_t t = profile_.target_counts();
  if (profile_.active() && (t < n.soft_limit_min_counts || t > n.soft_limit_max_counts)) {
    profile_.move_to(t < n.soft_limit_min_counts ? n.soft_limit_min_counts : n.soft_limit_max_counts,
                     n.profile_velocity_mps, n.profile_acceleration_mps2);
  }
  // So does a MOVE deferred to the first enabled tick: it is not in the profile yet, and ENABLE, MOVE and a narrower
  // limit in one tick's queue otherwise started a move outside the limits (found by tests/fuzz/fuzz_node).
  if (deferred_move_ && deferred_target_ < n.soft_limit_min_counts) deferred_target_ = n.soft_limit_min_counts;
  if (deferred_move_ && deferred_target_ > n.soft_limit_max_counts) deferred_target_ = n.soft_limit_max_counts;
}

void AxisNode::carry_out(const TickCommand& c) noexcept {
  const axis::AxisState s = axis_.state();
  const bool enabled = s == axis::AxisState::enabled || s == axis::AxisState::enabling;
  switch (c.kind) {
    case TickCommand::Kind::take_config: {
      // The newest configuration published (a later one may have replaced this marker's: its marker then finds
      // nothing new). One copy, then every derived value from it.
      const PreparedNodeConfig* p = prepared_.take();
      if (p == nullptr) return;
      axis_.apply(p->axis);
      settings_ = p->node;
      profile_.configure(p->axis.params.metres_per_count, p->axis.params.control_rate_hz);
      apply_node_settings();
      tick_counters_.configs_taken++;
      return;
    }
    case TickCommand::Kind::node_settings:
      settings_ = c.settings;
      apply_node_settings();
      return;
    case TickCommand::Kind::enable:
      if (enabled || !axis_.enable()) return;  // a fault found since the ACK wins
      // The axis holds the position the drive reports at its first enabled tick (whenever the ENABLE arrives,
      // before the first feedback too); the profile starts there (tick()).
      enable_pending_ = true;
      deferred_move_ = false;
      ticks_since_heartbeat_ = 0;  // the timeout counts from the enable: a pause while disabled is no timeout
      return;
    case TickCommand::Kind::disable:
      axis_.disable();
      enable_pending_ = false;
      deferred_move_ = false;
      profile_.reset(axis_.telemetry().position_counts);
      return;
    case TickCommand::Kind::clear_fault: axis_.clear_fault(); return;
    case TickCommand::Kind::move: {
      if (!enabled) return;  // the axis faulted or was disabled since the ACK
      // The soft limits the tick runs (a parameter write may have narrowed them since the MOVE was checked).
      std::int32_t target = c.target_counts;
      if (target < settings_.soft_limit_min_counts) target = settings_.soft_limit_min_counts;
      if (target > settings_.soft_limit_max_counts) target = settings_.soft_limit_max_counts;
      if (enable_pending_) {  // planned from the hold position at the first enabled tick
        deferred_move_ = true;
        deferred_target_ = target;
        deferred_v_ = c.max_velocity_mps;
        deferred_a_ = c.max_acceleration_mps2;
      } else {
        profile_.move_to(target, c.max_velocity_mps, c.max_acceleration_mps2);
      }
      move_pending_ = true;
      move_pending_info_ = {true, c.frame_timestamp_ns, 0, c.frame_tick};
      return;
    }
  }
}

void AxisNode::take_over() noexcept {
  // Everything queued, in order: at most kCommandQueueDepth, each a few hundred instructions at most.
  TickCommand c;
  std::uint32_t done = commands_done_.load(std::memory_order_relaxed);
  while (commands_.pop(c)) {
    carry_out(c);
    done++;
    tick_counters_.commands_applied++;
  }
  commands_done_.store(done, std::memory_order_release);
  const std::uint32_t hb = heartbeats_.load(std::memory_order_acquire);
  if (hb != heartbeats_taken_) {
    heartbeats_taken_ = hb;
    heartbeat_seen_ = true;
    ticks_since_heartbeat_ = 0;
    timed_out_ = false;
  }
}

void AxisNode::fire_timeout() noexcept {
  timed_out_ = true;
  tick_counters_.timeouts++;
  switch (settings_.timeout_action) {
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

// The stream's reference for this tick, when it drives the axis: while it runs or holds after an underrun, and, once
// it has finished on its last setpoint, until a MOVE starts the profile (which starts from the stream's last
// reference). An aborted stream gives none: the axis holds the last one.
void AxisNode::stream_tick(bool enabled) noexcept {
  // Numbered as the axis's ticks (MOTION's tick field): the number of the tick about to run.
  const axis::StreamReference ref = stream_.step(axis_.telemetry().tick + 1);
  const axis::StreamState st = stream_.state();
  const bool live = axis::live(st);
  const bool applies = ref.active && enabled && (live || (st == axis::StreamState::finished && !profile_.active()));
  if (applies) {
    // Between points inside the soft limits a cubic with sent velocities can still overshoot them, and the limits
    // may have narrowed since the points were checked: the reference is held inside the limits the tick runs.
    std::int32_t pos = ref.position_counts;
    if (pos < settings_.soft_limit_min_counts) pos = settings_.soft_limit_min_counts;
    if (pos > settings_.soft_limit_max_counts) pos = settings_.soft_limit_max_counts;
    axis_.set_reference(pos, ref.velocity_cps, ref.accel_cps2);
    profile_.reset(pos);
  } else if (stream_driving_ && enabled && !profile_.active()) {
    axis_.set_target_counts(axis_.telemetry().target_counts);  // aborted: hold there, without the feed-forward
  }
  stream_driving_ = applies;
  if (ref.timed_out && enabled) axis_.raise_fault(axis::Fault::stream_timeout);
}

void AxisNode::tick() noexcept {
  take_over();
  const bool enabled = axis_.state() == axis::AxisState::enabled;
  if (enabled && !enable_pending_ && profile_.active()) axis_.set_target_counts(profile_.step());
  stream_tick(enabled && !enable_pending_);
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
    MoveApplied m = move_pending_info_;
    m.tick = axis_.telemetry().tick;
    (void)moves_applied_.push(m);  // full: the main loop has not read the older ones; they are statistics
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
  state_seen_.store(static_cast<std::uint8_t>(axis_.state()), std::memory_order_relaxed);
  axis_tick_seen_.store(axis_.telemetry().tick, std::memory_order_relaxed);
  ticks_seen_.store(ticks_, std::memory_order_release);
}

void AxisNode::send_status() noexcept {
  if (axis_.state() == axis::AxisState::fault) {  // the drive's detail repeated while faulted, before the pair
    drive_sent_ = axis_.telemetry().drive;
    drive_sent_valid_ = true;
    send(protocol::encode_drive_status(node_, drive_sent_));
  }
  send(protocol::encode_status(node_, status()));
  send(protocol::encode_motion(node_, motion()));
  // The stream's state and counters while it is live, and once when it has ended.
  const axis::StreamState st = stream_.state();
  if (st == axis::StreamState::armed || axis::live(st) || st != stream_sent_) {
    stream_sent_ = st;
    send(protocol::encode_stream_status(node_, stream_status()));
  }
  suppressed_at_status_ = errors_suppressed_.load(std::memory_order_relaxed);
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
  if (conflict_seen_.load(std::memory_order_relaxed)) flags |= protocol::kFlagNodeConflict;
  if (errors_suppressed_.load(std::memory_order_relaxed) != suppressed_at_status_) {
    flags |= protocol::kFlagErrorsSuppressed;
  }
  const axis::StreamState st = stream_.state();
  if (stream_driving_ && axis::live(st)) {
    flags |= protocol::kFlagStreamActive;
  }
  if (st == axis::StreamState::held) flags |= protocol::kFlagStreamHeld;
  return {static_cast<std::uint8_t>(axis_.state()), static_cast<std::uint8_t>(axis_.fault()), flags,
          static_cast<ErrorCode>(last_error_.load(std::memory_order_relaxed)), t.position_counts};
}

protocol::StreamStatus AxisNode::stream_status() const noexcept {
  const axis::StreamCounters c = stream_.counters();
  const auto sat = [](std::uint32_t v) { return static_cast<std::uint8_t>(v > 255U ? 255U : v); };
  return {static_cast<std::uint8_t>(stream_.state()),
          static_cast<std::uint16_t>(c.accepted & 0xFFFFU),
          sat(c.underruns),
          sat(c.gaps),
          sat(c.late),
          sat(c.overruns),
          sat(c.invalid)};
}

protocol::Motion AxisNode::motion() const noexcept {
  const auto& t = axis_.telemetry();
  return {t.velocity_mps, t.law.u, t.law.u_c, static_cast<std::uint16_t>(t.tick & 0xFFFFU)};
}

}  // namespace firmware::node
