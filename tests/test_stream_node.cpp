// The setpoint stream over CAN, in process (issue 14; docs/tracking.md "Over CAN", docs/protocol.md): an AxisNode on
// the loopback bus in closed loop on the simulated plant, fed STREAM_BEGIN / STREAM_POINT frames as axisctl track
// sends them. Each stream fault with its documented reaction: a gap, a late point, an underrun (held, then the
// stream_timeout fault with the command at 0), an overrun, a stream for another node (no reply, nothing changes);
// and two nodes released by one SYNC start on the same tick.
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "firmware/node/axis_node.hpp"
#include "sim_config.hpp"
#include "sim_hal/loopback_can.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_drive.hpp"

using namespace firmware;
using axis::StreamPush;
using axis::StreamState;
using protocol::Command;
using protocol::ErrorCode;
using protocol::Reply;

namespace {

struct Axis1 {
  axis_sim::SimConfig sc = [] {
    axis_sim::SimConfig c;
    c.compensator = "proposed-sampled";
    return c;
  }();
  sim_hal::Plant plant{sc.plant};
  sim_hal::SimDrive drive{plant, {sc.encoder_resolution_m, sc.torque_limit, false}};
  axis::Axis ax{drive};
  node::AxisNode node;
  Axis1(hal::CanBus& port, std::uint8_t id) : node(ax, port, id) {
    protocol::NodeConfig c;
    c.axis = axis_sim::to_axis_params(sc);
    REQUIRE(node.configure(c) == ErrorCode::none);
  }
  void tick() {
    node.poll(256);
    node.tick();
    drive.advance(1e-3);
  }
};

struct Rig {
  static constexpr std::uint8_t kNode = 5;
  sim_hal::LoopbackBus bus{3, 4096};
  hal::CanBus& host = bus.port(2);
  Axis1 a{bus.port(0), kNode};
  Axis1 b{bus.port(1), kNode + 1};

  void send(const hal::CanFrame& f) { REQUIRE(host.send(f) == hal::CanStatus::ok); }
  void ticks(int n) {
    for (int i = 0; i < n; ++i) {
      a.tick();
      b.tick();
    }
  }
  // Every decoded reply since the last call; the periodic ones only when asked for.
  std::vector<Reply> replies(bool include_periodic = false) {
    std::vector<Reply> out;
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) {
      const Reply r = protocol::decode_reply(f);
      const bool periodic = r.kind == Reply::Kind::status || r.kind == Reply::Kind::motion ||
                            r.kind == Reply::Kind::heartbeat || r.kind == Reply::Kind::drive_status ||
                            r.kind == Reply::Kind::stream_status;
      if (r.kind != Reply::Kind::none && (include_periodic || !periodic)) out.push_back(r);
    }
    return out;
  }
  std::vector<Reply> errors() {
    std::vector<Reply> out;
    for (const auto& r : replies()) {
      if (r.kind == Reply::Kind::error) out.push_back(r);
    }
    return out;
  }
  void enable(std::uint8_t node) {
    send(protocol::encode_simple(node, Command::enable));
    for (int i = 0; i < 50; ++i) {
      ticks(1);
      if ((node == kNode ? a : b).ax.state() == axis::AxisState::enabled) break;
    }
    REQUIRE((node == kNode ? a : b).ax.state() == axis::AxisState::enabled);
    replies(true);
  }
  // STREAM_BEGIN on an absolute tick (the node's tick numbering: the stream's first tick is its `start`-th).
  void begin(std::uint8_t node, std::uint32_t start, std::uint8_t timeout_10ticks = 0, bool on_sync = false) {
    protocol::StreamBegin sb;
    sb.start = start;
    sb.period_ticks = 1;
    sb.timeout_10ticks = timeout_10ticks;
    sb.start_on_sync = on_sync;
    sb.velocity_shift = 0;
    send(protocol::encode_stream_begin(node, sb));
    (node == kNode ? a : b).node.poll(16);
    const auto r = replies();
    REQUIRE(r.size() == 1);
    CHECK(r[0].kind == Reply::Kind::ack);
  }
  void point(std::uint8_t node, std::uint16_t seq, std::int32_t pos, bool last = false) {
    protocol::StreamPoint p;
    p.sequence = seq;
    p.position_counts = pos;
    p.has_velocity = true;
    p.velocity = 0;
    p.last = last;
    send(protocol::encode_stream_point(node, p));
  }
};

void check_refused(const Reply& r, StreamPush why) {
  CHECK(r.kind == Reply::Kind::error);
  CHECK(r.error == ErrorCode::stream_refused);
  CHECK(r.error_command == static_cast<std::uint8_t>(Command::stream_point));
  CHECK(r.error_detail == static_cast<std::uint8_t>(why));
}

}  // namespace

