#include "can_runner.hpp"

#include "firmware/axis/shipped.hpp"
#include "hal/stm32/iwdg.hpp"
#include "hal/stm32/systick.hpp"

namespace axis_image {

CanRunner::CanRunner(hal::stm32::Pin led, const hal::stm32::BootReport& boot) noexcept
    : boot_(boot), axis_(*drive_), led_(led) {
  // The shipped set passes its own validation; a refusal would leave the axis disabled with defaults, not unsafe.
  (void)axis_.configure(firmware::axis::shipped_params());
}

void CanRunner::tick() noexcept {
  axis_.tick();
  ticked_ = true;
}

void CanRunner::service() noexcept {
  // TODO(can): the node's frame pump (receive, the setpoint protocol, the drive's PDOs and SDOs, transmit).

  // The watchdog is fed only when a tick has run since the last feed: a stopped tick (SysTick, a stuck higher
  // priority interrupt) and a stuck main loop both end in a reset, with IWDGRSTF telling which kind it was.
  if (ticked_) {
    ticked_ = false;
    hal::stm32::iwdg_feed();
  }
  // Heartbeat: 1 Hz while healthy, 5 Hz while the axis is faulted or the last reset was a fault or the watchdog.
  const std::uint32_t now = hal::stm32::systick_ticks();
  if (static_cast<std::int32_t>(now - led_next_tick_) >= 0) {
    const bool alarm = axis_.state() == firmware::axis::AxisState::fault || boot_.had_fault() || boot_.watchdog_reset();
    led_next_tick_ = now + (alarm ? 100U : 500U);
    led_.toggle();
  }
}

void wire_can_node(CanRunner& runner) noexcept {
  (void)runner;  // TODO(can): see can_runner.hpp
}

}  // namespace axis_image
