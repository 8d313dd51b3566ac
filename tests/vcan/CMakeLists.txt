# Tests that need a vcan0 interface; all carry the ctest label "vcan" and are excluded from the plain runs
# (tools/test: ctest -LE vcan, then ctest -L vcan on the host's vcan0 or inside tools/vcan-vm).
#  - test_*.cpp: one Catch2 binary, each TEST_CASE a ctest test.
#  - test_*.sh:  run with bash; test_*.py: run with Debian's /usr/bin/python3 (python3-can).
#    Both get AXIS_BIN_DIR (the built programs), AXIS_SOURCE_DIR and AXIS_IFACE (vcan0) in the environment.
set(AXIS_VCAN_IFACE vcan0 CACHE STRING "CAN interface the vcan-labelled tests use")
set(AXIS_VCAN_DRIVE_IFACE vcan1 CACHE STRING "CAN interface of the drive bus in the vcan-labelled tests (CiA 402)")
file(GLOB AXIS_VCAN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
if(AXIS_VCAN_TEST_SOURCES)
  add_executable(axis_vcan_tests ../main.cpp ${AXIS_VCAN_TEST_SOURCES})
  target_link_libraries(axis_vcan_tests PRIVATE axis_firmware axis_sim_hal axis_socketcan Catch2::Catch2)
  catch_discover_tests(axis_vcan_tests EXTRA_ARGS -w NoTests PROPERTIES LABELS vcan ENVIRONMENT "AXIS_IFACE=${AXIS_VCAN_IFACE}")
endif()

set(_vcan_env "AXIS_BIN_DIR=${CMAKE_BINARY_DIR}/bin;AXIS_SOURCE_DIR=${PROJECT_SOURCE_DIR};AXIS_IFACE=${AXIS_VCAN_IFACE};AXIS_DRIVE_IFACE=${AXIS_VCAN_DRIVE_IFACE}")
file(GLOB AXIS_VCAN_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(script IN LISTS AXIS_VCAN_SCRIPTS)
  get_filename_component(name ${script} NAME_WE)
  get_filename_component(ext ${script} EXT)
  if(ext STREQUAL ".py")
    add_test(NAME vcan_${name} COMMAND /usr/bin/python3 ${script})
  else()
    add_test(NAME vcan_${name} COMMAND bash ${script})
  endif()
  set_tests_properties(vcan_${name} PROPERTIES LABELS vcan ENVIRONMENT "${_vcan_env}" TIMEOUT 600)
endforeach()
