// The setpoint protocol's pure encode/decode: round trips, and every malformed frame refused with its code.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>

#include "firmware/protocol/protocol.hpp"

using namespace firmware::protocol;

namespace {

hal::CanFrame raw(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  hal::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (auto b : bytes) f.data[i++] = b;
  return f;
}

}  // namespace

TEST_CASE("protocol: identifiers are node << 5 | command", "[protocol]") {
  CHECK(can_id(1, Command::move) == 0x24);
  CHECK(can_id(2, Command::status) == 0x50);
  CHECK(can_id(63, Command::ack) == 0x7F5);
  CHECK(encode_sync(1).id == 0x001);
  CHECK(encode_sync(1).len == 0);
  CHECK(encode_sync(500).len == 2);
}

TEST_CASE("protocol: requests round-trip through decode", "[protocol]") {
  const Request m = decode(encode_move(3, -123456, 0.05F, 1.5F), 3);
  REQUIRE(m.kind == Request::Kind::command);
  CHECK(m.command == Command::move);
  CHECK(m.target_counts == -123456);
  CHECK(m.max_velocity_mps == Approx(0.05F));
  CHECK(m.max_acceleration_mps2 == Approx(1.5F));
  const Request m4 = decode(encode_move(3, 42), 3);
  CHECK(m4.kind == Request::Kind::command);
  CHECK(m4.max_velocity_mps == 0.0F);

  const Request s = decode(encode_set_param(3, ParamId::kp, ParamValue::of_float(1234.5F)), 3);
  REQUIRE(s.kind == Request::Kind::command);
  CHECK(s.param == ParamId::kp);
  CHECK(s.value.as_float() == 1234.5F);
  const Request g = decode(encode_get_param(3, ParamId::status_rate_hz), 3);
  CHECK(g.kind == Request::Kind::command);
  CHECK(g.param == ParamId::status_rate_hz);
  CHECK(decode(encode_simple(3, Command::enable), 3).command == Command::enable);
  const Request sync = decode(encode_sync(777), 3);
  CHECK(sync.kind == Request::Kind::sync);
  CHECK(sync.sync_ticks == 777);
}

TEST_CASE("protocol: frames for other nodes, extended ids and malformed SYNCs are ignored", "[protocol]") {
  CHECK(decode(encode_simple(4, Command::enable), 3).kind == Request::Kind::ignore);
  hal::CanFrame ext = encode_simple(3, Command::enable);
  ext.flags = hal::CanFrame::kExtended;
  CHECK(decode(ext, 3).kind == Request::Kind::ignore);
  CHECK(decode(raw(0x001, {0, 0}), 3).kind == Request::Kind::ignore);     // SYNC of 0 ticks
  CHECK(decode(raw(0x001, {1, 2, 3}), 3).kind == Request::Kind::ignore);  // SYNC of DLC 3
  CHECK(decode(raw(0x005, {}), 3).kind == Request::Kind::ignore);         // node 0, not SYNC
  CHECK(decode(encode_status(3, {}), 3).kind == Request::Kind::conflict);
}

TEST_CASE("protocol: malformed frames name their error", "[protocol]") {
  auto err = [](const hal::CanFrame& f) {
    const Request r = decode(f, 1);
    return r.kind == Request::Kind::invalid ? r.error : ErrorCode::none;
  };
  CHECK(err(raw(can_id(1, Command::enable), {0})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, Command::move), {1, 2, 3})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, Command::move), {1, 2, 3, 4, 5})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, Command::get_param), {})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, 0x00), {})) == ErrorCode::unknown_command);
  CHECK(err(raw(can_id(1, 0x0C), {})) == ErrorCode::unknown_command);
  CHECK(err(raw(can_id(1, 0x1F), {})) == ErrorCode::unknown_command);
  CHECK(err(raw(can_id(1, Command::get_param), {200})) == ErrorCode::unknown_parameter);
  CHECK(err(encode_set_param(1, ParamId::protocol_version, ParamValue::of_int(2))) == ErrorCode::read_only);
  CHECK(err(encode_set_param(1, ParamId::metres_per_count, ParamValue::of_float(1e-6F))) == ErrorCode::read_only);
  CHECK(err(encode_set_param(1, ParamId::kp, ParamValue::of_float(std::numeric_limits<float>::quiet_NaN()))) ==
        ErrorCode::not_finite);
  CHECK(err(encode_set_param(1, ParamId::kd, ParamValue::of_float(INFINITY))) == ErrorCode::not_finite);
  CHECK(err(encode_set_param(1, ParamId::kp, ParamValue::of_float(-1.0F))) == ErrorCode::out_of_range);
  CHECK(err(encode_set_param(1, ParamId::compensator, ParamValue::of_int(5))) == ErrorCode::out_of_range);
  CHECK(err(encode_set_param(1, ParamId::status_rate_hz, ParamValue::of_int(-1))) == ErrorCode::out_of_range);
  hal::CanFrame reserved = encode_set_param(1, ParamId::kp, ParamValue::of_float(1.0F));
  reserved.data[2] = 1;
  CHECK(err(reserved) == ErrorCode::out_of_range);
  hal::CanFrame rtr = encode_simple(1, Command::enable);
  rtr.flags = hal::CanFrame::kRemote;
  CHECK(err(rtr) == ErrorCode::remote_frame);
}

