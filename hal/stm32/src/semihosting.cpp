#include "hal/stm32/semihosting.hpp"

#include <cstdint>

namespace hal::stm32::semihosting {
namespace {

constexpr int kSysWrite0 = 0x04;
constexpr int kSysExitExtended = 0x20;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

int call(int op, const void* arg) noexcept {
  register int r0 asm("r0") = op;
  register const void* r1 asm("r1") = arg;
  asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

}  // namespace

void write0(const char* s) noexcept { call(kSysWrite0, s); }

void exit(int code) noexcept {
  // SYS_EXIT (0x18) on 32-bit ARM carries only the reason; the extended call carries the code as well.
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(code)};
  call(kSysExitExtended, block);
  for (;;) {
  }
}

}  // namespace hal::stm32::semihosting
