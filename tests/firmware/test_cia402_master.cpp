// The CiA 402 master (hal/cia402/master.hpp) against a scripted drive on the fake in-memory bus: the exact boot
// frame sequence, the boot failures, the enable sequence frame by frame, every fault with the tick at which it is
// reported, the reactions, fault reset, and the torque units of the RPDO. Against the simulator's drive node
// (the simulated CiA 402 drive): tests/test_cia402_master_node.cpp.
#include <catch2/catch.hpp>
#include <cstdint>
#include <initializer_list>
#include <map>
#include <set>
#include <vector>

#include "fake_bus.hpp"
#include "hal/canopen/canopen.hpp"
#include "hal/cia402/cia402.hpp"
#include "hal/cia402/master.hpp"

namespace co = hal::canopen;
using hal::CanFrame;
using hal::DriveFault;
using hal::DriveState;
using hal::cia402::BootPhase;
using hal::cia402::Cia402Drive;
using hal::cia402::FaultReaction;
using hal::cia402::MasterConfig;
using hal::cia402::State;

namespace {

constexpr std::uint8_t kNode = 5;

constexpr std::uint32_t key(std::uint16_t index, std::uint8_t sub) {
  return static_cast<std::uint32_t>(index) << 8 | sub;
}

// A CiA 402 drive as a script: an object dictionary with an SDO server, NMT, heartbeat, PDOs packed and unpacked by
// the mappings written to it (its defaults are not the master's), the state machine of Figure 17, and fault hooks.
// Each frame the master sends is logged in `log` (this port receives exactly what the master sends).
class ScriptedDrive {
 public:
  struct Entry {
    std::uint32_t value = 0;
    std::uint8_t size = 4;
  };

  explicit ScriptedDrive(fakes::FakePort& port) : port_(port) {
    od[key(0x6502, 0)] = {0x00000380, 4};  // CSP, CSV, CST
    od[key(0x6060, 0)] = {0, 1};
    od[key(0x6061, 0)] = {0, 1};
    od[key(0x6076, 0)] = {50000, 4};  // 50 N (mN, linear motor)
    od[key(0x6072, 0)] = {3000, 2};
    od[key(0x607E, 0)] = {0x80, 1};
    od[key(0x1017, 0)] = {0, 2};
    od[key(0x1006, 0)] = {0, 4};
    // Default PDOs of "some drive": all four of each enabled, with mappings that are not the master's.
    for (std::uint16_t k = 0; k < 4; ++k) {
      od[key(static_cast<std::uint16_t>(0x1400 + k), 1)] = {co::rpdo_id(k + 1, kNode), 4};
      od[key(static_cast<std::uint16_t>(0x1400 + k), 2)] = {0xFF, 1};
      od[key(static_cast<std::uint16_t>(0x1800 + k), 1)] = {co::tpdo_id(k + 1, kNode), 4};
      od[key(static_cast<std::uint16_t>(0x1800 + k), 2)] = {0x01, 1};  // synchronous: leftovers would show
      for (std::uint8_t s = 0; s <= 8; ++s) {
        od[key(static_cast<std::uint16_t>(0x1600 + k), s)] = {0, s == 0 ? std::uint8_t{1} : std::uint8_t{4}};
        od[key(static_cast<std::uint16_t>(0x1A00 + k), s)] = {0, s == 0 ? std::uint8_t{1} : std::uint8_t{4}};
      }
    }
    od[key(0x1600, 0)] = {1, 1};
    od[key(0x1600, 1)] = {0x60400010, 4};
    od[key(0x1A00, 0)] = {1, 1};
    od[key(0x1A00, 1)] = {0x60410010, 4};
    od[key(0x1A01, 0)] = {2, 1};
    od[key(0x1A01, 1)] = {0x60410010, 4};
    od[key(0x1A01, 2)] = {0x60770010, 4};
    od[key(0x1A02, 0)] = {1, 1};
    od[key(0x1A02, 1)] = {0x60640020, 4};
  }

  // Takes every frame the master sent and reacts.
  void process() {
    CanFrame f;
    while (port_.receive(f) == hal::CanStatus::ok) {
      log.push_back(f);
      on_frame(f);
    }
  }

  // Once per control period (1 ms in these tests): the heartbeat producer.
  void tick() {
    const std::uint32_t hb = od[key(0x1017, 0)].value;
    if (!heartbeat || hb == 0) return;
    if (++hb_count_ >= hb) {
      hb_count_ = 0;
      send(co::encode_heartbeat(kNode, nmt));
    }
  }

  void send(const CanFrame& f) { REQUIRE(port_.send(f) == hal::CanStatus::ok); }
  void emcy(std::uint16_t code) {
    co::Emcy e;
    e.error_code = code;
    e.error_register = code == 0 ? 0 : 1;
    send(co::encode_emcy(kNode, e));
  }
  void send_heartbeat(co::NmtState s) { send(co::encode_heartbeat(kNode, s)); }

  [[nodiscard]] std::uint16_t statusword() const {
    return static_cast<std::uint16_t>(hal::cia402::encode_state(state) | hal::cia402::kSwRemote | extra_sw);
  }

  std::map<std::uint32_t, Entry> od;
  std::map<std::uint32_t, std::uint32_t> aborts;  // object -> abort code for any access
  std::vector<CanFrame> log;
  // Script knobs.
  bool answer_sdo = true;
  bool boot_up = true;
  bool heartbeat = true;
  bool send_tpdo = true;
  int tpdo1_len_override = -1;
  bool refuse_mode = false;      // 0x6060 written, 0x6061 keeps its old value
  bool stuck_fault = false;      // a fault reset does not clear the fault
  bool refuse_enable = false;    // controlword ignored
  bool segmented_reads = false;  // answers uploads as segmented transfers
  std::uint16_t echo_index_offset = 0;
  std::uint16_t extra_sw = 0;
  co::NmtState nmt = co::NmtState::pre_operational;
  State state = State::switch_on_disabled;
  std::int32_t position = 0;
  std::int32_t velocity = 0;
  std::uint16_t controlword = 0;
  std::int16_t torque = 0;  // target torque applied at the last SYNC
  int syncs = 0;

