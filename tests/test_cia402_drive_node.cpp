// The simulated CiA 402 drive node over the in-process loopback bus, driven by a hand-written master sequence (raw
// frames built with the shared codecs): NMT and the boot-up message, the SDO server and its abort codes, the default
// and remapped PDOs, the order of events per SYNC and the one-period transport delay, the state machine through the
// controlword, quick stop, polarity, and every fault injection.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "hal/canopen/canopen.hpp"
#include "hal/cia402/cia402.hpp"
#include "hal/cia402/master.hpp"
#include "sim_config.hpp"
#include "sim_hal/cia402_drive_node.hpp"
#include "sim_hal/loopback_can.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_drive.hpp"

namespace co = hal::canopen;
namespace ds = hal::cia402;
using hal::CanFrame;
using sim_hal::Cia402DriveConfig;
using sim_hal::Cia402DriveNode;

namespace {

constexpr std::uint8_t kNode = 3;

struct Rig {
  sim_hal::LoopbackBus bus{2, 4096};
  hal::CanBus& master = bus.port(1);
  Cia402DriveConfig cfg;
  Cia402DriveNode node;
  std::vector<CanFrame> frames;  // everything the master received, in order

  static Cia402DriveConfig make(Cia402DriveConfig c) {
    c.node_id = kNode;
    return c;
  }
  explicit Rig(Cia402DriveConfig c = {}) : cfg(make(c)), node(bus.port(0), cfg) { node.power_on(); }

  // Delivers what the master sent to the node, and collects the node's answers.
  void pump() {
    node.poll(10000);
    CanFrame f;
    while (master.receive(f) == hal::CanStatus::ok) frames.push_back(f);
  }
  void tx(const CanFrame& f) {
    REQUIRE(master.send(f) == hal::CanStatus::ok);
    pump();
  }
  std::vector<CanFrame> take() {
    pump();
    auto out = frames;
    frames.clear();
    return out;
  }
  std::vector<CanFrame> take_id(std::uint32_t id) {
    std::vector<CanFrame> out;
    for (const auto& f : take()) {
      if (f.id == id) out.push_back(f);
    }
    return out;
  }
  void nmt(co::NmtCommand c, std::uint8_t target = kNode) { tx(co::encode_nmt(c, target)); }
  void sync() { tx(co::encode_sync()); }

  // One SDO exchange; returns the response (kind invalid when none came).
  co::SdoMessage sdo(const co::SdoMessage& req) {
    take();
    tx(co::encode_sdo_request(kNode, req));
    co::SdoMessage r;
    for (const auto& f : take()) {
      if (f.id == co::sdo_response_id(kNode)) r = co::decode_sdo_response(f, kNode);
    }
    return r;
  }
  co::SdoMessage read(std::uint16_t index, std::uint8_t sub) {
    co::SdoMessage m;
    m.kind = co::SdoKind::upload_request;
    m.index = index;
    m.subindex = sub;
    return sdo(m);
  }
  co::SdoMessage write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    co::SdoMessage m;
    m.kind = co::SdoKind::download_request;
    m.index = index;
    m.subindex = sub;
    m.size = size;
    m.value = value;
    return sdo(m);
  }
  // The abort code of a write (0 when it was acknowledged).
  std::uint32_t write_code(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    const auto r = write(index, sub, value, size);
    if (r.kind == co::SdoKind::download_response) return 0;
    REQUIRE(r.kind == co::SdoKind::abort);
    return r.value;
  }
  std::uint32_t read_code(std::uint16_t index, std::uint8_t sub) {
    const auto r = read(index, sub);
    if (r.kind == co::SdoKind::upload_response) return 0;
    REQUIRE(r.kind == co::SdoKind::abort);
    return r.value;
  }
  std::uint32_t value(std::uint16_t index, std::uint8_t sub) {
    const auto r = read(index, sub);
    REQUIRE(r.kind == co::SdoKind::upload_response);
    return r.value;
  }
  void ok(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    INFO("write 0x" << std::hex << index << ":" << int(sub) << " = 0x" << value);
    REQUIRE(write_code(index, sub, value, size) == 0);
  }

  // What a CST master configures (CiA 301 order: disable, count 0, entries, count, type, enable):
  // RPDO1 = controlword + target torque, TPDO1 = statusword + position + torque actual value, both synchronous;
  // TPDO2 disabled; mode 10.
  void configure_cst() {
    const std::uint32_t r1 = co::rpdo_id(1, kNode), t1 = co::tpdo_id(1, kNode), t2 = co::tpdo_id(2, kNode);
    ok(0x1400, 1, r1 | co::kCobIdInvalid, 4);
    ok(0x1600, 0, 0, 1);
    ok(0x1600, 1, 0x60400010, 4);
    ok(0x1600, 2, 0x60710010, 4);
    ok(0x1600, 0, 2, 1);
    ok(0x1400, 2, 1, 1);
    ok(0x1400, 1, r1, 4);
    ok(0x1800, 1, t1 | co::kCobIdInvalid, 4);
    ok(0x1A00, 0, 0, 1);
    ok(0x1A00, 1, 0x60410010, 4);
    ok(0x1A00, 2, 0x60640020, 4);
    ok(0x1A00, 3, 0x60770010, 4);
    ok(0x1A00, 0, 3, 1);
    ok(0x1800, 2, 1, 1);
    ok(0x1800, 1, t1, 4);
    ok(0x1801, 1, t2 | co::kCobIdInvalid, 4);
    ok(0x6060, 0, 10, 1);
  }
  void rpdo(std::uint16_t cw, std::int16_t torque) {
    CanFrame f;
    f.id = co::rpdo_id(1, kNode);
    f.len = 4;
    co::put_le(f, 0, 2, cw);
    co::put_le(f, 2, 2, static_cast<std::uint16_t>(torque));
    tx(f);
  }
  // Configured, operational and enabled (operation enabled), at rest.
  void enable_cst() {
    configure_cst();
    nmt(co::NmtCommand::start);
    for (std::uint16_t cw : {ds::kCwShutdown, ds::kCwSwitchOn, ds::kCwEnableOperation}) {
      rpdo(cw, 0);
      sync();
    }
    REQUIRE(node.state() == ds::State::operation_enabled);
    take();
  }
};

struct Tpdo1 {
  std::uint16_t sw = 0;
  std::int32_t pos = 0;
  std::int16_t torque = 0;
};
Tpdo1 decode_tpdo1(const CanFrame& f) {
  REQUIRE(f.len == 8);
  return {static_cast<std::uint16_t>(co::get_le(f, 0, 2)), static_cast<std::int32_t>(co::get_le(f, 2, 4)),
          static_cast<std::int16_t>(co::get_le(f, 6, 2))};
}

}  // namespace

