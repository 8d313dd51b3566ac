// The CAN axis node on the fakes (an in-memory bus, a frictionless mass-damper behind hal::Drive): every command
// answered as docs/protocol.md says, malformed frames refused without a change, soft limits, the setpoint timeout,
// the reply budget. The cases whose figures come from the simulated stick-slip plant (positions reached, random
// frames in closed loop): tests/test_axis_node_closed_loop.cpp.
#include <algorithm>
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "fake_bus.hpp"
#include "fake_drive.hpp"
#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"

using namespace firmware;
using protocol::Command;
using protocol::ErrorCode;
using protocol::ParamId;
using protocol::ParamValue;
using protocol::Reply;

namespace {

struct Rig {
  static constexpr std::uint8_t kNode = 5;
  fakes::FakeBus bus{2, 4096};
  hal::CanBus& host = bus.port(1);
  // The shipped set (proposed-sampled, 1 um, 100 N) on a mass-damper with the model's J and B, without friction.
  fakes::FakeDrive drive{1e-6, 100.0};
  axis::Axis ax{drive};
  node::AxisNode node{ax, bus.port(0), kNode};

  Rig() {
    protocol::NodeConfig c;
    c.axis = axis::shipped_params();
    REQUIRE(node.configure(c) == ErrorCode::none);
  }
  void send(const hal::CanFrame& f) { REQUIRE(host.send(f) == hal::CanStatus::ok); }
  void ticks(int n) {
    for (int i = 0; i < n; ++i) {
      node.poll(64);
      node.tick();
      drive.advance(1e-3);
    }
  }
  // Replies to the host, in order, other than the periodic ones.
  std::vector<Reply> replies(bool include_periodic = false) {
    std::vector<Reply> out;
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) {
      const Reply r = protocol::decode_reply(f);
      const bool periodic = r.kind == Reply::Kind::status || r.kind == Reply::Kind::motion ||
                            r.kind == Reply::Kind::heartbeat || r.kind == Reply::Kind::drive_status;
      if (include_periodic || !periodic) out.push_back(r);
    }
    return out;
  }
  // Sends a request, lets the node handle it, and returns the one reply it must produce.
  Reply request(const hal::CanFrame& f) {
    replies(true);
    send(f);
    node.poll(64);
    auto r = replies();
    REQUIRE(r.size() == 1);
    return r[0];
  }
};

}  // namespace

TEST_CASE("node: status frames at the configured rate, heartbeat every 100 ticks", "[node]") {
  Rig rig;
  rig.replies(true);
  rig.ticks(200);
  int status = 0, motion = 0, heartbeat = 0;
  for (const Reply& r : rig.replies(true)) {
    status += r.kind == Reply::Kind::status;
    motion += r.kind == Reply::Kind::motion;
    heartbeat += r.kind == Reply::Kind::heartbeat;
  }
  CHECK(status == 20);  // 100 Hz by default
  CHECK(motion == 20);
  CHECK(heartbeat == 2);
  CHECK(rig.request(protocol::encode_set_param(Rig::kNode, ParamId::status_rate_hz, ParamValue::of_int(0))).kind ==
        Reply::Kind::param_value);
  rig.ticks(100);
  for (const Reply& r : rig.replies(true)) CHECK(r.kind != Reply::Kind::status);
}

TEST_CASE("node: soft limits refuse a target and keep the old one", "[node]") {
  Rig rig;
  rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
  rig.ticks(1);  // the first enabled tick holds the position; the profile starts there
  REQUIRE(rig.request(protocol::encode_set_param(Rig::kNode, ParamId::soft_limit_max_counts, ParamValue::of_int(2000)))
              .kind == Reply::Kind::param_value);
  rig.request(protocol::encode_move(Rig::kNode, 1500));
  const Reply r = rig.request(protocol::encode_move(Rig::kNode, 2001));
  CHECK(r.error == ErrorCode::outside_soft_limits);
  rig.ticks(1);  // the tick carries out the queued MOVE at its start
  CHECK(rig.node.profile().target_counts() == 1500);
  // A lower limit above the upper one is refused as a whole.
  const Reply bad =
      rig.request(protocol::encode_set_param(Rig::kNode, ParamId::soft_limit_min_counts, ParamValue::of_int(3000)));
  CHECK(bad.error == ErrorCode::out_of_range);
  CHECK(rig.node.config().node.soft_limit_min_counts == -1'000'000);
}

