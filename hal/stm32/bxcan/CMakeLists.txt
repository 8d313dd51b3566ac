# The STM32F405 bxCAN backend of hal::CanBus (register level; docs/bxcan.md). Portable firmware-side code: built for
# the host (tested against a register model) and for arm-none-eabi.
add_library(axis_hal_bxcan STATIC
  src/bxcan.cpp
  src/bxcan_mmio.cpp)
target_include_directories(axis_hal_bxcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_hal_bxcan PUBLIC axis_hal)
target_compile_options(axis_hal_bxcan PRIVATE -fno-exceptions -fno-rtti -Wdouble-promotion)
