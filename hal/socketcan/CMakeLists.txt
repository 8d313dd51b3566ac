# The SocketCAN backend of hal::CanBus (Linux raw CAN sockets). Not built with AXIS_FIRMWARE_ONLY.
add_library(axis_socketcan STATIC
  src/error_frame.cpp
  src/open.cpp
  src/socketcan_bus.cpp)
target_include_directories(axis_socketcan PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_socketcan PUBLIC axis_hal)
