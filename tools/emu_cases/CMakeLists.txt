# The emulator image's host twin: the same scenarios (sim_hal/src/emu_cases.cpp) in a plain loop, the same lines.
add_executable(emu-cases-host main.cpp)
target_link_libraries(emu-cases-host PRIVATE axis_emu_cases)

