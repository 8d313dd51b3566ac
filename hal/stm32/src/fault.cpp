#include "hal/stm32/fault.hpp"

#include "hal/stm32/regs.hpp"

namespace hal::stm32 {
namespace {

// Not zeroed by the startup and not in the ELF's load segments, so a reset (and QEMU's) leaves it as it was.
[[gnu::section(".noinit")]] FaultRecord g_record;

[[noreturn]] void record_and_reset(const std::uint32_t* frame, FaultKind kind) noexcept {
  FaultRecord r;
  r.magic = FaultRecord::kMagic;
  r.kind = kind;
  r.vector = scb::ICSR() & scb::ICSR_VECTACTIVE_Msk;
  r.cfsr = scb::CFSR();
  r.hfsr = scb::HFSR();
  r.mmfar = scb::MMFAR();
  r.bfar = scb::BFAR();
  if (frame != nullptr) {  // r0 r1 r2 r3 r12 lr pc xpsr, with or without the FP extension behind them
    r.lr = frame[5];
    r.pc = frame[6];
    r.xpsr = frame[7];
  }
  g_record = r;  // system_reset()'s DSB and memory clobber keep this store
  system_reset();
}

}  // namespace

const char* to_string(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::none: return "none";
    case FaultKind::nmi: return "nmi";
    case FaultKind::hard_fault: return "hard_fault";
    case FaultKind::mem_manage: return "mem_manage";
    case FaultKind::bus_fault: return "bus_fault";
    case FaultKind::usage_fault: return "usage_fault";
    case FaultKind::unexpected_irq: return "unexpected_irq";
    case FaultKind::pure_virtual: return "pure_virtual";
    case FaultKind::software: return "software";
  }
  return "unknown";
}

bool BootReport::watchdog_reset() const noexcept { return (rcc_csr & rcc::IWDGRSTF) != 0; }

BootReport take_boot_report() noexcept {
  BootReport b;
  if (g_record.magic == FaultRecord::kMagic) b.fault = g_record;
  g_record.magic = 0;
  b.rcc_csr = rcc::CSR();
  rcc::CSR() = rcc::CSR() | rcc::RMVF;
  return b;
}

void fault_trap(FaultKind kind) noexcept { record_and_reset(nullptr, kind); }

}  // namespace hal::stm32

extern "C" [[noreturn, gnu::used]] void axis_fault_entry(const std::uint32_t* frame, std::uint32_t kind) {
  hal::stm32::record_and_reset(frame, static_cast<hal::stm32::FaultKind>(kind));
}

// The stacked frame is on the stack the fault interrupted: EXC_RETURN bit 2 says MSP (0) or PSP (1). Naked: no
// prologue may touch a stack that may be the cause of the fault.
#define AXIS_FAULT_HANDLER(name, kind)                              \
  extern "C" [[gnu::naked]] void name() {                           \
    asm volatile(                                                   \
        "tst lr, #4\n"                                              \
        "ite eq\n"                                                  \
        "mrseq r0, msp\n"                                           \
        "mrsne r0, psp\n"                                           \
        "movs r1, %0\n"                                             \
        "b axis_fault_entry\n" ::"i"(static_cast<unsigned>(kind))); \
  }
AXIS_FAULT_HANDLER(NMI_Handler, hal::stm32::FaultKind::nmi)
AXIS_FAULT_HANDLER(HardFault_Handler, hal::stm32::FaultKind::hard_fault)
AXIS_FAULT_HANDLER(MemManage_Handler, hal::stm32::FaultKind::mem_manage)
AXIS_FAULT_HANDLER(BusFault_Handler, hal::stm32::FaultKind::bus_fault)
AXIS_FAULT_HANDLER(UsageFault_Handler, hal::stm32::FaultKind::usage_fault)
