// A push-pull output pin (the status LED). The pin is a parameter of the board: PA10 on the Netduino Plus 2 (the
// board QEMU's netduinoplus2 is named after; QEMU models no GPIO there, the writes are ignored); an ODrive-v3-like
// board wires its own.
#pragma once

#include <cstdint>

namespace hal::stm32 {

struct Pin {
  std::uint8_t port = 0;  // 0 = GPIOA, 1 = GPIOB, ... (GPIOA..GPIOI)
  std::uint8_t pin = 0;   // 0..15
};

inline constexpr Pin kNetduinoPlus2Led{0, 10};

class OutputPin {
 public:
  // Enables the port clock (RCC_AHB1ENR GPIOxEN) and sets the pin as a low-speed push-pull output, low.
  explicit OutputPin(Pin p) noexcept;
  void set(bool on) noexcept;
  void toggle() noexcept;

 private:
  std::uintptr_t port_;
  std::uint32_t mask_;
};

}  // namespace hal::stm32
