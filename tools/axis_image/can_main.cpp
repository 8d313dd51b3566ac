// The CAN image (STM32F405 flash image): boot report, clock tree, watchdog, the 1 kHz tick into the runner, and the
// runner's service loop. No semihosting: on a board without a debugger its BKPT would fault.
#include "can_runner.hpp"
#include "hal/stm32/clock_tree.hpp"
#include "hal/stm32/iwdg.hpp"
#include "hal/stm32/regs.hpp"
#include "hal/stm32/systick.hpp"

namespace {

// The board's status LED: a parameter of the board (PA10 is the Netduino Plus 2's; an ODrive-v3-like board has its
// own, set here).
constexpr hal::stm32::Pin kStatusLed = hal::stm32::kNetduinoPlus2Led;
constexpr std::uint32_t kTickHz = 1000;
constexpr std::uint32_t kWatchdogMs = 50;

axis_image::CanRunner* g_runner = nullptr;

void on_tick() { g_runner->tick(); }

}  // namespace

int main() {
  const hal::stm32::BootReport boot = hal::stm32::take_boot_report();
  const hal::stm32::ClockInfo clk = hal::stm32::clock_init();
  static axis_image::CanRunner runner(kStatusLed, boot);  // static: constructed here, after the clock, not at boot
  g_runner = &runner;
  axis_image::wire_can_node(runner);
  hal::stm32::iwdg_start(kWatchdogMs);
  if (!hal::stm32::systick_start(clk.core_hz, kTickHz, on_tick))
    hal::stm32::fault_trap(hal::stm32::FaultKind::software);
  for (;;) {
    runner.service();
    hal::stm32::wfi();  // every interrupt (the tick, later the CAN RX) wakes the loop
  }
}
