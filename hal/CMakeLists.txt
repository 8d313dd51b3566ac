# The hardware-abstraction interfaces and their portable helpers (no OS, heap, exceptions or RTTI; also built for
# arm-none-eabi). Backends live elsewhere: sim_hal/, hal/socketcan/ (Linux only).
add_library(axis_hal STATIC
  src/can.cpp
  src/canopen.cpp
  src/cia402.cpp
  src/cia402_master.cpp
  src/drive.cpp)
target_include_directories(axis_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(axis_hal PRIVATE -fno-exceptions -fno-rtti -Wdouble-promotion)
