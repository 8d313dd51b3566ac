# Two Catch2 binaries, one per layer; every TEST_CASE becomes a ctest test (docs/testing.md).
#  - firmware_tests: tests/firmware/test_*.cpp, the tests of firmware/ and of the portable hal/ code. It links only
#    the firmware, its HAL and the fakes of tests/fakes/, so that it could be built for the target: a test that
#    includes sim_hal/ or a tool fails to compile (their include directories are not on its path).
#  - axis_tests: tests/test_*.cpp, the integration tests (the simulator, the tools, the Linux backends); links
#    everything.
# Tests that need vcan0 live in tests/vcan/ and carry the ctest label "vcan" (tools/test runs them on the host's
# vcan0, or inside tools/vcan-vm when the kernel has no CAN).
include(Catch)

# The fakes: header-only hal::Drive and hal::CanBus doubles on nothing but axis_hal.
add_library(axis_test_fakes INTERFACE)
target_include_directories(axis_test_fakes INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/fakes)
target_link_libraries(axis_test_fakes INTERFACE axis_hal)

file(GLOB AXIS_FIRMWARE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/firmware/test_*.cpp)
add_executable(firmware_tests main.cpp ${AXIS_FIRMWARE_TEST_SOURCES})
target_link_libraries(firmware_tests PRIVATE axis_firmware axis_hal axis_test_fakes Catch2::Catch2)
target_compile_definitions(firmware_tests PRIVATE AXIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# -w NoTests: a test whose name ctest mangles (a ";" splits it in two) would otherwise match nothing and pass. The
# prefix keeps the two binaries' names apart and selects the layer (ctest -R "^fw/"); no space in it: the discovery
# step drops a trailing one ("fw: " became "fw:").
catch_discover_tests(firmware_tests TEST_PREFIX "fw/" EXTRA_ARGS -w NoTests)

file(GLOB AXIS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(axis_tests main.cpp bxcan_model.cpp ${AXIS_TEST_SOURCES})
target_link_libraries(axis_tests PRIVATE axis_firmware axis_sim_hal axis_sim_lib axis_ctl_lib axisd_options axis_socketcan
                                         axis_hal_linux axis_hal_bxcan Catch2::Catch2)
target_compile_definitions(axis_tests PRIVATE AXIS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
catch_discover_tests(axis_tests EXTRA_ARGS -w NoTests)

add_subdirectory(vcan)

# axisd's statistics while it runs and at exit (no CAN: --iface none).
add_test(NAME axisd_stats_report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/axisd_stats.sh $<TARGET_FILE:axisd>)
set_tests_properties(axisd_stats_report PROPERTIES TIMEOUT 60)
# The usage error's exit status, through axisd's main (1) and sim-drive's (1): the parsers are CLI11's since issue 11.
add_test(NAME axisd_usage_exit_status COMMAND sh -c "\"$0\" --no-such-option; test $? -eq 1 && \"$0\" --help | grep -q -- --stats-json && \"$0\" --help | grep -q -- --stage-axis && { \"$0\" --stage-axis z 2>/dev/null; test $? -eq 1; }" $<TARGET_FILE:axisd>)

# The CAN path in the MCU's order (tools/axis_image/can_loop, the emulator image's program) as a host test too.
target_sources(axis_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/axis_image/can_loop.cpp)
target_include_directories(axis_tests PRIVATE ${PROJECT_SOURCE_DIR}/tools/axis_image)
target_link_libraries(axis_tests PRIVATE axis_emu_cases)

# The soak, short (docs/testing.md "Soak"; tools/soak runs 24 simulated hours): 3 simulated minutes.
add_test(NAME soak_short COMMAND $<TARGET_FILE:axis-soak> --minutes 3 --seed 7)
set_tests_properties(soak_short PROPERTIES TIMEOUT 120)

# axis-stability on the two-mass plant (docs/stability.md "Any linear plant"): a stiff transmission passes as the
# rigid plant does (exit 0), the paper's gains with the encoder on a 60 Hz load fail (exit 3, sampled_unstable), a
# bad plant name is a usage error (exit 2), and the table prints all 16 rows.
add_test(NAME axis_stability_two_mass COMMAND sh -c "\
\"$0\" --plant two-mass --resonance-hz 20000 >/dev/null && \
{ \"$0\" --plant two-mass --resonance-hz 60 --encoder-side load --json | grep -q '\"verdict\":\"sampled_unstable\"'; } && \
{ \"$0\" --plant two-mass --resonance-hz 60 --encoder-side load >/dev/null; test $? -eq 3; } && \
{ \"$0\" --plant three-mass 2>/dev/null; test $? -eq 2; } && \
test \"$(\"$0\" --two-mass-table | grep -c ' Hz |')\" -eq 16" $<TARGET_FILE:axis-stability>)

# sim-drive takes axis-sim's plant-model parameters (8/10): listed in --help, checked (a bad value is exit 1 with its
# message, before any CAN interface is opened).
add_test(NAME sim_drive_plant_options COMMAND sh -c "\
\"$0\" --help | grep -q -- '--resonance-hz' && \
{ \"$0\" --plant two-mass --encoder-side nope 2>&1 | grep -q 'encoder-side must be motor or load'; } && \
{ \"$0\" --plant two-mass --encoder-side nope 2>/dev/null; test $? -eq 1; }" $<TARGET_FILE:sim-drive>)

# sim-drive --stage-axis x|y (tools/hil --track): listed in --help, x or y only, not with plant parameters (exit 1
# with the message, before any CAN interface is opened).
add_test(NAME sim_drive_stage_axis_options COMMAND sh -c "\
\"$0\" --help | grep -q -- '--stage-axis' && \
{ \"$0\" --stage-axis z 2>&1 | grep -q 'stage-axis must be x or y'; } && \
{ \"$0\" --stage-axis z 2>/dev/null; test $? -eq 1; } && \
{ \"$0\" --stage-axis x --J 3 2>&1 | grep -q 'not with the plant parameters'; } && \
{ \"$0\" --stage-axis y --fc 3 2>/dev/null; test $? -eq 1; }" $<TARGET_FILE:sim-drive>)

# axis-sim drift-run (9/10, docs/compensation.md "Following a drifting plant"): with f_c drifting from 6 N down to
# 4.2 N, below the configured f_u = 5 N, the on-line Coulomb bound keeps Eq. (6) at the end of every move and every
# move within one count over CAN (60 s: 120 moves); the fixed f_u breaks Eq. (6) for part of the run; a bad
# --move-period is a usage error.
add_test(NAME axis_sim_drift_run COMMAND sh -c "\
{ \"$0\" drift-run --fc 6 --duration 60 --drive-delay-ticks 1 --delay-ticks 1 --json | grep -q '\"moves\": 120, \"within_one_count\": 120, .*\"eq6_held\": 120'; } && \
{ \"$0\" drift-run --fc 6 --duration 60 --drive-delay-ticks 1 --delay-ticks 1 --coulomb-online 0 --json | grep -qv '\"eq6_held\": 120'; } && \
{ \"$0\" drift-run --move-period 0 2>/dev/null; test $? -eq 2; } && \
\"$0\" drift-run --help | grep -q -- '--move-period'" $<TARGET_FILE:axis-sim>)

# axis-sim friction-map (9/10, docs/compensation.md "The friction table"): the pass calibrates within 5 % at every node
# with the torque noise on, writes a table that run reads back and uses, and refuses bad usage.
add_test(NAME axis_sim_friction_map COMMAND sh -c "\
t=$(mktemp) && \
{ \"$0\" friction-map --json --write-table \"$t\" | grep -q '\"status\": \"done\".*\"within_5pct\": true'; } && \
{ \"$0\" run --compensator proposed-sampled --friction-table \"$t\" --friction-position-ripple 0.2 --friction-position-period 0.02 --json | grep -q '\"limit_cycle\":false'; } && \
{ \"$0\" friction-map --map-cells 65 2>/dev/null; test $? -eq 2; } && \
{ \"$0\" run --friction-table /nonexistent 2>/dev/null; test $? -eq 2; } && \
\"$0\" friction-map --help | grep -q -- '--write-table' && rm -f \"$t\"" $<TARGET_FILE:axis-sim>)

# axis-sim track (docs/tracking.md): the two axes start on the same tick, the report's JSON fields, the paths, the
# usage errors.
add_test(NAME axis_sim_track COMMAND sh -c "\
{ \"$0\" track --radius 2 --feed 2000 --json | grep -q '\"first_stream_tick\":{\"x\":10,\"y\":10}.*\"glitches\":\\[{\"angle_deg\":0.*\"fault\":{\"x\":\"none\",\"y\":\"none\"}'; } && \
{ \"$0\" track --radius 2 --feed 2000 --numeric fixed --json | grep -q '\"underruns\":0'; } && \
{ \"$0\" track --radius 2 --mass-scaled-gains 0 --fs-equals-fc 1 --measure motor --json | grep -q '\"measure\":\"motor\",\"fs_equals_fc\":true'; } && \
{ \"$0\" track --path square --side 10 --corner-radius 2 --feed 3000 | grep -q 'contour error: RMS'; } && \
{ \"$0\" track --direction sideways 2>/dev/null; test $? -eq 2; } && \
{ \"$0\" track --stream-rate 300 2>/dev/null; test $? -eq 2; } && \
{ \"$0\" track --radius 2 --can-velocity-shift 1 --json | grep -q '\"can_velocity_shift\":1,'; } && \
\"$0\" --help | grep -q '^  track ' && \
\"$0\" track --help | grep -q -- '--start-angle'" $<TARGET_FILE:axis-sim>)