 private:
  void on_frame(const CanFrame& f) {
    co::NmtCommand c{};
    std::uint8_t node = 0;
    if (co::decode_nmt(f, c, node)) {
      if (node != 0 && node != kNode) return;
      if (c == co::NmtCommand::reset_communication || c == co::NmtCommand::reset_node) {
        nmt = co::NmtState::pre_operational;
        hb_count_ = 0;
        if (boot_up) send(co::encode_heartbeat(kNode, co::NmtState::boot_up));
      } else if (c == co::NmtCommand::start) {
        nmt = co::NmtState::operational;
        if (heartbeat && od[key(0x1017, 0)].value != 0) send(co::encode_heartbeat(kNode, nmt));
      } else if (c == co::NmtCommand::enter_pre_operational) {
        nmt = co::NmtState::pre_operational;
      } else if (c == co::NmtCommand::stop) {
        nmt = co::NmtState::stopped;
      }
      return;
    }
    if (co::is_sync(f)) {
      on_sync();
      return;
    }
    if (f.id == co::sdo_request_id(kNode)) {
      on_sdo(co::decode_sdo_request(f, kNode));
      return;
    }
    if (nmt == co::NmtState::operational && pdo_valid(0x1400) && f.id == cob(0x1400)) {
      // Unpacked by RPDO1's mapping, applied at the next SYNC.
      std::size_t offset = 0;
      const std::uint32_t n = od[key(0x1600, 0)].value;
      for (std::uint8_t i = 1; i <= n; ++i) {
        const co::MappingEntry e = co::decode_mapping(od[key(0x1600, i)].value);
        const std::uint32_t v = co::get_le(f, offset, e.bits / 8U);
        if (e.index == 0x6040) pending_cw_ = static_cast<std::uint16_t>(v);
        if (e.index == 0x6071) pending_torque_ = static_cast<std::int16_t>(v);
        offset += e.bits / 8U;
      }
      rpdo_len_ok_ = f.len == offset;
    }
  }

  std::uint32_t cob(std::uint16_t comm) { return od[key(comm, 1)].value & 0x7FFU; }
  bool pdo_valid(std::uint16_t comm) { return (od[key(comm, 1)].value & co::kCobIdInvalid) == 0; }

  void on_sync() {
    ++syncs;
    if (nmt != co::NmtState::operational) return;
    // The RPDO received since the last SYNC takes effect now.
    if (!refuse_enable) {
      const bool edge = (pending_cw_ & 0x80U) != 0 && (controlword & 0x80U) == 0;
      State next = hal::cia402::next_state(state, hal::cia402::decode_command(pending_cw_), edge);
      if (state == State::fault && stuck_fault) next = State::fault;
      state = next;
    }
    controlword = pending_cw_;
    torque = state == State::operation_enabled ? pending_torque_ : 0;
    if (!send_tpdo) return;
    for (std::uint16_t k = 0; k < 4; ++k) {
      const auto comm = static_cast<std::uint16_t>(0x1800 + k);
      const auto map = static_cast<std::uint16_t>(0x1A00 + k);
      const std::uint32_t type = od[key(comm, 2)].value;
      if (!pdo_valid(comm) || type < 1 || type > 240) continue;
      CanFrame t;
      t.id = cob(comm);
      std::size_t offset = 0;
      const std::uint32_t n = od[key(map, 0)].value;
      for (std::uint8_t i = 1; i <= n; ++i) {
        const co::MappingEntry e = co::decode_mapping(od[key(map, i)].value);
        std::uint32_t v = 0;
        if (e.index == 0x6041) v = statusword();
        if (e.index == 0x6064) v = static_cast<std::uint32_t>(position);
        if (e.index == 0x606C) v = static_cast<std::uint32_t>(velocity);
        co::put_le(t, offset, e.bits / 8U, v);
        offset += e.bits / 8U;
      }
      t.len = static_cast<std::uint8_t>(offset);
      if (k == 0 && tpdo1_len_override >= 0) t.len = static_cast<std::uint8_t>(tpdo1_len_override);
      send(t);
    }
  }

  void respond(const co::SdoMessage& m) { send(co::encode_sdo_response(kNode, m)); }
  void abort(const co::SdoMessage& req, std::uint32_t code) {
    co::SdoMessage a;
    a.kind = co::SdoKind::abort;
    a.index = req.index;
    a.subindex = req.subindex;
    a.value = code;
    respond(a);
  }

  void on_sdo(const co::SdoMessage& m) {
    if (!answer_sdo) return;
    if (m.kind == co::SdoKind::abort) return;
    const std::uint32_t k = key(m.index, m.subindex);
    if (aborts.count(k) != 0) return abort(m, aborts[k]);
    if (od.count(k) == 0) return abort(m, co::abort_code::kNoObject);
    if (m.kind == co::SdoKind::upload_request) {
      co::SdoMessage r;
      r.kind = co::SdoKind::upload_response;
      r.index = static_cast<std::uint16_t>(m.index + echo_index_offset);
      r.subindex = m.subindex;
      r.size = od[k].size;
      r.value = od[k].value;
      CanFrame f = co::encode_sdo_response(kNode, r);
      if (segmented_reads) f.data[0] = 0x41;  // initiate upload response, segmented, size indicated
      send(f);
      return;
    }
    if (m.kind != co::SdoKind::download_request) return abort(m, co::abort_code::kCommandSpecifier);
    // CiA 301: a mapping is changed only while its PDO is disabled, entries only while the count is 0.
    const bool mapping = (m.index >= 0x1600 && m.index <= 0x1603) || (m.index >= 0x1A00 && m.index <= 0x1A03);
    if (mapping) {
      const auto comm = static_cast<std::uint16_t>(m.index - 0x200);
      if (pdo_valid(comm)) return abort(m, co::abort_code::kDeviceState);
      if (m.subindex != 0 && od[key(m.index, 0)].value != 0) return abort(m, co::abort_code::kDeviceState);
    }
    const bool comm_param = (m.index >= 0x1400 && m.index <= 0x1403) || (m.index >= 0x1800 && m.index <= 0x1803);
    if (comm_param && m.subindex == 2 && pdo_valid(m.index)) return abort(m, co::abort_code::kDeviceState);
    od[k].value = m.value;
    if (m.index == 0x6060 && !refuse_mode) od[key(0x6061, 0)].value = m.value;
    co::SdoMessage r;
    r.kind = co::SdoKind::download_response;
    r.index = static_cast<std::uint16_t>(m.index + echo_index_offset);
    r.subindex = m.subindex;
    respond(r);
  }

  fakes::FakePort& port_;
  std::uint32_t hb_count_ = 0;
  std::uint16_t pending_cw_ = 0;
  std::int16_t pending_torque_ = 0;
  bool rpdo_len_ok_ = true;
};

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

struct Rig {
  explicit Rig(const MasterConfig& c = test_config()) : bus(2, 512), master(bus.port(0), c), drive(bus.port(1)) {}

