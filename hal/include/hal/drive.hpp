// The hardware abstraction the axis firmware runs against: one drive that reports position feedback and takes a
// torque command. Backends: sim_hal::SimDrive (the simulated plant), later a CiA 402 drive over CAN and the MCU's own
// peripherals. See docs/architecture.md for why this is a small virtual interface rather than a concept.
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

// A drive: position feedback in, torque command out. Calls are bounded, non-blocking and never throw.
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

 protected:
  // Not deleted through the interface: no virtual destructor, so no operator delete is pulled into heap-free images.
  ~Drive() = default;
};

}  // namespace hal
