# The emulator image's host twin: the same scenarios (sim_hal/src/emu_cases.cpp) in a plain loop, the same lines.
add_executable(emu-cases-host main.cpp)
target_link_libraries(emu-cases-host PRIVATE axis_emu_cases)


# The CAN-path emulator image's host twin: tools/axis_image/can_loop in a plain loop.
add_executable(can-loop-host can_loop_host.cpp ${PROJECT_SOURCE_DIR}/tools/axis_image/can_loop.cpp)
target_include_directories(can-loop-host PRIVATE ${PROJECT_SOURCE_DIR}/tools/axis_image)
target_link_libraries(can-loop-host PRIVATE axis_emu_cases)