  // Frames back and forth until both sides are idle (bounded: a few exchanges per period).
  void pump() {
    for (int i = 0; i < 8; ++i) {
      drive.process();
      master.poll(64);
    }
  }
  // One control period, as a runner does it: begin_cycle (SYNC), the TPDOs, the tick (feedback, command), RPDO.
  hal::Feedback tick(float u = 0.0F) {
    ++ticks;
    drive.tick();
    master.begin_cycle();
    pump();
    const hal::Feedback fb = master.read_feedback();
    master.command_torque(u);
    drive.process();
    return fb;
  }
  // Boots; returns the periods it took (-1 if not operational within 200).
  int boot() {
    master.start();
    for (int i = 1; i <= 200; ++i) {
      tick();
      if (master.boot_phase() == BootPhase::operational) return i;
      if (master.boot_phase() == BootPhase::failed) return -1;
    }
    return -1;
  }
  // Ticks until the predicate holds (at most n); returns the number of ticks, -1 if never.
  template <typename P>
  int ticks_until(P p, int n) {
    for (int i = 1; i <= n; ++i) {
      tick();
      if (p()) return i;
    }
    return -1;
  }
  // The RPDO1 frames the master sent since log index `from`.
  std::vector<CanFrame> rpdos(std::size_t from = 0) const {
    std::vector<CanFrame> r;
    for (std::size_t i = from; i < drive.log.size(); ++i) {
      if (drive.log[i].id == co::rpdo_id(1, kNode)) r.push_back(drive.log[i]);
    }
    return r;
  }
  std::uint16_t last_cw() const {
    const auto r = rpdos();
    REQUIRE(!r.empty());
    return static_cast<std::uint16_t>(co::get_le(r.back(), 0, 2));
  }
  std::int16_t last_torque() const {
    const auto r = rpdos();
    REQUIRE(!r.empty());
    return static_cast<std::int16_t>(co::get_le(r.back(), 2, 2));
  }
  // Boot, enable, and run until enabled.
  void enable_now() {
    REQUIRE(boot() > 0);
    master.enable();
    REQUIRE(ticks_until([&] { return master.status().state == DriveState::enabled; }, 10) > 0);
  }

  fakes::FakeBus bus;
  Cia402Drive master;
  ScriptedDrive drive;
  int ticks = 0;
};

struct Expected {
  std::uint32_t id;
  std::vector<std::uint8_t> bytes;
};

Expected sdo(std::initializer_list<std::uint8_t> b) { return {0x600U + kNode, b}; }

void check_frames(const std::vector<CanFrame>& got, const std::vector<Expected>& want) {
  REQUIRE(got.size() >= want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    INFO("frame " << i << " id 0x" << std::hex << got[i].id << " expected 0x" << want[i].id);
    CHECK(got[i].id == want[i].id);
    REQUIRE(got[i].len == want[i].bytes.size());
    for (std::size_t j = 0; j < want[i].bytes.size(); ++j) {
      INFO("byte " << j);
      CHECK(int{got[i].data[j]} == int{want[i].bytes[j]});
    }
  }
}

std::vector<Expected> boot_sequence(bool velocity) {
  std::vector<Expected> e = {
      {0x000, {0x82, kNode}},
      sdo({0x40, 0x02, 0x65, 0x00, 0, 0, 0, 0}),     // read 0x6502 supported drive modes
      sdo({0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}),  // write 0x6060 = 10
      sdo({0x40, 0x61, 0x60, 0x00, 0, 0, 0, 0}),     // read 0x6061
      sdo({0x40, 0x76, 0x60, 0x00, 0, 0, 0, 0}),     // read 0x6076 rated torque
      sdo({0x40, 0x72, 0x60, 0x00, 0, 0, 0, 0}),     // read 0x6072 max torque
      sdo({0x40, 0x7E, 0x60, 0x00, 0, 0, 0, 0}),     // read 0x607E polarity
      // RPDO1: disable, count 0, controlword + target torque, count 2, synchronous, enable
      sdo({0x23, 0x00, 0x14, 0x01, 0x05, 0x02, 0x00, 0x80}),
      sdo({0x2F, 0x00, 0x16, 0x00, 0x00, 0, 0, 0}),
      sdo({0x23, 0x00, 0x16, 0x01, 0x10, 0x00, 0x40, 0x60}),
      sdo({0x23, 0x00, 0x16, 0x02, 0x10, 0x00, 0x71, 0x60}),
      sdo({0x2F, 0x00, 0x16, 0x00, 0x02, 0, 0, 0}),
      sdo({0x2F, 0x00, 0x14, 0x02, 0x01, 0, 0, 0}),
      sdo({0x23, 0x00, 0x14, 0x01, 0x05, 0x02, 0x00, 0x00}),
      // RPDO2..4 disabled
      sdo({0x23, 0x01, 0x14, 0x01, 0x05, 0x03, 0x00, 0x80}),
      sdo({0x23, 0x02, 0x14, 0x01, 0x05, 0x04, 0x00, 0x80}),
      sdo({0x23, 0x03, 0x14, 0x01, 0x05, 0x05, 0x00, 0x80}),
      // TPDO1: statusword + position actual value
      sdo({0x23, 0x00, 0x18, 0x01, 0x85, 0x01, 0x00, 0x80}),
      sdo({0x2F, 0x00, 0x1A, 0x00, 0x00, 0, 0, 0}),
      sdo({0x23, 0x00, 0x1A, 0x01, 0x10, 0x00, 0x41, 0x60}),
      sdo({0x23, 0x00, 0x1A, 0x02, 0x20, 0x00, 0x64, 0x60}),
      sdo({0x2F, 0x00, 0x1A, 0x00, 0x02, 0, 0, 0}),
      sdo({0x2F, 0x00, 0x18, 0x02, 0x01, 0, 0, 0}),
      sdo({0x23, 0x00, 0x18, 0x01, 0x85, 0x01, 0x00, 0x00}),
  };
  if (velocity) {
    const std::vector<Expected> t2 = {
        sdo({0x23, 0x01, 0x18, 0x01, 0x85, 0x02, 0x00, 0x80}), sdo({0x2F, 0x01, 0x1A, 0x00, 0x00, 0, 0, 0}),
        sdo({0x23, 0x01, 0x1A, 0x01, 0x20, 0x00, 0x6C, 0x60}), sdo({0x2F, 0x01, 0x1A, 0x00, 0x01, 0, 0, 0}),
        sdo({0x2F, 0x01, 0x18, 0x02, 0x01, 0, 0, 0}),          sdo({0x23, 0x01, 0x18, 0x01, 0x85, 0x02, 0x00, 0x00}),
    };
    e.insert(e.end(), t2.begin(), t2.end());
  } else {
    e.push_back(sdo({0x23, 0x01, 0x18, 0x01, 0x85, 0x02, 0x00, 0x80}));  // TPDO2 disabled
  }
  e.push_back(sdo({0x23, 0x02, 0x18, 0x01, 0x85, 0x03, 0x00, 0x80}));  // TPDO3, 4 disabled
  e.push_back(sdo({0x23, 0x03, 0x18, 0x01, 0x85, 0x04, 0x00, 0x80}));
  e.push_back(sdo({0x2B, 0x17, 0x10, 0x00, 0x0A, 0x00, 0, 0}));  // heartbeat producer 10 ms
  e.push_back(sdo({0x23, 0x06, 0x10, 0x00, 0xE8, 0x03, 0, 0}));  // communication cycle period 1000 us
  e.push_back({0x000, {0x01, kNode}});                           // NMT start
  e.push_back({0x080, {}});                                      // the first SYNC
  e.push_back({0x205, {0x00, 0x00, 0x00, 0x00}});                // RPDO1: disable voltage, torque 0
  return e;
}

}  // namespace

