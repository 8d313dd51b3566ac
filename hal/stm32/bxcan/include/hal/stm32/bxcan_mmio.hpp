// Register access to the STM32F405's bxCAN on silicon: CAN1 at 0x40006400, CAN2 at 0x40006800. The filter block
// (FMR..F27R2, offset 0x200 on) exists only in CAN1's register block, so both policies reach it through CAN1: CAN1
// uses banks 0..13, CAN2 banks 14..27 (CAN2SB = 14). The board enables the CAN clocks (CAN2 needs CAN1's clock too,
// for the filters), the pins and the NVIC lines; this policy only reads and writes registers.
#pragma once

#include <cstdint>

#include "hal/stm32/bxcan.hpp"

namespace hal::stm32::bxcan {

class Mmio {
 public:
  static constexpr std::uintptr_t kCan1Base = 0x40006400U;
  static constexpr std::uintptr_t kCan2Base = 0x40006800U;
  // NVIC numbers of the TX interrupts (STM32F405 vector table): CAN1_TX 19, CAN2_TX 63.
  static constexpr std::uint8_t kCan1TxIrq = 19;
  static constexpr std::uint8_t kCan2TxIrq = 63;

  static constexpr Mmio can1() noexcept { return Mmio(kCan1Base, kCan1TxIrq, 0); }
  static constexpr Mmio can2() noexcept { return Mmio(kCan2Base, kCan2TxIrq, kCan2StartBank); }

  std::uint32_t read(Reg r) const noexcept { return *address(r); }
  void write(Reg r, std::uint32_t value) const noexcept { *address(r) = value; }
  // NVIC_ISPR: the TX handler runs as soon as its priority allows (at once from thread context, after the tick).
  void pend_tx_interrupt() const noexcept {
    *reinterpret_cast<volatile std::uint32_t*>(kNvicIspr + 4U * (tx_irq_ >> 5U)) = 1U << (tx_irq_ & 31U);
  }
  bool in_interrupt() const noexcept {
#if defined(__arm__)
    std::uint32_t ipsr = 0;
    __asm volatile("mrs %0, ipsr" : "=r"(ipsr));
    return (ipsr & 0x1FFU) != 0;
#else
    return false;  // host builds only compile this policy
#endif
  }
  unsigned first_filter_bank() const noexcept { return first_bank_; }

 private:
  static constexpr std::uintptr_t kNvicIspr = 0xE000E200U;
  constexpr Mmio(std::uintptr_t base, std::uint8_t tx_irq, unsigned first_bank) noexcept
      : base_(base), tx_irq_(tx_irq), first_bank_(first_bank) {}
  volatile std::uint32_t* address(Reg r) const noexcept {
    const auto offset = static_cast<std::uintptr_t>(r);
    const std::uintptr_t block = offset >= static_cast<std::uintptr_t>(Reg::FMR) ? kCan1Base : base_;
    return reinterpret_cast<volatile std::uint32_t*>(block + offset);
  }

  std::uintptr_t base_;
  std::uint8_t tx_irq_;
  unsigned first_bank_;
};

extern template class BxCan<Mmio>;

}  // namespace hal::stm32::bxcan
