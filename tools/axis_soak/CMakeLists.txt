# axis-soak: the XY stage in process for hours of simulated time, every tick checked (tools/soak, docs/testing.md).
add_executable(axis-soak main.cpp)
target_link_libraries(axis-soak PRIVATE axis_firmware axis_sim_hal axis_tool_common)
