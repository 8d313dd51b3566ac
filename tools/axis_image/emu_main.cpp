// The emulator image (QEMU netduinoplus2): boot, clock, a 1 kHz SysTick, then exit through semihosting.
#include "hal/stm32/clock_tree.hpp"
#include "hal/stm32/regs.hpp"
#include "hal/stm32/semihosting.hpp"
#include "hal/stm32/systick.hpp"

int main() {
  const auto clk = hal::stm32::clock_init();
  hal::stm32::semihosting::write0("hello from the axis emulator image, clock ");
  hal::stm32::semihosting::write0(hal::stm32::to_string(clk.source));
  hal::stm32::semihosting::write0("\n");
  if (!hal::stm32::systick_start(clk.core_hz, 1000, nullptr)) hal::stm32::semihosting::exit(2);
  while (hal::stm32::systick_ticks() < 100) hal::stm32::wfi();
  hal::stm32::semihosting::write0("100 ticks\n");
  hal::stm32::semihosting::exit(0);
}