TEST_CASE("cia402 master: the exact boot frame sequence", "[cia402]") {
  for (const bool velocity : {false, true}) {
    MasterConfig c = test_config();
    c.velocity_tpdo = velocity;
    Rig rig(c);
    CHECK(rig.master.status().state == DriveState::not_ready);
    CHECK(rig.master.boot_phase() == BootPhase::idle);
    const int periods = rig.boot();
    REQUIRE(periods > 0);
    CHECK(rig.master.status().state == DriveState::disabled);
    rig.tick();
    check_frames(rig.drive.log, boot_sequence(velocity));
    CHECK(rig.master.boot_steps() == (velocity ? 33U : 28U));
    CHECK(rig.master.counters().sdo_requests == rig.master.boot_steps());
    // What the drive now holds: the master's mappings, unused PDOs disabled.
    CHECK(rig.drive.od[key(0x1600, 0)].value == 2);
    CHECK(rig.drive.od[key(0x1A00, 2)].value == 0x60640020);
    CHECK(rig.drive.od[key(0x1802, 1)].value == (0x80000000U | 0x385U));
    CHECK(rig.drive.od[key(0x1403, 1)].value == (0x80000000U | 0x505U));
    CHECK(rig.drive.od[key(0x1801, 1)].value == (velocity ? 0x285U : 0x80000285U));
    CHECK(rig.drive.od[key(0x6061, 0)].value == 10);
    CHECK(rig.master.rated_torque_milli() == 50000);
    CHECK(rig.master.max_torque_permille() == 3000);
    CHECK(rig.master.polarity() == 0x80);  // reported, not applied by the master
    // Only our TPDOs come: no frame of a default mapping is left over.
    const auto before = rig.master.counters().ignored;
    for (int i = 0; i < 5; ++i) rig.tick();
    CHECK(rig.master.counters().ignored == before);
    CHECK(rig.master.counters().tpdos >= (velocity ? 10U : 5U));
    CHECK(rig.master.counters().tx_failed == 0);
  }
}

TEST_CASE("cia402 master: status is not_ready through the boot, SYNC only once operational", "[cia402]") {
  Rig rig;
  rig.master.start();
  CHECK(rig.master.boot_phase() == BootPhase::reset);
  for (int i = 0; i < 200 && rig.master.boot_phase() != BootPhase::operational; ++i) {
    CHECK(rig.master.status().state == DriveState::not_ready);
    CHECK_FALSE(rig.master.read_feedback().valid);  // no sample before the PDOs run
    rig.tick();
  }
  REQUIRE(rig.master.boot_phase() == BootPhase::operational);
  CHECK(rig.drive.syncs == 0);
  rig.tick();
  CHECK(rig.drive.syncs == 1);
  rig.tick();
  CHECK(rig.drive.syncs == 2);
  CHECK(rig.master.counters().syncs == 2);
  CHECK(rig.master.counters().rpdos == 2);
}

TEST_CASE("cia402 master: boot failures name the object and the abort code", "[cia402]") {
  SECTION("mode 10 refused: 0x6061 reads back another mode") {
    Rig rig;
    rig.drive.refuse_mode = true;
    rig.drive.od[key(0x6061, 0)].value = 8;
    CHECK(rig.boot() == -1);
    const auto s = rig.master.status();
    CHECK(s.state == DriveState::fault);
    CHECK(s.fault == DriveFault::boot_failed);
    CHECK(s.object == 0x606100U);
    CHECK(s.abort_code == 0x06090030U);
  }
  SECTION("mode 10 refused by an abort of the 0x6060 write") {
    Rig rig;
    rig.drive.aborts[key(0x6060, 0)] = co::abort_code::kValueRange;
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x606000U);
    CHECK(rig.master.status().abort_code == 0x06090030U);
  }
  SECTION("0x6502 without the CST bit") {
    Rig rig;
    rig.drive.od[key(0x6502, 0)].value = 0x00000180;  // CSP and CSV only
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().fault == DriveFault::boot_failed);
    CHECK(rig.master.status().object == 0x650200U);
    CHECK(rig.master.status().abort_code == 0x06090030U);
    // The configuration stopped there: nothing was written.
    CHECK(rig.drive.od[key(0x6060, 0)].value == 0);
  }
  SECTION("rated torque 0") {
    Rig rig;
    rig.drive.od[key(0x6076, 0)].value = 0;
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x607600U);
    CHECK(rig.master.status().abort_code == 0x06090030U);
  }
  SECTION("an SDO abort keeps the drive's code") {
    Rig rig;
    rig.drive.aborts[key(0x1A00, 2)] = co::abort_code::kNotMappable;
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().fault == DriveFault::boot_failed);
    CHECK(rig.master.status().object == 0x1A0002U);
    CHECK(rig.master.status().abort_code == 0x06040041U);
  }
  SECTION("a segmented answer to a read") {
    Rig rig;
    rig.drive.segmented_reads = true;
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x650200U);
    CHECK(rig.master.status().abort_code == 0x05040001U);
    // The master aborts the transfer it does not speak.
    const CanFrame& last = rig.drive.log.back();
    CHECK(last.id == 0x605);
    CHECK(int{last.data[0]} == 0x80);
    CHECK(co::get_le(last, 4, 4) == 0x05040001U);
  }
  SECTION("a response naming another object") {
    Rig rig;
    rig.drive.echo_index_offset = 1;
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x650200U);
    CHECK(rig.master.status().abort_code == 0x08000000U);
  }
  SECTION("optional PDO disables answered 'object does not exist' are done") {
    Rig rig;
    rig.drive.aborts[key(0x1403, 1)] = co::abort_code::kNoObject;
    rig.drive.aborts[key(0x1803, 1)] = co::abort_code::kNoSubindex;
    rig.drive.aborts[key(0x607E, 0)] = co::abort_code::kNoObject;
    rig.drive.aborts[key(0x6072, 0)] = co::abort_code::kNoObject;
    CHECK(rig.boot() > 0);
    CHECK(rig.master.polarity() == 0);
    CHECK(rig.master.max_torque_permille() == 0);
  }
  SECTION("but another abort on them is a failure") {
    Rig rig;
    rig.drive.aborts[key(0x1403, 1)] = co::abort_code::kGeneral;
    CHECK(rig.boot() == -1);
    CHECK(rig.master.status().object == 0x140301U);
    CHECK(rig.master.status().abort_code == 0x08000000U);
  }
}

