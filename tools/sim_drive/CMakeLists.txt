# sim-drive: a simulated CiA 402 drive (sim_hal::Cia402DriveNode) on a SocketCAN interface. It takes the plant's
# parameters from axis-sim's option table (axis_sim_lib), with the same names and defaults.
add_executable(sim-drive main.cpp sim_drive_options.cpp)
target_link_libraries(sim-drive PRIVATE axis_sim_hal axis_sim_lib axis_socketcan axis_hal_linux)
