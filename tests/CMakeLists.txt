# One Catch2 binary; every TEST_CASE becomes a ctest test. Tests that need vcan0 live in tests/vcan/ and carry the
# ctest label "vcan" (tools/test runs them on the host's vcan0, or inside tools/vcan-vm when the kernel has no CAN).
file(GLOB AXIS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(axis_tests main.cpp ${AXIS_TEST_SOURCES})
target_link_libraries(axis_tests PRIVATE axis_firmware axis_sim_hal axis_sim_lib axis_ctl_lib axis_socketcan axis_hal_linux Catch2::Catch2)
target_compile_definitions(axis_tests PRIVATE AXIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(Catch)
# -w NoTests: a test whose name ctest mangles (a ";" splits it in two) would otherwise match nothing and pass.
catch_discover_tests(axis_tests EXTRA_ARGS -w NoTests)

add_subdirectory(vcan)

# axisd's statistics while it runs and at exit (no CAN: --iface none).
add_test(NAME axisd_stats_report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/axisd_stats.sh $<TARGET_FILE:axisd>)
set_tests_properties(axisd_stats_report PROPERTIES TIMEOUT 60)
