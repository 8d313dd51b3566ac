#include "hal/stm32/board.hpp"

#include "hal/stm32/regs.hpp"

namespace hal::stm32::board {

void init_can() noexcept {
  rcc::APB1ENR() = rcc::APB1ENR() | rcc::CAN1EN | rcc::CAN2EN;
  dsb();  // the peripheral clock must run before the controllers' registers are touched
  // Fast (up to 50 MHz at 3.3 V) is ample for 1 Mbit/s edges and rings less than high speed.
  set_alternate_function(kCan1Rx, kCanAf, Speed::fast, Pull::up);
  set_alternate_function(kCan1Tx, kCanAf, Speed::fast, Pull::none);
  set_alternate_function(kCan2Rx, kCanAf, Speed::fast, Pull::up);
  set_alternate_function(kCan2Tx, kCanAf, Speed::fast, Pull::none);
}

}  // namespace hal::stm32::board