TEST_CASE("cia402 master: an SDO never answered fails after sdo_timeout_ms, exactly", "[cia402]") {
  Rig rig;  // sdo_timeout_ms 20 at 1 ms: 20 periods
  rig.master.start();
  rig.drive.answer_sdo = false;
  // The boot-up arrives in the first period's pump and the first SDO request goes out then.
  rig.tick();
  REQUIRE(rig.master.boot_phase() == BootPhase::configuring);
  const std::size_t requests = rig.drive.log.size();
  int n = 0;
  while (rig.master.status().state != DriveState::fault && n < 100) {
    rig.tick();
    ++n;
  }
  // The request went out during period 1; periods 2..21 are the 20 ms; the 21st begin_cycle after it fails.
  CHECK(n == 21);
  CHECK(rig.master.status().fault == DriveFault::boot_failed);
  CHECK(rig.master.status().object == 0x650200U);
  CHECK(rig.master.status().abort_code == 0x05040000U);
  // No retry: exactly one request, then the client's abort to the drive.
  REQUIRE(rig.drive.log.size() == requests + 1);
  const CanFrame& a = rig.drive.log.back();
  CHECK(a.id == 0x605);
  CHECK(int{a.data[0]} == 0x80);
  CHECK(co::get_le(a, 4, 4) == 0x05040000U);
  // A failed boot stays failed: nothing more is sent, whatever the time.
  for (int i = 0; i < 300; ++i) rig.tick();
  CHECK(rig.drive.log.size() == requests + 1);
  CHECK(rig.master.status().fault == DriveFault::boot_failed);
}

TEST_CASE("cia402 master: an SDO unanswered midway fails naming that object", "[cia402]") {
  Rig rig;
  rig.drive.aborts.clear();
  rig.master.start();
  // Answer until the TPDO1 mapping, then go silent.
  for (int i = 0; i < 100 && rig.master.status().state != DriveState::fault; ++i) {
    if (rig.drive.od[key(0x1600, 0)].value == 2) rig.drive.answer_sdo = false;
    rig.tick();
  }
  CHECK(rig.master.status().fault == DriveFault::boot_failed);
  CHECK(rig.master.status().abort_code == 0x05040000U);
  CHECK(rig.master.status().object != 0U);
}

TEST_CASE("cia402 master: no boot-up message", "[cia402]") {
  Rig rig;  // boot_timeout_ms 40
  rig.drive.boot_up = false;
  rig.master.start();
  int n = 0;
  while (rig.master.status().state != DriveState::fault && n < 200) {
    rig.tick();
    ++n;
  }
  CHECK(n == 41);
  CHECK(rig.master.status().fault == DriveFault::boot_failed);
  CHECK(rig.master.status().object == 0U);
  CHECK(rig.master.status().abort_code == 0x05040000U);
  CHECK(rig.drive.log.size() == 1);  // the NMT reset only, never repeated
}

TEST_CASE("cia402 master: a failed boot starts over only through reset_fault", "[cia402]") {
  Rig rig;
  rig.drive.od[key(0x6502, 0)].value = 0;
  REQUIRE(rig.boot() == -1);
  for (int i = 0; i < 50; ++i) rig.tick();
  CHECK(rig.master.status().state == DriveState::fault);
  rig.drive.od[key(0x6502, 0)].value = 0x200;
  const std::size_t before = rig.drive.log.size();
  rig.master.reset_fault();
  CHECK(rig.master.status().state == DriveState::not_ready);  // never fault while the retry is under way
  rig.drive.process();
  REQUIRE(rig.drive.log.size() == before + 1);
  CHECK(rig.drive.log.back().id == 0x000);
  CHECK(int{rig.drive.log.back().data[0]} == 0x82);
  CHECK(rig.ticks_until([&] { return rig.master.boot_phase() == BootPhase::operational; }, 50) > 0);
  CHECK(rig.master.status().state == DriveState::disabled);
}

TEST_CASE("cia402 master: the enable sequence frame by frame", "[cia402]") {
  Rig rig;
  REQUIRE(rig.boot() > 0);
  rig.tick();
  CHECK(rig.drive.state == State::switch_on_disabled);
  CHECK(rig.last_cw() == 0x0000);  // disabled: the master switches nothing on
  rig.master.enable();
  CHECK(rig.master.status().state == DriveState::enabling);
  // Each step when the statusword shows the previous state; the drive applies an RPDO at the next SYNC.
  rig.tick(10.0F);
  CHECK(rig.last_cw() == 0x0006);  // shutdown
  CHECK(rig.last_torque() == 0);
  CHECK(rig.master.status().state == DriveState::enabling);
  rig.tick(10.0F);
  CHECK(rig.drive.state == State::ready_to_switch_on);
  CHECK(rig.last_cw() == 0x0007);  // switch on
  CHECK(rig.last_torque() == 0);
  rig.tick(10.0F);
  CHECK(rig.drive.state == State::switched_on);
  CHECK(rig.last_cw() == 0x000F);  // enable operation
  CHECK(rig.last_torque() == 0);
  CHECK(rig.master.status().state == DriveState::enabling);
  rig.tick(10.0F);
  CHECK(rig.drive.state == State::operation_enabled);
  CHECK(rig.master.status().state == DriveState::enabled);
  CHECK(rig.last_cw() == 0x000F);
  CHECK(rig.last_torque() == 200);  // 10 N of a 50 N rated force
  rig.tick(10.0F);
  CHECK(rig.drive.torque == 200);
  // enable() again does nothing.
  rig.master.enable();
  CHECK(rig.master.status().state == DriveState::enabled);
  // disable(): torque 0, disable operation, then shutdown.
  rig.master.disable();
  CHECK(rig.master.status().state == DriveState::disabled);
  rig.tick(10.0F);
  CHECK(rig.last_cw() == 0x0007);
  CHECK(rig.last_torque() == 0);
  rig.tick(10.0F);
  CHECK(rig.drive.state == State::switched_on);
  CHECK(rig.last_cw() == 0x0006);
  rig.tick(10.0F);
  CHECK(rig.drive.state == State::ready_to_switch_on);
  CHECK(rig.last_cw() == 0x0006);
  CHECK(rig.drive.torque == 0);
  // And on again from ready to switch on: switch on, enable operation.
  rig.master.enable();
  rig.tick();
  CHECK(rig.last_cw() == 0x0007);
  rig.tick();
  CHECK(rig.last_cw() == 0x000F);
  rig.tick();
  CHECK(rig.master.status().state == DriveState::enabled);
}

