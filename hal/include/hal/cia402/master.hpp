// The axis controller as CANopen master of its CiA 402 servo drive in cyclic synchronous torque mode (CST, mode 10),
// behind hal::Drive. Portable (no OS, heap, exceptions): it runs on hal::CanBus, on Linux (axisd) and on the MCU.
//
// Calls, in the order of a control period (docs/cia402.md). Every call belongs to ONE context, the tick's: the
// master and its bus are never touched from the main loop (on the MCU the drive has its own bus, CAN2, received
// in the tick). axisd's loop runs begin_cycle(), waits up to its TPDO window polling, then ticks; the MCU's timer
// interrupt runs poll() (the TPDOs of the last SYNC, already in the FIFO), the tick, then begin_cycle(): the same
// calls with the same meaning, one period of transport delay either way.
//   poll(max_frames)  the tick's context, before the tick: takes frames from the drive bus (SDO responses,
//                     heartbeat, EMCY, TPDOs) and advances the boot sequence. Bounded by max_frames.
//   begin_cycle()     at the start of every control period: timeouts (SDO, heartbeat, enable), then SYNC (once
//                     operational). The drive answers with its TPDO(s), sampled at this SYNC.
//   read_feedback()   in the tick, after the TPDO(s) of this cycle arrived (the runner waits up to its window):
//                     the sample of this cycle's SYNC; a missing one counts, and after `max_missed_feedback`
//                     consecutive misses the drive faults with feedback_timeout.
//   command_torque()  in the tick: the RPDO (controlword + target torque). The drive applies it at the next SYNC:
//                     the command computed from the feedback of SYNC n acts from SYNC n+1, one tick of transport
//                     delay (transport_delay_ticks() = 1), which the stability certificate includes.
#pragma once

#include <cstddef>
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
  // Units: 0x6064 position actual value is taken as the firmware's encoder counts, and 0x606C velocity actual value
  // times this as m/s. CiA 402 gives both in the drive's user-defined units (its factor group, 0x608F..0x6096): the
  // master neither reads nor writes that group, so the drive must be set to increments and increments/s (docs).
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
  std::uint32_t bad_tpdos = 0;  // TPDOs of the drive with a length other than their mapping's (counted as a miss)
};

// The abort codes the master reports in DriveStatus::abort_code for failures it detects itself (the drive's own
// aborts are reported as received). status().object is index << 8 | subindex of the failing object, 0 for the NMT
// part of the boot (no boot-up message, never operational).
namespace master_code {
// An SDO unanswered for sdo_timeout_ms; also: no boot-up message within boot_timeout_ms (object 0).
inline constexpr std::uint32_t kTimeout = hal::canopen::abort_code::kTimeout;  // 0x05040000
// A response of the wrong kind (a download response to a read, a segmented or block transfer, a malformed frame).
inline constexpr std::uint32_t kUnexpectedResponse = hal::canopen::abort_code::kCommandSpecifier;  // 0x05040001
// A response naming another index/subindex than the request.
inline constexpr std::uint32_t kWrongObject = hal::canopen::abort_code::kGeneral;  // 0x08000000
// A read value of the wrong size (size indicated and not the object's data type).
inline constexpr std::uint32_t kWrongSize = hal::canopen::abort_code::kLength;  // 0x06070010
// A read value the master cannot run with: 0x6502 without the CST bit, 0x6061 != 10, 0x6076 = 0; also an invalid
// drive node id in the configuration (object 0).
inline constexpr std::uint32_t kValueRefused = hal::canopen::abort_code::kValueRange;  // 0x06090030
// Heartbeats arrive after NMT start but never say operational within boot_timeout_ms (object 0).
inline constexpr std::uint32_t kNotOperational = hal::canopen::abort_code::kDeviceState;  // 0x08000022
}  // namespace master_code

class Cia402Drive final : public hal::Drive {
 public:
  Cia402Drive(hal::CanBus& bus, const MasterConfig& config) noexcept;

  // Boot: NMT reset communication, then the configuration (docs/cia402.md), then NMT start. Non-blocking; progress in
  // boot_phase(). Called again (after CLEAR_FAULT of a boot failure) it starts over.
  void start() noexcept;
  // Takes at most max_frames received frames (fewer when none is pending) and handles each.
  void poll(int max_frames) noexcept;
  void handle(const hal::CanFrame& f) noexcept;
  void begin_cycle() noexcept;
  // True once this cycle's TPDO(s) arrived (the runner waits for this, up to its window, before the tick).
  [[nodiscard]] bool feedback_ready() const noexcept;

  // hal::Drive
  // Once operational: this cycle's TPDO1, else (a miss) the last sample until max_missed_feedback consecutive misses,
  // then feedback_timeout and valid = false. While not operational (booting, also again after reset_fault) no miss
  // is counted and the last sample is held, valid only if there ever was one (before the first TPDO: valid = false).
  hal::Feedback read_feedback() noexcept override;
  // One RPDO per cycle (the first call after begin_cycle(); later calls in the same cycle are ignored), only when
  // operational. The torque is 0 unless the drive is enabled.
  void command_torque(float command) noexcept override;
  void enable() noexcept override;
  void disable() noexcept override;
  void reset_fault() noexcept override;
  [[nodiscard]] hal::DriveStatus status() const noexcept override;
  [[nodiscard]] int transport_delay_ticks() const noexcept override { return 1; }

