// The CAN image's runner: the axis tick from the SysTick interrupt, everything else from the main loop, with the
// watchdog, the status LED and the boot report. The CAN side (the bxCAN driver, the node, the CiA 402 drive) is not
// wired yet: wire_can_node() is where it goes.
#pragma once

#include <cstdint>

#include "firmware/axis/axis.hpp"
#include "hal/drive.hpp"
#include "hal/stm32/fault.hpp"
#include "hal/stm32/gpio.hpp"

namespace axis_image {

// Until the CAN drive is wired: no valid feedback and commands go nowhere. The axis stays disabled with it (enable()
// would fault on feedback_invalid at the first tick), so the tick path runs as it will, without moving anything.
class UnwiredDrive final : public hal::Drive {
 public:
  hal::Feedback read_feedback() noexcept override { return {}; }
  void command_torque(float) noexcept override {}
};

class CanRunner {
 public:
  CanRunner(hal::stm32::Pin led, const hal::stm32::BootReport& boot) noexcept;

  // From the SysTick interrupt, every control period: the axis tick, then the tick's health flag for the watchdog.
  void tick() noexcept;
  // From the main loop, as often as it runs: the node's work (frames in and out), the LED, the watchdog.
  void service() noexcept;

  // What the last reset left (a fault record, the reset flags); kept for the protocol to read.
  [[nodiscard]] const hal::stm32::BootReport& boot_report() const noexcept { return boot_; }
  firmware::axis::Axis& axis() noexcept { return axis_; }

 private:
  hal::stm32::BootReport boot_;
  UnwiredDrive unwired_;
  hal::Drive* drive_ = &unwired_;
  firmware::axis::Axis axis_;
  hal::stm32::OutputPin led_;
  volatile bool ticked_ = false;  // set by tick(), consumed by the watchdog feed in service()
  std::uint32_t led_next_tick_ = 0;
};

// TODO(can): wire the bxCAN driver (hal/stm32/bxcan/) and the node hand-off here: build the CAN interface, the
// AxisNode (setpoint protocol) and the CiA 402 drive on the drive bus, hand the axis its drive, and make service()
// pump their frames. Called once from main before the tick starts.
void wire_can_node(CanRunner& runner) noexcept;

}  // namespace axis_image
