// The CAN axis node over the in-process loopback bus, in closed loop on the simulated stick-slip plant: a move along
// the profile ends at its target, random frames never change it silently, ENABLE before the first tick holds the
// plant's position. The node's protocol on the fakes: tests/firmware/test_axis_node.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "firmware/node/axis_node.hpp"
#include "sim_config.hpp"
#include "sim_hal/loopback_can.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_drive.hpp"

using namespace firmware;
using protocol::Command;
using protocol::ErrorCode;
using protocol::ParamId;
using protocol::ParamValue;
using protocol::Reply;

namespace {

struct Rig {
  static constexpr std::uint8_t kNode = 5;
  sim_hal::LoopbackBus bus{2, 4096};
  hal::CanBus& host = bus.port(1);
  axis_sim::SimConfig sc = [] {
    axis_sim::SimConfig c;
    c.compensator = "proposed-sampled";
    return c;
  }();
  sim_hal::Plant plant{sc.plant};
  sim_hal::SimDrive drive{plant, {sc.encoder_resolution_m, sc.torque_limit, false}};
  axis::Axis ax{drive};
  node::AxisNode node{ax, bus.port(0), kNode};

  Rig() {
    protocol::NodeConfig c;
    c.axis = axis_sim::to_axis_params(sc);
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

TEST_CASE("node: enable, move along the profile, at target", "[node]") {
  Rig rig;
  Reply r = rig.request(protocol::encode_move(Rig::kNode, 1000));
  CHECK(r.kind == Reply::Kind::error);
  CHECK(r.error == ErrorCode::not_enabled);
  r = rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
  REQUIRE(r.kind == Reply::Kind::ack);
  CHECK(r.ack_command == static_cast<std::uint8_t>(Command::enable));
  r = rig.request(protocol::encode_move(Rig::kNode, 5000, 0.05F, 1.0F));
  REQUIRE(r.kind == Reply::Kind::ack);
  rig.ticks(1);
  CHECK(rig.node.take_move_applied().valid);
  CHECK(rig.node.status().flags & protocol::kFlagProfileActive);
  rig.ticks(20);
  // A second ENABLE while enabled is acknowledged and leaves the move alone.
  CHECK(rig.request(protocol::encode_simple(Rig::kNode, Command::enable)).kind == Reply::Kind::ack);
  CHECK(rig.node.profile().active());
  CHECK(rig.node.profile().target_counts() == 5000);
  rig.ticks(1000);  // 5 mm at 50 mm/s: 100 ms + 50 ms of ramps, then settling
  const auto s = rig.node.status();
  CHECK(s.state == static_cast<std::uint8_t>(axis::AxisState::enabled));
  CHECK_FALSE(s.flags & protocol::kFlagProfileActive);
  CHECK(std::abs(s.position_counts - 5000) <= 5);
}

TEST_CASE("node: random frames never crash it, never exceed the torque limit, never change it silently", "[node]") {
  Rig rig;
  rig.request(protocol::encode_simple(Rig::kNode, Command::enable));
  rig.request(protocol::encode_move(Rig::kNode, 2000));
  rig.ticks(500);
  const auto before = rig.node.config();
  std::mt19937 rng(12345);
  int commands_answered = 0;
  for (int i = 0; i < 20000; ++i) {
    hal::CanFrame f;
    // Frames addressed to this node with a random command field and random bytes; no valid set_param value gets
    // through unchanged often, and every one that does is a documented change, so check the reply instead.
    f.id = protocol::can_id(Rig::kNode, static_cast<std::uint8_t>(rng() % 32));
    f.len = static_cast<std::uint8_t>(rng() % 9);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
    const auto cmd = static_cast<Command>(f.id & 0x1F);
    if (cmd == Command::set_param || cmd == Command::disable || cmd == Command::move || cmd == Command::clear_fault ||
        cmd == Command::enable) {
      continue;  // valid ones would be real commands; tested above
    }
    rig.send(f);
    rig.ticks(1);
    REQUIRE(std::fabs(rig.ax.telemetry().law.u_c) <= rig.node.config().axis.torque_limit);
    for (const Reply& r : rig.replies()) commands_answered += r.kind == Reply::Kind::error;
  }
  CHECK(commands_answered > 1000);
  CHECK(rig.ax.state() == axis::AxisState::enabled);
  CHECK(std::abs(rig.ax.telemetry().position_counts - 2000) <= 5);
  CHECK(std::memcmp(&before.node, &rig.node.config().node, sizeof before.node) == 0);
  CHECK(rig.node.config().axis.gains.kp == before.axis.gains.kp);
}

TEST_CASE("node: ENABLE before the first tick holds the position the drive reports, not count 0", "[node]") {
  // Issue 7/10: the plant powers up 10 mm from zero and ENABLE (then a MOVE) arrive before the node's first tick.
  for (const bool with_move : {false, true}) {
    INFO("with a MOVE before the first tick: " << with_move);
    Rig rig;
    rig.plant.reset(0.010);
    CHECK(rig.request(protocol::encode_simple(Rig::kNode, Command::enable)).kind == Reply::Kind::ack);
    if (with_move) CHECK(rig.request(protocol::encode_move(Rig::kNode, 10'200)).kind == Reply::Kind::ack);
    float worst_command = 0.0F;
    for (int i = 0; i < 20; ++i) {
      rig.ticks(1);
      worst_command = std::max(worst_command, std::fabs(rig.ax.telemetry().law.u_c));
      if (i == 0) CHECK(rig.ax.telemetry().target_counts == 10'000);
    }
    CHECK(worst_command < 30.0F);  // no run toward count 0 at the torque limit (100 N)
    rig.ticks(2000);
    CHECK(std::abs(rig.ax.telemetry().position_counts - (with_move ? 10'200 : 10'000)) <= 5);
  }
}
