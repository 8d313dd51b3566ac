# axisd: the firmware's Linux build (the node on SocketCAN; the drive: the simulated plant in process, or a CiA 402
# drive over CAN). The shipped parameters come from the firmware, not from axis-sim's library. Its command line
# (CLI11) is a library of its own so that tests/test_axisd_options.cpp can parse without a daemon.
add_library(axisd_options STATIC options.cpp)
target_include_directories(axisd_options PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(axisd_options PUBLIC axis_tool_common)

add_executable(axisd main.cpp stats.cpp)
# --stage-axis takes an XY stage axis's setup from axis-sim track's library (track_run.hpp), so that the two agree.
target_link_libraries(axisd PRIVATE axisd_options axis_firmware axis_sim_hal axis_sim_lib axis_socketcan axis_hal_linux)
