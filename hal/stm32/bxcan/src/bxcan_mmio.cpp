// The driver compiled for silicon, so that the arm-none-eabi build checks it (the tests compile it for the model).
#include "hal/stm32/bxcan_mmio.hpp"

namespace hal::stm32::bxcan {

template class BxCan<Mmio>;

}  // namespace hal::stm32::bxcan
