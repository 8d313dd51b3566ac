#!/usr/bin/env bash
# The emulator image in QEMU against its host twin: every "case" line (final position, overshoot, settling tick and
# the hash over each tick's position and command bits) must be identical, for each image given. Exit 77 (ctest's
# skip) when an image or qemu-system-arm is missing: build the stm32f405-emu presets first (tools/test does).
# usage: compare.sh --host EMU_CASES_HOST --shift S --image NUMERIC=ELF [--image NUMERIC=ELF ...]
set -euo pipefail
host= shift_= images=()
while (($#)); do
  case $1 in
    --host) host=$2; shift 2 ;;
    --shift) shift_=$2; shift 2 ;;
    --image) images+=("$2"); shift 2 ;;
    *) echo "compare.sh: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$host" ] && [ -n "$shift_" ] && [ ${#images[@]} -gt 0 ] || { echo "compare.sh: see the usage line" >&2; exit 2; }
if ! command -v qemu-system-arm >/dev/null; then
  echo "SKIP: qemu-system-arm is not installed (apt-get install qemu-system-arm)"
  exit 77
fi
for spec in "${images[@]}"; do
  elf=${spec#*=}
  if [ ! -f "$elf" ]; then
    echo "SKIP: $elf is not built (cmake --preset stm32f405-emu && cmake --build --preset stm32f405-emu, and -fixed)"
    exit 77
  fi
done
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
status=0
for spec in "${images[@]}"; do
  numeric=${spec%%=*} elf=${spec#*=}
  "$host" --numeric "$numeric" > "$tmp/host-$numeric.txt"
  start=$(date +%s.%N)
  # Semihosting output goes to QEMU's stderr; the exit code is the image's (SYS_EXIT_EXTENDED).
  rc=0
  timeout 120 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial null \
    -semihosting-config enable=on,target=native -icount "shift=$shift_,sleep=off" -kernel "$elf" \
    > "$tmp/emu-$numeric.txt" 2>&1 || rc=$?
  end=$(date +%s.%N)
  printf '%s: QEMU exit %d, %.1f s wall\n' "$numeric" "$rc" "$(awk -v a="$start" -v b="$end" 'BEGIN{print b - a}')"
  grep -E '^(boot|overrun|cost all)' "$tmp/emu-$numeric.txt" || true
  if [ "$rc" -ne 0 ]; then
    echo "FAIL: the $numeric image exited with $rc" >&2
    status=1
  fi
  if ! diff <(grep '^case ' "$tmp/emu-$numeric.txt") "$tmp/host-$numeric.txt"; then
    echo "FAIL: the $numeric image's cases differ from the host's (< image, > host)" >&2
    status=1
  else
    echo "$numeric: $(wc -l < "$tmp/host-$numeric.txt") cases identical to the host's"
  fi
done
exit $status
