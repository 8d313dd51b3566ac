// Nanoseconds per firmware tick, float and fixed, per compensator, with Google Benchmark (host wall clock; the
// repeatable figure is the instruction count of tick-cost under callgrind, see tools/bench).
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>

#include "firmware/axis/axis.hpp"

namespace {

constexpr int kTrace = 1024;

// The same replayed step response as tick-cost: moving, then hopping around the target.
struct ReplayDrive final : hal::Drive {
  std::array<std::int32_t, kTrace> trace{};
  unsigned i = 0;
  float sink = 0.0F;
  ReplayDrive() {
    for (int k = 0; k < kTrace; ++k) trace[static_cast<std::size_t>(k)] = k < 200 ? k * 5 : 1000 + ((k / 7) % 3) - 1;
  }
  hal::Feedback read_feedback() noexcept override {
    hal::Feedback fb;
    fb.position_counts = trace[i++ & (kTrace - 1)];
    return fb;
  }
  void command_torque(float c) noexcept override { sink += c; }
};

template <typename N>
void BM_tick(benchmark::State& state) {
  ReplayDrive drive;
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
