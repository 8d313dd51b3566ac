// The CiA 402 master (hal/cia402/master.hpp) against the simulator's CiA 402 drive node (sim_hal::Cia402DriveNode)
// on the in-process loopback bus: boot, enable, torque, the velocity TPDO, boot failures, faults and recovery. The
// master against a scripted drive: tests/firmware/test_cia402_master.cpp.
#include <catch2/catch.hpp>
#include <cstdint>

#include "hal/canopen/canopen.hpp"
#include "hal/cia402/cia402.hpp"
#include "hal/cia402/master.hpp"
#include "sim_hal/cia402_drive_node.hpp"
#include "sim_hal/loopback_can.hpp"

namespace co = hal::canopen;
using hal::DriveFault;
using hal::DriveState;
using hal::cia402::BootPhase;
using hal::cia402::Cia402Drive;
using hal::cia402::MasterConfig;
using hal::cia402::State;

namespace {

constexpr std::uint8_t kNode = 5;

// The master's settings of tests/firmware/test_cia402_master.cpp (the tick counts below depend on them).
MasterConfig test_config() {
  MasterConfig c;
  c.drive_node = kNode;
  c.drive_heartbeat_ms = 10;
  c.consumer_heartbeat_ms = 25;
  c.period_us = 1000;
  c.sdo_timeout_ms = 20;
  c.boot_timeout_ms = 40;
  c.enable_timeout_ms = 30;
  c.max_missed_feedback = 2;
  return c;
}

}  // namespace

namespace {

struct NodeRig {
  static sim_hal::Cia402DriveConfig node_config() {
    sim_hal::Cia402DriveConfig c;
    c.node_id = kNode;
    c.period_us = 1000;
    c.time_base = sim_hal::TimeBase::caller;  // this rig's clock: 1 ms per tick
    return c;
  }
  explicit NodeRig(const MasterConfig& mc = test_config(), const sim_hal::Cia402DriveConfig& nc = node_config())
      : bus(2, 512), master(bus.port(0), mc), node(bus.port(1), nc) {
    node.power_on();
  }
  void pump() {
    for (int i = 0; i < 8; ++i) {
      node.poll(64);
      master.poll(64);
    }
  }
  hal::Feedback tick(float u = 0.0F) {
    node.elapse_us(1000);
    master.begin_cycle();
    pump();
    const hal::Feedback fb = master.read_feedback();
    master.command_torque(u);
    node.poll(64);
    return fb;
  }
  int boot() {
    master.start();
    for (int i = 1; i <= 300; ++i) {
      tick();
      if (master.boot_phase() == BootPhase::operational) return i;
      if (master.boot_phase() == BootPhase::failed) return -1;
    }
    return -1;
  }
  template <typename P>
  int ticks_until(P p, int n) {
    for (int i = 1; i <= n; ++i) {
      tick();
      if (p()) return i;
    }
    return -1;
  }

  sim_hal::LoopbackBus bus;
  Cia402Drive master;
  sim_hal::Cia402DriveNode node;
};

}  // namespace

TEST_CASE("cia402 master with the simulated drive node: boot, enable, torque", "[cia402][master-node]") {
  sim_hal::Cia402DriveConfig nc = NodeRig::node_config();
  nc.initial_position_m = 0.010;  // 10 mm from zero
  nc.polarity = 0;
  NodeRig rig(test_config(), nc);
  rig.master.enable();  // before the first TPDO
  REQUIRE(rig.boot() > 0);
  CHECK(rig.master.status().state == DriveState::enabling);
  CHECK(rig.node.nmt_state() == co::NmtState::operational);
  CHECK(rig.node.mode_display() == 10);
  CHECK(rig.node.heartbeat_ms() == 10);
  CHECK(rig.master.rated_torque_milli() == 10000);
  CHECK(rig.master.max_torque_permille() == 10000);
  CHECK(rig.node.counters().tx_sdo_abort == 0);
  const int n = rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 20);
  CHECK(n == 4);
  CHECK(rig.node.state() == State::operation_enabled);
  hal::Feedback fb = rig.tick(0.0F);
  CHECK(fb.valid);
  CHECK(fb.position_counts == 10000);
  // 20 N on a 10 N rated motor: 2000 per mille, applied from the next SYNC; the mass moves forward.
  for (int i = 0; i < 50; ++i) fb = rig.tick(20.0F);
  CHECK(rig.node.target_torque() == 2000);
  CHECK(fb.position_counts > 10000);
  // Only the configured PDOs arrive (the node's default TPDO2 of statusword + position is disabled).
  const auto ignored = rig.master.counters().ignored;
  for (int i = 0; i < 20; ++i) rig.tick(0.0F);
  CHECK(rig.master.counters().ignored == ignored);
  CHECK(rig.master.counters().feedback_missed == 0);
  rig.master.disable();
  // Disable operation in the next RPDO (switched on at the SYNC after it), then shutdown.
  CHECK(rig.ticks_until([&] { return rig.node.state() == State::ready_to_switch_on; }, 10) == 3);
}

