// The setpoint stream over the protocol, on the fakes (docs/protocol.md "The setpoint stream"): the node's reference
// is the stream's, tick for tick; a start on SYNC begins on the same tick after the SYNC whatever the node's own tick
// count; the refusals and their ERROR details; STREAM_STATUS and the STATUS flags. The stream's faults against the
// simulated plant (underrun, timeout, overrun, gap, another node's stream): tests/test_stream_node.cpp.
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "fake_bus.hpp"
#include "fake_drive.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"

using namespace firmware;
using protocol::Command;
using protocol::ErrorCode;
using protocol::Reply;

namespace {

struct Rig {
  static constexpr std::uint8_t kNode = 3;
  fakes::FakeBus bus{2, 8192};
  hal::CanBus& host = bus.port(1);
  fakes::FakeDrive drive{1e-6, 100.0};
  axis::Axis ax{drive};
  node::AxisNode node{ax, bus.port(0), kNode};
  std::vector<Reply> seen;

  Rig() {
    protocol::NodeConfig c;
    c.axis = axis::shipped_params();
    REQUIRE(node.configure(c) == ErrorCode::none);
  }
  void send(const hal::CanFrame& f) { REQUIRE(host.send(f) == hal::CanStatus::ok); }
  void tick() {
    node.poll(64);
    node.tick();
    drive.advance(1e-3);
    collect();
  }
  void collect() {
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) seen.push_back(protocol::decode_reply(f));
  }
  void enable() {
    send(protocol::encode_simple(kNode, Command::enable));
    for (int i = 0; i < 20 && ax.state() != axis::AxisState::enabled; ++i) tick();
    REQUIRE(ax.state() == axis::AxisState::enabled);
  }
  // The replies of one kind seen since the last call, then forgotten.
  std::vector<Reply> take(Reply::Kind k) {
    std::vector<Reply> out;
    for (const auto& r : seen) {
      if (r.kind == k) out.push_back(r);
    }
    seen.clear();
    return out;
  }
};

// A path in counts at tick i of the stream (a smooth S-curve of 20000 counts over 400 ticks), and its velocity.
std::int32_t path(int i) {
  const double s = i >= 400 ? 1.0 : i / 400.0;
  return static_cast<std::int32_t>(20000.0 * s * s * (3.0 - 2.0 * s));
}
std::int16_t path_velocity(int i, int shift) {
  const double s = i >= 400 ? 1.0 : i / 400.0;
  const double cps = 20000.0 * 6.0 * s * (1.0 - s) / 0.4;
  return static_cast<std::int16_t>(cps / static_cast<double>(1 << shift));
}

}  // namespace

TEST_CASE("node stream: the axis's reference is the stream's, tick for tick, and ends at rest on the last point",
          "[node][stream]") {
  Rig rig;
  // The axis ticked before the node's first tick (axisd does, for a first feedback sample): the stream is numbered by
  // the axis's ticks, MOTION's, not the node's.
  rig.ax.tick();
  rig.ax.tick();
  rig.enable();
  // The same points into a stream of our own: what the node's axis must be given.
  axis::SetpointStream<64> twin;
  constexpr int kPeriod = 5, kPoints = 81, kShift = 2;
  rig.tick();
  const std::uint32_t now = rig.ax.telemetry().tick;
  const std::uint32_t start_tick = now + 10;
  rig.send(protocol::encode_stream_begin(Rig::kNode, {start_tick, kPeriod, 0, false, kShift}));
  axis::StreamConfig tc;
  tc.start_tick = start_tick;
  tc.period_ticks = kPeriod;
  REQUIRE(twin.begin(tc) == axis::StreamPush::ok);
  int sent = 0;
  std::vector<std::int32_t> node_targets, twin_targets;
  bool flag_seen = false;
  for (int k = 0; k < 520; ++k) {
    // Three periods ahead, as a host would.
    while (sent < kPoints && static_cast<std::int64_t>(start_tick) + sent * kPeriod <=
                                 static_cast<std::int64_t>(rig.ax.telemetry().tick) + 3 * kPeriod) {
      const protocol::StreamPoint p{static_cast<std::uint16_t>(sent), path(sent * kPeriod), true,
                                    path_velocity(sent * kPeriod, kShift), sent == kPoints - 1};
      rig.send(protocol::encode_stream_point(Rig::kNode, p));
      axis::StreamSetpoint q;
      q.sequence = p.sequence;
      q.position_counts = p.position_counts;
      q.has_velocity = true;
      q.velocity_cps = static_cast<float>(p.velocity) * static_cast<float>(1 << kShift);
      q.last = p.last;
      REQUIRE(twin.push(q) == axis::StreamPush::ok);
      sent++;
    }
    const std::uint32_t tick = rig.ax.telemetry().tick + 1;
    const axis::StreamReference r = twin.step(tick);
    rig.tick();
    if (r.active) {
      twin_targets.push_back(r.position_counts);
      node_targets.push_back(rig.ax.telemetry().target_counts);
    }
    for (const auto& s : rig.take(Reply::Kind::status)) {
      flag_seen = flag_seen || (s.status.flags & protocol::kFlagStreamActive) != 0;
    }
  }
  REQUIRE(twin_targets.size() > 400);
  CHECK(node_targets == twin_targets);
  CHECK(flag_seen);
  CHECK(rig.ax.telemetry().target_counts == 20000);
  CHECK(rig.node.stream_state() == axis::StreamState::finished);
  const axis::StreamCounters c = rig.node.stream_counters();
  CHECK(c.accepted == static_cast<std::uint32_t>(kPoints));
  CHECK(c.underruns == 0);
  CHECK(c.gaps + c.late + c.overruns + c.invalid == 0);
  // A MOVE afterwards starts from the stream's last point (no jump back to where the profile was).
  rig.send(protocol::encode_move(Rig::kNode, 20500));
  rig.tick();
  CHECK(rig.ax.telemetry().target_counts >= 20000);
  CHECK(rig.ax.telemetry().target_counts <= 20010);
}