TEST_CASE("cia402 master: enable before operational is carried out once operational", "[cia402]") {
  Rig rig;
  rig.drive.position = 10000;  // 10 mm from zero at 1 um per count
  rig.master.enable();
  rig.master.start();
  rig.master.enable();
  CHECK(rig.master.status().state == DriveState::not_ready);
  int i = 0;
  while (rig.master.boot_phase() != BootPhase::operational && i < 100) {
    CHECK(rig.master.status().state == DriveState::not_ready);
    rig.tick(5.0F);
    ++i;
  }
  REQUIRE(rig.master.boot_phase() == BootPhase::operational);
  CHECK(rig.master.status().state == DriveState::enabling);
  const int n = rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 20);
  CHECK(n == 4);  // the first SYNC, then shutdown, switch on, enable operation
  const hal::Feedback fb = rig.tick(1.0F);
  CHECK(fb.valid);
  CHECK(fb.position_counts == 10000);
  CHECK(rig.last_torque() == 20);
  // The torque sent before "enabled" was always 0.
  const auto r = rig.rpdos();
  for (std::size_t k = 0; k + 2 < r.size(); ++k) CHECK(co::get_le(r[k], 2, 2) == 0U);
}

TEST_CASE("cia402 master: enable timeout", "[cia402]") {
  Rig rig;  // enable_timeout_ms 30
  REQUIRE(rig.boot() > 0);
  rig.drive.refuse_enable = true;
  rig.master.enable();
  const int n = rig.ticks_until([&] { return rig.master.status().state == DriveState::fault; }, 100);
  CHECK(n == 31);
  CHECK(rig.master.status().fault == DriveFault::enable_timeout);
  // Latched: only reset_fault clears it.
  for (int i = 0; i < 20; ++i) rig.tick();
  CHECK(rig.master.status().fault == DriveFault::enable_timeout);
  rig.drive.refuse_enable = false;
  rig.master.reset_fault();
  CHECK(rig.master.status().state == DriveState::disabled);  // the drive is not faulted: nothing to reset
  rig.master.enable();
  CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 10) == 4);
}

TEST_CASE("cia402 master: heartbeat lost within the consumer time + 1 tick", "[cia402]") {
  Rig rig;  // producer 10 ms, consumer 25 ms
  rig.enable_now();
  for (int i = 0; i < 30; ++i) rig.tick(1.0F);
  CHECK(rig.master.status().state == DriveState::enabled);  // the heartbeat keeps it alive
  // Stop the heartbeat right after one was sent.
  while (rig.drive.log.empty() || rig.master.counters().heartbeats == 0) rig.tick(1.0F);
  const auto hb = rig.master.counters().heartbeats;
  while (rig.master.counters().heartbeats == hb) rig.tick(1.0F);
  rig.drive.heartbeat = false;
  const int n = rig.ticks_until([&] { return rig.master.status().state == DriveState::fault; }, 100);
  CHECK(n == 26);  // 25 periods without a heartbeat are allowed; the 26th begin_cycle reports it
  CHECK(rig.master.status().fault == DriveFault::heartbeat_lost);
  CHECK(rig.last_torque() == 0);
  // Recovery only through reset_fault: it boots the link again.
  for (int i = 0; i < 20; ++i) rig.tick();
  CHECK(rig.master.status().fault == DriveFault::heartbeat_lost);
  rig.drive.heartbeat = true;
  rig.drive.position = 4321;
  rig.master.reset_fault();
  CHECK(rig.master.status().state == DriveState::not_ready);
  // While it boots again the last sample is held (valid: the drive had one), never a miss.
  const auto missed = rig.master.counters().feedback_missed;
  const hal::Feedback held = rig.master.read_feedback();
  CHECK(held.valid);
  CHECK_FALSE(held.velocity_valid);
  CHECK(rig.master.counters().feedback_missed == missed);
  CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::disabled; }, 50) > 0);
  CHECK(rig.tick().position_counts == 4321);
}

TEST_CASE("cia402 master: a missing TPDO is acted on within max_missed_feedback ticks", "[cia402]") {
  for (const int max_missed : {1, 2, 3}) {
    MasterConfig c = test_config();
    c.max_missed_feedback = static_cast<std::uint8_t>(max_missed);
    Rig rig(c);
    rig.enable_now();
    rig.drive.position = 1234;
    hal::Feedback fb = rig.tick(1.0F);
    CHECK(fb.valid);
    CHECK(fb.position_counts == 1234);
    CHECK(rig.master.feedback_ready());
    rig.drive.send_tpdo = false;
    rig.drive.position = 999;
    for (int k = 1; k < max_missed; ++k) {
      fb = rig.tick(1.0F);
      CHECK_FALSE(rig.master.feedback_ready());
      CHECK(fb.valid);  // the last sample, held
      CHECK(fb.position_counts == 1234);
      CHECK(rig.master.status().state == DriveState::enabled);
    }
    fb = rig.tick(1.0F);
    CHECK_FALSE(fb.valid);
    CHECK(rig.master.status().fault == DriveFault::feedback_timeout);
    CHECK(rig.master.counters().feedback_missed == static_cast<std::uint32_t>(max_missed));
    CHECK(rig.last_torque() == 0);  // the RPDO of the very tick that reported it
    // Latched until reset_fault, even when the TPDOs come back.
    rig.drive.send_tpdo = true;
    for (int i = 0; i < 5; ++i) rig.tick();
    CHECK(rig.master.status().fault == DriveFault::feedback_timeout);
    rig.master.reset_fault();
    CHECK(rig.master.status().state == DriveState::disabled);
    CHECK(rig.tick().position_counts == 999);
  }
}

