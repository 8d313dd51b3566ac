// The STM32F405 registers this firmware uses, and only those. Names and bits as in RM0090 (the STM32F405/415
// reference manual) and the Cortex-M4 generic user guide (SysTick, SCB, NVIC, CPACR).
#pragma once

#include <cstdint>

namespace hal::stm32 {

// One memory-mapped 32-bit register at a fixed address.
inline volatile std::uint32_t& reg(std::uintptr_t addr) noexcept {
  return *reinterpret_cast<volatile std::uint32_t*>(addr);
}

namespace rcc {
inline constexpr std::uintptr_t kBase = 0x40023800;
inline volatile std::uint32_t& CR() noexcept { return reg(kBase + 0x00); }
inline volatile std::uint32_t& PLLCFGR() noexcept { return reg(kBase + 0x04); }
inline volatile std::uint32_t& CFGR() noexcept { return reg(kBase + 0x08); }
inline volatile std::uint32_t& AHB1ENR() noexcept { return reg(kBase + 0x30); }
inline volatile std::uint32_t& APB1ENR() noexcept { return reg(kBase + 0x40); }
inline volatile std::uint32_t& CSR() noexcept { return reg(kBase + 0x74); }
// CR
inline constexpr std::uint32_t HSION = 1U << 0;
inline constexpr std::uint32_t HSIRDY = 1U << 1;
inline constexpr std::uint32_t HSEON = 1U << 16;
inline constexpr std::uint32_t HSERDY = 1U << 17;
inline constexpr std::uint32_t PLLON = 1U << 24;
inline constexpr std::uint32_t PLLRDY = 1U << 25;
// PLLCFGR
inline constexpr unsigned PLLM_Pos = 0;
inline constexpr unsigned PLLN_Pos = 6;
inline constexpr unsigned PLLP_Pos = 16;           // 0b00: /2
inline constexpr std::uint32_t PLLSRC = 1U << 22;  // 1: HSE, 0: HSI
inline constexpr unsigned PLLQ_Pos = 24;
// CFGR
inline constexpr std::uint32_t SW_Msk = 3U << 0;
inline constexpr std::uint32_t SW_PLL = 2U << 0;
inline constexpr std::uint32_t SWS_Msk = 3U << 2;
inline constexpr std::uint32_t SWS_PLL = 2U << 2;
inline constexpr std::uint32_t HPRE_Msk = 0xFU << 4;
inline constexpr std::uint32_t PPRE1_Msk = 7U << 10;
inline constexpr std::uint32_t PPRE1_DIV4 = 5U << 10;
inline constexpr std::uint32_t PPRE2_Msk = 7U << 13;
inline constexpr std::uint32_t PPRE2_DIV2 = 4U << 13;
// AHB1ENR, APB1ENR
inline constexpr std::uint32_t GPIOAEN = 1U << 0;  // GPIOBEN = GPIOAEN << 1, ... (one bit per port)
inline constexpr std::uint32_t CAN1EN = 1U << 25;
inline constexpr std::uint32_t CAN2EN = 1U << 26;
inline constexpr std::uint32_t PWREN = 1U << 28;
// CSR: reset flags, cleared together by RMVF
inline constexpr std::uint32_t RMVF = 1U << 24;
inline constexpr std::uint32_t PINRSTF = 1U << 26;
inline constexpr std::uint32_t PORRSTF = 1U << 27;
inline constexpr std::uint32_t SFTRSTF = 1U << 28;
inline constexpr std::uint32_t IWDGRSTF = 1U << 29;
inline constexpr std::uint32_t WWDGRSTF = 1U << 30;
}  // namespace rcc

namespace flash {
inline volatile std::uint32_t& ACR() noexcept { return reg(0x40023C00); }
inline constexpr std::uint32_t LATENCY_Msk = 7U << 0;
inline constexpr std::uint32_t PRFTEN = 1U << 8;
inline constexpr std::uint32_t ICEN = 1U << 9;
inline constexpr std::uint32_t DCEN = 1U << 10;
}  // namespace flash

namespace pwr {
inline volatile std::uint32_t& CR() noexcept { return reg(0x40007000); }
inline constexpr std::uint32_t VOS = 1U << 14;  // 1: scale 1 mode, needed for 168 MHz
}  // namespace pwr

namespace gpio {
inline constexpr std::uintptr_t kPortA = 0x40020000;
inline constexpr std::uintptr_t kPortStride = 0x400;  // GPIOB = GPIOA + 0x400, ...
inline volatile std::uint32_t& MODER(std::uintptr_t port) noexcept { return reg(port + 0x00); }
inline volatile std::uint32_t& OTYPER(std::uintptr_t port) noexcept { return reg(port + 0x04); }
inline volatile std::uint32_t& OSPEEDR(std::uintptr_t port) noexcept { return reg(port + 0x08); }
inline volatile std::uint32_t& PUPDR(std::uintptr_t port) noexcept { return reg(port + 0x0C); }
inline volatile std::uint32_t& ODR(std::uintptr_t port) noexcept { return reg(port + 0x14); }
inline volatile std::uint32_t& BSRR(std::uintptr_t port) noexcept { return reg(port + 0x18); }
inline volatile std::uint32_t& AFRL(std::uintptr_t port) noexcept { return reg(port + 0x20); }  // pins 0..7
inline volatile std::uint32_t& AFRH(std::uintptr_t port) noexcept { return reg(port + 0x24); }  // pins 8..15
}  // namespace gpio

namespace iwdg {
inline volatile std::uint32_t& KR() noexcept { return reg(0x40003000); }
inline volatile std::uint32_t& PR() noexcept { return reg(0x40003004); }
inline volatile std::uint32_t& RLR() noexcept { return reg(0x40003008); }
inline volatile std::uint32_t& SR() noexcept { return reg(0x4000300C); }
inline constexpr std::uint32_t KEY_RELOAD = 0xAAAA;
inline constexpr std::uint32_t KEY_ENABLE = 0x5555;  // write access to PR and RLR
inline constexpr std::uint32_t KEY_START = 0xCCCC;
inline constexpr std::uint32_t PVU = 1U << 0;
inline constexpr std::uint32_t RVU = 1U << 1;
}  // namespace iwdg

namespace systick {
inline volatile std::uint32_t& CTRL() noexcept { return reg(0xE000E010); }
inline volatile std::uint32_t& LOAD() noexcept { return reg(0xE000E014); }
inline volatile std::uint32_t& VAL() noexcept { return reg(0xE000E018); }
inline constexpr std::uint32_t ENABLE = 1U << 0;
inline constexpr std::uint32_t TICKINT = 1U << 1;
inline constexpr std::uint32_t CLKSOURCE = 1U << 2;  // 1: the processor clock
inline constexpr std::uint32_t COUNTFLAG = 1U << 16;
}  // namespace systick

namespace scb {
inline volatile std::uint32_t& ICSR() noexcept { return reg(0xE000ED04); }
inline volatile std::uint32_t& VTOR() noexcept { return reg(0xE000ED08); }
inline volatile std::uint32_t& AIRCR() noexcept { return reg(0xE000ED0C); }
inline volatile std::uint32_t& SHPR3() noexcept { return reg(0xE000ED20); }
inline volatile std::uint32_t& SHCSR() noexcept { return reg(0xE000ED24); }
inline volatile std::uint32_t& CFSR() noexcept { return reg(0xE000ED28); }
inline volatile std::uint32_t& HFSR() noexcept { return reg(0xE000ED2C); }
inline volatile std::uint32_t& MMFAR() noexcept { return reg(0xE000ED34); }
inline volatile std::uint32_t& BFAR() noexcept { return reg(0xE000ED38); }
inline volatile std::uint32_t& CPACR() noexcept { return reg(0xE000ED88); }
inline constexpr std::uint32_t ICSR_PENDSTSET = 1U << 26;
inline constexpr std::uint32_t ICSR_VECTACTIVE_Msk = 0x1FFU;
inline constexpr std::uint32_t AIRCR_VECTKEY = 0x05FAU << 16;
inline constexpr std::uint32_t AIRCR_SYSRESETREQ = 1U << 2;
inline constexpr std::uint32_t SHCSR_MEMFAULTENA = 1U << 16;
inline constexpr std::uint32_t SHCSR_BUSFAULTENA = 1U << 17;
inline constexpr std::uint32_t SHCSR_USGFAULTENA = 1U << 18;
inline constexpr std::uint32_t CPACR_CP10_CP11_FULL = 0xFU << 20;
}  // namespace scb

namespace nvic {
// The STM32F4 implements the top 4 bits of each 8-bit priority field: priority p is the byte p << 4, 0 the highest.
inline constexpr unsigned kPriorityBits = 4;
inline volatile std::uint32_t& ISER(unsigned n) noexcept { return reg(0xE000E100 + 4U * n); }
inline volatile std::uint8_t& IPR(unsigned irq) noexcept {  // NVIC_IPRx, one byte per IRQ
  return *reinterpret_cast<volatile std::uint8_t*>(0xE000E400 + irq);
}
inline void set_priority(unsigned irq, unsigned priority) noexcept {
  IPR(irq) = static_cast<std::uint8_t>(priority << (8U - kPriorityBits));
}
inline void enable(unsigned irq) noexcept { ISER(irq >> 5U) = 1U << (irq & 31U); }
}  // namespace nvic

// Device IRQ numbers (RM0090 table 61) of the interrupts an image takes.
namespace irq {
inline constexpr unsigned CAN1_TX = 19;
inline constexpr unsigned CAN1_RX0 = 20;
inline constexpr unsigned CAN1_RX1 = 21;
inline constexpr unsigned CAN1_SCE = 22;
inline constexpr unsigned CAN2_TX = 63;
inline constexpr unsigned CAN2_RX0 = 64;
inline constexpr unsigned CAN2_RX1 = 65;
inline constexpr unsigned CAN2_SCE = 66;
}  // namespace irq

inline void dsb() noexcept { asm volatile("dsb" ::: "memory"); }
inline void isb() noexcept { asm volatile("isb" ::: "memory"); }
inline void wfi() noexcept { asm volatile("wfi" ::: "memory"); }
inline void disable_irq() noexcept { asm volatile("cpsid i" ::: "memory"); }
inline void enable_irq() noexcept { asm volatile("cpsie i" ::: "memory"); }

// A system reset through the SCB (AIRCR SYSRESETREQ); does not return.
[[noreturn]] inline void system_reset() noexcept {
  dsb();
  scb::AIRCR() = scb::AIRCR_VECTKEY | scb::AIRCR_SYSRESETREQ;
  dsb();
  for (;;) {
  }
}

}  // namespace hal::stm32
