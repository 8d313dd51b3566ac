# The STM32F405 images: runners on top of the firmware core and the MCU backends (hal/stm32), like axisd on Linux.
if(AXIS_IMAGE STREQUAL "emu")
  add_executable(axis-emu emu_main.cpp)
  target_link_libraries(axis-emu PRIVATE axis_emu_cases axis_firmware)
  target_compile_definitions(axis-emu PRIVATE AXIS_EMU_ICOUNT_SHIFT=${AXIS_EMU_ICOUNT_SHIFT})
  axis_stm32_image(axis-emu)
endif()
if(AXIS_IMAGE STREQUAL "can")
  # The axis's node id on the protocol bus (docs/protocol.md: 1..63; the XY stage: X 1, Y 2). One image per node:
  # cmake --preset stm32f405 -DAXIS_NODE_ID=2.
  set(AXIS_NODE_ID 1 CACHE STRING "Node id of the CAN image on the protocol bus (1..63)")
  if(NOT AXIS_NODE_ID MATCHES "^[0-9]+$" OR AXIS_NODE_ID LESS 1 OR AXIS_NODE_ID GREATER 63)
    message(FATAL_ERROR "AXIS_NODE_ID must be a node id 1..63 (docs/protocol.md), not '${AXIS_NODE_ID}'")
  endif()
  add_executable(axis-can can_main.cpp can_runner.cpp)
  target_link_libraries(axis-can PRIVATE axis_firmware axis_hal_bxcan)
  target_compile_definitions(axis-can PRIVATE AXIS_NODE_ID=${AXIS_NODE_ID})
  axis_stm32_image(axis-can)
endif()
