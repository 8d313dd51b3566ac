add_library(axis_sim_hal
  src/plant.cpp
  src/sim_drive.cpp
  src/loopback_can.cpp
  src/cia402_drive_node.cpp)
target_include_directories(axis_sim_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_sim_hal PUBLIC axis_hal)