TEST_CASE("node: parameters refused by the stability certificate change nothing", "[node]") {
  Rig rig;
  const float kp = rig.node.config().axis.gains.kp;
  const Reply r = rig.request(protocol::encode_set_param(Rig::kNode, ParamId::kp, ParamValue::of_float(1e8F)));
  REQUIRE(r.kind == Reply::Kind::error);
  CHECK(r.error == ErrorCode::rejected);
  CHECK(r.error_param == static_cast<std::uint8_t>(ParamId::kp));
  CHECK(r.error_detail != 0);
  CHECK(rig.node.config().axis.gains.kp == kp);
  CHECK(rig.ax.params().gains.kp == kp);
  const Reply g = rig.request(protocol::encode_get_param(Rig::kNode, ParamId::kp));
  CHECK(g.value.as_float() == kp);
  const Reply ok = rig.request(protocol::encode_set_param(Rig::kNode, ParamId::fo_pos, ParamValue::of_float(18.0F)));
  CHECK(ok.kind == Reply::Kind::param_value);
  CHECK(rig.ax.params().compensator.fo_pos != 18.0F);  // prepared in the main loop, taken over by the next tick
  rig.ticks(1);
  CHECK(rig.ax.params().compensator.fo_pos == 18.0F);
}

TEST_CASE("node: the setpoint timeout holds, disables or faults", "[node]") {
  for (int action = 0; action <= 2; ++action) {
    Rig rig;
    INFO("action " << action);
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::timeout_action, ParamValue::of_int(action)));
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::setpoint_timeout_ms, ParamValue::of_int(100)));
    rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
    rig.send(protocol::encode_simple(Rig::kNode, Command::host_heartbeat));  // arms the timeout
    rig.send(protocol::encode_move(Rig::kNode, 100000, 0.1F, 2.0F));
    rig.ticks(99);
    CHECK(rig.node.counters().timeouts == 0);
    CHECK(rig.node.profile().active());
    rig.ticks(2);
    CHECK(rig.node.counters().timeouts == 1);
    CHECK(rig.node.status().flags & protocol::kFlagHostTimeout);
    if (action == 0) {
      CHECK(rig.ax.state() == axis::AxisState::enabled);
      rig.ticks(500);
      CHECK_FALSE(rig.node.profile().active());
      // Stopped at 2 m/s^2 from at most 0.1 m/s: well short of the target.
      CHECK(rig.node.profile().target_counts() < 20000);
    } else if (action == 1) {
      CHECK(rig.ax.state() == axis::AxisState::disabled);
    } else {
      CHECK(rig.ax.state() == axis::AxisState::fault);
      CHECK(rig.ax.fault() == axis::Fault::host_timeout);
    }
    // A heartbeat clears the flag.
    rig.send(protocol::encode_simple(Rig::kNode, Command::host_heartbeat));
    rig.ticks(1);
    CHECK_FALSE(rig.node.status().flags & protocol::kFlagHostTimeout);
  }
}

TEST_CASE("node: a node setting leaves the control law's state alone", "[node]") {
  // Two identical rigs; one gets node settings written in the middle of a move: the motion must be identical.
  Rig a, b;
  for (Rig* r : {&a, &b}) {
    r->request(protocol::encode_simple(Rig::kNode, Command::enable));
    r->request(protocol::encode_move(Rig::kNode, 3000, 0.05F, 1.0F));
  }
  a.ticks(50);
  b.ticks(50);
  CHECK(b.request(protocol::encode_set_param(Rig::kNode, ParamId::status_rate_hz, ParamValue::of_int(50))).kind ==
        Reply::Kind::param_value);
  CHECK(b.request(protocol::encode_set_param(Rig::kNode, ParamId::setpoint_timeout_ms, ParamValue::of_int(0))).kind ==
        Reply::Kind::param_value);
  for (int i = 0; i < 400; ++i) {
    a.ticks(1);
    b.ticks(1);
    REQUIRE(a.ax.telemetry().law.u_c == b.ax.telemetry().law.u_c);
    REQUIRE(a.ax.telemetry().position_counts == b.ax.telemetry().position_counts);
  }
}

TEST_CASE("node: without a first heartbeat the timeout is not armed", "[node]") {
  Rig rig;
  rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
  rig.ticks(3000);
  CHECK(rig.node.counters().timeouts == 0);
  CHECK(rig.ax.state() == axis::AxisState::enabled);
}

TEST_CASE("node: a burst of bad frames gets at most the reply budget per tick", "[node]") {
  Rig rig;
  rig.replies(true);
  for (int i = 0; i < 10; ++i) rig.send(protocol::encode_get_param(Rig::kNode, static_cast<ParamId>(200)));
  rig.node.poll(64);
  const auto r = rig.replies();
  CHECK(r.size() == node::AxisNode::kErrorRepliesPerTick);
  CHECK(rig.node.counters().errors_suppressed == 10 - node::AxisNode::kErrorRepliesPerTick);
  CHECK(rig.node.status().flags & protocol::kFlagErrorsSuppressed);
  CHECK(rig.node.status().last_error == ErrorCode::unknown_parameter);
}

