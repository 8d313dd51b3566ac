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

constexpr bool operator==(Pin a, Pin b) noexcept { return a.port == b.port && a.pin == b.pin; }

enum class Speed : std::uint8_t { low = 0, medium = 1, fast = 2, high = 3 };  // OSPEEDR
enum class Pull : std::uint8_t { none = 0, up = 1, down = 2 };                // PUPDR

// Enables the port clock and hands the pin to a peripheral: MODER 10 (alternate function), AFRL/AFRH = af,
// push-pull, the given output speed and pull.
void set_alternate_function(Pin p, std::uint8_t af, Speed speed, Pull pull) noexcept;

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
