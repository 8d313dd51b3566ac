if(AXIS_IMAGE)
  # The emulator image's plant: just the plant and the simulated drive, compiled for the target (double in software
  # on the M4F). Same sources as the host's, same behaviour.
  add_library(axis_sim_plant STATIC src/plant.cpp src/sim_drive.cpp)
  target_include_directories(axis_sim_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(axis_sim_plant PUBLIC axis_hal)
  return()
endif()

add_library(axis_sim_hal
  src/plant.cpp
  src/sim_drive.cpp
  src/loopback_can.cpp
  src/cia402_drive_node.cpp)
target_include_directories(axis_sim_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_sim_hal PUBLIC axis_hal)