TEST_CASE("node: the setpoint timeout counts only while enabled, and its disable zeroes the command at once",
          "[node]") {
  // Issue 7/10: a heartbeat pause while disabled fired the timeout at the first tick after ENABLE.
  for (int action = 1; action <= 2; ++action) {
    INFO("action " << action);
    Rig rig;
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::timeout_action, ParamValue::of_int(action)));
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::setpoint_timeout_ms, ParamValue::of_int(100)));
    rig.send(protocol::encode_simple(Rig::kNode, Command::host_heartbeat));  // arms the timeout
    rig.ticks(500);                                                          // disabled, no heartbeat
    CHECK(rig.node.counters().timeouts == 0);
    CHECK(rig.request(protocol::encode_simple(Rig::kNode, Command::enable)).kind == Reply::Kind::ack);
    rig.ticks(99);
    CHECK(rig.ax.state() == axis::AxisState::enabled);
    CHECK(rig.node.counters().timeouts == 0);
    // The timeout's own disable (or fault) leaves no command applied for another period.
    rig.send(protocol::encode_move(Rig::kNode, 5000, 0.1F, 2.0F));
    rig.node.poll(64);
    rig.node.tick();  // tick 100 since the enable: the law commands the move, then the timeout fires
    CHECK(rig.node.counters().timeouts == 1);
    CHECK(rig.drive.command() == 0.0);
  }
}

TEST_CASE("node: the timeout's hold while decelerating to a soft limit stays inside it", "[node]") {
  // Fuzzing found the hold (TrapezoidalProfile::stop) landing about v/2 counts past a move's target that sat at the
  // soft limit. Every timeout tick through the deceleration phase: the setpoint never passes the limit.
  for (int timeout_ms = 100; timeout_ms <= 160; ++timeout_ms) {
    INFO("timeout " << timeout_ms << " ms");
    Rig rig;
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::soft_limit_max_counts, ParamValue::of_int(10000)));
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::setpoint_timeout_ms, ParamValue::of_int(timeout_ms)));
    rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
    rig.ticks(1);
    rig.send(protocol::encode_simple(Rig::kNode, Command::host_heartbeat));  // arms the timeout
    rig.send(protocol::encode_move(Rig::kNode, 10000, 0.1F, 2.0F));          // 100 counts/tick, 2 counts/tick^2
    std::int32_t furthest = 0;
    for (int i = 0; i < 400; ++i) {
      rig.ticks(1);
      furthest = std::max(furthest, rig.ax.telemetry().target_counts);
    }
    CHECK(rig.node.counters().timeouts == 1);
    CHECK_FALSE(rig.node.profile().active());
    REQUIRE(furthest <= 10000);
  }
}

TEST_CASE("node: random replans never carry the setpoint outside the soft limits (property)", "[node]") {
  // Fuzzing found a MOVE that replans a fast move with a lower acceleration carrying the setpoint past the soft
  // limit: only the MOVE's target was checked, not the path. Random limits, moves towards them at high speed, then
  // replans (targets behind, at or near the limits, lower accelerations) at random ticks.
  std::mt19937 rng(20240611U);
  auto uniform = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto pick = [&rng](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  int outside = 0;
  int worst = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Rig rig;
    const int lo = -pick(0, 20000);
    const int hi = pick(0, 20000);
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::soft_limit_min_counts, ParamValue::of_int(lo)));
    rig.request(protocol::encode_set_param(Rig::kNode, ParamId::soft_limit_max_counts, ParamValue::of_int(hi)));
    rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
    rig.ticks(1);
    const int moves = pick(2, 5);
    for (int m = 0; m < moves; ++m) {
      const int kind = pick(0, 3);
      int target = 0;
      if (kind == 0) target = hi - pick(0, 50);
      if (kind == 1) target = lo + pick(0, 50);
      if (kind == 2) target = pick(lo, hi);
      if (kind == 3) target = (m % 2 == 0) ? hi : lo;
      // The first moves fast (to reach the limits' neighbourhood at speed), the later ones mostly slower to brake.
      const auto v = static_cast<float>(uniform(0.01, 1.0));
      const auto a = static_cast<float>(m == 0 ? uniform(1.0, 60.0) : uniform(0.001, m % 2 == 0 ? 60.0 : 2.0));
      rig.send(protocol::encode_move(Rig::kNode, target, v, a));
      const int ticks = m + 1 < moves ? pick(1, 200) : 3000;
      for (int i = 0; i < ticks; ++i) {
        rig.ticks(1);
        const std::int32_t s = rig.ax.telemetry().target_counts;
        if (s > hi || s < lo) {
          outside++;
          worst = std::max(worst, s > hi ? s - hi : lo - s);
        }
      }
    }
  }
  INFO("setpoints outside the limits " << outside << ", by at most " << worst << " counts");
  CHECK(outside == 0);
}

