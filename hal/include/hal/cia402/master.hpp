// The axis controller as CANopen master of its CiA 402 servo drive in cyclic synchronous torque mode (CST, mode 10),
// behind hal::Drive. Portable (no OS, heap, exceptions): it runs on hal::CanBus, on Linux (axisd) and on the MCU.
//
// Contexts (docs/cia402.md):
//   poll(max_frames)  main loop / between ticks: takes frames from the drive bus (SDO responses, heartbeat, EMCY,
//                     TPDOs) and advances the boot sequence. Bounded by max_frames.
//   begin_cycle()     at the start of every control period: timeouts (SDO, heartbeat, enable), then SYNC (once
//                     operational). The drive answers with its TPDO(s), sampled at this SYNC.
//   read_feedback()   in the tick, after the TPDO(s) of this cycle arrived (the runner waits up to its window):
//                     the sample of this cycle's SYNC; a missing one counts, and after `max_missed_feedback`
//                     consecutive misses the drive faults with feedback_timeout.
//   command_torque()  in the tick: the RPDO (controlword + target torque). The drive applies it at the next SYNC:
//                     the command computed from the feedback of SYNC n acts from SYNC n+1, one tick of transport
//                     delay (transport_delay_ticks() = 1), which the stability certificate includes.
#pragma once

#include <cstdint>

#include "hal/can.hpp"
#include "hal/canopen/canopen.hpp"
#include "hal/cia402/cia402.hpp"
#include "hal/drive.hpp"

namespace hal::cia402 {

// What the master does to the drive when the axis or the link faults (the drive's own faults react by themselves).
enum class FaultReaction : std::uint8_t {
  zero_torque = 0,  // target torque 0 and "disable operation": the power stage stops applying torque
  quick_stop = 1,   // controlword quick stop: the drive's own quick stop (0x605A) brakes the motor
};

struct MasterConfig {
  std::uint8_t drive_node = 1;  // the drive's CANopen node id, 1..127
  // TPDO2 with velocity actual value 0x606C (else only TPDO1: statusword + position; the firmware estimates velocity
  // from the counts). Off by default: 27 % instead of 36 % of a 1 Mbit/s bus at 1 kHz.
  bool velocity_tpdo = false;
  std::uint16_t drive_heartbeat_ms = 100;     // written to the drive's 0x1017 (producer time)
  std::uint16_t consumer_heartbeat_ms = 250;  // the master's timeout for the drive's heartbeat (> producer time)
  std::uint32_t period_us = 1000;             // the control period (ticks of begin_cycle())
  std::uint32_t sdo_timeout_ms = 100;         // one SDO request unanswered this long: boot_failed (0x05040000)
  std::uint32_t boot_timeout_ms = 2000;       // no boot-up message after reset communication: boot_failed
  std::uint32_t enable_timeout_ms = 500;      // enable() to operation enabled (counted once operational)
  std::uint8_t max_missed_feedback = 2;       // consecutive cycles without TPDO1 before feedback_timeout (1..3)
  FaultReaction reaction = FaultReaction::zero_torque;
  // Units: position actual value in increments = the firmware's encoder counts (1:1, the drive's factor group left
  // at its default); velocity actual value in increments/s times this = m/s (metres per count).
  float metres_per_increment = 1e-6F;
  // The law's command u times kt is the force in N; 0x6076 (read at boot) converts it to per mille.
  float kt = 1.0F;
};

// Where the boot is (DriveStatus shows not_ready until `operational`).
enum class BootPhase : std::uint8_t {
  idle = 0,     // start() not called yet
  reset,        // NMT reset communication sent; waiting for the boot-up message
  configuring,  // the SDO sequence (docs/cia402.md) is under way
  starting,     // NMT start sent; waiting for the operational heartbeat
  operational,  // PDOs running
  failed,       // boot_failed: see status().object and abort_code
};
const char* to_string(BootPhase p) noexcept;

// Counters for axisd's statistics and the tests.
struct MasterCounters {
  std::uint32_t syncs = 0;
  std::uint32_t tpdos = 0;
  std::uint32_t rpdos = 0;
  std::uint32_t feedback_missed = 0;  // cycles whose TPDO1 had not arrived when read_feedback() was called
  std::uint32_t emcys = 0;
  std::uint32_t heartbeats = 0;
  std::uint32_t sdo_requests = 0;
  std::uint32_t tx_failed = 0;  // sends the bus refused
  std::uint32_t ignored = 0;    // frames of other nodes or of no interest
};

class Cia402Drive final : public hal::Drive {
 public:
  Cia402Drive(hal::CanBus& bus, const MasterConfig& config) noexcept;

  // Boot: NMT reset communication, then the configuration (docs/cia402.md), then NMT start. Non-blocking; progress in
  // boot_phase(). Called again (after CLEAR_FAULT of a boot failure) it starts over.
  void start() noexcept;
  void poll(int max_frames) noexcept;
  void handle(const hal::CanFrame& f) noexcept;
  void begin_cycle() noexcept;
  // True once this cycle's TPDO(s) arrived (the runner waits for this, up to its window, before the tick).
  [[nodiscard]] bool feedback_ready() const noexcept;

  // hal::Drive
  hal::Feedback read_feedback() noexcept override;
  void command_torque(float command) noexcept override;
  void enable() noexcept override;
  void disable() noexcept override;
  void reset_fault() noexcept override;
  [[nodiscard]] hal::DriveStatus status() const noexcept override;
  [[nodiscard]] int transport_delay_ticks() const noexcept override { return 1; }

  [[nodiscard]] BootPhase boot_phase() const noexcept;
  [[nodiscard]] State drive_state() const noexcept;  // the last statusword's state
  [[nodiscard]] std::uint16_t statusword() const noexcept;
  [[nodiscard]] std::uint32_t rated_torque_milli() const noexcept;  // 0x6076 as read at boot
  [[nodiscard]] std::uint8_t polarity() const noexcept;             // 0x607E as read at boot
  [[nodiscard]] const MasterCounters& counters() const noexcept;
  [[nodiscard]] const MasterConfig& config() const noexcept;

 private:
  // Implementation state: see src/cia402_master.cpp (fixed size, no heap).
  struct Impl;
  // Large enough for the implementation; checked by a static_assert there.
  alignas(8) unsigned char storage_[512];
  Impl& impl() noexcept;
  [[nodiscard]] const Impl& impl() const noexcept;
};

}  // namespace hal::cia402
