# Installs Debian packages that are missing, idempotently: nothing is fetched when all are present.
# usage: . tools/lib/deps.sh; ensure_packages pkg...
ensure_packages() {
  local missing=()
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "== installing: ${missing[*]}"
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "error: need root (or sudo) to install: ${missing[*]}" >&2; return 1; }
    sudo=sudo
  fi
  $sudo apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
}

# The packages every build needs (nlohmann-json3-dev: the host tools' JSON; libcli11-dev: their command lines; both
# header-only, found by CMake's find_package; the fuzz build needs them too).
BUILD_PACKAGES=(g++ make cmake catch2 libeigen3-dev nlohmann-json3-dev libcli11-dev python3 python3-matplotlib)
# What the whole test suite needs on top: the Cortex-M4F cross compiler (and its libstdc++ for the images), QEMU for
# the emulator image (tests/emu), valgrind (callgrind benchmark), clang-format.
TEST_PACKAGES=(gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-dev libstdc++-arm-none-eabi-newlib
  qemu-system-arm valgrind clang-format libbenchmark-dev)
# The fuzz build (tools/fuzz, the fuzz preset): clang 14 and its runtimes (libclang-rt-14-dev has libFuzzer,
# libclang_rt.fuzzer-x86_64.a, and the sanitizers' runtimes).
FUZZ_PACKAGES=(clang-14 libclang-rt-14-dev)
# The vcan tests on a host that has vcan0: can-utils (candump, cansend), python-can for Debian's /usr/bin/python3, ip.
VCAN_TEST_PACKAGES=(can-utils python3-can iproute2)
# tools/vcan-vm (a qemu VM with vcan0, for kernels without CAN) on top: qemu, the initramfs' busybox and cpio, flock.
VCAN_PACKAGES=(qemu-system-x86 can-utils busybox-static python3-can cpio iproute2 util-linux)

jobs() { nproc 2>/dev/null || echo 2; }

# Configures and builds a CMake preset (incremental when already configured).
build_preset() {
  local preset=$1
  cmake --preset "$preset" >/dev/null
  cmake --build --preset "$preset" -j "$(jobs)"
}