TEST_CASE("drive node: boot-up message and the NMT states", "[sim-drive]") {
  Rig r;
  auto boot = r.take();
  REQUIRE(boot.size() == 1);
  CHECK(boot[0].id == 0x700U + kNode);
  CHECK(boot[0].len == 1);
  CHECK(boot[0].data[0] == 0x00);
  CHECK(r.node.nmt_state() == co::NmtState::pre_operational);

  // SDO in pre-operational; PDOs not.
  CHECK(r.value(0x1000, 0) == 0x00020192U);
  r.sync();
  CHECK(r.take_id(co::tpdo_id(2, kNode)).empty());

  r.nmt(co::NmtCommand::start);
  CHECK(r.node.nmt_state() == co::NmtState::operational);
  r.sync();
  CHECK(r.take_id(co::tpdo_id(2, kNode)).size() == 1);

  r.nmt(co::NmtCommand::stop);
  CHECK(r.node.nmt_state() == co::NmtState::stopped);
  CHECK(r.read(0x1000, 0).kind == co::SdoKind::invalid);  // no SDO while stopped
  r.sync();
  CHECK(r.take_id(co::tpdo_id(2, kNode)).empty());

  r.nmt(co::NmtCommand::enter_pre_operational);
  CHECK(r.node.nmt_state() == co::NmtState::pre_operational);
  CHECK(r.value(0x1000, 0) == 0x00020192U);

  // Another node's NMT command is not ours; the broadcast (node 0) is.
  r.nmt(co::NmtCommand::start, kNode + 1);
  CHECK(r.node.nmt_state() == co::NmtState::pre_operational);
  r.nmt(co::NmtCommand::start, 0);
  CHECK(r.node.nmt_state() == co::NmtState::operational);

  // Reset communication: boot-up again, pre-operational, the communication objects back to their defaults but not
  // the application's.
  r.ok(0x1017, 0, 50, 2);
  r.ok(0x6072, 0, 1234, 2);
  r.nmt(co::NmtCommand::reset_communication);
  auto again = r.take_id(0x700U + kNode);
  REQUIRE(again.size() == 1);
  CHECK(again[0].data[0] == 0x00);
  CHECK(r.node.nmt_state() == co::NmtState::pre_operational);
  CHECK(r.value(0x1017, 0) == 1000U);
  CHECK(r.value(0x6072, 0) == 1234U);
  // Reset node: everything back.
  r.nmt(co::NmtCommand::reset_node);
  CHECK(r.take_id(0x700U + kNode).size() == 1);
  CHECK(r.value(0x6072, 0) == 10000U);
  CHECK(r.node.counters().tx_bootup == 3);
}

TEST_CASE("drive node: SDO reads of the dictionary's defaults", "[sim-drive]") {
  Rig r;
  CHECK(r.value(0x1000, 0) == 0x00020192U);
  CHECK(r.read(0x1000, 0).size == 4);
  CHECK(r.value(0x1001, 0) == 0U);
  CHECK(r.read(0x1001, 0).size == 1);
  CHECK(r.value(0x1017, 0) == 1000U);
  CHECK(r.read(0x1017, 0).size == 2);
  CHECK(r.value(0x1018, 0) == 4U);
  CHECK(r.value(0x1018, 2) == 0x402U);
  CHECK(r.value(0x1018, 4) == kNode);
  CHECK(r.value(0x603F, 0) == 0U);
  CHECK(r.value(0x6041, 0) == (0x0040U | ds::kSwRemote));  // switch on disabled
  CHECK(ds::decode_state(static_cast<std::uint16_t>(r.value(0x6041, 0))) == ds::State::switch_on_disabled);
  CHECK(r.value(0x6060, 0) == 0U);
  CHECK(r.value(0x6061, 0) == 0U);
  CHECK(r.value(0x605A, 0) == 2U);
  CHECK(r.value(0x6064, 0) == 0U);
  CHECK(r.value(0x606C, 0) == 0U);
  CHECK(r.value(0x6071, 0) == 0U);
  CHECK(r.value(0x6072, 0) == 10000U);
  CHECK(r.value(0x6076, 0) == 10000U);
  CHECK(r.value(0x6077, 0) == 0U);
  CHECK(r.value(0x607E, 0) == 0U);
  CHECK((r.value(0x6502, 0) & ds::kSupportedModeCst) != 0);
  CHECK((r.value(0x6502, 0) & 0x180U) == 0x180U);  // CSP and CSV bits too

  // Values written read back, with their sizes and signs.
  r.ok(0x6071, 0, static_cast<std::uint16_t>(-250), 2);
  const auto t = r.read(0x6071, 0);
  CHECK(co::sdo_signed(t) == -250);
  r.ok(0x6060, 0, 10, 1);
  CHECK(r.value(0x6061, 0) == 10U);
  // Size not indicated (e = 1, s = 0): the object's size is taken.
  r.ok(0x6072, 0, 3000, 0);
  CHECK(r.value(0x6072, 0) == 3000U);
}

TEST_CASE("drive node: every SDO abort code", "[sim-drive]") {
  Rig r;
  namespace ab = co::abort_code;
  // Segmented download (e = 0), block upload (ccs 5), an unknown command specifier (7).
  for (std::uint8_t b0 : {std::uint8_t{0x21}, std::uint8_t{0xA0}, std::uint8_t{0xC0}, std::uint8_t{0xE0}}) {
    CanFrame f;
    f.id = co::sdo_request_id(kNode);
    f.len = 8;
    f.data[0] = b0;
    f.data[1] = 0x08;
    f.data[2] = 0x10;
    r.take();
    r.tx(f);
    auto rs = r.take_id(co::sdo_response_id(kNode));
    REQUIRE(rs.size() == 1);
    const auto m = co::decode_sdo_response(rs[0], kNode);
    CHECK(m.kind == co::SdoKind::abort);
    CHECK(m.value == ab::kCommandSpecifier);
    CHECK(m.index == 0x1008);
  }
  CHECK(r.read_code(0x2000, 0) == ab::kNoObject);
  CHECK(r.write_code(0x1008, 0, 1, 4) == ab::kNoObject);
  CHECK(r.read_code(0x1018, 5) == ab::kNoSubindex);
  CHECK(r.read_code(0x6041, 1) == ab::kNoSubindex);
  CHECK(r.read_code(0x1800, 4) == ab::kNoSubindex);  // reserved in CiA 301
  CHECK(r.read_code(0x1A00, 9) == ab::kNoSubindex);
  CHECK(r.write_code(0x6041, 0, 0, 2) == ab::kReadOnly);
  CHECK(r.write_code(0x6064, 0, 0, 4) == ab::kReadOnly);
  CHECK(r.write_code(0x1000, 0, 0, 4) == ab::kReadOnly);
  CHECK(r.write_code(0x1800, 0, 5, 1) == ab::kReadOnly);
  CHECK(r.write_code(0x6040, 0, 6, 4) == ab::kLength);
  CHECK(r.write_code(0x6060, 0, 10, 2) == ab::kLength);
  CHECK(r.write_code(0x1017, 0, 10, 1) == ab::kLength);
  CHECK(r.write_code(0x6060, 0, 8, 1) == ab::kValueRange);  // CSP: refused, only CST is simulated
  CHECK(r.write_code(0x6060, 0, 1, 1) == ab::kValueRange);
  CHECK(r.write_code(0x605A, 0, 9, 2) == ab::kValueRange);
  CHECK(r.write_code(0x607E, 0, 0x01, 1) == ab::kValueRange);
  CHECK(r.write_code(0x1800, 2, 245, 1) == ab::kValueRange);          // reserved transmission type
  CHECK(r.write_code(0x1800, 1, 0x20000181U, 4) == ab::kValueRange);  // 29-bit COB-ID
  CHECK(r.write_code(0x1800, 1, 0x182U, 4) == ab::kValueRange);       // new id of a valid PDO
  // Mapping while the PDO is valid, and entries while the count is not 0.
  CHECK(r.write_code(0x1A00, 1, 0x60640020, 4) == ab::kDeviceState);
  CHECK(r.write_code(0x1A00, 0, 0, 1) == ab::kDeviceState);
  r.ok(0x1800, 1, co::tpdo_id(1, kNode) | co::kCobIdInvalid, 4);
  CHECK(r.write_code(0x1A00, 1, 0x60640020, 4) == ab::kDeviceState);  // count still 1
  r.ok(0x1A00, 0, 0, 1);
  // Objects that cannot be mapped: not in the dictionary, the wrong direction, a wrong length, not mappable at all.
  CHECK(r.write_code(0x1A00, 1, 0x20000010, 4) == ab::kNotMappable);
  CHECK(r.write_code(0x1A00, 1, 0x60400010, 4) == ab::kNotMappable);  // controlword into a TPDO
  CHECK(r.write_code(0x1A00, 1, 0x60640010, 4) == ab::kNotMappable);  // 16 bits of a 32-bit object
  CHECK(r.write_code(0x1A00, 1, 0x60760020, 4) == ab::kNotMappable);  // rated torque
  r.ok(0x1400, 1, co::rpdo_id(1, kNode) | co::kCobIdInvalid, 4);
  r.ok(0x1600, 0, 0, 1);
  CHECK(r.write_code(0x1600, 0, 9, 1) == ab::kValueRange);
  CHECK(r.write_code(0x1600, 1, 0x60410010, 4) == ab::kNotMappable);  // statusword into an RPDO
  // More than 64 bits.
  r.ok(0x1A00, 1, 0x60640020, 4);
  r.ok(0x1A00, 2, 0x606C0020, 4);
  r.ok(0x1A00, 3, 0x60410010, 4);
  CHECK(r.write_code(0x1A00, 0, 3, 1) == ab::kPdoLength);
  CHECK(r.value(0x1A00, 0) == 0U);
  CHECK(r.write_code(0x1A00, 0, 2, 1) == 0U);
  // The count is checked against entries never written (0: not mappable).
  CHECK(r.write_code(0x1A00, 0, 0, 1) == 0U);
  CHECK(r.write_code(0x1A00, 0, 5, 1) == ab::kNotMappable);
  // A client's abort is not answered.
  co::SdoMessage a;
  a.kind = co::SdoKind::abort;
  a.index = 0x6040;
  a.value = ab::kTimeout;
  CHECK(r.sdo(a).kind == co::SdoKind::invalid);
  CHECK(r.node.counters().tx_sdo_abort >= 20);
}

