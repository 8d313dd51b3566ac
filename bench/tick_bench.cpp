// Nanoseconds per firmware tick, float and fixed, per compensator, with Google Benchmark (host wall clock; the
// repeatable figure is the instruction count of tick-cost under callgrind, see tools/bench).
#include <benchmark/benchmark.h>

#include <cmath>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/ident_regression.hpp"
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

// The identification's least squares (firmware/axis/ident_regression.hpp): the work one row adds to a tick, and the
// largest step of the solve (one 5 x 5 LU of a leave-one-out fit), which is the most one tick of the solve does.
firmware::axis::MotionRegression filled_regression() {
  using R = firmware::axis::MotionRegression;
  R reg;
  for (int s = 0; s < 8; ++s) {
    for (int k = 0; k < 60; ++k) {
      R::Vector phi{};
      phi[R::kJ] = 1e-4 * std::sin(0.3 * k + s);
      phi[s % 2 == 0 ? R::kFcPos : R::kFcNeg] = 1e-3 * (1.0 + 0.1 * (s / 2));
      phi[s % 2 == 0 ? R::kBPos : R::kBNeg] = 3e-5 * (1.0 + (s / 2) % 2);
      reg.add(phi, phi, 0.01 + 1e-4 * std::cos(0.7 * k));
    }
    reg.end_batch();
  }
  return reg;
}

void BM_ident_row(benchmark::State& state) {
  firmware::axis::MotionRegression reg = filled_regression();
  firmware::axis::MotionRegression::Vector phi{1e-4, 1e-3, 0.0, 3e-5, 0.0};
  for (auto _ : state) {
    reg.add(phi, phi, 0.01);
    benchmark::DoNotOptimize(reg);
  }
}
BENCHMARK(BM_ident_row);

void BM_ident_solve_step(benchmark::State& state) {
  const firmware::axis::MotionRegression base = filled_regression();
  firmware::axis::MotionRegression reg = base;
  reg.begin_solve();
  for (auto _ : state) {
    if (reg.solve_step()) {
      state.PauseTiming();
      reg = base;
      reg.begin_solve();
      state.ResumeTiming();
    }
  }
}
BENCHMARK(BM_ident_solve_step);

}  // namespace

BENCHMARK_MAIN();
