// fuzz_drive_node: the simulated CiA 402 drive (sim_hal::Cia402DriveNode) fed arbitrary frames from the master's side
// (NMT, SYNC, SDO requests biased to its objects, RPDOs, garbage), time passing and its fault injections. It must
// never crash and keep its invariants after every step: a valid NMT state, a valid CiA 402 state that its own
// statusword reports, PDOs only while operational, a finite plant, a bounded number of frames per step.
#include <cmath>
#include <cstdint>

#include "fuzz_input.hpp"
#include "hal/canopen/canopen.hpp"
#include "hal/cia402/cia402.hpp"
#include "sim_hal/cia402_drive_node.hpp"
#include "sim_hal/loopback_can.hpp"

namespace {

namespace co = hal::canopen;
namespace ds = hal::cia402;

// Objects the drive has (and a few it has not), so that SDO requests reach its dictionary.
constexpr std::uint16_t kObjects[] = {0x1000, 0x1001, 0x1017, 0x1018, 0x1400, 0x1401, 0x1600, 0x1601,
                                      0x1800, 0x1801, 0x1802, 0x1A00, 0x1A01, 0x1A02, 0x603F, 0x6040,
                                      0x6041, 0x605A, 0x6060, 0x6061, 0x6064, 0x606C, 0x6071, 0x6072,
                                      0x6076, 0x6077, 0x607E, 0x6502, 0x2000, 0x1403, 0x1A03};

hal::CanFrame master_frame(fuzz::Reader& in, std::uint8_t node) {
  const std::uint8_t kind = in.u8();
  hal::CanFrame f;
  switch (kind % 8) {
    case 0: {
      const co::NmtCommand cmds[] = {co::NmtCommand::start, co::NmtCommand::stop, co::NmtCommand::enter_pre_operational,
                                     co::NmtCommand::reset_node, co::NmtCommand::reset_communication};
      return co::encode_nmt(cmds[in.u8() % 5], (kind & 0x80U) != 0 ? 0 : node);
    }
    case 1:
    case 2: return co::encode_sync();
    case 3:
    case 4: {  // an expedited SDO request on one of its objects
      co::SdoMessage m;
      m.kind = (kind & 0x80U) != 0 ? co::SdoKind::upload_request : co::SdoKind::download_request;
      m.index = kObjects[in.u8() % (sizeof kObjects / sizeof kObjects[0])];
      m.subindex = (kind & 0x40U) != 0 ? in.u8() : in.u8() % 4;
      m.size = static_cast<std::uint8_t>(in.u8() % 5);
      m.value = in.u32();
      if ((kind & 0x20U) != 0) m.value = m.value & 0x8000FFFFU;  // COB-IDs and mapping-like values
      return co::encode_sdo_request(node, m);
    }
    case 5: {  // RPDO k: controlword (mostly a command of Table 28) and target torque
      f.id = co::rpdo_id(1 + (kind >> 4) % 4, node);
      f.len = (kind & 0x08U) != 0 ? static_cast<std::uint8_t>(in.u8() % 9) : 4;
      const std::uint16_t cws[] = {ds::kCwShutdown,  ds::kCwSwitchOn,   ds::kCwEnableOperation, ds::kCwDisableVoltage,
                                   ds::kCwQuickStop, ds::kCwFaultReset, 0x000F | 0x0080,        0};
      co::put_le(f, 0, 2, (kind & 0x80U) != 0 ? in.u16() : cws[in.u8() % 8]);
      co::put_le(f, 2, 2, in.u16());
      co::put_le(f, 4, 4, in.u32());
      return f;
    }
    default: {
      f = fuzz::sendable(in.frame());
      if ((kind & 0x80U) == 0) f.id = (f.id & 0x780U) | node;
      return f;
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  sim_hal::LoopbackBus bus(2, 256);
  sim_hal::LoopbackPort& master = bus.port(0);
  sim_hal::Cia402DriveConfig c;
  const std::uint8_t sel = in.u8();
  c.node_id = static_cast<std::uint8_t>(1 + in.u8() % 127);
  c.time_base = (sel & 1U) != 0 ? sim_hal::TimeBase::caller : sim_hal::TimeBase::sync_count;
  c.quick_stop_option = static_cast<std::int16_t>(static_cast<std::int8_t>(in.u8()));
  if ((sel & 2U) != 0) {
    c.rated_torque_mN = in.u32();
    c.max_torque_permille = in.u16();
    c.heartbeat_ms = in.u16();
    c.polarity = in.u8();
  }
  sim_hal::Cia402DriveNode drive(bus.port(1), c);
  drive.power_on();
  int steps = 0;
  while (!in.empty() && steps++ < 4000) {
    const std::uint8_t op = in.u8();
    const auto tx_before = drive.counters();
    if (op < 200) {
      (void)master.send(master_frame(in, c.node_id));
      (void)drive.poll(1 + op % 4);
    } else {
      switch (op % 8) {
        case 0: drive.elapse_us(in.u16()); break;
        case 1: drive.raise_fault(in.u16()); break;
        case 2: drive.drop_tpdos(in.u8() % 4); break;
        case 3: drive.set_tpdo_delay_syncs(in.u8() % 3); break;
        case 4: drive.set_sdo_silent((in.u8() & 1U) != 0); break;
        case 5: (void)drive.add_sdo_abort(kObjects[in.u8() % 8], in.u8(), in.u32()); break;
        case 6: drive.set_mode_refusal(static_cast<sim_hal::ModeRefusal>(in.u8() % 3)); break;
        default: drive.power_on(); break;
      }
    }
    // Invariants.
    const co::NmtState n = drive.nmt_state();
    FUZZ_CHECK(n == co::NmtState::pre_operational || n == co::NmtState::operational || n == co::NmtState::stopped);
    FUZZ_CHECK(static_cast<std::uint8_t>(drive.state()) <= static_cast<std::uint8_t>(ds::State::fault));
    FUZZ_CHECK(ds::decode_state(drive.statusword()) == drive.state());
    FUZZ_CHECK(std::isfinite(drive.applied_force_N()));
    const auto& k = drive.counters();
    if (n != co::NmtState::operational) FUZZ_CHECK(k.tx_tpdo == tx_before.tx_tpdo || op >= 200);
    FUZZ_CHECK(k.tx_sdo - tx_before.tx_sdo <= 4U);
    hal::CanFrame f;
    int frames = 0;
    while (master.receive(f) == hal::CanStatus::ok) {
      frames++;
      if (f.id == co::sdo_response_id(c.node_id)) FUZZ_CHECK(f.len == 8);
    }
    FUZZ_CHECK(frames <= 16);  // a step: a few SDO responses, the TPDOs of a SYNC, a heartbeat, an EMCY
  }
  return 0;
}