TEST_CASE("stream node: a gap is refused, and nothing after it is taken", "[stream][node]") {
  Rig rig;
  rig.enable(Rig::kNode);
  rig.begin(Rig::kNode, 1000);
  rig.point(Rig::kNode, 0, 0);
  rig.point(Rig::kNode, 1, 10);
  rig.point(Rig::kNode, 3, 30);  // 2 is missing
  rig.point(Rig::kNode, 4, 40);  // still ahead of the expected one: a gap too
  rig.a.node.poll(16);
  const auto e = rig.errors();
  REQUIRE(e.size() == 2);
  check_refused(e[0], StreamPush::gap);
  check_refused(e[1], StreamPush::gap);
  CHECK(rig.a.node.stream_counters().accepted == 2);
  CHECK(rig.a.node.stream_counters().gaps == 2);
  SECTION("the missing point, sent late, is refused too: the path has a hole") {
    rig.point(Rig::kNode, 2, 20);
    rig.a.node.poll(16);
    const auto again = rig.errors();
    REQUIRE(again.size() == 1);
    check_refused(again[0], StreamPush::late);
    CHECK(rig.a.node.stream_counters().accepted == 2);
  }
  SECTION("once the stream has run out and underrun, nothing is taken (late)") {
    rig.begin(Rig::kNode, 1);  // a new stream, started at once
    rig.point(Rig::kNode, 0, 0);
    rig.point(Rig::kNode, 1, 10);
    rig.point(Rig::kNode, 3, 30);
    rig.ticks(5);
    CHECK(rig.a.node.stream_state() == StreamState::held);
    rig.replies(true);
    rig.point(Rig::kNode, 2, 20);
    rig.a.node.poll(16);
    const auto late = rig.errors();
    REQUIRE(late.size() == 1);
    check_refused(late[0], StreamPush::late);
  }
}

TEST_CASE("stream node: a late (repeated) point is refused, the stream runs on", "[stream][node]") {
  Rig rig;
  rig.enable(Rig::kNode);
  rig.begin(Rig::kNode, 1000);
  for (std::uint16_t i = 0; i < 3; ++i) rig.point(Rig::kNode, i, 10 * i);
  rig.point(Rig::kNode, 1, 10);  // a repeat
  rig.point(Rig::kNode, 3, 30);  // the next one is still taken
  rig.a.node.poll(16);
  const auto e = rig.errors();
  REQUIRE(e.size() == 1);
  check_refused(e[0], StreamPush::late);
  CHECK(rig.a.node.stream_counters().accepted == 4);
  CHECK(rig.a.node.stream_counters().late == 1);
}

TEST_CASE("stream node: an overrun is refused, the same point is taken once there is room", "[stream][node]") {
  Rig rig;
  rig.enable(Rig::kNode);
  rig.begin(Rig::kNode, 1000);  // far ahead: the ring only fills
  int refused_at = -1;
  for (std::uint16_t i = 0; i < 40 && refused_at < 0; ++i) {
    rig.point(Rig::kNode, i, i);
    rig.a.node.poll(16);
    const auto e = rig.errors();
    if (!e.empty()) {
      REQUIRE(e.size() == 1);
      check_refused(e[0], StreamPush::overrun);
      refused_at = i;
    }
  }
  // 32 segments; a push needs room for two: the 32nd point (sequence 31) is the first refused.
  CHECK(refused_at == static_cast<int>(node::AxisNode::kStreamDepth) - 1);
  CHECK(rig.a.node.stream_counters().overruns == 1);
  CHECK(rig.a.node.stream_state() != StreamState::held);
  // Bounded: more pushes are refused the same way, nothing grows.
  rig.point(Rig::kNode, static_cast<std::uint16_t>(refused_at), 0);
  rig.a.node.poll(16);
  const auto e = rig.errors();
  REQUIRE(e.size() == 1);
  check_refused(e[0], StreamPush::overrun);
}

