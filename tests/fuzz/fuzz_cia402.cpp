// fuzz_cia402: the CiA 402 master (hal::cia402::Cia402Drive) against a drive played by the fuzzer: during boot and
// operation it answers with frames of the input's choosing (the right SDO response with a chosen value, aborts,
// boot-up and heartbeats, TPDOs with chosen statuswords, EMCY, garbage), interleaved with begin_cycle(), poll(),
// read_feedback(), command_torque() and enable/disable/reset_fault/start. Checked after every call:
//   - it returns (libFuzzer's -timeout catches a hang) and sends a bounded number of frames;
//   - every RPDO the master sends carries a target torque within the limit (0x6072 as read at boot, else the int16
//     range), and a torque other than 0 only while status() says enabled;
//   - status() is a valid DriveState/DriveFault (fault set exactly in DriveState::fault), boot_phase() a BootPhase;
//   - read_feedback() gives a finite velocity.
#include <cmath>
#include <cstdint>

#include "fuzz_input.hpp"
#include "hal/canopen/canopen.hpp"
#include "hal/cia402/master.hpp"
#include "sim_hal/loopback_can.hpp"

namespace {

namespace co = hal::canopen;
namespace ds = hal::cia402;

ds::MasterConfig config_from(fuzz::Reader& in) {
  ds::MasterConfig c;
  const std::uint8_t sel = in.u8();
  c.drive_node = (sel & 0x80U) != 0 ? in.u8() : static_cast<std::uint8_t>(1 + in.u8() % 127);  // 0 and > 127 too
  c.velocity_tpdo = (sel & 1U) != 0;
  c.reaction = static_cast<ds::FaultReaction>((sel >> 1) & 1U);
  if ((sel & 0x04U) != 0) {  // the timing anywhere, not just the defaults
    c.drive_heartbeat_ms = in.u16();
    c.consumer_heartbeat_ms = in.u16();
    c.period_us = in.u32();
    c.sdo_timeout_ms = in.u16();
    c.boot_timeout_ms = in.u16();
    c.enable_timeout_ms = in.u16();
  } else {
    c.sdo_timeout_ms = 5;  // short waits: the fuzzer reaches the timeouts within a few cycles
    c.boot_timeout_ms = 20;
    c.enable_timeout_ms = 10;
  }
  c.max_missed_feedback = (sel & 0x08U) != 0 ? in.u8() : static_cast<std::uint8_t>(1 + in.u8() % 3);
  c.kt = (sel & 0x10U) != 0 ? in.f32() : 0.25F * static_cast<float>(1 + in.u8() % 16);
  c.metres_per_increment = (sel & 0x20U) != 0 ? in.f32() : 1e-6F;
  return c;
}

struct Rig {
  sim_hal::LoopbackBus bus{2, 64};
  sim_hal::LoopbackPort& drive_port = bus.port(1);
  ds::Cia402Drive master;
  std::uint8_t node;
  co::SdoMessage last_request{};
  bool request_seen = false;

  explicit Rig(const ds::MasterConfig& c) : master(bus.port(0), c), node(c.drive_node) {}

  // The master's frames since the last call: each RPDO checked, the last SDO request kept for the answer.
  void drain() {
    hal::CanFrame f;
    int frames = 0;
    while (drive_port.receive(f) == hal::CanStatus::ok) {
      frames++;
      if (f.id == co::rpdo_id(1, node) && co::valid_node(node)) {
        FUZZ_CHECK(f.len == 4);
        const auto torque = static_cast<std::int16_t>(co::get_le(f, 2, 2));
        const std::uint16_t max = master.max_torque_permille();
        const int limit = max == 0 || max > 32767 ? 32767 : max;
        FUZZ_CHECK(torque <= limit && torque >= -limit);
        if (torque != 0) FUZZ_CHECK(master.status().state == hal::DriveState::enabled);
      } else if (f.id == co::sdo_request_id(node)) {
        const co::SdoMessage m = co::decode_sdo_request(f, node);
        if (m.kind == co::SdoKind::download_request || m.kind == co::SdoKind::upload_request) {
          last_request = m;
          request_seen = true;
        }
      }
    }
    FUZZ_CHECK(frames <= 4);  // one call: an NMT or SDO frame, a SYNC, an RPDO, an abort at most
    const hal::DriveStatus s = master.status();
    FUZZ_CHECK(static_cast<std::uint8_t>(s.state) <= static_cast<std::uint8_t>(hal::DriveState::fault));
    FUZZ_CHECK(static_cast<std::uint8_t>(s.fault) <= static_cast<std::uint8_t>(hal::DriveFault::state_lost));
    FUZZ_CHECK((s.fault != hal::DriveFault::none) == (s.state == hal::DriveState::fault));
    FUZZ_CHECK(static_cast<std::uint8_t>(master.boot_phase()) <= static_cast<std::uint8_t>(ds::BootPhase::failed));
  }