TEST_CASE("protocol: replies round-trip, telemetry saturates", "[protocol]") {
  const Reply s = decode_reply(encode_status(7, {1, 0, kFlagAtTarget, ErrorCode::not_enabled, -987654}));
  REQUIRE(s.kind == Reply::Kind::status);
  CHECK(s.node == 7);
  CHECK(s.status.state == 1);
  CHECK(s.status.flags == kFlagAtTarget);
  CHECK(s.status.last_error == ErrorCode::not_enabled);
  CHECK(s.status.position_counts == -987654);

  const Reply m = decode_reply(encode_motion(7, {0.0123F, -45.67F, 99.99F, 65535}));
  REQUIRE(m.kind == Reply::Kind::motion);
  CHECK(m.motion.velocity_mps == Approx(0.0123F).margin(1e-4));
  CHECK(m.motion.u == Approx(-45.67F).margin(0.01));
  CHECK(m.motion.u_c == Approx(99.99F).margin(0.01));
  CHECK(m.motion.tick == 65535);
  const Reply big = decode_reply(encode_motion(7, {100.0F, -1e9F, std::numeric_limits<float>::quiet_NaN(), 0}));
  CHECK(big.motion.velocity_mps == Approx(3.2767F));
  CHECK(big.motion.u == Approx(-327.68F));
  CHECK(big.motion.u_c == Approx(-327.68F));  // NaN reads as the lowest value, never as a plausible one

  const Reply e = decode_reply(encode_error(7, ErrorCode::rejected, 0x05, 0, 16));
  REQUIRE(e.kind == Reply::Kind::error);
  CHECK(e.error == ErrorCode::rejected);
  CHECK(e.error_command == 0x05);
  CHECK(e.error_detail == 16);
  const Reply p = decode_reply(encode_param_value(7, ParamId::torque_limit_N, ParamValue::of_float(50.0F)));
  CHECK(p.kind == Reply::Kind::param_value);
  CHECK(p.param == ParamId::torque_limit_N);
  CHECK(p.value.as_float() == 50.0F);
  CHECK(decode_reply(encode_ack(7, 0x04)).ack_command == 0x04);
  CHECK(decode_reply(encode_heartbeat(7, 2, 9)).heartbeat_counter == 9);
  CHECK(decode_reply(encode_move(7, 1)).kind == Reply::Kind::none);
}

TEST_CASE("protocol: the parameter table is consistent", "[protocol]") {
  std::size_t n = 0;
  const ParamInfo* t = param_table(n);
  REQUIRE(n >= 17);
  NodeConfig c;
  for (std::size_t i = 0; i < n; ++i) {
    INFO(t[i].name);
    CHECK(find_param(static_cast<std::uint8_t>(t[i].id)) == &t[i]);
    CHECK(find_param(t[i].name) == &t[i]);
    if (i > 0) CHECK(static_cast<int>(t[i].id) > static_cast<int>(t[i - 1].id));
    // The defaults lie inside the accepted ranges, and set() then get() returns the value.
    const ParamValue v = get(c, t[i].id);
    CHECK(check_value(t[i], v) == ValueCheck::ok);
    NodeConfig copy = c;
    CHECK(set(copy, t[i].id, v) == !t[i].read_only);
    CHECK(get(copy, t[i].id).bits == v.bits);
  }
  CHECK(find_param("no_such_param") == nullptr);
  CHECK(node_settings_valid(c.node));
  c.node.soft_limit_min_counts = 10;
  c.node.soft_limit_max_counts = 9;
  CHECK_FALSE(node_settings_valid(c.node));
}

