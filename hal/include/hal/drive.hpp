// The hardware abstraction the axis firmware runs against: one drive that reports position feedback and takes a
// torque command, and that has a power stage to enable, a fault to report and a transport delay. Backends:
// sim_hal::SimDrive (the simulated plant in process), hal::cia402::Cia402Drive (a CiA 402 servo drive over CAN), later
// the MCU's own peripherals. See docs/architecture.md for why this is a small virtual interface rather than a concept.
#pragma once

#include <cstdint>

namespace hal {

// One feedback sample, taken at the start of a tick.
struct Feedback {
  // Position in encoder counts (the only position the firmware sees). The count-to-metre scale is a firmware
  // parameter (AxisParams::metres_per_count).
  std::int32_t position_counts = 0;
  // Velocity reported by the drive itself (CiA 402 "velocity actual value", or the simulator's ideal sensor), in m/s.
  // Only used when velocity_valid is true and the firmware is configured to take the drive's velocity.
  float velocity_mps = 0.0F;
  bool velocity_valid = false;
  // False when the drive could not produce a sample (sensor fault, lost frame): the axis faults and commands zero.
  bool valid = true;
};

// The drive's power stage as the axis sees it (for a CiA 402 drive, a summary of its state machine and of the
// CANopen link; docs/cia402.md maps one onto the other).
enum class DriveState : std::uint8_t {
  not_ready = 0,  // booting or being configured: cannot be enabled yet
  disabled = 1,   // ready, power stage off: commands are not applied
  enabling = 2,   // the enable sequence is under way (several frames for a CiA 402 drive)
  enabled = 3,    // commands are applied
  fault = 4,      // faulted; see DriveStatus::fault. Leaves only through reset_fault()
};

// Why a drive is in DriveState::fault.
enum class DriveFault : std::uint8_t {
  none = 0,
  drive_reported = 1,    // the drive's own fault (CiA 402 statusword bit 3, or an EMCY): DriveStatus::error_code
  heartbeat_lost = 2,    // the drive's heartbeat did not arrive within the consumer time
  feedback_timeout = 3,  // the feedback (TPDO) did not arrive within its window
  boot_failed = 4,       // configuration refused (SDO abort or timeout, unsupported mode): object and abort code
  bus_off = 5,           // the CAN controller is bus-off
  enable_timeout = 6,    // the enable sequence did not reach "enabled" in time
  state_lost = 7,        // the drive left operation (NMT state or CiA 402 state) while enabled, without a fault bit
};

struct DriveStatus {
  DriveState state = DriveState::disabled;
  DriveFault fault = DriveFault::none;
  // The drive's own error code (CiA 301 EMCY error code / CiA 402 0x603F), 0 when none was reported.
  std::uint16_t error_code = 0;
  // boot_failed: the object that failed as index << 8 | subindex, and the SDO abort code (0 for a timeout of ours:
  // then abort_code is CiA 301's 0x05040000 "SDO protocol timed out").
  std::uint32_t object = 0;
  std::uint32_t abort_code = 0;
};

const char* to_string(DriveState s) noexcept;
const char* to_string(DriveFault f) noexcept;

// A drive: position feedback in, torque command out. Calls are bounded, non-blocking and never throw. The defaults
// describe an ideal drive in process (always enabled, never faulted, no delay), so that a backend overrides only what
// it has.
class Drive {
 public:
  Drive() = default;
  Drive(const Drive&) = delete;
  Drive& operator=(const Drive&) = delete;

  // The latest feedback sample.
  virtual Feedback read_feedback() noexcept = 0;
  // The command for the coming period, in controller units: the drive applies force Kt * command (N for the linear
  // axis; with Kt = 1, as in the paper, the command is the force in N). Held until the next call (zero-order hold).
  virtual void command_torque(float command) noexcept = 0;

  // Starts the enable sequence (non-blocking); its progress shows in status().state: enabling, then enabled. Called
  // again while enabling or enabled, it does nothing.
  virtual void enable() noexcept {}
  // Power stage off (the drive stops applying commands).
  virtual void disable() noexcept {}
  // Asks the drive to leave its fault (CiA 402: a rising edge of controlword bit 7). Asynchronous: the state shows
  // not_ready or disabled while it is under way, and fault again if the drive stays faulted.
  virtual void reset_fault() noexcept {}
  [[nodiscard]] virtual DriveStatus status() const noexcept { return {DriveState::enabled, DriveFault::none, 0, 0, 0}; }
  // Ticks between the feedback a command is computed from and the start of its application, beyond the in-process
  // zero-order hold: 0 for SimDrive, 1 for a CiA 402 drive in cyclic synchronous mode (docs/cia402.md). The stability
  // certificate is computed for at least this delay.
  [[nodiscard]] virtual int transport_delay_ticks() const noexcept { return 0; }

 protected:
  // Not deleted through the interface: no virtual destructor, so no operator delete is pulled into heap-free images.
  ~Drive() = default;
};

}  // namespace hal