TEST_CASE("cia402 master: a TPDO of the wrong length is a miss", "[cia402]") {
  Rig rig;  // max_missed_feedback 2
  rig.enable_now();
  rig.drive.tpdo1_len_override = 5;
  CHECK(rig.tick(1.0F).valid);
  CHECK(rig.master.counters().bad_tpdos == 1);
  CHECK(rig.master.counters().feedback_missed == 1);
  CHECK_FALSE(rig.tick(1.0F).valid);
  CHECK(rig.master.status().fault == DriveFault::feedback_timeout);
  CHECK(rig.master.counters().bad_tpdos == 2);
}

TEST_CASE("cia402 master: EMCY latches drive_reported with its code", "[cia402]") {
  Rig rig;
  rig.enable_now();
  rig.drive.emcy(0x0000);  // "no error": nothing
  rig.tick(1.0F);
  CHECK(rig.master.status().state == DriveState::enabled);
  rig.drive.emcy(0x2310);  // continuous over-current
  rig.master.poll(8);      // noticed at the next frame handling, before the next tick
  const auto s = rig.master.status();
  CHECK(s.state == DriveState::fault);
  CHECK(s.fault == DriveFault::drive_reported);
  CHECK(s.error_code == 0x2310);
  rig.tick(1.0F);
  CHECK(rig.last_torque() == 0);
  CHECK(rig.master.counters().emcys == 2);
}

TEST_CASE("cia402 master: statusword fault bit latches drive_reported", "[cia402]") {
  SECTION("without an EMCY: code 0") {
    Rig rig;
    rig.enable_now();
    rig.drive.state = State::fault;
    rig.tick(1.0F);  // this cycle's TPDO shows it
    CHECK(rig.master.status().fault == DriveFault::drive_reported);
    CHECK(rig.master.status().error_code == 0);
    CHECK(rig.last_torque() == 0);
  }
  SECTION("after an EMCY: its code is kept") {
    Rig rig;
    rig.enable_now();
    rig.drive.emcy(0x7305);
    rig.drive.state = State::fault_reaction_active;
    rig.tick(1.0F);
    CHECK(rig.master.status().fault == DriveFault::drive_reported);
    CHECK(rig.master.status().error_code == 0x7305);
  }
  SECTION("also while disabled") {
    Rig rig;
    REQUIRE(rig.boot() > 0);
    rig.tick();
    rig.drive.state = State::fault;
    rig.tick();
    CHECK(rig.master.status().fault == DriveFault::drive_reported);
  }
}

TEST_CASE("cia402 master: fault reset is a rising edge of bit 7, then switch on disabled", "[cia402]") {
  Rig rig;
  rig.enable_now();
  rig.drive.emcy(0x3210);
  rig.drive.state = State::fault;
  rig.tick(1.0F);
  REQUIRE(rig.master.status().fault == DriveFault::drive_reported);
  for (int i = 0; i < 10; ++i) rig.tick(1.0F);
  CHECK(rig.master.status().fault == DriveFault::drive_reported);  // latched
  const std::size_t from = rig.drive.log.size();
  rig.master.reset_fault();
  CHECK(rig.master.status().state == DriveState::not_ready);
  rig.tick(1.0F);
  CHECK(rig.master.status().state == DriveState::not_ready);
  rig.tick(1.0F);
  const auto r = rig.rpdos(from);
  REQUIRE(r.size() == 2);
  CHECK(co::get_le(r[0], 0, 2) == 0x0000U);  // bit 7 low ...
  CHECK(co::get_le(r[1], 0, 2) == 0x0080U);  // ... then high in the next RPDO
  rig.tick(1.0F);                            // the drive applies it at this SYNC: switch on disabled
  CHECK(rig.drive.state == State::switch_on_disabled);
  CHECK(rig.master.status().state == DriveState::disabled);
  CHECK(rig.master.status().error_code == 0);
  rig.tick();
  CHECK(rig.last_cw() == 0x0000);  // bit 7 released
  rig.master.enable();
  CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::enabled; }, 10) == 4);
}

TEST_CASE("cia402 master: a drive still faulted after the reset faults again after 50 ms", "[cia402]") {
  Rig rig;
  rig.enable_now();
  rig.drive.emcy(0x5530);
  rig.drive.state = State::fault;
  rig.drive.stuck_fault = true;
  rig.tick();
  REQUIRE(rig.master.status().fault == DriveFault::drive_reported);
  rig.master.reset_fault();
  int n = 0;
  while (rig.master.status().state != DriveState::fault && n < 200) {
    CHECK(rig.master.status().state == DriveState::not_ready);
    rig.tick();
    ++n;
  }
  CHECK(n == 51);
  CHECK(rig.master.status().fault == DriveFault::drive_reported);
  CHECK(rig.master.status().error_code == 0x5530);
}

TEST_CASE("cia402 master: bus off", "[cia402]") {
  Rig rig;
  rig.enable_now();
  rig.bus.port(0).force_bus_state(hal::BusState::bus_off);
  rig.master.begin_cycle();
  CHECK(rig.master.status().fault == DriveFault::bus_off);
  const auto failed = rig.master.counters().tx_failed;
  CHECK(failed == 1);  // the SYNC of that cycle, refused, not retried
  rig.master.command_torque(1.0F);
  CHECK(rig.master.counters().tx_failed == failed + 1);
  // Still bus off: a reset attempt shows not_ready, then fault again at the next cycle.
  rig.master.reset_fault();
  CHECK(rig.master.status().state == DriveState::not_ready);
  rig.tick();
  CHECK(rig.master.status().fault == DriveFault::bus_off);
  // Bus back: reset_fault boots again.
  rig.bus.port(0).force_bus_state(hal::BusState::error_active);
  rig.master.reset_fault();
  CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::disabled; }, 50) > 0);
}

TEST_CASE("cia402 master: state lost", "[cia402]") {
  SECTION("heartbeat reports pre-operational") {
    Rig rig;
    rig.enable_now();
    rig.drive.send_heartbeat(co::NmtState::pre_operational);
    rig.master.poll(8);
    CHECK(rig.master.status().fault == DriveFault::state_lost);
  }
  SECTION("the drive reset itself: a boot-up message") {
    Rig rig;
    rig.enable_now();
    rig.drive.send_heartbeat(co::NmtState::boot_up);
    rig.master.poll(8);
    CHECK(rig.master.status().fault == DriveFault::state_lost);
    // reset_fault boots it again from the start.
    const std::size_t from = rig.drive.log.size();
    rig.master.reset_fault();
    rig.drive.process();
    CHECK(rig.drive.log.size() == from + 1);
    CHECK(rig.drive.log.back().id == 0x000);
  }
  SECTION("the drive leaves operation enabled by itself") {
    Rig rig;
    rig.enable_now();
    rig.drive.state = State::switch_on_disabled;
    rig.tick(1.0F);
    CHECK(rig.master.status().fault == DriveFault::state_lost);
    CHECK(rig.last_torque() == 0);
  }
}