TEST_CASE("node stream: begun on SYNC, two nodes start on the same tick after it whatever their tick counts",
          "[node][stream]") {
  Rig a, b;
  a.enable();
  b.enable();
  for (int i = 0; i < 37; ++i) a.tick();  // a's tick count is 37 ahead of b's
  for (Rig* r : {&a, &b}) {
    r->send(protocol::encode_stream_begin(Rig::kNode, {4, 1, 0, true, 0}));
    for (int i = 0; i < 8; ++i) {
      r->send(
          protocol::encode_stream_point(Rig::kNode, {static_cast<std::uint16_t>(i), 100 * (i + 1), false, 0, i == 7}));
    }
    r->tick();  // armed: no SYNC yet, nothing moves however long it waits
    r->tick();
    CHECK(r->node.stream_state() == axis::StreamState::armed);
  }
  const std::uint32_t sync_a = a.ax.telemetry().tick, sync_b = b.ax.telemetry().tick;
  CHECK(sync_a == sync_b + 37);
  for (Rig* r : {&a, &b}) r->send(protocol::encode_sync(1));
  std::int64_t first_a = -1, first_b = -1;
  for (int k = 1; k <= 20; ++k) {
    for (Rig* r : {&a, &b}) {
      r->tick();
      auto& first = r == &a ? first_a : first_b;
      if (first < 0 && r->ax.telemetry().target_counts == 100) first = k;
    }
  }
  CHECK(first_a == 4);  // the 4th tick after the SYNC, on both
  CHECK(first_b == 4);
}

