# The scenario library (also used by tests and benchmarks) and the axis-sim command.
add_library(axis_sim_lib STATIC
  drift_run.cpp
  friction_map_cmd.cpp
  friction_map_run.cpp
  identify.cpp
  metrics.cpp
  options.cpp
  paper_cases.cpp
  report.cpp
  scenario.cpp
  sim_config.cpp
  sweep.cpp
  sweep_grid.cpp
  sweep_report.cpp
  sweep_run.cpp
  sweep_stats.cpp
  table_file.cpp
  track.cpp
  track_metrics.cpp
  track_path.cpp
  track_run.cpp)
target_include_directories(axis_sim_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(axis_sim_lib PUBLIC axis_firmware axis_sim_hal axis_tool_common Threads::Threads)

add_executable(axis-sim main.cpp)
target_link_libraries(axis-sim PRIVATE axis_sim_lib)

