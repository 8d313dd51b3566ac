# Benchmarks: programs that print their figures (tools/bench runs them; docs/performance.md has the results).
add_executable(tick-cost tick_cost.cpp)
target_link_libraries(tick-cost PRIVATE axis_firmware)
add_executable(sim-throughput sim_throughput.cpp)
target_link_libraries(sim-throughput PRIVATE axis_sim_lib)
