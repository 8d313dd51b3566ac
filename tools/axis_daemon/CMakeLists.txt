# axisd: the firmware's Linux build (the node on SocketCAN; the drive: the simulated plant in process, or a CiA 402
# drive over CAN). The shipped parameters come from the firmware, not from axis-sim's library.
add_executable(axisd main.cpp options.cpp stats.cpp)
target_link_libraries(axisd PRIVATE axis_firmware axis_sim_hal axis_socketcan axis_hal_linux CLI11::CLI11)