TEST_CASE("cia402 master: the fault reaction, quick stop or zero torque", "[cia402]") {
  for (const auto reaction : {FaultReaction::quick_stop, FaultReaction::zero_torque}) {
    MasterConfig c = test_config();
    c.reaction = reaction;
    Rig rig(c);
    rig.enable_now();
    rig.tick(10.0F);
    CHECK(rig.last_torque() == 200);
    rig.drive.send_tpdo = false;  // feedback timeout while the drive is enabled
    rig.tick(10.0F);
    rig.tick(10.0F);
    REQUIRE(rig.master.status().fault == DriveFault::feedback_timeout);
    CHECK(rig.last_torque() == 0);
    if (reaction == FaultReaction::quick_stop) {
      CHECK(rig.last_cw() == 0x0002);
      rig.drive.send_tpdo = true;
      rig.tick(10.0F);
      CHECK(rig.drive.state == State::quick_stop_active);
      rig.tick(10.0F);
      CHECK(rig.last_cw() == 0x0002);  // held while the fault is latched
      CHECK(rig.last_torque() == 0);
    } else {
      CHECK(rig.last_cw() == 0x0007);  // disable operation
      rig.drive.send_tpdo = true;
      rig.tick(10.0F);
      CHECK(rig.drive.state == State::switched_on);
      CHECK(rig.drive.torque == 0);
    }
  }
}

TEST_CASE("cia402 master: a fault while disabled sends no quick stop", "[cia402]") {
  MasterConfig c = test_config();
  c.reaction = FaultReaction::quick_stop;
  Rig rig(c);
  REQUIRE(rig.boot() > 0);
  rig.tick();
  rig.drive.emcy(0x1000);
  rig.tick();
  CHECK(rig.master.status().fault == DriveFault::drive_reported);
  CHECK(rig.last_cw() == 0x0000);
}

TEST_CASE("cia402 master: the RPDO's torque units", "[cia402]") {
  SECTION("per mille of the rated force, half away from zero") {
    Rig rig;  // rated 50 N: 1 N = 20 per mille
    rig.enable_now();
    rig.tick(1.0F);
    CHECK(rig.last_torque() == 20);
    rig.tick(-0.075F);  // -1.5 per mille -> -2
    CHECK(rig.last_torque() == -2);
    rig.tick(200.0F);  // 4000 per mille, above 0x6072 = 3000
    CHECK(rig.last_torque() == 3000);
    rig.tick(-1e9F);
    CHECK(rig.last_torque() == -3000);
    const CanFrame r = rig.rpdos().back();
    CHECK(r.len == 4);
    CHECK(int{r.data[2]} == 0x48);  // -3000 = 0xF448, little-endian
    CHECK(int{r.data[3]} == 0xF4);
  }
  SECTION("with Kt") {
    MasterConfig c = test_config();
    c.kt = 2.0F;
    Rig rig(c);
    rig.drive.od[key(0x6076, 0)].value = 1000000;  // 1000 N
    rig.enable_now();
    rig.tick(1.25F);  // 2.5 N: 2.5 per mille -> 3
    CHECK(rig.last_torque() == 3);
  }
}

TEST_CASE("cia402 master: velocity from TPDO2", "[cia402]") {
  MasterConfig c = test_config();
  c.velocity_tpdo = true;
  c.metres_per_increment = 1e-6F;
  Rig rig(c);
  REQUIRE(rig.boot() > 0);
  rig.drive.velocity = -25000;
  rig.drive.position = 7;
  const hal::Feedback fb = rig.tick();
  CHECK(fb.valid);
  CHECK(fb.position_counts == 7);
  CHECK(fb.velocity_valid);
  CHECK(fb.velocity_mps == Approx(-0.025F));
}

TEST_CASE("cia402 master: refused sends are counted, never retried in a loop, poll is bounded", "[cia402]") {
  Rig rig;
  REQUIRE(rig.boot() > 0);
  rig.tick();
  rig.bus.port(0).set_tx_limit(0);
  const auto failed = rig.master.counters().tx_failed;
  rig.master.begin_cycle();
  rig.master.command_torque(0.0F);
  CHECK(rig.master.counters().tx_failed == failed + 2);  // one SYNC, one RPDO
  rig.master.command_torque(0.0F);                       // one RPDO per cycle: the second call sends nothing
  CHECK(rig.master.counters().tx_failed == failed + 2);
  rig.bus.port(0).set_tx_limit(fakes::FakePort::kUnlimited);
  // poll(n) takes at most n frames.
  for (int i = 0; i < 10; ++i) rig.drive.send(co::encode_heartbeat(9, co::NmtState::operational));
  const auto ignored = rig.master.counters().ignored;
  rig.master.poll(3);
  CHECK(rig.master.counters().ignored == ignored + 3);
  CHECK(rig.bus.port(0).pending() == 7);
}

TEST_CASE("cia402 master: an invalid node id fails the boot at once", "[cia402]") {
  MasterConfig c = test_config();
  c.drive_node = 0;
  fakes::FakeBus bus(1, 8);
  Cia402Drive m(bus.port(0), c);
  m.start();
  CHECK(m.status().fault == DriveFault::boot_failed);
  CHECK(m.status().abort_code == 0x06090030U);
  CHECK(m.transport_delay_ticks() == 1);
}

TEST_CASE("cia402 master: a power-on boot-up still queued at start() is not a reset", "[cia402]") {
  Rig rig;
  rig.drive.send_heartbeat(co::NmtState::boot_up);  // the drive powered on before the master started
  REQUIRE(rig.boot() > 0);
  CHECK(rig.master.status().state == DriveState::disabled);
}

TEST_CASE("cia402 master: a boot-up in the middle of the configuration is state_lost", "[cia402]") {
  Rig rig;
  rig.master.start();
  rig.tick();
  REQUIRE(rig.master.boot_phase() == BootPhase::configuring);
  rig.drive.send_heartbeat(co::NmtState::boot_up);
  rig.master.poll(8);
  CHECK(rig.master.status().fault == DriveFault::state_lost);
  CHECK(rig.master.boot_phase() == BootPhase::failed);
  rig.master.reset_fault();
  CHECK(rig.ticks_until([&] { return rig.master.status().state == DriveState::disabled; }, 50) > 0);
}
