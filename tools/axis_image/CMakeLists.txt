# The STM32F405 images: runners on top of the firmware core and the MCU backends (hal/stm32), like axisd on Linux.
if(AXIS_IMAGE STREQUAL "emu")
  add_executable(axis-emu emu_main.cpp)
  target_link_libraries(axis-emu PRIVATE axis_emu_cases axis_firmware)
  target_compile_definitions(axis-emu PRIVATE AXIS_EMU_ICOUNT_SHIFT=${AXIS_EMU_ICOUNT_SHIFT})
  axis_stm32_image(axis-emu)
endif()
