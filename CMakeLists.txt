cmake_minimum_required(VERSION 3.22)
project(friction_axis VERSION 0.1.0 LANGUAGES CXX)

# AXIS_FIRMWARE_ONLY: build just the portable firmware core (used for the arm-none-eabi portability check).
option(AXIS_FIRMWARE_ONLY "Build only the portable firmware core" OFF)
# AXIS_IMAGE: an STM32F405 image (arm-none-eabi) instead of the host tools: "can" (the flash image: the axis
# controller on CAN1/CAN2, node id AXIS_NODE_ID) or "emu" (the emulator image for QEMU netduinoplus2: the axis against the simulated plant).
set(AXIS_IMAGE "" CACHE STRING "STM32F405 image to build: can, emu, or empty for none")
set_property(CACHE AXIS_IMAGE PROPERTY STRINGS "" can emu)
if(AXIS_IMAGE AND NOT AXIS_IMAGE MATCHES "^(can|emu)$")
  message(FATAL_ERROR "AXIS_IMAGE must be can, emu or empty, not '${AXIS_IMAGE}'")
endif()
# QEMU's -icount shift for the emulator image and its test: one instruction = 2^shift ns of virtual time. The image
# converts SysTick counts to instructions with it, so the run must use the same value (docs/performance.md).
# AXIS_FUZZ: the libFuzzer targets of tests/fuzz (clang only; the fuzz preset) and only the libraries they link.
option(AXIS_FUZZ "Build the libFuzzer targets (tests/fuzz) and only what they link" OFF)
set(AXIS_EMU_ICOUNT_SHIFT 2 CACHE STRING "QEMU -icount shift the emulator image is measured with")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion)
# Same float results on host and target (see docs/architecture.md): no fused multiply-add contraction.
add_compile_options(-ffp-contract=off)

add_subdirectory(hal)
add_subdirectory(hal/stm32/bxcan)
add_subdirectory(firmware)

if(AXIS_IMAGE)
  add_subdirectory(hal/stm32)
  add_subdirectory(sim_hal)
  add_subdirectory(tools/axis_image)
  return()
endif()
if(AXIS_FIRMWARE_ONLY)
  return()
endif()

# The host tools' JSON (nlohmann-json3-dev) and command lines (libcli11-dev), both header-only: docs/architecture.md,
# "Host-side parsing". Found here so that the fuzz tree (which builds the tools' libraries) has them too.
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 REQUIRED)

if(AXIS_FUZZ)
  # A minimal tree, so that the CI smoke builds in a minute: the simulator, the SocketCAN parser and the tools'
  # libraries, each instrumented (the preset's flags); their programs are left out (EXCLUDE_FROM_ALL).
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  add_subdirectory(sim_hal)
  add_subdirectory(hal/socketcan)
  add_subdirectory(tools/common EXCLUDE_FROM_ALL)
  add_subdirectory(tools/axis_sim EXCLUDE_FROM_ALL)
  add_subdirectory(tools/axis_ctl EXCLUDE_FROM_ALL)
  add_subdirectory(tests/fuzz)
  return()
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Catch2 2 REQUIRED)

add_subdirectory(sim_hal)
add_subdirectory(hal/socketcan)
add_subdirectory(hal/linux)
add_subdirectory(tools)
add_subdirectory(bench)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
  add_subdirectory(tests/emu)
endif()
