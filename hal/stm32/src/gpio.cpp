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

void set_alternate_function(Pin p, std::uint8_t af, Speed speed, Pull pull) noexcept {
  const std::uintptr_t port = gpio::kPortA + gpio::kPortStride * p.port;
  const unsigned pin = p.pin & 15U;
  rcc::AHB1ENR() = rcc::AHB1ENR() | (rcc::GPIOAEN << p.port);
  dsb();
  const unsigned shift2 = 2U * pin;
  const unsigned shift4 = 4U * (pin & 7U);
  volatile std::uint32_t& afr = pin < 8U ? gpio::AFRL(port) : gpio::AFRH(port);
  // AFR before MODER: the pin never drives the peripheral of another alternate function, even briefly.
  afr = (afr & ~(0xFU << shift4)) | (static_cast<std::uint32_t>(af & 0xFU) << shift4);
  gpio::OTYPER(port) = gpio::OTYPER(port) & ~(1U << pin);
  gpio::OSPEEDR(port) = (gpio::OSPEEDR(port) & ~(3U << shift2)) | (static_cast<std::uint32_t>(speed) << shift2);
  gpio::PUPDR(port) = (gpio::PUPDR(port) & ~(3U << shift2)) | (static_cast<std::uint32_t>(pull) << shift2);
  gpio::MODER(port) = (gpio::MODER(port) & ~(3U << shift2)) | (2U << shift2);
}

void OutputPin::set(bool on) noexcept { gpio::BSRR(port_) = on ? mask_ : (mask_ << 16); }

void OutputPin::toggle() noexcept { set((gpio::ODR(port_) & mask_) == 0); }

}  // namespace hal::stm32