  // The answer a drive would give to the last request, with the value (of a read) good or chosen by the input. It
  // always takes 7 bytes (how, a value, a wrong value), so that a hand-written seed stays aligned.
  hal::CanFrame answer(fuzz::Reader& in) {
    const co::SdoMessage& q = last_request;
    const std::uint8_t how = in.u8();
    const std::uint16_t v = in.u16();
    const std::uint32_t wrong = in.u32();
    co::SdoMessage r;
    r.index = q.index;
    r.subindex = q.subindex;
    if (q.kind == co::SdoKind::download_request) {
      r.kind = co::SdoKind::download_response;
    } else {
      r.kind = co::SdoKind::upload_response;
      r.size = 4;
      for (std::size_t i = 0; i < master.boot_steps(); ++i) {
        const auto& s = master.boot_step(i);
        if (s.index == q.index && s.subindex == q.subindex) r.size = s.size;
      }
      switch (q.index) {
        case ds::kSupportedDriveModes: r.value = ds::kSupportedModeCst | 0x180U; break;
        case ds::kModesOfOperationDisplay: r.value = static_cast<std::uint8_t>(ds::kModeCyclicSynchronousTorque); break;
        case ds::kMotorRatedTorque: r.value = 1U + v; break;
        case ds::kMaxTorque: r.value = v; break;
        default: r.value = v & 0xFFU; break;
      }
    }
    if ((how & 0xC0U) == 0xC0U) {  // a wrong answer: an abort, another object, another size, any value
      switch (how & 3U) {
        case 0:
          r.kind = co::SdoKind::abort;
          r.value = (how & 4U) != 0 ? co::abort_code::kNoObject : wrong;
          break;
        case 1: r.subindex = static_cast<std::uint8_t>(r.subindex + 1); break;
        case 2: r.size = static_cast<std::uint8_t>(wrong % 5); break;
        default: r.value = wrong; break;
      }
    }
    return co::encode_sdo_response(node, r);
  }

  // A drive's frame: what the boot waits for, PDOs, EMCY, or anything.
  hal::CanFrame drive_frame(fuzz::Reader& in) {
    const std::uint8_t kind = in.u8();
    hal::CanFrame f;
    switch (kind % 8) {
      case 0:
      case 1:
        if (request_seen) return answer(in);
        return co::encode_heartbeat(node, co::NmtState::boot_up);
      case 2: return co::encode_heartbeat(node, co::NmtState::boot_up);
      case 3:
        return co::encode_heartbeat(
            node, (kind & 0x80U) != 0 ? co::NmtState::operational : static_cast<co::NmtState>(in.u8()));
      case 4: {  // TPDO1: statusword (mostly a state's own bits) and position
        f.id = co::tpdo_id(1, node);
        f.len = (kind & 0x80U) != 0 ? static_cast<std::uint8_t>(in.u8() % 9) : 6;
        const std::uint16_t sw = (kind & 0x40U) != 0 ? in.u16() : ds::encode_state(static_cast<ds::State>(in.u8() % 8));
        co::put_le(f, 0, 2, sw);
        co::put_le(f, 2, 4, in.u32());
        return f;
      }
      case 5:
        f.id = co::tpdo_id(2, node);
        f.len = (kind & 0x80U) != 0 ? static_cast<std::uint8_t>(in.u8() % 9) : 4;
        co::put_le(f, 0, 4, in.u32());
        return f;
      case 6: {
        co::Emcy e;
        e.error_code = (kind & 0x80U) != 0 ? 0 : in.u16();
        e.error_register = in.u8();
        return co::encode_emcy(node, e);
      }
      default: {  // anything on the drive's ids or elsewhere
        f = fuzz::sendable(in.frame());
        if ((kind & 0x80U) == 0) f.id = (f.id & 0x780U) | (node & 0x7FU);
        return f;
      }
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  Rig rig(config_from(in));
  ds::Cia402Drive& m = rig.master;
  m.start();
  rig.drain();
  int calls = 0;
  while (!in.empty() && calls++ < 4000) {
    const std::uint8_t op = in.u8();
    if (op < 96) {
      (void)rig.drive_port.send(rig.drive_frame(in));
      m.poll(1 + op % 4);
    } else if (op < 176) {  // one control period, as axisd and the MCU run it
      m.begin_cycle();
      rig.drain();
      if ((op & 1U) != 0) {
        (void)rig.drive_port.send(rig.drive_frame(in));
        m.poll(4);
      }
      const hal::Feedback fb = m.read_feedback();
      FUZZ_CHECK(std::isfinite(fb.velocity_mps) || !fb.velocity_valid);
      const float u = (op & 2U) != 0 ? in.f32() : static_cast<float>(static_cast<std::int8_t>(in.u8()));
      m.command_torque(u);
      m.command_torque(-u);  // a second call in the cycle is ignored
    } else {
      switch (op % 5) {
        case 0: m.enable(); break;
        case 1: m.disable(); break;
        case 2: m.reset_fault(); break;
        case 3:
          if ((op & 0x08U) != 0) m.start();
          break;
        default: rig.bus.port(0).force_bus_state(static_cast<hal::BusState>(in.u8() % 4)); break;
      }
    }
    rig.drain();
  }
  if (std::getenv("FUZZ_TRACE") != nullptr) {  // where a seed got to
    std::fprintf(stderr, "phase %s, state %s, fault %s, rpdos %u, tpdos %u\n", ds::to_string(m.boot_phase()),
                 hal::to_string(m.status().state), hal::to_string(m.status().fault), m.counters().rpdos,
                 m.counters().tpdos);
  }
  return 0;
}
