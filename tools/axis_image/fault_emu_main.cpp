// The fault record across a reset, in QEMU (netduinoplus2): the first boot finds no record and executes an undefined
// instruction; the UsageFault handler records its cause and the stacked PC in .noinit RAM and resets the core; the
// second boot must find that record (kind usage_fault, UNDEFINSTR in CFSR, the PC of the faulting instruction) and
// exits 0, or 1 when the record is missing or wrong. ctest fault_record_survives_reset runs it.
#include <cstdint>

#include "hal/stm32/clock_tree.hpp"
#include "hal/stm32/fault.hpp"
#include "hal/stm32/semihosting.hpp"
#include "sim_hal/emu_cases.hpp"

namespace {

namespace stm = hal::stm32;

// The faulting instruction's address, for the check on the second boot (the same image, the same address).
[[gnu::noinline, gnu::naked]] void undefined_instruction() {
  asm volatile(".global axis_fault_site\naxis_fault_site:\n udf #0\n");
}

}  // namespace

extern "C" const char axis_fault_site[];

int main() {
  const stm::BootReport boot = stm::take_boot_report();
  (void)stm::clock_init();
  sim_hal::emu::Line l;
  if (!boot.had_fault()) {
    stm::semihosting::write0(l.str("boot 1: no fault record; executing an undefined instruction").end().c_str());
    undefined_instruction();
    stm::semihosting::write0("the undefined instruction returned\n");
    stm::semihosting::exit(1);
  }
  const std::uint32_t site = reinterpret_cast<std::uintptr_t>(axis_fault_site) & ~1U;  // without the Thumb bit
  constexpr std::uint32_t kUndefInstr = 1U << 16;                                      // CFSR UFSR UNDEFINSTR
  l.str("boot 2: fault=").str(stm::to_string(boot.fault.kind)).str(" cfsr=").hex64(boot.fault.cfsr);
  l.str(" pc=").hex64(boot.fault.pc).str(" site=").hex64(site);
  stm::semihosting::write0(l.end().c_str());
  const bool ok =
      boot.fault.kind == stm::FaultKind::usage_fault && (boot.fault.cfsr & kUndefInstr) != 0 && boot.fault.pc == site;
  // A second take finds nothing: the record was cleared.
  const stm::BootReport again = stm::take_boot_report();
  stm::semihosting::exit(ok && !again.had_fault() ? 0 : 1);
}