TEST_CASE("drive node: default PDO mappings are not a CST master's", "[sim-drive]") {
  Rig r;
  CHECK(r.value(0x1400, 0) == 2U);
  CHECK(r.value(0x1400, 1) == co::rpdo_id(1, kNode));
  CHECK(r.value(0x1400, 2) == 255U);
  CHECK(r.value(0x1600, 0) == 1U);
  CHECK(r.value(0x1600, 1) == 0x60400010U);
  CHECK(r.value(0x1401, 1) == (co::rpdo_id(2, kNode) | co::kCobIdInvalid));
  CHECK(r.value(0x1601, 0) == 2U);
  CHECK(r.value(0x1601, 2) == 0x60600008U);
  CHECK((r.value(0x1402, 1) & co::kCobIdInvalid) != 0);
  CHECK((r.value(0x1403, 1) & co::kCobIdInvalid) != 0);
  CHECK(r.value(0x1800, 0) == 5U);
  CHECK((r.value(0x1800, 1) & 0x7FFU) == co::tpdo_id(1, kNode));
  CHECK((r.value(0x1800, 1) & co::kCobIdInvalid) == 0);
  CHECK(r.value(0x1800, 2) == 255U);
  CHECK(r.value(0x1A00, 0) == 1U);
  CHECK(r.value(0x1A00, 1) == 0x60410010U);
  CHECK((r.value(0x1801, 1) & co::kCobIdInvalid) == 0);
  CHECK(r.value(0x1801, 2) == 1U);
  CHECK(r.value(0x1A01, 0) == 2U);
  CHECK(r.value(0x1A01, 1) == 0x60410010U);
  CHECK(r.value(0x1A01, 2) == 0x60640020U);
  CHECK((r.value(0x1802, 1) & co::kCobIdInvalid) != 0);
  CHECK(r.value(0x1A02, 1) == 0x606C0020U);
  CHECK((r.value(0x1803, 1) & co::kCobIdInvalid) != 0);
  CHECK(r.value(0x1A03, 0) == 0U);

  // Operational: TPDO1 (on change) once on entering, TPDO2 (statusword + position) every SYNC.
  r.take();
  r.nmt(co::NmtCommand::start);
  auto t1 = r.take_id(co::tpdo_id(1, kNode));
  REQUIRE(t1.size() == 1);
  CHECK(t1[0].len == 2);
  CHECK(co::get_le(t1[0], 0, 2) == (0x0040U | ds::kSwRemote));
  for (int i = 0; i < 3; ++i) {
    r.sync();
    auto fs = r.take();
    REQUIRE(fs.size() == 1);
    CHECK(fs[0].id == co::tpdo_id(2, kNode));
    CHECK(fs[0].len == 6);
  }
  // RPDO1 = controlword only, acting at once (type 255): 0x06 shuts down, and TPDO1 reports the change.
  CanFrame cw;
  cw.id = co::rpdo_id(1, kNode);
  cw.len = 2;
  cw.data[0] = 0x06;
  r.tx(cw);
  CHECK(r.node.state() == ds::State::ready_to_switch_on);
  t1 = r.take_id(co::tpdo_id(1, kNode));
  REQUIRE(t1.size() == 1);
  CHECK(ds::decode_state(static_cast<std::uint16_t>(co::get_le(t1[0], 0, 2))) == ds::State::ready_to_switch_on);
  // A CST master's RPDO (controlword + torque) on the default RPDO1 writes the controlword only.
  r.rpdo(ds::kCwSwitchOn, 500);
  CHECK(r.node.target_torque() == 0);
  // A disabled RPDO is not received.
  CanFrame r2;
  r2.id = co::rpdo_id(2, kNode);
  r2.len = 3;
  r2.data[0] = 0x06;
  r2.data[2] = 10;
  const auto ignored = r.node.counters().rx_ignored;
  r.tx(r2);
  CHECK(r.node.counters().rx_ignored == ignored + 1);
  CHECK(r.node.mode_display() == 0);
}

