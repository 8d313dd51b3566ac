// The reset path (src/startup.cpp): FPU on, .data copied, .bss zeroed, static constructors, main(); and the vector
// table with every STM32F405 IRQ slot. IRQ handlers are weak aliases of a default that records an unexpected
// interrupt in the fault record and resets: a driver defines e.g. `extern "C" void CAN1_RX0_IRQHandler()` to take one.
#pragma once

namespace hal::stm32 {

// The number of device IRQs of the STM32F405/407 (RM0090 table 61: WWDG = 0 ... FPU = 81).
inline constexpr int kIrqCount = 82;

}  // namespace hal::stm32
