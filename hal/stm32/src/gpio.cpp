#include "hal/stm32/gpio.hpp"

#include "hal/stm32/regs.hpp"

namespace hal::stm32 {

OutputPin::OutputPin(Pin p) noexcept : port_(gpio::kPortA + gpio::kPortStride * p.port), mask_(1U << (p.pin & 15U)) {
  rcc::AHB1ENR() = rcc::AHB1ENR() | (rcc::GPIOAEN << p.port);
  dsb();  // the port clock must run before its registers are written (RM0090 6.3.10 errata note)
  gpio::BSRR(port_) = mask_ << 16;
  const unsigned shift = 2U * (p.pin & 15U);
  gpio::OTYPER(port_) = gpio::OTYPER(port_) & ~mask_;
  gpio::MODER(port_) = (gpio::MODER(port_) & ~(3U << shift)) | (1U << shift);  // 01: general-purpose output
}

void OutputPin::set(bool on) noexcept { gpio::BSRR(port_) = on ? mask_ : (mask_ << 16); }

void OutputPin::toggle() noexcept { set((gpio::ODR(port_) & mask_) == 0); }

}  // namespace hal::stm32
