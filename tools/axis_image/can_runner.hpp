// The CAN image's runner: the axis controller of one axis with its two buses (docs/hardware.md). CAN1 carries the
// setpoint protocol to the host (AxisNode, frames received by interrupt, handled in the main loop); CAN2 is the
// axis's own CiA 402 drive bus (Cia402Drive, polled in the tick). The tick (SysTick, the highest priority the image
// uses) runs ControllerRunner::tick(); the main loop runs service(): the protocol frames, the watchdog, the LED.
#pragma once

#include <cstdint>

#include "firmware/axis/axis.hpp"
#include "firmware/node/axis_node.hpp"
#include "firmware/node/runner.hpp"
#include "hal/cia402/master.hpp"
#include "hal/stm32/bxcan_mmio.hpp"
#include "hal/stm32/fault.hpp"
#include "hal/stm32/gpio.hpp"

namespace axis_image {

using Can = hal::stm32::bxcan::BxCan<hal::stm32::bxcan::Mmio>;

// How the CAN side came up: the boot report's second half, kept for a debugger (and the LED).
struct CanBootReport {
  hal::stm32::bxcan::InitResult can1 = hal::stm32::bxcan::InitResult::ok;
  hal::stm32::bxcan::InitResult can2 = hal::stm32::bxcan::InitResult::ok;
  bool configured = false;  // the node accepted the shipped parameters
};

// What the status LED shows, most urgent first (docs/hardware.md has the timing).
enum class LedPattern : std::uint8_t {
  can_failed = 0,  // a controller did not come up: 2 (CAN1), 3 (CAN2) or 4 (both) flashes every 2 s
  alarm = 1,       // 5 Hz: the axis is faulted, the shipped parameters were refused, or the last reset was a fault
                   // or the watchdog
  healthy = 2,     // 1 Hz
};

class CanRunner {
 public:
  static constexpr std::uint8_t kDriveNode = 1;  // the CiA 402 drive's node id on CAN2 (its own bus)

  CanRunner(hal::stm32::Pin led, const hal::stm32::BootReport& boot, std::uint8_t node_id) noexcept;
  CanRunner(const CanRunner&) = delete;
  CanRunner& operator=(const CanRunner&) = delete;

  // Main loop, once, before the tick starts: the board's CAN pins and clocks, both controllers (a failure is
  // recorded, never waited on), CAN1's filters, the shipped parameters, the CAN interrupts in the NVIC.
  void start(std::uint32_t apb1_hz) noexcept;

  // SysTick, every control period: CAN2's frames, the node's tick (the axis), SYNC (ControllerRunner).
  void tick() noexcept { runner_.tick(); }
  // The main loop, as often as it runs: CAN1's frames, the watchdog, the LED.
  void service() noexcept;

  // The CAN interrupts' handlers (can_main.cpp) reach the drivers here.
  Can& can1() noexcept { return can1_; }
  Can& can2() noexcept { return can2_; }

  // What the last reset left (a fault record, the reset flags) and how CAN came up.
  [[nodiscard]] const hal::stm32::BootReport& boot_report() const noexcept { return boot_; }
  [[nodiscard]] const CanBootReport& can_report() const noexcept { return can_report_; }
  [[nodiscard]] LedPattern led_pattern() noexcept;  // reads MSR (a controller that has joined its bus since)
  [[nodiscard]] const firmware::node::AxisNode& node() const noexcept { return node_; }
  [[nodiscard]] const hal::cia402::Cia402Drive& master() const noexcept { return master_; }

 private:
  [[nodiscard]] static bool can_down(Can& can, hal::stm32::bxcan::InitResult r) noexcept;
  void update_led() noexcept;

  hal::stm32::BootReport boot_;
  CanBootReport can_report_{};
  Can can1_;
  Can can2_;
  hal::cia402::Cia402Drive master_;
  firmware::axis::Axis axis_;
  firmware::node::AxisNode node_;
  firmware::node::ControllerRunner<hal::cia402::Cia402Drive> runner_;
  hal::stm32::OutputPin led_;
  std::uint32_t led_next_tick_ = 0;
  std::uint8_t led_slot_ = 0;  // 100 ms slots of a 2 s frame
};

}  // namespace axis_image
