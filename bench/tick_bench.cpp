// Nanoseconds per firmware tick, float and fixed, per compensator, with Google Benchmark (host wall clock; the
// repeatable figure is the instruction count of tick-cost under callgrind, see tools/bench).
#include <benchmark/benchmark.h>

#include "firmware/axis/axis.hpp"
#include "replay_drive.hpp"

namespace {

template <typename N>
void BM_tick(benchmark::State& state) {
  bench::ReplayDrive drive;
  firmware::axis::BasicAxis<N> axis(drive);
  firmware::axis::AxisParams p;
  p.compensator.kind = static_cast<firmware::control::CompensatorKind>(state.range(0));
  p.compensator.conventional_f_pos = p.compensator.conventional_f_neg = 14.0F;
  p.compensator.kubo_threshold_mps = 1e-3F;
  p.compensator.fo_pos = p.compensator.fo_neg = 19.5F;
  p.compensator.fu_pos = p.compensator.fu_neg = 5.0F;
  if (axis.configure(p) != firmware::axis::ParamError::ok) {
    state.SkipWithError("parameters refused");
    return;
  }
  axis.enable();
  axis.set_target_counts(1000);
  for (auto _ : state) axis.tick();
  benchmark::DoNotOptimize(drive.sink);
}

// Arguments: CompensatorKind 0 none, 1 conventional, 2 kubo, 3 proposed, 4 proposed_sampled.
BENCHMARK_TEMPLATE(BM_tick, firmware::control::FloatNumeric)->DenseRange(0, 4);
BENCHMARK_TEMPLATE(BM_tick, firmware::control::FixedNumeric)->DenseRange(0, 4);

}  // namespace

BENCHMARK_MAIN();