TEST_CASE("drive node: a remap is honoured", "[sim-drive]") {
  Rig r;
  r.configure_cst();
  r.take();
  r.nmt(co::NmtCommand::start);
  r.sync();
  auto fs = r.take();
  REQUIRE(fs.size() == 1);  // TPDO1 only: TPDO2 disabled, TPDO1 synchronous now
  CHECK(fs[0].id == co::tpdo_id(1, kNode));
  const auto t = decode_tpdo1(fs[0]);
  CHECK(ds::decode_state(t.sw) == ds::State::switch_on_disabled);
  CHECK(t.pos == 0);
  CHECK(t.torque == 0);

  // A different layout: velocity first, then the statusword; every second SYNC; on another COB-ID.
  r.nmt(co::NmtCommand::enter_pre_operational);
  r.ok(0x1800, 1, 0x1A5U | co::kCobIdInvalid, 4);
  r.ok(0x1A00, 0, 0, 1);
  r.ok(0x1A00, 1, 0x606C0020, 4);
  r.ok(0x1A00, 2, 0x60410010, 4);
  r.ok(0x1A00, 3, 0x60610008, 4);
  r.ok(0x1A00, 0, 3, 1);
  r.ok(0x1800, 2, 2, 1);
  r.ok(0x1800, 1, 0x1A5U, 4);
  r.nmt(co::NmtCommand::start);
  r.take();
  int seen = 0;
  for (int i = 0; i < 6; ++i) {
    r.sync();
    for (const auto& f : r.take()) {
      REQUIRE(f.id == 0x1A5U);
      CHECK(f.len == 7);
      CHECK(co::get_le(f, 0, 4) == 0U);
      CHECK(co::get_le(f, 4, 2) == (0x0040U | ds::kSwRemote));
      CHECK(f.data[6] == 10);
      ++seen;
    }
  }
  CHECK(seen == 3);
}

TEST_CASE("drive node: SYNC order and the one-period transport delay", "[sim-drive]") {
  Rig r;
  r.enable_cst();
  const double period = 1e-3;
  sim_hal::Plant ref(r.cfg.plant);
  ref.reset(0.0);
  for (int i = 0; i < 3; ++i) ref.advance(0.0, period);  // the three SYNCs of the enable sequence, at rest
  REQUIRE(r.node.plant().state().t_s == ref.state().t_s);

  // Torque sent before SYNC n: not yet in effect when it arrives (synchronous RPDO) ...
  r.rpdo(ds::kCwEnableOperation, 2000);  // 2000 per mille of 10 N = 20 N, above the 13 N break-away
  CHECK(r.node.target_torque() == 0);
  // ... SYNC n: it takes effect at (a), the TPDO at (c) still shows the position of t_n (at rest), and (d) applies it
  // over [t_n, t_n+1).
  r.sync();
  CHECK(r.node.target_torque() == 2000);
  auto fs = r.take_id(co::tpdo_id(1, kNode));
  REQUIRE(fs.size() == 1);
  auto t = decode_tpdo1(fs[0]);
  CHECK(t.pos == 0);
  CHECK(ds::decode_state(t.sw) == ds::State::operation_enabled);
  CHECK(t.torque == 0);  // 0x6077 sampled at (c): the torque over the period that just ended
  CHECK(r.node.last_sync().applied_force_N == Approx(20.0));
  ref.advance(20.0, period);
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  CHECK(r.node.plant().state().v_mps == ref.state().v_mps);
  // SYNC n+1: the TPDO shows the motion the torque caused; a new torque sent before it acts over [t_n+1, t_n+2).
  r.rpdo(ds::kCwEnableOperation, -1500);
  r.sync();
  fs = r.take_id(co::tpdo_id(1, kNode));
  REQUIRE(fs.size() == 1);
  t = decode_tpdo1(fs[0]);
  CHECK(t.pos == sim_hal::encoder_counts(ref.state().x_m, 1e-6));
  CHECK(t.torque == 2000);
  ref.advance(-15.0, period);
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  // Without a new RPDO the torque holds.
  r.sync();
  ref.advance(-15.0, period);
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  CHECK(r.node.last_sync().applied_force_N == Approx(-15.0));
  // Saturation at 0x6072, reported by statusword bit 11.
  r.ok(0x6072, 0, 1000, 2);
  r.rpdo(ds::kCwEnableOperation, 3000);
  r.sync();
  CHECK(r.node.last_sync().applied_force_N == Approx(10.0));
  r.sync();
  fs = r.take_id(co::tpdo_id(1, kNode));
  REQUIRE(fs.size() == 2);
  CHECK((decode_tpdo1(fs[1]).sw & ds::kSwInternalLimit) != 0);
  CHECK(decode_tpdo1(fs[1]).torque == 1000);
  CHECK(r.value(0x6077, 0) == 1000U);
}

TEST_CASE("drive node: the state machine through the controlword", "[sim-drive]") {
  Rig r;
  r.configure_cst();
  r.nmt(co::NmtCommand::start);
  auto step = [&](std::uint16_t cw) {
    r.rpdo(cw, 1500);
    r.sync();
    return r.node.state();
  };
  // Synchronous RPDO: nothing happens before the SYNC.
  r.rpdo(ds::kCwShutdown, 0);
  CHECK(r.node.state() == ds::State::switch_on_disabled);
  r.sync();
  CHECK(r.node.state() == ds::State::ready_to_switch_on);
  CHECK(r.node.statusword() == (0x0031U | ds::kSwRemote));
  CHECK(step(ds::kCwSwitchOn) == ds::State::switched_on);
  CHECK(r.node.statusword() == (0x0033U | ds::kSwRemote));
  CHECK(r.node.last_sync().applied_force_N == 0.0);  // not enabled: no torque
  CHECK(step(ds::kCwEnableOperation) == ds::State::operation_enabled);
  CHECK(r.node.statusword() == (0x0037U | ds::kSwRemote));
  CHECK(r.node.last_sync().applied_force_N == Approx(15.0));
  CHECK(step(ds::kCwDisableOperation) == ds::State::switched_on);
  CHECK(r.node.last_sync().applied_force_N == 0.0);
  CHECK(step(ds::kCwEnableOperation) == ds::State::operation_enabled);
  CHECK(step(ds::kCwShutdown) == ds::State::ready_to_switch_on);
  CHECK(step(ds::kCwDisableVoltage) == ds::State::switch_on_disabled);
  // Enable operation from switch on disabled does nothing; from ready it passes through switched on.
  CHECK(step(ds::kCwEnableOperation) == ds::State::switch_on_disabled);
  CHECK(step(ds::kCwShutdown) == ds::State::ready_to_switch_on);
  CHECK(step(ds::kCwEnableOperation) == ds::State::switched_on);
  CHECK(step(ds::kCwEnableOperation) == ds::State::operation_enabled);
  // Quick stop: braking until v == 0 (a few periods at most here), then switch on disabled (0x605A = 2).
  r.rpdo(ds::kCwQuickStop, 0);
  r.sync();
  for (int i = 0; i < 10 && r.node.state() == ds::State::quick_stop_active; ++i) r.sync();
  CHECK(r.node.state() == ds::State::switch_on_disabled);
  CHECK(r.node.plant().state().v_mps == 0.0);

  Rig m;
  m.configure_cst();
  m.nmt(co::NmtCommand::start);
  // SDO writes of the controlword act at once (no SYNC needed), one transition per write.
  m.ok(0x6040, 0, ds::kCwShutdown, 2);
  CHECK(m.node.state() == ds::State::ready_to_switch_on);
  m.ok(0x6040, 0, ds::kCwSwitchOn, 2);
  m.ok(0x6040, 0, ds::kCwEnableOperation, 2);
  CHECK(m.node.state() == ds::State::operation_enabled);
  CHECK(ds::decode_state(static_cast<std::uint16_t>(m.value(0x6041, 0))) == ds::State::operation_enabled);
}

