// The CAN backends on the host: the in-process loopback bus and the SocketCAN error-frame parser (pure, no kernel CAN
// needed). The SocketCAN socket itself is tested over vcan0 in tests/vcan/test_socketcan.cpp; the portable helpers
// of hal/can.hpp in tests/firmware/test_can_frame.cpp.
#include <linux/can/error.h>

#include <catch2/catch.hpp>
#include <cerrno>
#include <cstring>
#include <string>

#include "hal/can.hpp"
#include "hal/socketcan/error_frame.hpp"
#include "hal/socketcan/socketcan_bus.hpp"
#include "sim_hal/loopback_can.hpp"

using hal::BusState;
using hal::CanFilter;
using hal::CanFrame;
using hal::CanStatus;

namespace {

CanFrame frame(std::uint32_t id, std::uint8_t len = 0, std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.flags = flags;
  for (std::size_t i = 0; i < len && i < f.data.size() && (flags & CanFrame::kRemote) == 0; ++i)
    f.data[i] = static_cast<std::uint8_t>(i + 1);
  return f;
}

struct can_frame error_frame(canid_t classes, std::uint8_t crtl = 0) {
  struct can_frame f {};
  f.can_id = CAN_ERR_FLAG | classes;
  f.len = CAN_ERR_DLC;
  f.data[1] = crtl;
  return f;
}

}  // namespace

TEST_CASE("loopback: a frame reaches every other port, not the sender", "[can][loopback]") {
  sim_hal::LoopbackBus bus(3, 4);
  REQUIRE(bus.size() == 3);
  CHECK(bus.port(0).send(frame(0x321, 3)) == CanStatus::ok);
  CanFrame got;
  CHECK(bus.port(0).receive(got) == CanStatus::would_block);
  for (std::size_t i : {1U, 2U}) {
    REQUIRE(bus.port(i).receive(got) == CanStatus::ok);
    CHECK(got.id == 0x321);
    CHECK(got.len == 3);
    CHECK(got.data[2] == 3);
    CHECK(got.timestamp_ns == 1000);
    CHECK(bus.port(i).receive(got) == CanStatus::would_block);
    CHECK(bus.port(i).counters().rx_frames == 1);
  }
  CHECK(bus.port(0).counters().tx_frames == 1);
}

TEST_CASE("loopback: receive order and fake timestamps", "[can][loopback]") {
  sim_hal::LoopbackBus bus(2, 8);
  bus.set_time_ns(5000);
  bus.set_time_step_ns(250);
  for (std::uint32_t id = 1; id <= 3; ++id) REQUIRE(bus.port(0).send(frame(id)) == CanStatus::ok);
  CanFrame got;
  for (std::uint32_t id = 1; id <= 3; ++id) {
    REQUIRE(bus.port(1).receive(got) == CanStatus::ok);
    CHECK(got.id == id);
    CHECK(got.timestamp_ns == 5000 + 250 * id);
  }
  bus.set_time_step_ns(0);
  bus.set_time_ns(42);
  REQUIRE(bus.port(0).send(frame(9)) == CanStatus::ok);
  REQUIRE(bus.port(1).receive(got) == CanStatus::ok);
  CHECK(got.timestamp_ns == 42);
}

TEST_CASE("loopback: filters and receive-own", "[can][loopback]") {
  sim_hal::LoopbackBus bus(3, 4);
  const CanFilter f[] = {{0x100, 0x700, false}};
  REQUIRE(bus.port(1).set_filters(f, 1) == CanStatus::ok);
  bus.port(0).set_receive_own(true);
  REQUIRE(bus.port(0).send(frame(0x180)) == CanStatus::ok);
  REQUIRE(bus.port(0).send(frame(0x280)) == CanStatus::ok);
  CHECK(bus.port(0).pending() == 2);  // its own two
  CHECK(bus.port(1).pending() == 1);  // 0x180 only
  CHECK(bus.port(2).pending() == 2);
  CanFrame got;
  REQUIRE(bus.port(1).receive(got) == CanStatus::ok);
  CHECK(got.id == 0x180);
  // Too many filters: refused, the old ones stay.
  CanFilter many[hal::CanBus::kMaxFilters + 1] = {};
  CHECK(bus.port(1).set_filters(many, hal::CanBus::kMaxFilters + 1) == CanStatus::invalid_frame);
  REQUIRE(bus.port(2).send(frame(0x280)) == CanStatus::ok);
  CHECK(bus.port(1).pending() == 0);
  // No filters: everything again.
  REQUIRE(bus.port(1).set_filters(nullptr, 0) == CanStatus::ok);
  REQUIRE(bus.port(2).send(frame(0x280)) == CanStatus::ok);
  CHECK(bus.port(1).pending() == 1);
}

TEST_CASE("loopback: a full receive queue drops and counts", "[can][loopback]") {
  sim_hal::LoopbackBus bus(2, 3);
  for (std::uint32_t id = 1; id <= 5; ++id) REQUIRE(bus.port(0).send(frame(id)) == CanStatus::ok);
  CHECK(bus.port(1).pending() == 3);
  CHECK(bus.port(1).counters().rx_dropped == 2);
  CanFrame got;
  REQUIRE(bus.port(1).receive(got) == CanStatus::ok);
  CHECK(got.id == 1);  // the oldest are kept, the newest dropped (as a kernel socket queue does)
  REQUIRE(bus.port(0).send(frame(6)) == CanStatus::ok);
  for (std::uint32_t id : {2U, 3U, 6U}) {
    REQUIRE(bus.port(1).receive(got) == CanStatus::ok);
    CHECK(got.id == id);
  }
}

