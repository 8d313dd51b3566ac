// The fault record: what the fault handlers (NMI, HardFault, MemManage, BusFault, UsageFault, an unexpected IRQ)
// saw, kept in .noinit RAM across the reset they trigger, and the reset cause from RCC_CSR. Read once at boot
// (take_boot_report), reported by the image (semihosting in the emulator image, a protocol read later in the CAN
// image) and cleared.
#pragma once

#include <cstdint>

namespace hal::stm32 {

enum class FaultKind : std::uint32_t {
  none = 0,
  nmi = 2,  // the exception numbers of the Cortex-M4
  hard_fault = 3,
  mem_manage = 4,
  bus_fault = 5,
  usage_fault = 6,
  unexpected_irq = 16,  // a vector without a handler (vector number in `vector`)
  pure_virtual = 17,
  software = 18,  // fault_trap() called by the firmware itself
};

const char* to_string(FaultKind k) noexcept;

struct FaultRecord {
  static constexpr std::uint32_t kMagic = 0xFA017ED5;
  std::uint32_t magic = 0;  // kMagic when the rest is valid
  FaultKind kind = FaultKind::none;
  std::uint32_t vector = 0;  // SCB ICSR VECTACTIVE at the fault
  std::uint32_t cfsr = 0;    // SCB CFSR (MMFSR | BFSR | UFSR)
  std::uint32_t hfsr = 0;
  std::uint32_t mmfar = 0;
  std::uint32_t bfar = 0;
  std::uint32_t pc = 0;  // from the stacked exception frame (0 when recorded outside a fault handler)
  std::uint32_t lr = 0;
  std::uint32_t xpsr = 0;
};

// What the last reset left behind.
struct BootReport {
  FaultRecord fault{};        // magic == kMagic: the reset followed this recorded fault
  std::uint32_t rcc_csr = 0;  // RCC_CSR as found at boot (reset flags; RMVF then clears them)
  [[nodiscard]] bool had_fault() const noexcept { return fault.magic == FaultRecord::kMagic; }
  [[nodiscard]] bool watchdog_reset() const noexcept;  // RCC_CSR IWDGRSTF
};

// Reads and clears the fault record and the reset flags. Call once at boot, before anything can fault.
BootReport take_boot_report() noexcept;

// Records a fault of this kind (no stacked frame) and resets.
[[noreturn]] void fault_trap(FaultKind kind) noexcept;

}  // namespace hal::stm32
