// ARM semihosting (BKPT 0xAB) for the emulator image: text to the host's stdout and an exit code. Only for images run
// under a debugger or QEMU -semihosting-config enable=on: on a bare board (or QEMU without it) the BKPT escalates to
// HardFault, so the flash (CAN) image must not link this.
#pragma once

namespace hal::stm32::semihosting {

// SYS_WRITE0: a NUL-terminated string.
void write0(const char* s) noexcept;
// SYS_EXIT_EXTENDED (ADP_Stopped_ApplicationExit with a code): QEMU exits with this status.
[[noreturn]] void exit(int code) noexcept;

}  // namespace hal::stm32::semihosting
