if(AXIS_IMAGE)
  # The emulator images' plant: the plant, the simulated drive and the simulated CiA 402 drive (the CAN path's
  # image), compiled for the target (double in software on the M4F). Same sources as the host's, same behaviour.
  # Rigid only: the state-space plants (Eigen, heap-allocated by the factory) stay on the host.
  add_library(axis_sim_plant STATIC src/plant.cpp src/sim_drive.cpp src/cia402_drive_node.cpp
                                    src/axis_plant_factory_rigid_only.cpp)
  target_include_directories(axis_sim_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(axis_sim_plant PUBLIC axis_hal)
  set(emu_plant axis_sim_plant)
else()
  find_package(Eigen3 3.3 REQUIRED NO_MODULE)
  add_library(axis_sim_hal
    src/plant.cpp
    src/plant_model.cpp
    src/disturbance.cpp
    src/rigid_axis_plant.cpp
    src/state_space_plant.cpp
    src/axis_plant_factory.cpp
    src/xy_stage.cpp
    src/sim_axis.cpp
    src/sim_drive.cpp
    src/loopback_can.cpp
    src/cia402_drive_node.cpp)
  target_include_directories(axis_sim_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(axis_sim_hal PUBLIC axis_hal Eigen3::Eigen)
  set(emu_plant axis_sim_hal)
endif()

# The emulator image's scenarios and their runner: one source for the image and its host twin (tools/emu_cases).
add_library(axis_emu_cases STATIC src/emu_cases.cpp)
target_link_libraries(axis_emu_cases PUBLIC ${emu_plant} axis_firmware)
target_compile_options(axis_emu_cases PRIVATE -fno-exceptions -fno-rtti)
