# axisctl: the host client of the setpoint protocol. The pure parts (command line, units, XY plan, formatting) are a
# library of their own so that tests/test_axisctl_*.cpp can use them without a bus.
add_library(axis_ctl_lib STATIC cli.cpp format.cpp values.cpp xy.cpp)
target_include_directories(axis_ctl_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(axis_ctl_lib PUBLIC axis_firmware axis_tool_common)

# track takes axis-sim track's paths, report and JSON (tools/axis_sim/track.hpp), so that the two agree.
add_executable(axisctl main.cpp client.cpp commands.cpp track_cmd.cpp)
target_link_libraries(axisctl PRIVATE axis_ctl_lib axis_socketcan axis_sim_lib)