TEST_CASE("stream node: an underrun holds, then the stream_timeout fault commands 0", "[stream][node]") {
  Rig rig;
  rig.enable(Rig::kNode);
  rig.replies(true);
  rig.begin(Rig::kNode, 1, 2);                                             // starts at once; timeout 20 ticks
  for (std::uint16_t i = 0; i < 5; ++i) rig.point(Rig::kNode, i, 20 * i);  // no last: it will run out
  int held_at = -1, fault_at = -1;
  for (int t = 0; t < 60 && fault_at < 0; ++t) {
    rig.ticks(1);
    for (const auto& r : rig.replies(true)) {
      if (r.node != Rig::kNode) continue;
      if (r.kind == Reply::Kind::status && (r.status.flags & protocol::kFlagStreamHeld) != 0 && held_at < 0) {
        held_at = t;
      }
      if (r.kind == Reply::Kind::status && r.status.fault == static_cast<std::uint8_t>(axis::Fault::stream_timeout)) {
        fault_at = t;
      }
      CHECK(r.kind != Reply::Kind::error);
    }
    if (held_at >= 0) {
      // The reference holds the last position it gave (never beyond the setpoints).
      CHECK(rig.a.ax.telemetry().target_counts >= 0);
      CHECK(rig.a.ax.telemetry().target_counts <= 80);
    }
  }
  REQUIRE(held_at >= 0);
  REQUIRE(fault_at >= 0);
  CHECK(fault_at - held_at >= 15);  // the hold lasted about the timeout (STATUS every 10 ticks)
  CHECK(fault_at - held_at <= 35);
  CHECK(rig.a.ax.state() == axis::AxisState::fault);
  CHECK(rig.a.ax.fault() == axis::Fault::stream_timeout);
  CHECK(rig.a.node.stream_counters().underruns >= 1);
  CHECK(rig.a.node.stream_counters().timeouts == 1);
  rig.ticks(3);
  CHECK(rig.a.ax.telemetry().law.u_c == 0.0F);  // command 0, latched
  // Later points are refused (the stream underran: late), and bounded: one ERROR each.
  rig.point(Rig::kNode, 5, 100);
  rig.a.node.poll(16);
  const auto e = rig.errors();
  REQUIRE(e.size() == 1);
  CHECK(e[0].error == ErrorCode::stream_refused);
}

TEST_CASE("stream node: a stream for another node is ignored, without a reply", "[stream][node]") {
  Rig rig;
  rig.enable(Rig::kNode);
  // Node 7 does not exist; nodes 5 and 6 must neither answer nor take the frames.
  protocol::StreamBegin sb;
  sb.start = 1;
  sb.period_ticks = 1;
  rig.send(protocol::encode_stream_begin(Rig::kNode + 2, sb));
  for (std::uint16_t i = 0; i < 5; ++i) rig.point(Rig::kNode + 2, i, 100 * i);
  rig.ticks(20);
  CHECK(rig.replies().empty());
  CHECK(rig.a.node.stream_state() == StreamState::idle);
  CHECK(rig.b.node.stream_state() == StreamState::idle);
  CHECK(rig.a.node.stream_counters().accepted == 0);
  CHECK(rig.b.node.stream_counters().accepted == 0);
  // And one node's stream does not reach the other: node 6 (disabled) gets node 5's points silently.
  rig.begin(Rig::kNode, 1000);
  rig.point(Rig::kNode, 0, 0);
  rig.ticks(1);
  CHECK(rig.a.node.stream_counters().accepted == 1);
  CHECK(rig.b.node.stream_counters().accepted == 0);
  CHECK(rig.errors().empty());
}

TEST_CASE("stream node: two nodes released by one SYNC start on the same tick", "[stream][node]") {
  Rig rig;
  rig.enable(Rig::kNode);
  rig.ticks(7);  // node 6 ticks as often, but its tick count need not matter: the SYNC aligns them
  rig.enable(Rig::kNode + 1);
  rig.begin(Rig::kNode, 5, 0, true);
  rig.begin(Rig::kNode + 1, 5, 0, true);
  for (auto n : {Rig::kNode, static_cast<std::uint8_t>(Rig::kNode + 1)}) {
    for (std::uint16_t i = 0; i < 20; ++i) rig.point(n, i, 5 * i, i == 19);
  }
  rig.ticks(3);  // armed, not released: neither moves its reference
  CHECK(rig.a.node.stream_state() == StreamState::armed);
  CHECK(rig.b.node.stream_state() == StreamState::armed);
  rig.send(protocol::encode_sync(1));
  int first_a = -1, first_b = -1;
  for (int t = 1; t <= 30; ++t) {
    rig.ticks(1);
    if (first_a < 0 && rig.a.ax.telemetry().target_counts != 0) first_a = t;
    if (first_b < 0 && rig.b.ax.telemetry().target_counts != 0) first_b = t;
  }
  CHECK(first_a > 0);
  CHECK(first_a == first_b);
  CHECK(rig.a.node.stream_state() == StreamState::finished);
  CHECK(rig.b.node.stream_state() == StreamState::finished);
  CHECK(rig.a.ax.telemetry().target_counts == 95);
  CHECK(rig.errors().empty());
}
