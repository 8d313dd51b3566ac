#!/usr/bin/env bash
# Runs one emulator image in QEMU (netduinoplus2, semihosting) and passes its exit code on; exit 77 (ctest's skip)
# when the image or qemu-system-arm is missing (tools/test builds the emulator presets first).
# usage: run_image.sh ELF [SHIFT]
set -euo pipefail
elf=$1 shift_=${2:-2}
command -v qemu-system-arm >/dev/null || { echo "SKIP: qemu-system-arm is not installed"; exit 77; }
[ -f "$elf" ] || { echo "SKIP: $elf is not built (cmake --preset stm32f405-emu && cmake --build --preset stm32f405-emu)"; exit 77; }
exec timeout 60 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial null \
  -semihosting-config enable=on,target=native -icount "shift=$shift_,sleep=off" -kernel "$elf"
