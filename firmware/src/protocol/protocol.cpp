#include "firmware/protocol/protocol.hpp"

#include <cmath>
#include <cstring>

namespace firmware::protocol {
namespace {

std::uint16_t u16(const hal::CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8));
}
std::int16_t i16(const hal::CanFrame& f, std::size_t at) noexcept { return static_cast<std::int16_t>(u16(f, at)); }
std::uint32_t u32(const hal::CanFrame& f, std::size_t at) noexcept {
  return static_cast<std::uint32_t>(f.data[at]) | (static_cast<std::uint32_t>(f.data[at + 1]) << 8) |
         (static_cast<std::uint32_t>(f.data[at + 2]) << 16) | (static_cast<std::uint32_t>(f.data[at + 3]) << 24);
}
void put_u16(hal::CanFrame& f, std::size_t at, std::uint16_t v) noexcept {
  f.data[at] = static_cast<std::uint8_t>(v & 0xFFU);
  f.data[at + 1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(hal::CanFrame& f, std::size_t at, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
}

// Round to the field's unit and saturate to its range: telemetry never wraps. A non-finite value (NaN, +inf or
// -inf) reads as the lowest value, never as a plausible one: checked on the value itself, since a huge finite one
// may overflow value / unit to inf and must saturate with its sign.
std::int16_t to_i16(float value, float unit) noexcept {
  if (!std::isfinite(value)) return -32768;
  const float q = std::nearbyint(value / unit);
  if (q < -32768.0F) return -32768;
  if (q > 32767.0F) return 32767;
  return static_cast<std::int16_t>(q);
}
std::uint16_t to_u16(float value, float unit) noexcept {
  const float q = std::nearbyint(value / unit);
  if (!(q >= 0.0F)) return 0;
  if (q > 65535.0F) return 65535;
  return static_cast<std::uint16_t>(q);
}

hal::CanFrame frame(std::uint8_t node, Command c, std::uint8_t len) noexcept {
  hal::CanFrame f;
  f.id = can_id(node, c);
  f.len = len;
  return f;
}

bool is_host_command(std::uint8_t c) noexcept { return c >= 0x01 && c <= 0x0B; }
bool is_axis_frame(std::uint8_t c) noexcept { return c >= 0x10 && c <= 0x17; }

std::uint8_t expected_length(Command c) noexcept {
  switch (c) {
    case Command::set_param: return 8;
    case Command::get_param: return 1;
    case Command::stream_begin: return 8;
    default: return 0;  // enable, disable, clear_fault, host_heartbeat, stream_abort; move, points apart
  }
}

Request invalid(Request r, ErrorCode e) noexcept {
  r.kind = Request::Kind::invalid;
  r.error = e;
  return r;
}

}  // namespace

const char* to_string(ErrorCode e) noexcept {
  switch (e) {
    case ErrorCode::none: return "none";
    case ErrorCode::wrong_length: return "wrong_length";
    case ErrorCode::unknown_command: return "unknown_command";
    case ErrorCode::unknown_parameter: return "unknown_parameter";
    case ErrorCode::out_of_range: return "out_of_range";
    case ErrorCode::not_finite: return "not_finite";
    case ErrorCode::not_enabled: return "not_enabled";
    case ErrorCode::outside_soft_limits: return "outside_soft_limits";
    case ErrorCode::rejected: return "rejected";
    case ErrorCode::read_only: return "read_only";
    case ErrorCode::in_fault: return "in_fault";
    case ErrorCode::remote_frame: return "remote_frame";
    case ErrorCode::busy: return "busy";
    case ErrorCode::stream_refused: return "stream_refused";
  }
  return "unknown";
}

Request decode(const hal::CanFrame& f, std::uint8_t node) noexcept {
  Request r;
  if ((f.flags & hal::CanFrame::kExtended) != 0 || f.id > hal::CanFrame::kStandardIdMask) return r;  // not ours
  const auto to = static_cast<std::uint8_t>(f.id >> 5);
  const auto cmd = static_cast<std::uint8_t>(f.id & 0x1FU);
  r.raw_command = cmd;
  if (to == kBroadcastNode) {
    if (cmd != kSyncCommand || (f.flags & hal::CanFrame::kRemote) != 0) return r;
    // A malformed SYNC is ignored: no axis owns the broadcast address, so none may answer it.
    if (f.len == 0) {
      r.kind = Request::Kind::sync;
      r.sync_ticks = 1;
    } else if (f.len == 2 && u16(f, 0) >= 1) {
      r.kind = Request::Kind::sync;
      r.sync_ticks = u16(f, 0);
    }
    return r;
  }
  if (to != node) return r;
  if (is_axis_frame(cmd)) {
    r.kind = Request::Kind::conflict;
    return r;
  }
  if ((f.flags & hal::CanFrame::kRemote) != 0) return invalid(r, ErrorCode::remote_frame);
  if (!is_host_command(cmd)) return invalid(r, ErrorCode::unknown_command);
  r.command = static_cast<Command>(cmd);

  if (r.command == Command::move) {
    if (f.len != 4 && f.len != 8) return invalid(r, ErrorCode::wrong_length);
    r.target_counts = static_cast<std::int32_t>(u32(f, 0));
    if (f.len == 8) {
      r.max_velocity_mps = static_cast<float>(u16(f, 4)) * kMoveVelocityUnit_mps;
      r.max_acceleration_mps2 = static_cast<float>(u16(f, 6)) * kMoveAccelUnit_mps2;
    }
    r.kind = Request::Kind::command;
    return r;
  }
  if (r.command == Command::stream_point || r.command == Command::stream_last) {
    if (f.len != 6 && f.len != 8) return invalid(r, ErrorCode::wrong_length);
    r.point.sequence = u16(f, 0);
    r.point.position_counts = static_cast<std::int32_t>(u32(f, 2));
    r.point.has_velocity = f.len == 8;
    r.point.velocity = f.len == 8 ? i16(f, 6) : std::int16_t{0};
    r.point.last = r.command == Command::stream_last;
    r.kind = Request::Kind::command;
    return r;
  }
  if (f.len != expected_length(r.command)) return invalid(r, ErrorCode::wrong_length);
  if (r.command == Command::stream_begin) {
    StreamBegin& b = r.stream_begin;
    b.start = u32(f, 0);
    b.period_ticks = u16(f, 4);
    b.timeout_10ticks = f.data[6];
    b.start_on_sync = (f.data[7] & kStreamFlagStartOnSync) != 0;
    b.velocity_shift = static_cast<std::uint8_t>(f.data[7] >> 4);
    if (b.period_ticks < 1 || b.period_ticks > kStreamMaxPeriodTicks || (f.data[7] & kStreamFlagsReserved) != 0 ||
        (b.start_on_sync && b.start < 1)) {
      return invalid(r, ErrorCode::out_of_range);
    }
  }
  if (r.command == Command::set_param || r.command == Command::get_param) {
    r.raw_param = f.data[0];
    const ParamInfo* info = find_param(r.raw_param);
    if (info == nullptr) return invalid(r, ErrorCode::unknown_parameter);
    r.param = info->id;
    if (r.command == Command::set_param) {
      if (info->read_only) return invalid(r, ErrorCode::read_only);
      if (f.data[1] != 0 || f.data[2] != 0 || f.data[3] != 0) return invalid(r, ErrorCode::out_of_range);
      r.value = ParamValue{u32(f, 4)};
      switch (check_value(*info, r.value)) {
        case ValueCheck::ok: break;
        case ValueCheck::not_finite: return invalid(r, ErrorCode::not_finite);
        case ValueCheck::out_of_range: return invalid(r, ErrorCode::out_of_range);
      }
    }
  }
  r.kind = Request::Kind::command;
  return r;
}

hal::CanFrame encode_status(std::uint8_t node, const Status& s) noexcept {
  hal::CanFrame f = frame(node, Command::status, 8);
  f.data[0] = s.state;
  f.data[1] = s.fault;
  f.data[2] = s.flags;
  f.data[3] = static_cast<std::uint8_t>(s.last_error);
  put_u32(f, 4, static_cast<std::uint32_t>(s.position_counts));
  return f;
}

hal::CanFrame encode_motion(std::uint8_t node, const Motion& m) noexcept {
  hal::CanFrame f = frame(node, Command::motion, 8);
  put_u16(f, 0, static_cast<std::uint16_t>(to_i16(m.velocity_mps, kMotionVelocityUnit_mps)));
  put_u16(f, 2, static_cast<std::uint16_t>(to_i16(m.u, kMotionForceUnit_N)));
  put_u16(f, 4, static_cast<std::uint16_t>(to_i16(m.u_c, kMotionForceUnit_N)));
  put_u16(f, 6, m.tick);
  return f;
}

// SET_PARAM and PARAM_VALUE share one layout: id, three reserved bytes (0), the value's 32 bits.
static hal::CanFrame param_frame(std::uint8_t node, Command c, ParamId id, ParamValue v) noexcept {
  hal::CanFrame f = frame(node, c, 8);
  f.data[0] = static_cast<std::uint8_t>(id);
  put_u32(f, 4, v.bits);
  return f;
}

hal::CanFrame encode_param_value(std::uint8_t node, ParamId id, ParamValue v) noexcept {
  return param_frame(node, Command::param_value, id, v);
}

hal::CanFrame encode_error(std::uint8_t node, ErrorCode code, std::uint8_t command, std::uint8_t param,
                           std::uint8_t detail) noexcept {
  hal::CanFrame f = frame(node, Command::error, 4);
  f.data[0] = static_cast<std::uint8_t>(code);
  f.data[1] = command;
  f.data[2] = param;
  f.data[3] = detail;
  return f;
}

hal::CanFrame encode_heartbeat(std::uint8_t node, std::uint8_t state, std::uint8_t counter) noexcept {
  hal::CanFrame f = frame(node, Command::heartbeat, 2);
  f.data[0] = state;
  f.data[1] = counter;
  return f;
}

hal::CanFrame encode_ack(std::uint8_t node, std::uint8_t command) noexcept {
  hal::CanFrame f = frame(node, Command::ack, 1);
  f.data[0] = command;
  return f;
}

hal::CanFrame encode_drive_status(std::uint8_t node, const hal::DriveStatus& d) noexcept {
  hal::CanFrame f = frame(node, Command::drive_status, 8);
  f.data[0] = static_cast<std::uint8_t>((static_cast<unsigned>(d.state) & 0x0FU) |
                                        (static_cast<unsigned>(d.fault) & 0x0FU) << 4);
  const bool boot = d.fault == hal::DriveFault::boot_failed;
  const std::uint32_t code = boot ? (d.object >> 8) & 0xFFFFU : d.error_code;
  f.data[1] = static_cast<std::uint8_t>(code);
  f.data[2] = static_cast<std::uint8_t>(code >> 8);
  f.data[3] = boot ? static_cast<std::uint8_t>(d.object) : 0;
  put_u32(f, 4, boot ? d.abort_code : 0U);
  return f;
}

hal::CanFrame encode_stream_status(std::uint8_t node, const StreamStatus& s) noexcept {
  hal::CanFrame f = frame(node, Command::stream_status, 8);
  f.data[0] = s.state;
  put_u16(f, 1, s.accepted);
  f.data[3] = s.underruns;
  f.data[4] = s.gaps;
  f.data[5] = s.late;
  f.data[6] = s.overruns;
  f.data[7] = s.invalid;
  return f;
}

hal::CanFrame encode_simple(std::uint8_t node, Command c) noexcept { return frame(node, c, 0); }

hal::CanFrame encode_stream_begin(std::uint8_t node, const StreamBegin& b) noexcept {
  hal::CanFrame f = frame(node, Command::stream_begin, 8);
  put_u32(f, 0, b.start);
  put_u16(f, 4, b.period_ticks);
  f.data[6] = b.timeout_10ticks;
  f.data[7] =
      static_cast<std::uint8_t>((b.start_on_sync ? kStreamFlagStartOnSync : 0U) | ((b.velocity_shift & 0x0FU) << 4));
  return f;
}

hal::CanFrame encode_stream_point(std::uint8_t node, const StreamPoint& p) noexcept {
  hal::CanFrame f = frame(node, p.last ? Command::stream_last : Command::stream_point, p.has_velocity ? 8 : 6);
  put_u16(f, 0, p.sequence);
  put_u32(f, 2, static_cast<std::uint32_t>(p.position_counts));
  if (p.has_velocity) put_u16(f, 6, static_cast<std::uint16_t>(p.velocity));
  return f;
}

hal::CanFrame encode_move(std::uint8_t node, std::int32_t target_counts, float max_velocity_mps,
                          float max_acceleration_mps2) noexcept {
  const bool limits = max_velocity_mps > 0.0F || max_acceleration_mps2 > 0.0F;
  hal::CanFrame f = frame(node, Command::move, limits ? 8 : 4);
  put_u32(f, 0, static_cast<std::uint32_t>(target_counts));
  if (limits) {
    put_u16(f, 4, to_u16(max_velocity_mps, kMoveVelocityUnit_mps));
    put_u16(f, 6, to_u16(max_acceleration_mps2, kMoveAccelUnit_mps2));
  }
  return f;
}

hal::CanFrame encode_set_param(std::uint8_t node, ParamId id, ParamValue v) noexcept {
  return param_frame(node, Command::set_param, id, v);
}

hal::CanFrame encode_get_param(std::uint8_t node, ParamId id) noexcept {
  hal::CanFrame f = frame(node, Command::get_param, 1);
  f.data[0] = static_cast<std::uint8_t>(id);
  return f;
}

hal::CanFrame encode_sync(std::uint16_t ticks) noexcept {
  hal::CanFrame f;
  f.id = can_id(kBroadcastNode, kSyncCommand);
  f.len = ticks == 1 ? 0 : 2;
  if (ticks != 1) put_u16(f, 0, ticks);
  return f;
}

Reply decode_reply(const hal::CanFrame& f) noexcept {
  Reply r;
  if ((f.flags & (hal::CanFrame::kExtended | hal::CanFrame::kRemote)) != 0 || f.id > hal::CanFrame::kStandardIdMask) {
    return r;
  }
  r.node = static_cast<std::uint8_t>(f.id >> 5);
  if (r.node == kBroadcastNode) return r;
  switch (static_cast<Command>(f.id & 0x1FU)) {
    case Command::status:
      if (f.len != 8) return r;
      r.kind = Reply::Kind::status;
      r.status = {f.data[0], f.data[1], f.data[2], static_cast<ErrorCode>(f.data[3]),
                  static_cast<std::int32_t>(u32(f, 4))};
      return r;
    case Command::motion:
      if (f.len != 8) return r;
      r.kind = Reply::Kind::motion;
      r.motion = {static_cast<float>(i16(f, 0)) * kMotionVelocityUnit_mps,
                  static_cast<float>(i16(f, 2)) * kMotionForceUnit_N,
                  static_cast<float>(i16(f, 4)) * kMotionForceUnit_N, u16(f, 6)};
      return r;
    case Command::param_value: {
      if (f.len != 8) return r;
      r.raw_param = f.data[0];
      const ParamInfo* info = find_param(r.raw_param);
      if (info != nullptr) r.param = info->id;
      r.value = ParamValue{u32(f, 4)};
      r.kind = Reply::Kind::param_value;
      return r;
    }
    case Command::error:
      if (f.len != 4) return r;
      r.kind = Reply::Kind::error;
      r.error = static_cast<ErrorCode>(f.data[0]);
      r.error_command = f.data[1];
      r.error_param = f.data[2];
      r.error_detail = f.data[3];
      return r;
    case Command::heartbeat:
      if (f.len != 2) return r;
      r.kind = Reply::Kind::heartbeat;
      r.heartbeat_state = f.data[0];
      r.heartbeat_counter = f.data[1];
      return r;
    case Command::ack:
      if (f.len != 1) return r;
      r.kind = Reply::Kind::ack;
      r.ack_command = f.data[0];
      return r;
    case Command::drive_status: {
      if (f.len != 8) return r;
      r.kind = Reply::Kind::drive_status;
      r.drive.state = static_cast<hal::DriveState>(f.data[0] & 0x0FU);
      r.drive.fault = static_cast<hal::DriveFault>(f.data[0] >> 4);
      const auto code = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
      if (r.drive.fault == hal::DriveFault::boot_failed) {
        r.drive.object = static_cast<std::uint32_t>(code) << 8 | f.data[3];
        r.drive.abort_code = u32(f, 4);
      } else {
        r.drive.error_code = code;
      }
      return r;
    }
    case Command::stream_status:
      if (f.len != 8) return r;
      r.kind = Reply::Kind::stream_status;
      r.stream = {f.data[0], u16(f, 1), f.data[3], f.data[4], f.data[5], f.data[6], f.data[7]};
      return r;
    default: return r;
  }
}

}  // namespace firmware::protocol