TEST_CASE("cia402 master with the simulated drive node: velocity TPDO", "[cia402][master-node]") {
  MasterConfig c = test_config();
  c.velocity_tpdo = true;
  NodeRig rig(c);
  rig.master.enable();
  REQUIRE(rig.boot() > 0);
  REQUIRE(rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 20) > 0);
  hal::Feedback fb;
  for (int i = 0; i < 100; ++i) fb = rig.tick(30.0F);
  CHECK(fb.velocity_valid);
  CHECK(fb.velocity_mps > 0.0F);
  CHECK(fb.velocity_mps == Approx(static_cast<float>(rig.node.last_sync().velocity_counts_per_s) * 1e-6F));
}

TEST_CASE("cia402 master with the simulated drive node: boot failures", "[cia402][master-node]") {
  SECTION("mode 10 refused by the read-back") {
    NodeRig rig;
    rig.node.set_mode_refusal(sim_hal::ModeRefusal::readback);
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().fault == DriveFault::boot_failed);
    CHECK(rig.master.status().object == 0x606100U);
    CHECK(rig.master.status().abort_code == 0x06090030U);
  }
  SECTION("mode 10 refused by an abort") {
    NodeRig rig;
    rig.node.set_mode_refusal(sim_hal::ModeRefusal::abort);
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x606000U);
    CHECK(rig.master.status().abort_code == 0x06090030U);
  }
  SECTION("an injected abort") {
    NodeRig rig;
    REQUIRE(rig.node.add_sdo_abort(0x1A00, 0xFF, 0x06040042));
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x1A0000U);
    CHECK(rig.master.status().abort_code == 0x06040042U);
  }
  SECTION("never answered") {
    NodeRig rig;
    rig.node.set_sdo_silent(true);
    rig.master.start();
    const int n = rig.ticks_until([&] { return rig.master.status().state == DriveState::fault; }, 100);
    CHECK(n == 22);  // the request goes out in period 1, then 20 periods allowed, reported in the 21st after it
    CHECK(rig.master.status().object == 0x650200U);
    CHECK(rig.master.status().abort_code == 0x05040000U);
    // Recovered by reset_fault once the node answers.
    rig.node.set_sdo_silent(false);
    rig.master.reset_fault();
    CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::disabled; }, 100) > 0);
  }
}

TEST_CASE("cia402 master with the simulated drive node: faults and recovery", "[cia402][master-node]") {
  SECTION("a drive fault with its EMCY code, reset by the rising edge") {
    NodeRig rig;
    rig.master.enable();
    REQUIRE(rig.boot() > 0);
    REQUIRE(rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 20) > 0);
    rig.node.raise_fault(0x2310);
    rig.master.poll(8);
    CHECK(rig.master.status().fault == DriveFault::drive_reported);
    CHECK(rig.master.status().error_code == 0x2310);
    for (int i = 0; i < 5; ++i) rig.tick(5.0F);
    CHECK(rig.node.target_torque() == 0);
    rig.master.reset_fault();
    CHECK(rig.master.status().state == DriveState::not_ready);
    const int n = rig.ticks_until([&] { return rig.master.status().state == DriveState::disabled; }, 60);
    CHECK(n == 3);  // bit 7 low, high, applied at the next SYNC
    CHECK(rig.node.state() == State::switch_on_disabled);
    rig.master.enable();
    CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 20) == 4);
  }
  SECTION("heartbeat lost") {
    NodeRig rig;
    REQUIRE(rig.boot() > 0);
    // Stop it right after a heartbeat.
    const auto hb = rig.master.counters().heartbeats;
    REQUIRE(rig.ticks_until([&] { return rig.master.counters().heartbeats > hb; }, 20) > 0);
    rig.node.set_heartbeat_enabled(false);
    CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::fault; }, 100) == 26);
    CHECK(rig.master.status().fault == DriveFault::heartbeat_lost);
    rig.node.set_heartbeat_enabled(true);
    rig.master.reset_fault();
    CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::disabled; }, 100) > 0);
  }
  SECTION("TPDOs dropped") {
    NodeRig rig;
    rig.master.enable();
    REQUIRE(rig.boot() > 0);
    REQUIRE(rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 20) > 0);
    rig.node.set_drop_all_tpdos(true);
    CHECK(rig.tick(1.0F).valid);
    CHECK_FALSE(rig.tick(1.0F).valid);  // max_missed_feedback = 2
    CHECK(rig.master.status().fault == DriveFault::feedback_timeout);
    rig.tick(1.0F);
    CHECK(rig.node.target_torque() == 0);
  }
}
