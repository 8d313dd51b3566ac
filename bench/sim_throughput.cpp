// Simulation throughput: firmware ticks per second with the plant in the loop (axis-sim's scenario runner, no series
// recorded), on one core, for each case of `axis-sim paper` at 1 kHz with the encoder and the default plant.
#include <chrono>
#include <cstdio>
#include <cstring>

#include "paper_cases.hpp"
#include "scenario.hpp"

int main(int argc, char** argv) {
  int repeats = 20;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--help")) {
      std::printf(
          "usage: sim-throughput [--repeats N]\n"
          "Runs each `axis-sim paper` case (2 s at 1 kHz, encoder, default plant) N times (default 20) and prints\n"
          "simulated firmware ticks per second (plant included) per case and overall.\n");
      return 0;
    }
    if (!std::strcmp(argv[a], "--repeats") && a + 1 < argc) repeats = std::atoi(argv[++a]);
  }
  axis_sim::SimConfig base;
  double all_ticks = 0.0, all_s = 0.0;
  std::printf("%-12s %14s\n", "case", "ticks/s");
  for (const auto& c : axis_sim::paper_cases(base)) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < repeats; ++r) axis_sim::run_case(c.cfg);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double ticks = (c.cfg.duration_s * c.cfg.control_rate_hz + 1.0) * repeats;
    all_ticks += ticks;
    all_s += s;
    std::printf("%-12s %14.0f\n", c.name.c_str(), ticks / s);
  }
  std::printf("%-12s %14.0f\n", "all", all_ticks / all_s);
  return 0;
}