// Found by tests/fuzz/fuzz_node: ENABLE, MOVE and a narrower soft limit handled before one tick. The tick defers the
// MOVE to the first enabled tick, after it has applied the new limit; the deferred target was not clamped, so the
// profile started towards a target outside the soft limits.
TEST_CASE("node: a soft limit narrowed in the tick that defers a move clamps the move", "[node][fuzz]") {
  Rig rig;
  rig.ticks(1);
  rig.replies(true);
  rig.send(protocol::encode_simple(Rig::kNode, Command::enable));
  rig.send(protocol::encode_move(Rig::kNode, 0, 0.0F, 0.0F));
  rig.send(protocol::encode_set_param(Rig::kNode, ParamId::soft_limit_min_counts, ParamValue::of_int(2725)));
  rig.node.poll(64);
  const auto r = rig.replies();
  REQUIRE(r.size() == 3);
  CHECK(r[2].kind == Reply::Kind::param_value);
  rig.node.tick();
  REQUIRE(rig.ax.state() == axis::AxisState::enabled);
  REQUIRE(rig.node.profile().active());
  CHECK(rig.node.profile().target_counts() == 2725);
  for (int i = 0; i < 3000; ++i) {
    rig.node.tick();
    rig.drive.advance(1e-3);
    CHECK(rig.node.profile().target_counts() >= 2725);
  }
  CHECK(rig.ax.telemetry().target_counts == 2725);
}

TEST_CASE("node: the friction table is written node by node over the protocol and enabled whole", "[node][table]") {
  Rig rig;
  // Each accepted write is handed to the tick: one tick after each keeps the node's queue from filling.
  const auto set_i = [&](ParamId id, std::int32_t v) {
    const Reply r = rig.request(protocol::encode_set_param(Rig::kNode, id, ParamValue::of_int(v)));
    rig.ticks(1);
    return r;
  };
  const auto set_f = [&](ParamId id, float v) {
    const Reply r = rig.request(protocol::encode_set_param(Rig::kNode, id, ParamValue::of_float(v)));
    rig.ticks(1);
    return r;
  };
  REQUIRE(set_i(ParamId::friction_table_start_counts, -2000).kind == Reply::Kind::param_value);
  REQUIRE(set_i(ParamId::friction_table_cell_counts, 1000).kind == Reply::Kind::param_value);
  REQUIRE(set_i(ParamId::friction_table_cells, 4).kind == Reply::Kind::param_value);
  constexpr std::int32_t kNodes = control::FrictionTableParams::kMaxNodes;
  for (int q = 0; q < 4; ++q) {
    for (int i = 0; i <= 4; ++i) {
      REQUIRE(set_i(ParamId::friction_table_index, i + kNodes * q).kind == Reply::Kind::param_value);
      const float v = (q < 2 ? 13.0F : 10.0F) + 0.1F * static_cast<float>(i);
      const Reply r = set_f(ParamId::friction_table_value, v);
      REQUIRE(r.kind == Reply::Kind::param_value);
      CHECK(r.value.as_float() == v);
    }
  }
  CHECK_FALSE(rig.node.config().axis.friction_table.enabled);  // written, not yet in force
  REQUIRE(set_i(ParamId::friction_table_enabled, 1).kind == Reply::Kind::param_value);
  rig.ticks(1);
  const auto& t = rig.ax.params().friction_table;
  CHECK(t.enabled);
  CHECK(t.cells == 4);
  CHECK(t.fs_neg_N[3] == 13.3F);
  CHECK(t.fc_neg_N[4] == 10.4F);
  REQUIRE(set_i(ParamId::friction_table_index, 2 * kNodes + 1).kind == Reply::Kind::param_value);
  CHECK(rig.request(protocol::encode_get_param(Rig::kNode, ParamId::friction_table_value)).value.as_float() == 10.1F);
  // A table whose end lies beyond the count range is refused whole (detail friction_table) and changes nothing.
  const Reply bad = set_i(ParamId::friction_table_start_counts, 2147483647 - 100);
  REQUIRE(bad.kind == Reply::Kind::error);
  CHECK(bad.error == ErrorCode::rejected);
  CHECK(bad.error_detail == static_cast<std::uint8_t>(axis::ParamError::friction_table));
  CHECK(rig.node.config().axis.friction_table.start_counts == -2000);
  // The selector is range-checked like any parameter.
  CHECK(set_i(ParamId::friction_table_index, 4 * kNodes).error == ErrorCode::out_of_range);
}