TEST_CASE("drive node: no torque without mode 10, the mode is an application object", "[sim-drive]") {
  Rig r;
  r.ok(0x6040, 0, ds::kCwShutdown, 2);
  r.ok(0x6040, 0, ds::kCwSwitchOn, 2);
  r.ok(0x6040, 0, ds::kCwEnableOperation, 2);
  r.ok(0x6071, 0, 3000, 2);
  REQUIRE(r.node.state() == ds::State::operation_enabled);
  r.sync();
  CHECK(r.node.last_sync().applied_force_N == 0.0);
  r.ok(0x6060, 0, 10, 1);
  r.sync();
  CHECK(r.node.last_sync().applied_force_N == Approx(30.0));
  r.nmt(co::NmtCommand::reset_communication);  // keeps the application's objects
  CHECK(r.value(0x6061, 0) == 10U);
  r.nmt(co::NmtCommand::reset_node);
  CHECK(r.value(0x6061, 0) == 0U);
  CHECK(r.node.state() == ds::State::switch_on_disabled);
}

TEST_CASE("drive node: quick stop brakes a moving axis to rest, then switch on disabled", "[sim-drive]") {
  Rig r;
  r.enable_cst();
  for (int i = 0; i < 50; ++i) {
    r.rpdo(ds::kCwEnableOperation, 3000);
    r.sync();
  }
  const double v0 = r.node.plant().state().v_mps;
  REQUIRE(v0 > 0.01);
  r.rpdo(ds::kCwQuickStop, 3000);
  r.sync();
  CHECK(r.node.state() == ds::State::quick_stop_active);
  CHECK(ds::decode_state(r.node.statusword()) == ds::State::quick_stop_active);
  CHECK(r.node.last_sync().applied_force_N < 0.0);
  int n = 1;
  double x_prev = r.node.plant().state().x_m;
  while (r.node.state() == ds::State::quick_stop_active && n < 100) {
    r.sync();
    CHECK(r.node.plant().state().x_m >= x_prev);  // no reversal
    x_prev = r.node.plant().state().x_m;
    ++n;
  }
  CHECK(r.node.state() == ds::State::switch_on_disabled);
  CHECK(r.node.plant().state().v_mps == 0.0);
  // 100 N against 2 kg at v0: at most v0 / 50 m/s^2 plus a period.
  CHECK(n <= static_cast<int>(std::ceil(v0 / 50.0 / 1e-3)) + 2);
}

TEST_CASE("drive node: polarity and the initial position", "[sim-drive]") {
  Cia402DriveConfig c;
  c.initial_position_m = 0.010;
  Rig r(c);
  CHECK(r.value(0x6064, 0) == 10000U);
  r.ok(0x607E, 0, 0xC0, 1);
  CHECK(static_cast<std::int32_t>(r.value(0x6064, 0)) == -10000);
  r.configure_cst();
  r.nmt(co::NmtCommand::start);
  for (std::uint16_t cw : {ds::kCwShutdown, ds::kCwSwitchOn, ds::kCwEnableOperation}) {
    r.rpdo(cw, 0);
    r.sync();
  }
  for (int i = 0; i < 20; ++i) {
    r.rpdo(ds::kCwEnableOperation, 2500);
    r.sync();
  }
  // +torque in the user's frame moves the plant to -x: the reported position rises, the velocity reported negated.
  CHECK(r.node.plant().state().x_m < 0.010);
  CHECK(r.node.last_sync().applied_force_N == Approx(-25.0));
  CHECK(r.node.position_counts() > -10000);
  CHECK(r.node.velocity_counts_per_s() > 0);
  CHECK(r.node.velocity_counts_per_s() ==
        -static_cast<std::int32_t>(std::nearbyint(r.node.plant().state().v_mps / 1e-6)));
  r.ok(0x607E, 0, 0x80, 1);  // position only: the velocity in the plant's sign
  CHECK(r.node.velocity_counts_per_s() < 0);
}

