# Benchmarks: programs that print their figures (tools/bench runs them; docs/performance.md has the results).
add_executable(tick-cost tick_cost.cpp)
target_link_libraries(tick-cost PRIVATE axis_firmware)
add_executable(sim-throughput sim_throughput.cpp)
target_link_libraries(sim-throughput PRIVATE axis_sim_lib)
add_executable(plant-bench plant_bench.cpp)
target_link_libraries(plant-bench PRIVATE axis_sim_hal)

# Google Benchmark (Debian's libbenchmark-dev) for wall-clock ns per tick; optional: the instruction counts above
# do not need it.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(tick-bench tick_bench.cpp)
  target_link_libraries(tick-bench PRIVATE axis_firmware benchmark::benchmark)
  add_executable(node-bench node_bench.cpp)
  target_link_libraries(node-bench PRIVATE axis_firmware axis_sim_hal benchmark::benchmark)
endif()
