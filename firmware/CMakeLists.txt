# The portable firmware core: no OS, no heap, no exceptions, no RTTI, no I/O in the tick.
add_library(axis_firmware STATIC
  src/axis.cpp
  src/identification.cpp
  src/params.cpp)
target_include_directories(axis_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_firmware PUBLIC axis_hal)
target_compile_options(axis_firmware PRIVATE -fno-exceptions -fno-rtti -Wdouble-promotion)
