# axis-stability: the firmware's stability certificate for one parameter set, and its Nyquist plot.
add_executable(axis-stability main.cpp)
target_link_libraries(axis-stability PRIVATE axis_firmware axis_tool_common)

