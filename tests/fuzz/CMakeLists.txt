# libFuzzer targets (docs/testing.md "Fuzzing"); run them with tools/fuzz. The libraries are instrumented by the
# preset's -fsanitize=fuzzer-no-link; each target links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "AXIS_FUZZ needs clang (libFuzzer): configure with the fuzz preset")
endif()

function(axis_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

axis_fuzz_target(fuzz_protocol axis_firmware)
axis_fuzz_target(fuzz_node axis_firmware axis_sim_hal)
axis_fuzz_target(fuzz_cia402 axis_hal axis_sim_hal)
axis_fuzz_target(fuzz_drive_node axis_hal axis_sim_hal)
axis_fuzz_target(fuzz_error_frame axis_socketcan)
axis_fuzz_target(fuzz_params axis_firmware)
axis_fuzz_target(fuzz_stream axis_firmware)
axis_fuzz_target(fuzz_host_parsers axis_ctl_lib axis_sim_lib)
