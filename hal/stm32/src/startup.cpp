// Compiled with -fno-tree-loop-distribute-patterns: GCC would otherwise turn the copy and zero loops into memcpy and
// memset calls (newlib's, about 470 B), and memset would run before .bss is valid for anything it needs.
#include "hal/stm32/startup.hpp"

#include <cstdint>

#include "hal/stm32/fault.hpp"
#include "hal/stm32/regs.hpp"

extern "C" {
extern std::uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();

[[noreturn]] void Reset_Handler();
void Default_Handler();
void NMI_Handler();
void HardFault_Handler();
void MemManage_Handler();
void BusFault_Handler();
void UsageFault_Handler();
void SVC_Handler() __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler() __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));

#define AXIS_IRQ(name) void name##_IRQHandler() __attribute__((weak, alias("Default_Handler")));
// The RM0090 table 61 order, IRQ 0 (WWDG) to 81 (FPU), by hand: clang-format does not settle on a layout.
// clang-format off
#define AXIS_IRQ_LIST(X) \
  X(WWDG) X(PVD) X(TAMP_STAMP) X(RTC_WKUP) X(FLASH) X(RCC) X(EXTI0) X(EXTI1) X(EXTI2) X(EXTI3) X(EXTI4) \
  X(DMA1_Stream0) X(DMA1_Stream1) X(DMA1_Stream2) X(DMA1_Stream3) X(DMA1_Stream4) X(DMA1_Stream5) \
  X(DMA1_Stream6) X(ADC) X(CAN1_TX) X(CAN1_RX0) X(CAN1_RX1) X(CAN1_SCE) X(EXTI9_5) X(TIM1_BRK_TIM9) \
  X(TIM1_UP_TIM10) X(TIM1_TRG_COM_TIM11) X(TIM1_CC) X(TIM2) X(TIM3) X(TIM4) X(I2C1_EV) X(I2C1_ER) X(I2C2_EV) \
  X(I2C2_ER) X(SPI1) X(SPI2) X(USART1) X(USART2) X(USART3) X(EXTI15_10) X(RTC_Alarm) X(OTG_FS_WKUP) \
  X(TIM8_BRK_TIM12) X(TIM8_UP_TIM13) X(TIM8_TRG_COM_TIM14) X(TIM8_CC) X(DMA1_Stream7) X(FSMC) X(SDIO) X(TIM5) \
  X(SPI3) X(UART4) X(UART5) X(TIM6_DAC) X(TIM7) X(DMA2_Stream0) X(DMA2_Stream1) X(DMA2_Stream2) \
  X(DMA2_Stream3) X(DMA2_Stream4) X(ETH) X(ETH_WKUP) X(CAN2_TX) X(CAN2_RX0) X(CAN2_RX1) X(CAN2_SCE) X(OTG_FS) \
  X(DMA2_Stream5) X(DMA2_Stream6) X(DMA2_Stream7) X(USART6) X(I2C3_EV) X(I2C3_ER) X(OTG_HS_EP1_OUT) \
  X(OTG_HS_EP1_IN) X(OTG_HS_WKUP) X(OTG_HS) X(DCMI) X(CRYP) X(HASH_RNG) X(FPU)
// clang-format on
AXIS_IRQ_LIST(AXIS_IRQ)
#undef AXIS_IRQ

// A pure virtual call is a bug: record it like a fault rather than pull in libsupc++'s terminate machinery.
void __cxa_pure_virtual() { hal::stm32::fault_trap(hal::stm32::FaultKind::pure_virtual); }
}

namespace {

using Vector = void (*)();
constexpr int kSystemVectors = 16;

// [[gnu::used]]: referenced only by the hardware (and KEEP in the linker script).
[[gnu::used, gnu::section(".isr_vector")]] const Vector kVectors[kSystemVectors + hal::stm32::kIrqCount] = {
    reinterpret_cast<Vector>(&_estack),
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    SVC_Handler,
    DebugMon_Handler,
    nullptr,
    PendSV_Handler,
    SysTick_Handler,
#define AXIS_IRQ_ENTRY(name) name##_IRQHandler,
    AXIS_IRQ_LIST(AXIS_IRQ_ENTRY)
#undef AXIS_IRQ_ENTRY
};
static_assert(sizeof kVectors == 98 * sizeof(Vector), "16 system vectors + 82 STM32F405 IRQs");

}  // namespace

extern "C" void Default_Handler() { hal::stm32::fault_trap(hal::stm32::FaultKind::unexpected_irq); }

extern "C" [[noreturn]] void Reset_Handler() {
  // The FPU first: the static constructors and anything after may use float instructions.
  hal::stm32::scb::CPACR() = hal::stm32::scb::CPACR() | hal::stm32::scb::CPACR_CP10_CP11_FULL;
  hal::stm32::dsb();
  hal::stm32::isb();
  const std::uint32_t* src = &_sidata;
  for (std::uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (std::uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // MemManage, BusFault and UsageFault get their own handlers (and record) instead of escalating to HardFault.
  hal::stm32::scb::SHCSR() = hal::stm32::scb::SHCSR() | hal::stm32::scb::SHCSR_MEMFAULTENA |
                             hal::stm32::scb::SHCSR_BUSFAULTENA | hal::stm32::scb::SHCSR_USGFAULTENA;
  for (auto* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  main();
  hal::stm32::system_reset();
}