TEST_CASE("loopback: transmit limit gives would_block, invalid frames are refused", "[can][loopback]") {
  sim_hal::LoopbackBus bus(2, 8);
  bus.port(0).set_tx_limit(2);
  CHECK(bus.port(0).send(frame(1)) == CanStatus::ok);
  CHECK(bus.port(0).send(frame(2)) == CanStatus::ok);
  CHECK(bus.port(0).send(frame(3)) == CanStatus::would_block);
  CHECK(bus.port(0).counters().tx_would_block == 1);
  CHECK(bus.port(0).counters().tx_frames == 2);
  CHECK(bus.port(1).pending() == 2);
  bus.port(0).set_tx_limit(sim_hal::LoopbackPort::kUnlimited);
  CHECK(bus.port(0).send(frame(3)) == CanStatus::ok);
  CHECK(bus.port(0).send(frame(0x800)) == CanStatus::invalid_frame);
  CHECK(bus.port(0).send(frame(1, 8, CanFrame::kFd)) == CanStatus::invalid_frame);  // FD not enabled
  bus.port(0).set_fd_frames(true);
  bus.port(1).set_fd_frames(true);
  CHECK(bus.port(0).send(frame(1, 64, CanFrame::kFd)) == CanStatus::ok);
  CHECK(bus.port(1).pending() == 4);
}

TEST_CASE("loopback: bus off refuses sends and receives nothing, error counts", "[can][loopback]") {
  sim_hal::LoopbackBus bus(2, 8);
  bus.port(0).force_bus_state(BusState::bus_off);
  CHECK(bus.port(0).bus_state() == BusState::bus_off);
  CHECK(bus.port(0).send(frame(1)) == CanStatus::bus_off);
  CHECK(bus.port(0).counters().tx_frames == 0);
  CHECK(bus.port(1).send(frame(1)) == CanStatus::ok);
  CHECK(bus.port(0).pending() == 0);
  bus.port(0).force_bus_state(BusState::error_active);
  CHECK(bus.port(0).send(frame(1)) == CanStatus::ok);
  bus.port(1).inject_errors(3, 130, 7);
  const hal::CanCounters c = bus.port(1).counters();
  CHECK(c.error_frames == 3);
  CHECK(c.tx_error_count == 130);
  CHECK(c.rx_error_count == 7);
}

TEST_CASE("socketcan: error frames become the bus state", "[can][socketcan]") {
  using hal::socketcan::next_bus_state;
  const BusState all[] = {BusState::error_active, BusState::error_warning, BusState::error_passive, BusState::bus_off};
  for (BusState s : all) {
    CHECK(next_bus_state(s, error_frame(CAN_ERR_BUSOFF)) == BusState::bus_off);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_RESTARTED)) == BusState::error_active);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_PASSIVE)) == BusState::error_passive);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE)) == BusState::error_passive);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING)) == BusState::error_warning);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING)) == BusState::error_warning);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE)) == BusState::error_active);
    // No state information: unchanged.
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW)) == s);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_UNSPEC)) == s);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_PROT | CAN_ERR_BUSERROR)) == s);
    CHECK(next_bus_state(s, error_frame(CAN_ERR_LOSTARB)) == s);
    // Not an error frame at all.
    struct can_frame data {};
    data.can_id = CAN_ERR_BUSOFF;  // the same bit pattern as an id, without CAN_ERR_FLAG
    CHECK(next_bus_state(s, data) == s);
  }
  // Several bits in one frame: bus off wins; passive over warning; a restart with a state report takes the report.
  CHECK(next_bus_state(BusState::error_active, error_frame(CAN_ERR_BUSOFF | CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING)) ==
        BusState::bus_off);
  CHECK(next_bus_state(BusState::error_active,
                       error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_PASSIVE)) ==
        BusState::error_passive);
  CHECK(next_bus_state(BusState::bus_off, error_frame(CAN_ERR_RESTARTED | CAN_ERR_CRTL, CAN_ERR_CRTL_TX_WARNING)) ==
        BusState::error_warning);
}

TEST_CASE("socketcan: error counters from CAN_ERR_CNT", "[can][socketcan]") {
  std::uint8_t tx = 1;
  std::uint8_t rx = 2;
  struct can_frame f = error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  f.data[6] = 128;
  f.data[7] = 5;
  CHECK_FALSE(hal::socketcan::error_counts(f, tx, rx));
  CHECK(tx == 1);
  f.can_id |= CAN_ERR_CNT;
  CHECK(hal::socketcan::error_counts(f, tx, rx));
  CHECK(tx == 128);
  CHECK(rx == 5);
}

TEST_CASE("socketcan: opening without kernel CAN or with a bad name says what to do", "[can][socketcan]") {
  const auto bad = hal::socketcan::SocketCanBus::open("a-name-far-too-long-for-linux");
  CHECK_FALSE(bad);
  CHECK(bad.error.find("invalid CAN interface name") != std::string::npos);
  CHECK_FALSE(hal::socketcan::SocketCanBus::open(""));

  // On a kernel without CAN (this project's CI machines) the text must point to the VM runner; elsewhere the
  // vcan tests cover opening.
  const auto r = hal::socketcan::SocketCanBus::open("vcan0");
  if (!r && r.error_number == EAFNOSUPPORT) {
    INFO(r.error);
    CHECK(r.error.find("no CAN support") != std::string::npos);
    CHECK(r.error.find("tools/vcan-vm -- CMD") != std::string::npos);
  }
}