TEST_CASE("protocol: MOTION encodes every non-finite value as the lowest value", "[protocol]") {
  // Fuzzing found +inf encoded as +32767 (a saturated, plausible-looking reading); docs/protocol.md says a
  // non-finite value reads as the lowest value. Each field, each non-finite value; the raw int16 is checked.
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto field = [](const hal::CanFrame& f, std::size_t at) {
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(f.data[at] | (f.data[at + 1] << 8)));
  };
  for (const float bad : {inf, -inf, nan, -nan}) {
    INFO("value " << bad);
    const hal::CanFrame v = encode_motion(3, {bad, 1.0F, -1.0F, 7});
    CHECK(field(v, 0) == -32768);
    CHECK(field(v, 2) == 100);
    CHECK(field(v, 4) == -100);
    const hal::CanFrame u = encode_motion(3, {0.5F, bad, 1.0F, 7});
    CHECK(field(u, 0) == 5000);
    CHECK(field(u, 2) == -32768);
    CHECK(field(u, 4) == 100);
    const hal::CanFrame uc = encode_motion(3, {0.5F, 1.0F, bad, 7});
    CHECK(field(uc, 2) == 100);
    CHECK(field(uc, 4) == -32768);
    CHECK(decode_reply(uc).motion.u_c == Approx(-327.68F));
  }
  // Finite values saturate with their sign, however large (even where value / unit overflows the float).
  const hal::CanFrame big = encode_motion(3, {std::numeric_limits<float>::max(), 1e30F, -1e30F, 0});
  CHECK(field(big, 0) == 32767);
  CHECK(field(big, 2) == 32767);
  CHECK(field(big, 4) == -32768);
}

TEST_CASE("protocol: the stream's frames round-trip, malformed ones name their error", "[protocol][stream]") {
  const StreamBegin b{0xDEADBEEFU, 1000, 255, true, 15};
  Request r = decode(encode_stream_begin(1, b), 1);
  REQUIRE(r.kind == Request::Kind::command);
  CHECK(r.command == Command::stream_begin);
  CHECK(r.stream_begin.start == 0xDEADBEEFU);
  CHECK(r.stream_begin.period_ticks == 1000);
  CHECK(r.stream_begin.timeout_ticks() == 2550);
  CHECK(r.stream_begin.start_on_sync);
  CHECK(r.stream_begin.velocity_shift == 15);
  CHECK(StreamBegin{}.timeout_ticks() == kStreamDefaultTimeoutTicks);
  for (const bool last : {false, true}) {
    for (const bool vel : {false, true}) {
      const StreamPoint p{65535, -2147483647 - 1, vel, -32768, last};
      const hal::CanFrame f = encode_stream_point(3, p);
      CHECK(f.len == (vel ? 8 : 6));
      r = decode(f, 3);
      REQUIRE(r.kind == Request::Kind::command);
      CHECK(r.command == (last ? Command::stream_last : Command::stream_point));
      CHECK(r.point.sequence == 65535);
      CHECK(r.point.position_counts == -2147483647 - 1);
      CHECK(r.point.has_velocity == vel);
      CHECK(r.point.velocity == (vel ? -32768 : 0));
      CHECK(r.point.last == last);
    }
  }
  auto err = [](const hal::CanFrame& f) {
    const Request q = decode(f, 1);
    return q.kind == Request::Kind::invalid ? q.error : ErrorCode::none;
  };
  CHECK(err(raw(can_id(1, Command::stream_point), {0, 0, 0, 0, 0})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, Command::stream_last), {0, 0, 0, 0, 0, 0, 0})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, Command::stream_begin), {0, 0, 0, 0, 1, 0, 0})) == ErrorCode::wrong_length);
  CHECK(err(raw(can_id(1, Command::stream_abort), {0})) == ErrorCode::wrong_length);
  CHECK(err(encode_stream_begin(1, {0, 0, 0, false, 0})) == ErrorCode::out_of_range);     // period 0
  CHECK(err(encode_stream_begin(1, {0, 1001, 0, false, 0})) == ErrorCode::out_of_range);  // period > 1000
  CHECK(err(encode_stream_begin(1, {0, 1, 0, true, 0})) == ErrorCode::out_of_range);      // SYNC + 0 ticks
  CHECK(err(encode_stream_begin(1, {0, 1, 0, false, 0})) == ErrorCode::none);             // tick 0: at once
  hal::CanFrame reserved = encode_stream_begin(1, {5, 1, 0, false, 0});
  reserved.data[7] |= 0x02U;
  CHECK(err(reserved) == ErrorCode::out_of_range);
  // Another node's stream is not this node's: ignored, never answered.
  CHECK(decode(encode_stream_point(2, {}), 1).kind == Request::Kind::ignore);
  CHECK(decode(encode_stream_begin(2, {}), 1).kind == Request::Kind::ignore);
  const Reply s = decode_reply(encode_stream_status(4, {2, 300, 0, 1, 0, 0, 0}));
  REQUIRE(s.kind == Reply::Kind::stream_status);
  CHECK(s.node == 4);
  CHECK(s.stream.state == 2);
  CHECK(s.stream.accepted == 300);
  CHECK(s.stream.gaps == 1);
}
