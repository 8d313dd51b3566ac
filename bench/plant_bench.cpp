// Plant throughput: simulated 1 kHz ticks per second on one core for each plant model, under a sampled PD loop with
// the paper's gains (encoder counts, backward-difference velocity) stepping 1 mm back and forth, so that the runs
// include break-aways, stops and sticking. Plant only: the firmware's tick is measured by sim-throughput.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "sim_hal/axis_plant.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"
#include "sim_hal/sim_drive.hpp"

namespace {

constexpr double kTick_s = 1e-3;
constexpr double kKp = 2.825e4;
constexpr double kKd = 474.0;

template <typename Advance, typename Position>
double ticks_per_s(int ticks, Advance advance, Position position) {
  double prev = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < ticks; ++k) {
    const double target = (k / 500) % 2 == 0 ? 1e-3 : 0.0;
    const double x = sim_hal::encoder_counts(position(), 1e-6) * 1e-6;
    const double v = (x - prev) / kTick_s;
    prev = x;
    double u = kKp * (target - x) - kKd * v;
    u = u > 100.0 ? 100.0 : (u < -100.0 ? -100.0 : u);
    advance(u);
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return ticks / s;
}

void run_model(const char* name, const sim_hal::PlantModelParams& m, int ticks) {
  const sim_hal::PlantParams pp;
  const sim_hal::AxisPlantPtr plant = sim_hal::make_axis_plant(pp, m);
  if (!plant) {
    std::printf("%-28s invalid: %s\n", name, sim_hal::validate(pp, m).c_str());
    return;
  }
  const double r = ticks_per_s(
      ticks, [&](double u) { plant->advance(u, kTick_s); }, [&] { return plant->sensed().x_m; });
  std::printf("%-28s %14.0f  (sticks %llu)\n", name, r, static_cast<unsigned long long>(plant->stick_count()));
}

}  // namespace

int main(int argc, char** argv) {
  int ticks = 200000;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--help")) {
      std::printf("usage: plant-bench [--ticks N]\nPrints simulated 1 kHz ticks per second per plant model.\n");
      return 0;
    }
    if (!std::strcmp(argv[a], "--ticks") && a + 1 < argc) ticks = std::atoi(argv[++a]);
  }
  std::printf("%-28s %14s\n", "plant", "ticks/s");
  {
    sim_hal::Plant plant{sim_hal::PlantParams{}};
    const double r = ticks_per_s(
        ticks, [&](double u) { plant.advance(u, kTick_s); }, [&] { return plant.state().x_m; });
    std::printf("%-28s %14.0f  (sticks %llu)\n", "rigid (Plant)", r,
                static_cast<unsigned long long>(plant.stick_count()));
  }
  sim_hal::PlantModelParams m;
  sim_hal::PlantModelParams cog = m;
  cog.disturbances.cogging_N = 0.5;
  run_model("rigid state-space, cogging", cog, ticks);
  m.model = sim_hal::PlantModel::two_mass;
  for (double f : {30.0, 60.0, 120.0}) {
    m.two_mass.resonance_Hz = f;
    char name[64];
    std::snprintf(name, sizeof name, "two-mass %.0f Hz", f);
    run_model(name, m, ticks);
  }
  m.two_mass.resonance_Hz = 60.0;
  m.disturbances.cogging_N = 0.5;
  m.disturbances.torque_noise_N = 0.2;
  m.disturbances.load_random_N = 0.5;
  run_model("two-mass 60 Hz, disturbances", m, ticks);
  return 0;
}
