// fuzz_protocol: the setpoint protocol's codecs (firmware/protocol). Arbitrary bytes as a CanFrame through decode()
// (for the frame's own node and for a node from the input) and decode_reply(); whatever decodes is encoded again and
// must decode to the same request or reply. Then the encoders on arbitrary values (NaN, infinities, extremes): what
// they produce decodes, saturated to the field's range, never wrapped.
#include <cmath>
#include <cstdint>

#include "firmware/protocol/protocol.hpp"
#include "fuzz_input.hpp"

namespace {

using namespace firmware::protocol;

bool same(const Request& a, const Request& b) {
  return a.kind == b.kind && a.command == b.command && a.raw_command == b.raw_command && a.error == b.error &&
         a.target_counts == b.target_counts && a.max_velocity_mps == b.max_velocity_mps &&
         a.max_acceleration_mps2 == b.max_acceleration_mps2 && a.param == b.param && a.raw_param == b.raw_param &&
         a.value.bits == b.value.bits && a.sync_ticks == b.sync_ticks && a.stream_begin.start == b.stream_begin.start &&
         a.stream_begin.period_ticks == b.stream_begin.period_ticks &&
         a.stream_begin.timeout_10ticks == b.stream_begin.timeout_10ticks &&
         a.stream_begin.start_on_sync == b.stream_begin.start_on_sync &&
         a.stream_begin.velocity_shift == b.stream_begin.velocity_shift && a.point.sequence == b.point.sequence &&
         a.point.position_counts == b.point.position_counts && a.point.has_velocity == b.point.has_velocity &&
         a.point.velocity == b.point.velocity && a.point.last == b.point.last;
}

bool same(const Reply& a, const Reply& b) {
  const auto& s = a.status;
  const auto& t = b.status;
  const auto& m = a.motion;
  const auto& n = b.motion;
  const auto& d = a.drive;
  const auto& e = b.drive;
  return a.kind == b.kind && a.node == b.node && s.state == t.state && s.fault == t.fault && s.flags == t.flags &&
         s.last_error == t.last_error && s.position_counts == t.position_counts && m.velocity_mps == n.velocity_mps &&
         m.u == n.u && m.u_c == n.u_c && m.tick == n.tick && a.param == b.param && a.raw_param == b.raw_param &&
         a.value.bits == b.value.bits && a.error == b.error && a.error_command == b.error_command &&
         a.error_param == b.error_param && a.error_detail == b.error_detail && a.heartbeat_state == b.heartbeat_state &&
         a.heartbeat_counter == b.heartbeat_counter && a.ack_command == b.ack_command && d.state == e.state &&
         d.fault == e.fault && d.error_code == e.error_code && d.object == e.object && d.abort_code == e.abort_code &&
         a.stream.state == b.stream.state && a.stream.accepted == b.stream.accepted &&
         a.stream.underruns == b.stream.underruns && a.stream.gaps == b.stream.gaps && a.stream.late == b.stream.late &&
         a.stream.overruns == b.stream.overruns && a.stream.invalid == b.stream.invalid;
}

// The frame a host would send for a decoded request.
hal::CanFrame encode_request(const Request& r, std::uint8_t node) {
  if (r.kind == Request::Kind::sync) return encode_sync(r.sync_ticks);
  switch (r.command) {
    case Command::move: return encode_move(node, r.target_counts, r.max_velocity_mps, r.max_acceleration_mps2);
    case Command::set_param: return encode_set_param(node, r.param, r.value);
    case Command::get_param: return encode_get_param(node, r.param);
    case Command::stream_begin: return encode_stream_begin(node, r.stream_begin);
    case Command::stream_point:
    case Command::stream_last: return encode_stream_point(node, r.point);
    default: return encode_simple(node, r.command);
  }
}

hal::CanFrame encode(const Reply& r) {
  switch (r.kind) {
    case Reply::Kind::status: return encode_status(r.node, r.status);
    case Reply::Kind::motion: return encode_motion(r.node, r.motion);
    // An id outside the table is carried as it came (raw_param): the host prints it, the node never sends it.
    case Reply::Kind::param_value: return encode_param_value(r.node, static_cast<ParamId>(r.raw_param), r.value);
    case Reply::Kind::error: return encode_error(r.node, r.error, r.error_command, r.error_param, r.error_detail);
    case Reply::Kind::heartbeat: return encode_heartbeat(r.node, r.heartbeat_state, r.heartbeat_counter);
    case Reply::Kind::ack: return encode_ack(r.node, r.ack_command);
    case Reply::Kind::drive_status: return encode_drive_status(r.node, r.drive);
    case Reply::Kind::stream_status: return encode_stream_status(r.node, r.stream);
    case Reply::Kind::none: break;
  }
  return {};
}

void check_request(const hal::CanFrame& f, std::uint8_t node) {
  const Request r = decode(f, node);
  switch (r.kind) {
    case Request::Kind::ignore: FUZZ_CHECK(r.error == ErrorCode::none); return;
    case Request::Kind::conflict: FUZZ_CHECK((f.id >> 5) == node); return;
    case Request::Kind::invalid:
      FUZZ_CHECK(r.error != ErrorCode::none && static_cast<std::uint8_t>(r.error) <= 13);
      FUZZ_CHECK((f.id >> 5) == node && node != kBroadcastNode);
      return;
    case Request::Kind::sync:
      FUZZ_CHECK(r.sync_ticks >= 1);
      FUZZ_CHECK((f.id >> 5) == kBroadcastNode);
      break;
    case Request::Kind::command: {
      FUZZ_CHECK((f.id >> 5) == node && node != kBroadcastNode);
      const auto c = static_cast<std::uint8_t>(r.command);
      FUZZ_CHECK(c >= 0x01 && c <= 0x0B);
      if (r.command == Command::stream_begin) {
        FUZZ_CHECK(r.stream_begin.period_ticks >= 1 && r.stream_begin.period_ticks <= kStreamMaxPeriodTicks);
        FUZZ_CHECK(r.stream_begin.velocity_shift <= kStreamMaxVelocityShift);
        FUZZ_CHECK(!r.stream_begin.start_on_sync || r.stream_begin.start >= 1);
      }
      FUZZ_CHECK(std::isfinite(r.max_velocity_mps) && r.max_velocity_mps >= 0.0F);
      FUZZ_CHECK(std::isfinite(r.max_acceleration_mps2) && r.max_acceleration_mps2 >= 0.0F);
      if (r.command == Command::set_param) {
        const ParamInfo* info = find_param(r.raw_param);
        FUZZ_CHECK(info != nullptr && !info->read_only);
        FUZZ_CHECK(check_value(*info, r.value) == ValueCheck::ok);
      }
      break;
    }
  }
  const Request again = decode(encode_request(r, node), node);
  FUZZ_CHECK(same(r, again));
}

void check_reply(const hal::CanFrame& f) {
  const Reply r = decode_reply(f);
  if (r.kind == Reply::Kind::none) return;
  FUZZ_CHECK(r.node >= 1 && r.node <= 63);
  FUZZ_CHECK(std::isfinite(r.motion.velocity_mps) && std::isfinite(r.motion.u) && std::isfinite(r.motion.u_c));
  FUZZ_CHECK(static_cast<unsigned>(r.drive.fault) <= 15 && static_cast<unsigned>(r.drive.state) <= 15);
  FUZZ_CHECK(same(r, decode_reply(encode(r))));
}

// A telemetry field after encode and decode: finite, inside the field's range, and the nearest unit to a value that
// fits; every non-finite value (NaN, +inf, -inf) reads as the lowest value, as docs/protocol.md says.
void check_saturated(float sent, float got, float unit) {
  FUZZ_CHECK(std::isfinite(got));
  FUZZ_CHECK(got <= 32767.0F * unit * 1.0001F && got >= -32768.0F * unit * 1.0001F);
  if (std::isfinite(sent) && std::fabs(sent) < 32000.0F * unit) {
    FUZZ_CHECK(std::fabs(got - sent) <= 0.5F * unit * 1.001F + std::fabs(sent) * 1e-6F);
  }
  if (!std::isfinite(sent)) FUZZ_CHECK(got <= -32767.5F * unit);
}

void encoders(fuzz::Reader& in) {
  const auto node = static_cast<std::uint8_t>(1 + in.u8() % 63);
  // MOTION on arbitrary floats.
  Motion m{in.f32(), in.f32(), in.f32(), in.u16()};
  const Reply mr = decode_reply(encode_motion(node, m));
  FUZZ_CHECK(mr.kind == Reply::Kind::motion && mr.node == node && mr.motion.tick == m.tick);
  check_saturated(m.velocity_mps, mr.motion.velocity_mps, kMotionVelocityUnit_mps);
  check_saturated(m.u, mr.motion.u, kMotionForceUnit_N);
  check_saturated(m.u_c, mr.motion.u_c, kMotionForceUnit_N);
  // MOVE with arbitrary limits: a limit that does not fit is saturated (non-positive and NaN: the node's default).
  const std::int32_t target = in.i32();
  const float v = in.f32();
  const float a = in.f32();
  const Request mv = decode(encode_move(node, target, v, a), node);
  FUZZ_CHECK(mv.kind == Request::Kind::command && mv.command == Command::move && mv.target_counts == target);
  FUZZ_CHECK(mv.max_velocity_mps >= 0.0F && mv.max_velocity_mps <= 65535.0F * kMoveVelocityUnit_mps * 1.0001F);
  FUZZ_CHECK(mv.max_acceleration_mps2 >= 0.0F && mv.max_acceleration_mps2 <= 65535.0F * kMoveAccelUnit_mps2 * 1.0001F);
  if (!(v > 0.0F)) FUZZ_CHECK(mv.max_velocity_mps == 0.0F);
  if (!(a > 0.0F)) FUZZ_CHECK(mv.max_acceleration_mps2 == 0.0F);
  // SET_PARAM with any id and bits: accepted exactly when the table accepts the value, never changed.
  const std::uint8_t id = in.u8();
  const ParamValue value{in.u32()};
  const Request sp = decode(encode_set_param(node, static_cast<ParamId>(id), value), node);
  const ParamInfo* info = find_param(id);
  if (info == nullptr || info->read_only) {
    FUZZ_CHECK(sp.kind == Request::Kind::invalid);
  } else {
    const ValueCheck vc = check_value(*info, value);
    FUZZ_CHECK((sp.kind == Request::Kind::command) == (vc == ValueCheck::ok));
    if (vc == ValueCheck::ok) FUZZ_CHECK(sp.value.bits == value.bits && sp.param == info->id);
    if (vc == ValueCheck::not_finite) FUZZ_CHECK(sp.error == ErrorCode::not_finite);
    if (vc == ValueCheck::out_of_range) FUZZ_CHECK(sp.error == ErrorCode::out_of_range);
  }
  // SYNC with any count (0 is no count: the frame is ignored, as no axis may answer a broadcast).
  const std::uint16_t ticks = in.u16();
  const Request sy = decode(encode_sync(ticks), node);
  FUZZ_CHECK(ticks == 0 ? sy.kind == Request::Kind::ignore : sy.kind == Request::Kind::sync && sy.sync_ticks == ticks);
  // STATUS and DRIVE_STATUS from any field values in their domain.
  Status s{in.u8(), in.u8(), in.u8(), static_cast<ErrorCode>(in.u8()), in.i32()};
  const Reply sr = decode_reply(encode_status(node, s));
  FUZZ_CHECK(sr.kind == Reply::Kind::status && sr.status.position_counts == s.position_counts &&
             sr.status.state == s.state && sr.status.fault == s.fault && sr.status.flags == s.flags &&
             sr.status.last_error == s.last_error);
  hal::DriveStatus d;
  d.state = static_cast<hal::DriveState>(in.u8() % 5);
  d.fault = static_cast<hal::DriveFault>(in.u8() % 8);
  const bool boot = d.fault == hal::DriveFault::boot_failed;
  d.error_code = boot ? 0 : in.u16();
  d.object = boot ? in.u32() & 0xFFFFFFU : 0;
  d.abort_code = boot ? in.u32() : 0;
  const Reply dr = decode_reply(encode_drive_status(node, d));
  FUZZ_CHECK(dr.kind == Reply::Kind::drive_status && dr.drive.state == d.state && dr.drive.fault == d.fault &&
             dr.drive.error_code == d.error_code && dr.drive.object == d.object && dr.drive.abort_code == d.abort_code);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  const hal::CanFrame f = in.frame();
  const std::uint8_t node = in.u8();
  check_request(f, static_cast<std::uint8_t>((f.id >> 5) & 0x3FU));
  check_request(f, node);
  check_reply(f);
  encoders(in);
  return 0;
}