TEST_CASE("node stream: refusals name their reason, and every other command ends the stream", "[node][stream]") {
  Rig rig;
  const auto error_of = [&](const hal::CanFrame& f) {
    rig.seen.clear();
    rig.send(f);
    rig.node.poll(64);
    rig.collect();
    const auto e = rig.take(Reply::Kind::error);
    REQUIRE(e.size() == 1);
    return e[0];
  };
  // Disabled: no stream.
  Reply e = error_of(protocol::encode_stream_begin(Rig::kNode, {0, 1, 0, false, 0}));
  CHECK(e.error == ErrorCode::not_enabled);
  e = error_of(protocol::encode_stream_point(Rig::kNode, {0, 0, false, 0, false}));
  CHECK(e.error == ErrorCode::stream_refused);
  CHECK(e.error_detail == static_cast<std::uint8_t>(axis::StreamPush::not_started));
  CHECK(e.error_command == static_cast<std::uint8_t>(Command::stream_point));
  rig.enable();
  const std::uint32_t t0 = rig.ax.telemetry().tick;
  rig.seen.clear();
  rig.send(protocol::encode_stream_begin(Rig::kNode, {t0 + 100, 1, 0, false, 0}));
  rig.node.poll(64);
  rig.collect();
  const auto acks = rig.take(Reply::Kind::ack);
  REQUIRE(acks.size() == 1);
  CHECK(acks[0].ack_command == static_cast<std::uint8_t>(Command::stream_begin));
  rig.send(protocol::encode_stream_point(Rig::kNode, {0, 10, false, 0, false}));
  e = error_of(protocol::encode_stream_point(Rig::kNode, {2, 30, false, 0, false}));  // 1 is missing
  CHECK(e.error_detail == static_cast<std::uint8_t>(axis::StreamPush::gap));
  e = error_of(protocol::encode_stream_point(Rig::kNode, {0, 10, false, 0, false}));  // a repeat
  CHECK(e.error_detail == static_cast<std::uint8_t>(axis::StreamPush::late));
  e = error_of(protocol::encode_stream_point(Rig::kNode, {1, 2000000000, false, 0, false}));
  CHECK(e.error == ErrorCode::outside_soft_limits);
  // A velocity beyond 2^23 counts per period is refused as invalid (32767 * 2^15 counts/s at period 1 is not).
  rig.send(protocol::encode_simple(Rig::kNode, Command::stream_abort));
  rig.tick();
  rig.send(protocol::encode_stream_begin(Rig::kNode, {t0 + 100, 1000, 0, false, 15}));
  rig.send(protocol::encode_stream_point(Rig::kNode, {0, 0, false, 0, false}));
  e = error_of(protocol::encode_stream_point(Rig::kNode, {1, 5, true, 32767, false}));
  CHECK(e.error_detail == static_cast<std::uint8_t>(axis::StreamPush::invalid));
  // A MOVE ends the stream (the host's newest intent wins): points after it are refused.
  rig.send(protocol::encode_move(Rig::kNode, 50));
  rig.tick();
  e = error_of(protocol::encode_stream_point(Rig::kNode, {1, 5, false, 0, false}));
  CHECK(e.error_detail == static_cast<std::uint8_t>(axis::StreamPush::not_started));
  // STREAM_STATUS was sent while the stream was armed, with its counters.
  rig.seen.clear();
  rig.send(protocol::encode_stream_begin(Rig::kNode, {t0 + 1000, 1, 0, false, 0}));
  for (int i = 0; i < 10; ++i) rig.tick();
  const auto ss = rig.take(Reply::Kind::stream_status);
  REQUIRE_FALSE(ss.empty());
  CHECK(ss.back().stream.state == static_cast<std::uint8_t>(axis::StreamState::armed));
}

TEST_CASE("node stream: a STREAM_BEGIN during a stream replaces it: the axis holds, then follows the new one",
          "[node][stream]") {
  Rig rig;
  rig.enable();
  const std::uint32_t t0 = rig.ax.telemetry().tick;
  rig.send(protocol::encode_stream_begin(Rig::kNode, {t0 + 2, 1, 0, false, 0}));
  for (int i = 0; i < 20; ++i) {  // a ramp of 10 counts per tick, without velocities
    rig.send(protocol::encode_stream_point(Rig::kNode, {static_cast<std::uint16_t>(i), 10 * i, false, 0, false}));
  }
  for (int k = 0; k < 8; ++k) rig.tick();
  const std::int32_t held = rig.ax.telemetry().target_counts;
  CHECK(held > 0);
  CHECK(rig.node.stream_state() == axis::StreamState::running);
  // The new stream starts 5 ticks from now, at 1000 counts, and ends there.
  const std::uint32_t t1 = rig.ax.telemetry().tick;
  rig.send(protocol::encode_stream_begin(Rig::kNode, {t1 + 5, 1, 0, false, 0}));
  rig.send(protocol::encode_stream_point(Rig::kNode, {0, 1000, false, 0, false}));
  rig.send(protocol::encode_stream_point(Rig::kNode, {1, 1000, false, 0, true}));
  std::vector<std::int32_t> targets;
  for (int k = 0; k < 10; ++k) {
    rig.tick();
    targets.push_back(rig.ax.telemetry().target_counts);
  }
  // Until the new start the old stream's last reference holds (no jump, no running on); then the new one's.
  for (int k = 0; k < 4; ++k) CHECK(targets[static_cast<std::size_t>(k)] == held);
  CHECK(targets.back() == 1000);
  CHECK(rig.node.stream_state() == axis::StreamState::finished);
}
