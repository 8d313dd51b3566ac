# axisd: the firmware's Linux build (the node on SocketCAN, the simulated plant in process).
add_executable(axisd main.cpp options.cpp stats.cpp)
target_link_libraries(axisd PRIVATE axis_firmware axis_sim_lib axis_sim_hal axis_socketcan)
