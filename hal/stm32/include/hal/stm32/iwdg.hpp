// The independent watchdog (RM0090 section 19), clocked by the LSI (32 kHz nominal, 17-47 kHz over the part's
// range: a nominal timeout of 50 ms lies between 34 and 94 ms). Once started it cannot be stopped.
#pragma once

#include <cstdint>

namespace hal::stm32 {

// Starts the watchdog with about timeout_ms (prescaler /4, so 1-512 ms at the nominal LSI).
void iwdg_start(std::uint32_t timeout_ms) noexcept;
void iwdg_feed() noexcept;

}  // namespace hal::stm32
