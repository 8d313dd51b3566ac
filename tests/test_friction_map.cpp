// The friction table's calibration pass (firmware/axis/friction_map.hpp) on the simulated plant with the drive's
// torque noise on: every node's f_s and f_c per direction within 5 % of the plant's true friction there, on plants
// that differ in friction level, Stribeck drop, asymmetry, the profile's period and phase, mass and delay; and its
// refusals.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "firmware/axis/axis.hpp"
#include "friction_map_run.hpp"
#include "sim_hal/sim_axis.hpp"

using namespace axis_sim;
using firmware::axis::FrictionMapConfig;
using firmware::axis::IdentAbort;
using firmware::axis::IdentStatus;

namespace {

SimConfig noisy_plant() {
  SimConfig c;
  c.plant.friction.position_ripple = 0.2;
  c.plant.friction.position_period_m = 0.02;
  c.disturbances.torque_noise_N = 0.2;
  return c;
}

}  // namespace

TEST_CASE("friction map: every cell within 5 % of the true profile with torque noise on", "[friction_map]") {
  struct Plant {
    const char* name;
    double fs_pos, fs_neg, fc_pos, fc_neg, period_m, ripple, J, B;
    int delay;
    std::uint64_t seed;
    std::int32_t start_counts;
  };
  const Plant plants[] = {
      {"paper", 13.0, 13.0, 10.0, 10.0, 0.02, 0.2, 2.0, 1.0, 0, 1, -25000},
      {"large Stribeck drop", 15.5, 15.5, 7.0, 7.0, 0.02, 0.2, 2.0, 1.0, 0, 2, -25000},
      {"asymmetric", 15.5, 12.0, 7.0, 8.0, 0.03, 0.15, 2.0, 1.0, 0, 3, -10000},
      {"short period", 13.0, 12.0, 10.0, 9.0, 0.01, 0.2, 2.0, 1.0, 0, 4, -25000},
      {"heavy and damped", 11.0, 11.0, 9.5, 9.5, 0.025, 0.1, 3.0, 5.0, 0, 5, -7000},
      {"over CAN", 13.0, 14.0, 10.0, 11.0, 0.02, 0.2, 2.0, 1.0, 1, 6, -25000},
  };
  for (const Plant& p : plants) {
    SimConfig c = noisy_plant();
    auto& f = c.plant.friction;
    f.fs_pos_N = p.fs_pos;
    f.fs_neg_N = p.fs_neg;
    f.fc_pos_N = p.fc_pos;
    f.fc_neg_N = p.fc_neg;
    f.position_period_m = p.period_m;
    f.position_ripple = p.ripple;
    c.plant.J_kg = p.J;
    c.plant.B_Nspm = p.B;
    c.drive_delay_ticks = p.delay;
    c.disturbances.seed = p.seed;
    FrictionMapConfig m;
    m.start_counts = p.start_counts;
    const FrictionMapRun run = run_friction_map(c, m);
    INFO(p.name);
    REQUIRE(run.result.status == IdentStatus::done);
    const WorstErrors w = worst_errors(table_errors(c, run.result.table));
    INFO("worst %: fs+ " << w.fs_pos << ", fs- " << w.fs_neg << ", fc+ " << w.fc_pos << ", fc- " << w.fc_neg);
    CHECK(w.worst() <= 5.0);
    // Time and travel as docs/compensation.md states them: about a minute, the span plus the run-ups.
    CHECK(run.duration_s < 90.0);
    const double span_m = m.cells * m.cell_counts * c.encoder_resolution_m;
    CHECK(run.travel_m <= span_m + 2.0 * static_cast<double>(m.run_up_m) + 1e-3);
    CHECK(run.result.breakaways >= 2 * (m.cells + 1));
  }
}

TEST_CASE("friction map: refused when the table does not fit or the axis cannot run it", "[friction_map]") {
  SimConfig c = noisy_plant();
  FrictionMapConfig m;
  m.cells = 0;
  CHECK(run_friction_map(c, m).result.reason == IdentAbort::invalid_config);
  m = FrictionMapConfig{};
  m.start_counts = 200000;  // 0.2 m away, beyond max_approach_m
  CHECK(run_friction_map(c, m).result.reason == IdentAbort::window_too_small);
  m = FrictionMapConfig{};
  m.ramp_rate_Nps = -1.0F;
  CHECK(run_friction_map(c, m).result.reason == IdentAbort::invalid_config);

  // A faulted axis refuses; disable() aborts a running pass (command 0 at once).
  sim_hal::SimDriveParams dp;
  sim_hal::SimAxis sim(c.plant, plant_model(c), dp);
  firmware::axis::Axis axis(sim.drive());
  REQUIRE(axis.configure(to_axis_params(c)) == firmware::axis::ParamError::ok);
  axis.tick();
  REQUIRE(axis.start_friction_map(FrictionMapConfig{}));
  for (int k = 0; k < 500; ++k) {
    axis.tick();
    sim.drive().advance(1e-3);
  }
  CHECK(axis.state() == firmware::axis::AxisState::identifying);
  axis.disable();
  CHECK(axis.state() == firmware::axis::AxisState::disabled);
  CHECK(axis.friction_map().status == IdentStatus::aborted);
  CHECK(axis.friction_map().reason == IdentAbort::commanded);
  CHECK(sim.drive().command() == 0.0);
  axis.raise_fault(firmware::axis::Fault::host_timeout);
  CHECK_FALSE(axis.start_friction_map(FrictionMapConfig{}));
  CHECK(axis.friction_map().reason == IdentAbort::axis_fault);
}

TEST_CASE("friction map: the measured table configures the axis and the law follows it", "[friction_map]") {
  SimConfig c = noisy_plant();
  const FrictionMapRun run = run_friction_map(c, FrictionMapConfig{});
  REQUIRE(run.result.status == IdentStatus::done);
  SimConfig t = c;
  t.compensator = "proposed-sampled";
  t.friction_table = run.result.table;
  sim_hal::SimDriveParams dp;
  sim_hal::SimAxis sim(t.plant, plant_model(t), dp);
  firmware::axis::Axis axis(sim.drive());
  REQUIRE(axis.configure(to_axis_params(t)) == firmware::axis::ParamError::ok);
  axis.enable();
  for (double target : {0.005, -0.012, 0.018}) {
    axis.set_target_m(static_cast<float>(target));
    for (int k = 0; k < 1500; ++k) {
      axis.tick();
      sim.drive().advance(1e-3);
    }
    // At rest at the target: the f_o and f_u in force are the table's at this position.
    const auto at = firmware::control::friction_at(run.result.table, axis.telemetry().position_counts);
    CHECK(std::fabs(sim.sensed().x_m - target) <= 1e-6);
    const float m = run.result.table.margin_N;
    CHECK(axis.compensator().fo_in_force(+1) == Approx(at.fs_pos_N + m).margin(firmware::axis::kTableTolerance_N));
    CHECK(axis.compensator().fu_in_force(-1) ==
          Approx(std::fmin(at.fc_neg_N - m, 0.5F * at.fc_neg_N)).margin(firmware::axis::kTableTolerance_N));
  }
}
