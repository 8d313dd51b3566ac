// The firmware tick's cost: runs Axis::tick() N times against a drive replaying a recorded-like encoder trace (a
// step response with stick-slip hops, so every compensator branch is taken). Run it under callgrind to count
// instructions per tick (tools/bench does): `valgrind --tool=callgrind --collect-atstart=no
// --toggle-collect='firmware::axis::Axis::tick()' build/host/bin/tick-cost`.
// Without valgrind it prints nanoseconds per tick (host wall clock, indicative only).
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "firmware/axis/axis.hpp"

namespace {

constexpr int kTrace = 1024;

struct ReplayDrive final : hal::Drive {
  std::array<std::int32_t, kTrace> trace{};
  unsigned i = 0;
  float sink = 0.0F;
  hal::Feedback read_feedback() noexcept override {
    hal::Feedback fb;
    fb.position_counts = trace[i++ & (kTrace - 1)];
    return fb;
  }
  void command_torque(float c) noexcept override { sink += c; }
};

}  // namespace

int main(int argc, char** argv) {
  long n = 100000;
  const char* kind = "proposed";
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--help")) {
      std::printf(
          "usage: tick-cost [--ticks N] [--compensator none|conventional|kubo|proposed|proposed-sampled]\n"
          "Runs the firmware tick N times (default 100000) against a replayed encoder trace and prints ns/tick.\n"
          "Under callgrind (see tools/bench) it gives instructions per tick.\n");
      return 0;
    }
    if (!std::strcmp(argv[a], "--ticks") && a + 1 < argc) n = std::atol(argv[++a]);
    if (!std::strcmp(argv[a], "--compensator") && a + 1 < argc) kind = argv[++a];
  }
  static ReplayDrive drive;
  // A step towards 1000 counts that ends hopping around the target: moving, stuck, both signs of u and v.
  for (int k = 0; k < kTrace; ++k) {
    const int settle = k < 200 ? k * 5 : 1000 + ((k / 7) % 3) - 1;
    drive.trace[static_cast<std::size_t>(k)] = settle;
  }
  firmware::axis::AxisParams p;
  using firmware::control::CompensatorKind;
  p.compensator.kind = !std::strcmp(kind, "none")               ? CompensatorKind::none
                       : !std::strcmp(kind, "conventional")     ? CompensatorKind::conventional
                       : !std::strcmp(kind, "kubo")             ? CompensatorKind::kubo
                       : !std::strcmp(kind, "proposed-sampled") ? CompensatorKind::proposed_sampled
                                                                : CompensatorKind::proposed;
  p.compensator.breakaway_ramp_Nps = 2000.0F;
  p.compensator.conventional_f_pos = p.compensator.conventional_f_neg = 14.0F;
  p.compensator.kubo_threshold_mps = 1e-3F;
  p.compensator.fo_pos = p.compensator.fo_neg = 19.5F;
  p.compensator.fu_pos = p.compensator.fu_neg = 5.0F;
  static firmware::axis::Axis axis(drive);
  if (axis.configure(p) != firmware::axis::ParamError::ok) return 1;
  axis.enable();
  axis.set_target_counts(1000);
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < n; ++k) axis.tick();
  const auto t1 = std::chrono::steady_clock::now();
  const double ns = std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(n);
  std::printf("tick-cost: compensator %s, %ld ticks, %.1f ns/tick (checksum %g)\n", kind, n, ns,
              static_cast<double>(drive.sink));
  return 0;
}
