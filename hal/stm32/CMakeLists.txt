# The STM32F405 backends (only with AXIS_IMAGE; arm-none-eabi): registers, the board (pin map), startup and vectors,
# clock tree, SysTick tick and hal::Clock, IWDG, fault record, GPIO, semihosting. hal/stm32/bxcan/ (the CAN driver) has its own list.
# The startup is an object library: nothing references the vector table or Reset_Handler by symbol, so from an
# archive the linker would drop them.
add_library(axis_stm32_startup OBJECT src/startup.cpp)
target_include_directories(axis_stm32_startup PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_stm32_startup PUBLIC axis_hal)
target_compile_options(axis_stm32_startup PRIVATE -fno-tree-loop-distribute-patterns)

add_library(axis_stm32 STATIC
  src/board.cpp
  src/clock_tree.cpp
  src/fault.cpp
  src/gpio.cpp
  src/iwdg.cpp
  src/semihosting.cpp
  src/systick.cpp)
target_include_directories(axis_stm32 PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_stm32 PUBLIC axis_hal)
target_compile_options(axis_stm32 PRIVATE -Wdouble-promotion)

# What an image links: the startup objects, the backends, the linker script and a bare-metal runtime (no crt0, no
# syscalls: nothing may need them). A map file per image lets tools/test see what pulled in what.
set(AXIS_STM32_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld CACHE INTERNAL "")
function(axis_stm32_image target)
  target_link_libraries(${target} PRIVATE axis_stm32_startup axis_stm32)
  target_link_options(${target} PRIVATE -T${AXIS_STM32_LINKER_SCRIPT} -nostartfiles --specs=nano.specs
                      -Wl,--gc-sections -Wl,-Map=$<TARGET_FILE:${target}>.map -Wl,--print-memory-usage)
  set_target_properties(${target} PROPERTIES SUFFIX .elf LINK_DEPENDS ${AXIS_STM32_LINKER_SCRIPT})
  add_custom_command(TARGET ${target} POST_BUILD COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${target}> VERBATIM)
endfunction()