  [[nodiscard]] BootPhase boot_phase() const noexcept { return phase_; }
  [[nodiscard]] State drive_state() const noexcept { return decode_state(statusword_); }  // the last statusword's
  [[nodiscard]] std::uint16_t statusword() const noexcept { return statusword_; }
  [[nodiscard]] std::uint32_t rated_torque_milli() const noexcept { return rated_milli_; }  // 0x6076 read at boot
  // 0x6072 as read at boot (0 when the drive has no such object: saturation at the int16 range only).
  [[nodiscard]] std::uint16_t max_torque_permille() const noexcept { return max_permille_; }
  [[nodiscard]] std::uint8_t polarity() const noexcept { return polarity_; }  // 0x607E as read at boot
  [[nodiscard]] const MasterCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const MasterConfig& config() const noexcept { return config_; }
  // The controlword of the last RPDO sent.
  [[nodiscard]] std::uint16_t controlword() const noexcept { return controlword_; }

  // The boot's SDO sequence (built by start() from the configuration); for docs and tests.
  enum class Check : std::uint8_t { none, cst_supported, mode_is_cst, rated_torque, max_torque, polarity };
  struct SdoStep {
    std::uint16_t index = 0;
    std::uint8_t subindex = 0;
    bool write = false;
    std::uint8_t size = 0;  // bytes written, or the object's size when read
    std::uint32_t value = 0;
    Check check = Check::none;
    bool optional = false;  // "object / subindex does not exist" (0x06020000, 0x06090011) counts as done
  };
  static constexpr std::size_t kMaxSteps = 40;
  [[nodiscard]] std::size_t boot_steps() const noexcept { return step_count_; }
  [[nodiscard]] const SdoStep& boot_step(std::size_t i) const noexcept { return steps_[i < kMaxSteps ? i : 0]; }

 private:
  void reset_runtime() noexcept;
  void build_steps() noexcept;
  void add_step(const SdoStep& s) noexcept;
  bool send(const hal::CanFrame& f) noexcept;
  void send_nmt(hal::canopen::NmtCommand c) noexcept;
  void send_sdo() noexcept;
  void send_sdo_abort(std::uint32_t code) noexcept;
  void advance_sdo() noexcept;
  void fail_step(std::uint32_t code) noexcept;
  void latch(hal::DriveFault f, std::uint16_t error_code, std::uint32_t object, std::uint32_t abort_code,
             bool reboot) noexcept;
  void on_heartbeat(hal::canopen::NmtState s) noexcept;
  void on_emcy(const hal::canopen::Emcy& e) noexcept;
  void on_sdo(const hal::CanFrame& f) noexcept;
  void on_tpdo1(const hal::CanFrame& f) noexcept;
  void on_tpdo2(const hal::CanFrame& f) noexcept;
  void enter_operational() noexcept;
  [[nodiscard]] std::uint16_t next_controlword() const noexcept;
  [[nodiscard]] std::uint32_t ticks_for_ms(std::uint32_t ms) const noexcept;

  hal::CanBus& bus_;
  MasterConfig config_;
  MasterCounters counters_;

  // Boot.
  BootPhase phase_ = BootPhase::idle;
  SdoStep steps_[kMaxSteps]{};
  std::size_t step_count_ = 0;
  std::size_t step_ = 0;
  bool tx_pending_ = false;       // the phase's frame (NMT reset, SDO request, NMT start) still has to go out
  bool sdo_outstanding_ = false;  // the current SDO request went out and waits for its response
  std::uint32_t phase_age_ = 0;   // begin_cycle() calls in the current wait (boot-up, SDO response, operational)
  std::uint32_t sdo_ticks_ = 1;
  std::uint32_t boot_ticks_ = 1;
  std::uint32_t hb_ticks_ = 0;  // 0: no consumer
  std::uint32_t enable_ticks_ = 1;
  std::uint32_t reset_ticks_ = 1;

  // Heartbeat consumer (from the acknowledged 0x1017 write on).
  bool hb_monitor_ = false;
  std::uint32_t hb_age_ = 0;

  // The latched fault.
  hal::DriveFault fault_ = hal::DriveFault::none;
  std::uint16_t error_code_ = 0;
  std::uint32_t object_ = 0;
  std::uint32_t abort_code_ = 0;
  bool needs_reboot_ = false;        // reset_fault() boots again (boot failure, NMT state or link lost)
  bool quick_stop_latched_ = false;  // the fault came while enabled and the reaction is quick_stop
  bool reset_after_boot_ = false;    // a reset_fault() rebooted: a fault the drive reports at once is reset too
  std::uint16_t last_emcy_code_ = 0;

  // CiA 402 state machine.
  std::uint16_t statusword_ = 0;
  bool have_statusword_ = false;
  bool want_enabled_ = false;
  bool enabled_ = false;
  std::uint32_t enable_age_ = 0;
  bool resetting_ = false;        // fault reset under way (rising edge of bit 7, then wait for a non-fault state)
  std::uint8_t reset_rpdos_ = 0;  // RPDOs sent in the reset: 0 -> bit 7 low, then high
  std::uint32_t reset_age_ = 0;
  std::uint16_t controlword_ = 0;
  TorqueScale torque_scale_{};  // from Kt, 0x6076 and 0x6072 when the boot completes

  // The cycle.
  bool cycle_active_ = false;  // begin_cycle() ran while operational (a SYNC was due)
  bool cycle_tpdo1_ = false;
  bool cycle_tpdo2_ = false;
  bool cycle_read_ = false;
  bool cycle_rpdo_ = false;
  std::uint8_t missed_ = 0;
  hal::Feedback cycle_result_{};
  hal::Feedback last_{};
  bool has_sample_ = false;
  std::int32_t position_ = 0;
  std::int32_t velocity_raw_ = 0;

  // Read at boot.
  std::uint32_t rated_milli_ = 0;
  std::uint16_t max_permille_ = 0;
  std::uint8_t polarity_ = 0;
};

}  // namespace hal::cia402
