// `axis-sim sweep`: the robustness benchmark. Grid in sweep_grid.hpp, runner in sweep_run.hpp, verdicts and totals
// in sweep_stats.hpp, output in sweep_report.hpp.
#pragma once

namespace axis_sim {

// argv[1] is "sweep". Returns the exit status: 0 ok, 2 bad usage, 1 a failure.
int sweep_main(int argc, char** argv);

}  // namespace axis_sim