TEST_CASE("drive node: heartbeat by SYNC count and by elapsed time, stopped and resumed", "[sim-drive]") {
  Rig r;
  r.take();
  // Before SYNCs flow: caller time.
  r.node.elapse_us(999'000);
  CHECK(r.take_id(0x700U + kNode).empty());
  r.node.elapse_us(1'000);
  auto hb = r.take_id(0x700U + kNode);
  REQUIRE(hb.size() == 1);
  CHECK(hb[0].data[0] == 0x7F);
  // 10 ms, in SYNC periods of 1 ms.
  r.ok(0x1017, 0, 10, 2);
  r.nmt(co::NmtCommand::start);
  r.take();
  for (int i = 0; i < 50; ++i) r.sync();
  hb = r.take_id(0x700U + kNode);
  CHECK(hb.size() == 5);
  for (const auto& f : hb) CHECK(f.data[0] == 0x05);
  r.node.set_heartbeat_enabled(false);
  for (int i = 0; i < 50; ++i) r.sync();
  CHECK(r.take_id(0x700U + kNode).empty());
  r.node.set_heartbeat_enabled(true);
  for (int i = 0; i < 50; ++i) r.sync();
  CHECK(r.take_id(0x700U + kNode).size() == 5);
  r.ok(0x1017, 0, 0, 2);
  for (int i = 0; i < 50; ++i) r.sync();
  CHECK(r.take_id(0x700U + kNode).empty());
}

TEST_CASE("drive node: injected fault, EMCY, fault reset on a rising edge", "[sim-drive]") {
  Rig r;
  r.enable_cst();
  r.rpdo(ds::kCwEnableOperation, 2000);
  r.sync();
  r.take();
  r.node.raise_fault(0x2310);
  auto em = r.take_id(co::emcy_id(kNode));
  REQUIRE(em.size() == 1);
  co::Emcy e;
  REQUIRE(co::decode_emcy(em[0], kNode, e));
  CHECK(e.error_code == 0x2310);
  CHECK(e.error_register == 0x03);  // generic + current
  CHECK(r.node.state() == ds::State::fault);
  CHECK(r.value(0x603F, 0) == 0x2310U);
  CHECK(r.value(0x1001, 0) == 0x03U);
  r.rpdo(ds::kCwEnableOperation, 2000);
  r.sync();
  auto fs = r.take_id(co::tpdo_id(1, kNode));
  REQUIRE(fs.size() == 1);
  CHECK((decode_tpdo1(fs[0]).sw & ds::kSwFault) != 0);
  CHECK(ds::decode_state(decode_tpdo1(fs[0]).sw) == ds::State::fault);
  CHECK(r.node.last_sync().applied_force_N == 0.0);
  // Bit 7 held from before does not reset; its rising edge does, with EMCY 0x0000.
  r.rpdo(ds::kCwFaultReset, 0);
  r.sync();
  CHECK(r.node.state() == ds::State::switch_on_disabled);
  em = r.take_id(co::emcy_id(kNode));
  REQUIRE(em.size() == 1);
  REQUIRE(co::decode_emcy(em[0], kNode, e));
  CHECK(e.error_code == 0x0000);
  CHECK(e.error_register == 0x00);
  CHECK(r.value(0x603F, 0) == 0U);
  r.node.raise_fault(0x7500);
  r.rpdo(ds::kCwFaultReset, 0);  // bit 7 still set: no edge
  r.sync();
  CHECK(r.node.state() == ds::State::fault);
  r.rpdo(0, 0);
  r.sync();
  r.rpdo(ds::kCwFaultReset, 0);
  r.sync();
  CHECK(r.node.state() == ds::State::switch_on_disabled);
  CHECK(r.node.counters().tx_emcy == 4);
}

TEST_CASE("drive node: TPDOs dropped and delayed", "[sim-drive]") {
  Rig r;
  r.nmt(co::NmtCommand::start);
  r.take();
  const std::uint32_t t2 = co::tpdo_id(2, kNode);
  r.node.drop_tpdos(2);
  r.sync();
  r.sync();
  CHECK(r.take_id(t2).empty());
  r.sync();
  CHECK(r.take_id(t2).size() == 1);
  r.node.set_drop_all_tpdos(true);
  for (int i = 0; i < 5; ++i) r.sync();
  CHECK(r.take_id(t2).empty());
  r.node.set_drop_all_tpdos(false);
  r.sync();
  CHECK(r.take_id(t2).size() == 1);
  CHECK(r.node.counters().tpdo_dropped == 7);

  // Two SYNCs of delay: the TPDO of SYNC n comes out at SYNC n+2, before that SYNC's own (held too).
  r.node.set_tpdo_delay_syncs(2);
  r.sync();  // n
  CHECK(r.take_id(t2).empty());
  r.sync();  // n+1
  CHECK(r.take_id(t2).empty());
  r.sync();  // n+2: the TPDO of n
  CHECK(r.take_id(t2).size() == 1);
  r.node.set_tpdo_delay_syncs(0);
  r.sync();  // the held ones of n+1 and n+2 are released once due; the new one goes at once
  r.sync();
  r.sync();
  CHECK(r.take_id(t2).size() == 5);
  // A delay in microseconds of node time: in lock-step a SYNC period counts 1000 us; elapse_us() right after a SYNC
  // does not count (SYNCs are the time base while they flow).
  r.node.set_tpdo_delay_us(1500);
  r.sync();
  r.node.elapse_us(100'000);
  CHECK(r.take_id(t2).empty());
  r.sync();  // + 1000 us: not yet
  CHECK(r.take_id(t2).empty());
  r.sync();  // + 2000 us: the first one
  CHECK(r.take_id(t2).size() == 1);
  r.node.set_tpdo_delay_us(0);
  r.sync();
  CHECK(r.take_id(t2).size() == 2);  // the held one (due at + 2500 us: now + 3000) and the new one
}

TEST_CASE("drive node: TPDOs delayed in real time", "[sim-drive]") {
  Cia402DriveConfig c;
  c.time_base = sim_hal::TimeBase::caller;
  Rig r(c);
  r.nmt(co::NmtCommand::start);
  r.take();
  const std::uint32_t t2 = co::tpdo_id(2, kNode);
  r.node.set_tpdo_delay_us(300);
  r.sync();
  CHECK(r.take_id(t2).empty());
  r.node.elapse_us(299);
  CHECK(r.take_id(t2).empty());
  r.node.elapse_us(1);
  CHECK(r.take_id(t2).size() == 1);
  CHECK(r.node.counters().tpdo_delayed == 1);
}

TEST_CASE("drive node: in lock-step elapse_us counts only while no SYNC flows", "[sim-drive]") {
  Rig r;
  r.ok(0x1017, 0, 10, 2);
  r.take();
  // A runner that calls elapse_us(period) every cycle, SYNC or not: with SYNCs, one heartbeat per 10 SYNCs.
  for (int i = 0; i < 100; ++i) {
    r.sync();
    r.node.elapse_us(1000);
  }
  CHECK(r.take_id(0x700U + kNode).size() == 10);
  CHECK(r.node.now_us() == 100'000U);
  // Without SYNCs the calls count (the first one after the last SYNC does not).
  for (int i = 0; i < 101; ++i) r.node.elapse_us(1000);
  CHECK(r.take_id(0x700U + kNode).size() == 10);
}

TEST_CASE("drive node: SDO silent, aborts injected, mode 10 refused", "[sim-drive]") {
  Rig r;
  r.node.set_sdo_silent(true);
  CHECK(r.read(0x1000, 0).kind == co::SdoKind::invalid);
  CHECK(r.write(0x6060, 0, 10, 1).kind == co::SdoKind::invalid);
  CHECK(r.node.counters().sdo_ignored == 2);
  r.node.set_sdo_silent(false);
  CHECK(r.value(0x1000, 0) == 0x00020192U);

  REQUIRE(r.node.add_sdo_abort(0x6076, 0, co::abort_code::kGeneral));
  REQUIRE(r.node.add_sdo_abort(0x1A00, 0xFF, co::abort_code::kDeviceState));
  CHECK(r.read_code(0x6076, 0) == co::abort_code::kGeneral);
  CHECK(r.write_code(0x6076, 0, 1, 4) == co::abort_code::kGeneral);
  CHECK(r.read_code(0x1A00, 0) == co::abort_code::kDeviceState);
  CHECK(r.read_code(0x1A00, 1) == co::abort_code::kDeviceState);
  CHECK(r.read_code(0x1A01, 0) == 0U);
  r.node.clear_sdo_aborts();
  CHECK(r.read_code(0x6076, 0) == 0U);

  r.node.set_mode_refusal(sim_hal::ModeRefusal::abort);
  CHECK(r.write_code(0x6060, 0, 10, 1) == co::abort_code::kValueRange);
  CHECK(r.value(0x6061, 0) == 0U);
  r.node.set_mode_refusal(sim_hal::ModeRefusal::readback);
  CHECK(r.write_code(0x6060, 0, 10, 1) == 0U);
  CHECK(r.value(0x6060, 0) == 10U);
  CHECK(r.value(0x6061, 0) == 0U);  // the display keeps the old mode
  r.node.set_mode_refusal(sim_hal::ModeRefusal::none);
  CHECK(r.write_code(0x6060, 0, 10, 1) == 0U);
  CHECK(r.value(0x6061, 0) == 10U);
}

TEST_CASE("drive node: real-time mode steps the plant by the time between SYNCs", "[sim-drive]") {
  Cia402DriveConfig c;
  c.time_base = sim_hal::TimeBase::caller;
  Rig r(c);
  r.ok(0x6060, 0, 10, 1);
  r.ok(0x6040, 0, ds::kCwShutdown, 2);
  r.ok(0x6040, 0, ds::kCwSwitchOn, 2);
  r.ok(0x6040, 0, ds::kCwEnableOperation, 2);
  r.ok(0x6071, 0, 2000, 2);
  sim_hal::Plant ref(r.cfg.plant);
  ref.reset(0.0);
  r.sync();  // the first SYNC: one period
  ref.advance(20.0, 1e-3);
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  r.node.elapse_us(2500);
  r.sync();
  ref.advance(20.0, 2.5e-3);
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  r.node.elapse_us(50'000);  // a gap: clamped to 4 periods
  r.sync();
  ref.advance(20.0, 4e-3);
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  r.sync();  // no time since the last: no step
  CHECK(r.node.plant().state().x_m == ref.state().x_m);
  CHECK(r.node.counters().syncs == 4);
}

TEST_CASE("drive node: frames of others and malformed frames change nothing", "[sim-drive]") {
  Rig r;
  r.take();
  CanFrame f;
  f.id = co::sdo_request_id(kNode + 1);
  f.len = 8;
  f.data[0] = 0x40;
  f.data[1] = 0x00;
  f.data[2] = 0x10;
  r.tx(f);
  f.id = co::sdo_request_id(kNode);
  f.len = 4;  // too short for an SDO
  r.tx(f);
  f.id = co::sdo_request_id(kNode);
  f.len = 8;
  f.flags = CanFrame::kRemote;
  r.tx(f);
  CanFrame nmt = co::encode_nmt(co::NmtCommand::start, kNode);
  nmt.len = 1;
  r.tx(nmt);
  CHECK(r.take().empty());
  CHECK(r.node.nmt_state() == co::NmtState::pre_operational);
  // An RPDO shorter than its mapping is not processed.
  r.configure_cst();
  r.nmt(co::NmtCommand::start);
  CanFrame p;
  p.id = co::rpdo_id(1, kNode);
  p.len = 2;
  p.data[0] = 0x06;
  r.tx(p);
  r.sync();
  CHECK(r.node.state() == ds::State::switch_on_disabled);
  CHECK(r.node.counters().rpdo_length_errors == 1);
}

// ---- The master (hal::cia402::Cia402Drive) against the node, in process ----------------------------------------

namespace {

// The CAN path in lock-step, one control period per cycle: begin_cycle() (SYNC) -> the node (its TPDO) -> the
// master takes the TPDO -> axis.tick() (RPDO). Before SYNCs flow the node's time runs by the period per cycle, as
// sim-drive's wall clock does (its heartbeat is what tells the master that NMT start took effect).
struct CanLoop {
  sim_hal::LoopbackBus bus{2, 4096};
  Cia402DriveNode node;
  hal::cia402::Cia402Drive master;
  firmware::axis::Axis axis{master};

  static Cia402DriveConfig drive_config(const axis_sim::SimConfig& sc, double x0) {
    Cia402DriveConfig c;
    c.node_id = 1;
    c.plant = sc.plant;
    c.metres_per_count = sc.encoder_resolution_m;
    c.initial_position_m = x0;
    return c;
  }
  static hal::cia402::MasterConfig master_config(const axis_sim::SimConfig& sc) {
    hal::cia402::MasterConfig m;
    m.drive_node = 1;
    m.kt = static_cast<float>(sc.plant.Kt);
    m.metres_per_increment = static_cast<float>(sc.encoder_resolution_m);
    return m;
  }
  CanLoop(const axis_sim::SimConfig& sc, double x0)
      : node(bus.port(0), drive_config(sc, x0)), master(bus.port(1), master_config(sc)) {
    node.power_on();
    master.start();
  }
  // The axis ticks only in cycles that began operational (with a SYNC): during the boot the master has no sample,
  // and the axis faults on invalid feedback.
  void cycle() {
    const bool operational = master.boot_phase() == hal::cia402::BootPhase::operational;
    master.begin_cycle();
    const auto syncs = node.counters().syncs;
    node.poll(1000);
    if (node.counters().syncs == syncs) node.elapse_us(1000);
    master.poll(1000);
    if (operational) axis.tick();
  }
};

}  // namespace

TEST_CASE("drive node: the CiA 402 master boots it, enables it and closes the loop", "[sim-drive][cia402]") {
  axis_sim::SimConfig sc;
  sc.compensator = "proposed-sampled";
  CanLoop c(sc, 0.010);  // 10 mm from zero at power-on
  REQUIRE(c.axis.configure(axis_sim::to_axis_params(sc)) == firmware::axis::ParamError::ok);
  CHECK(c.axis.params().stability.delay_ticks >= 1);
  // The ENABLE before the first TPDO: the axis waits for the drive, then holds where the drive is.
  REQUIRE(c.axis.enable());
  int n = 0;
  while (c.master.boot_phase() != hal::cia402::BootPhase::operational && n < 3000) {
    c.cycle();
    ++n;
  }
  INFO("boot phase " << hal::cia402::to_string(c.master.boot_phase()) << " object 0x" << std::hex
                     << c.master.status().object << " abort 0x" << c.master.status().abort_code);
  REQUIRE(c.master.boot_phase() == hal::cia402::BootPhase::operational);
  // The master remapped the node as it wants it.
  CHECK(c.node.nmt_state() == co::NmtState::operational);
  CHECK(c.node.mode_display() == 10);
  CHECK(c.node.heartbeat_ms() == 100);
  for (int i = 0; i < 50 && c.axis.state() != firmware::axis::AxisState::enabled; ++i) c.cycle();
  REQUIRE(c.axis.state() == firmware::axis::AxisState::enabled);
  CHECK(c.node.state() == ds::State::operation_enabled);
  CHECK(c.axis.telemetry().position_counts == 10000);
  CHECK(std::abs(c.axis.telemetry().target_counts - 10000) <= 1);
  // A 1 mm step, settled within a second to a count or two, with the drive's heartbeat and TPDOs all there.
  c.axis.set_target_counts(11000);
  for (int i = 0; i < 1000; ++i) c.cycle();
  CHECK(c.axis.state() == firmware::axis::AxisState::enabled);
  CHECK(std::abs(c.axis.telemetry().position_counts - 11000) <= 2);
  CHECK(c.master.counters().feedback_missed == 0);
  CHECK(c.master.status().fault == hal::DriveFault::none);
  CHECK(c.node.counters().rpdo_length_errors == 0);
  CHECK(c.node.counters().tx_heartbeat >= 10);

  // A drive fault: the axis faults with the drive's code; CLEAR_FAULT resets the drive (rising edge of bit 7).
  c.node.raise_fault(0x2310);
  for (int i = 0; i < 5; ++i) c.cycle();
  CHECK(c.axis.state() == firmware::axis::AxisState::fault);
  CHECK(c.axis.telemetry().drive.error_code == 0x2310);
  c.axis.clear_fault();
  for (int i = 0; i < 100 && c.node.state() == ds::State::fault; ++i) c.cycle();
  CHECK(c.node.state() == ds::State::switch_on_disabled);
  CHECK(c.node.error_code() == 0);
}

TEST_CASE("drive node: over the CAN path the trajectory is the in-process one with one tick of delay",
          "[sim-drive][cia402]") {
  axis_sim::SimConfig sc;
  sc.compensator = "proposed-sampled";
  sc.drive_delay_ticks = 1;
  const firmware::axis::AxisParams ap = axis_sim::to_axis_params(sc);
  constexpr int kTicks = 1500;
  constexpr std::int32_t kTarget = 1000;

  // Over CAN: boot, enable, the first enabled tick holds; then the step.
  CanLoop c(sc, 0.0);
  REQUIRE(c.axis.configure(ap) == firmware::axis::ParamError::ok);
  for (int i = 0; i < 3000 && c.master.boot_phase() != hal::cia402::BootPhase::operational; ++i) c.cycle();
  REQUIRE(c.master.boot_phase() == hal::cia402::BootPhase::operational);
  REQUIRE(c.axis.enable());
  for (int i = 0; i < 50 && c.axis.state() != firmware::axis::AxisState::enabled; ++i) c.cycle();
  REQUIRE(c.axis.state() == firmware::axis::AxisState::enabled);
  c.axis.set_target_counts(kTarget);
  std::vector<std::int32_t> can;
  for (int i = 0; i < kTicks; ++i) {
    c.cycle();
    can.push_back(c.axis.telemetry().position_counts);
  }

  // In process: SimDrive with delay_ticks = 1 (the command of tick k acts over [t_k+1, t_k+2)).
  sim_hal::Plant plant(sc.plant);
  plant.reset(0.0);
  sim_hal::SimDriveParams dp;
  dp.metres_per_count = sc.encoder_resolution_m;
  dp.torque_limit = sc.torque_limit;
  dp.delay_ticks = 1;
  dp.rated_torque_milli = 10000;  // the CAN path's torque unit: per mille of the drive's 10 N rated torque
  sim_hal::SimDrive drive(plant, dp);
  firmware::axis::Axis axis(drive);
  REQUIRE(axis.configure(ap) == firmware::axis::ParamError::ok);
  REQUIRE(axis.enable());
  axis.tick();  // the holding tick
  drive.advance(1e-3);
  axis.set_target_counts(kTarget);
  std::vector<std::int32_t> local;
  for (int i = 0; i < kTicks; ++i) {
    axis.tick();
    local.push_back(axis.telemetry().position_counts);
    drive.advance(1e-3);
  }

  int worst = 0, worst_at = 0;
  for (int i = 0; i < kTicks; ++i) {
    if (std::abs(can[i] - local[i]) > worst) {
      worst = std::abs(can[i] - local[i]);
      worst_at = i;
    }
  }
  INFO("largest difference " << worst << " counts at tick " << worst_at << " (CAN " << can[worst_at] << ", in process "
                             << local[worst_at] << ")");
  CHECK(worst <= 1);
  CHECK(std::abs(can.back() - kTarget) <= 2);
}

// Found by tests/fuzz/fuzz_drive_node: TPDOs held by an injected delay were sent at the next SYNC after NMT stop (or
// enter pre-operational), although a node sends PDOs only while operational.
TEST_CASE("cia402 drive node: TPDOs held by a delay are dropped when the node leaves operational", "[cia402][fuzz]") {
  for (const co::NmtCommand leave : {co::NmtCommand::stop, co::NmtCommand::enter_pre_operational}) {
    Rig rig;
    rig.nmt(co::NmtCommand::start);
    rig.node.set_tpdo_delay_syncs(1);
    rig.sync();  // the default TPDO2 (every SYNC) is held for one SYNC
    CHECK(rig.node.counters().tpdo_delayed >= 1);
    rig.nmt(leave);
    rig.take();
    const std::uint32_t sent = rig.node.counters().tx_tpdo;
    rig.sync();
    rig.sync();
    CHECK(rig.node.counters().tx_tpdo == sent);
    CHECK(rig.take_id(co::tpdo_id(2, kNode)).empty());
  }
}

// Found by tests/fuzz/fuzz_drive_node: with a delay in SYNCs, an event-driven TPDO queued on every elapse_us() while
// no SYNC came, and the next SYNC released all of them at once (25 TPDO1 frames). A TPDO has one transmit buffer:
// a newer event frame replaces the one still held, and the SYNC's own TPDOs keep one frame per SYNC of delay.
TEST_CASE("cia402 drive node: a delay holds one event-driven TPDO per PDO and not a burst", "[cia402][fuzz]") {
  Rig rig;
  const std::uint32_t t1 = co::tpdo_id(1, kNode);
  rig.ok(co::kTpdoCommunication, 5, 1, 2);  // TPDO1 (on change): event timer 1 ms as well
  rig.nmt(co::NmtCommand::start);
  rig.take();
  rig.node.set_tpdo_delay_syncs(1);
  for (int i = 0; i < 40; ++i) rig.node.elapse_us(1000);  // time passes, no SYNC: the timer fires 40 times
  CHECK(rig.take_id(t1).empty());
  rig.sync();
  CHECK(rig.take_id(t1).size() == 1);  // the newest content, once
  rig.sync();
  CHECK(rig.take_id(t1).size() <= 1);
  // The SYNC's own TPDO2 still comes out one per SYNC, a SYNC late.
  rig.node.set_tpdo_delay_syncs(2);
  for (int i = 0; i < 3; ++i) rig.sync();
  rig.node.set_tpdo_delay_syncs(0);
  rig.take();
  rig.sync();  // the one held since two SYNCs ago, and the new one at once
  CHECK(rig.take_id(co::tpdo_id(2, kNode)).size() == 2);
  rig.sync();  // the last held one, and the new one
  CHECK(rig.take_id(co::tpdo_id(2, kNode)).size() == 2);
}

// Found by tests/fuzz/fuzz_drive_node: a PDO could be given one of CiA 301's restricted CAN-IDs (here the node's own
// SDO response id, 0x580 + n), and its TPDOs then went out as malformed "SDO responses".
TEST_CASE("cia402 drive node: a PDO refuses a restricted COB-ID", "[cia402][fuzz]") {
  Rig rig;
  const std::uint16_t tpdo1 = co::kTpdoCommunication;
  REQUIRE(rig.write_code(tpdo1, 1, co::kCobIdInvalid | co::tpdo_id(1, kNode), 4) == 0);
  for (const std::uint32_t id : {0x000U, 0x07FU, 0x101U, co::sdo_response_id(kNode), co::sdo_request_id(kNode), 0x6E0U,
                                 co::heartbeat_id(kNode), 0x7E5U}) {
    CHECK(rig.write_code(tpdo1, 1, id, 4) == co::abort_code::kValueRange);
    CHECK(rig.write_code(co::kRpdoCommunication, 1, co::kCobIdInvalid | id, 4) == 0);  // disabled: any id
  }
  CHECK(rig.write_code(tpdo1, 1, co::tpdo_id(1, kNode), 4) == 0);  // the predefined ones stay fine
  CHECK(rig.write_code(tpdo1, 1, co::kCobIdInvalid | co::tpdo_id(1, kNode), 4) == 0);
  CHECK(rig.write_code(tpdo1, 1, 0x1C0U, 4) == 0);
}

TEST_CASE("drive node: the two-mass plant model with the encoder on the load", "[sim-drive][state-space]") {
  Cia402DriveConfig c;
  c.plant_model.model = sim_hal::PlantModel::two_mass;
  c.plant_model.encoder_side = sim_hal::EncoderSide::load;
  Rig r(c);
  REQUIRE(r.node.axis_plant() != nullptr);
  r.enable_cst();
  r.rpdo(ds::kCwEnableOperation, 2000);  // 20 N on the motor: both contacts break away
  for (int i = 0; i < 50; ++i) r.sync();
  const sim_hal::PlantState s = r.node.sensed_state();
  CHECK(s.x_m > 1e-4);
  CHECK(s.x_m == r.node.axis_plant()->sensed().x_m);
  CHECK(r.node.position_counts() == sim_hal::encoder_counts(s.x_m, 1e-6));
  CHECK(r.node.plant().state().x_m == 0.0);  // the rigid plant stays idle
  // Quick stop brakes on the motor's velocity (dissipative whatever the spring does): the load ends stuck. The motor
  // does not: the load holds the wound spring at ~7 N, above the motor's 2.6 N break-away, and the near-rest rule
  // (0.9 x break-away, sized for a rigid axis) makes it chatter at a fraction of the Stribeck velocity, so options
  // 1..4 never see the axis at rest. Measured here, not fixed: the drive's braking law is not part of this change.
  r.rpdo(ds::kCwQuickStop, 0);
  for (int i = 0; i < 400; ++i) r.sync();
  CHECK(r.node.sensed_state().motion == sim_hal::Motion::stuck);
  CHECK(std::abs(r.node.axis_plant()->motor().v_mps) < 1e-3);
}
