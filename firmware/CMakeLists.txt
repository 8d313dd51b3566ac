# The portable firmware core: no OS, no heap, no exceptions, no RTTI, no I/O in the tick.
add_library(axis_firmware STATIC
  src/axis.cpp
  src/axis_feedforward.cpp
  src/setpoint_stream.cpp
  src/axis_node.cpp
  src/friction_map.cpp
  src/friction_table.cpp
  src/handoff.cpp
  src/ident_regression.cpp
  src/resonance_probe.cpp
  src/identification.cpp
  src/linear_plant.cpp
  src/params.cpp
  src/shipped.cpp
  src/protocol/parameters.cpp
  src/protocol/protocol.cpp
  src/stability.cpp
  src/stability_report.cpp
  src/trajectory.cpp
  src/velocity_observer.cpp)
target_include_directories(axis_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(axis_firmware PUBLIC axis_hal)
target_compile_options(axis_firmware PRIVATE -fno-exceptions -fno-rtti -Wdouble-promotion)
# Eigen (header only, Debian's libeigen3-dev; the host's headers serve the cross builds too) for the certificate's
# linear plants (firmware/stability/linear_plant.hpp): configure time only, fixed-size types. EIGEN_NO_MALLOC makes
# any heap request inside Eigen an assertion; the CI's nm check proves none is linked.
find_package(Eigen3 3.3 REQUIRED NO_MODULE NO_CMAKE_FIND_ROOT_PATH)
target_link_libraries(axis_firmware PUBLIC Eigen3::Eigen)
target_compile_definitions(axis_firmware PRIVATE EIGEN_NO_MALLOC)

# Which number type the firmware's control path runs (firmware::axis::Axis): float (the Cortex-M4F's FPU) or fixed
# (Q15.16 forces, Q7.24 gains; docs/fixed-point.md). Both instantiations are always compiled; this picks the default.
set(AXIS_NUMERIC float CACHE STRING "Number type of the control path: float or fixed")
set_property(CACHE AXIS_NUMERIC PROPERTY STRINGS float fixed)
if(AXIS_NUMERIC STREQUAL "fixed")
  target_compile_definitions(axis_firmware PUBLIC AXIS_NUMERIC_FIXED)
elseif(NOT AXIS_NUMERIC STREQUAL "float")
  message(FATAL_ERROR "AXIS_NUMERIC must be float or fixed, not '${AXIS_NUMERIC}'")
endif()
