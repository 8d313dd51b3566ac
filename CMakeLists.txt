cmake_minimum_required(VERSION 3.22)
project(friction_axis VERSION 0.1.0 LANGUAGES CXX)

# AXIS_FIRMWARE_ONLY: build just the portable firmware core (used for the arm-none-eabi portability check).
option(AXIS_FIRMWARE_ONLY "Build only the portable firmware core" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

add_compile_options(-Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion)
# Same float results on host and target (see docs/architecture.md): no fused multiply-add contraction.
add_compile_options(-ffp-contract=off)

add_subdirectory(hal)
add_subdirectory(firmware)

if(AXIS_FIRMWARE_ONLY)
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
endif()
