// The plant model's parameters (sim_hal/plant_model.hpp): validation, the disturbances (off by default, seeded and
// reproducible), the XY stage helper, and SimAxis (the default is today's Plant, bit for bit).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_hal/axis_plant.hpp"
#include "sim_hal/disturbance.hpp"
#include "sim_hal/plant_model.hpp"
#include "sim_hal/sim_axis.hpp"
#include "sim_hal/xy_stage.hpp"

using sim_hal::PlantModel;
using sim_hal::PlantModelParams;
using sim_hal::PlantParams;

namespace {

constexpr double kTick_s = 1e-3;

PlantModelParams two_mass() {
  PlantModelParams m;
  m.model = PlantModel::two_mass;
  return m;
}

std::vector<double> positions(const PlantParams& pp, const PlantModelParams& m, int ticks, double command) {
  const sim_hal::AxisPlantPtr plant = sim_hal::make_axis_plant(pp, m);
  REQUIRE(plant != nullptr);
  std::vector<double> x;
  for (int k = 0; k < ticks; ++k) {
    plant->advance(command, kTick_s);
    x.push_back(plant->sensed().x_m);
  }
  return x;
}

bool mentions(const std::string& message, const std::string& word) { return message.find(word) != std::string::npos; }

}  // namespace

TEST_CASE("plant model: validation names what is wrong", "[plant][plant-model]") {
  const PlantParams pp;
  CHECK(sim_hal::validate(pp, PlantModelParams{}).empty());
  CHECK(sim_hal::validate(pp, two_mass()).empty());
  PlantParams bad = pp;
  bad.J_kg = 0.0;
  CHECK(mentions(sim_hal::validate(bad, PlantModelParams{}), "J must be > 0"));
  PlantModelParams m = two_mass();
  m.two_mass.Jl_kg = -1.0;
  CHECK(mentions(sim_hal::validate(pp, m), "load mass"));
  m = two_mass();
  m.two_mass.damping_ratio = 1.2;
  CHECK(mentions(sim_hal::validate(pp, m), "damping ratio"));
  m = two_mass();
  m.two_mass.resonance_Hz = 2000.0;  // 1e-4 s step: Nyquist 5 kHz, but 10 steps per period allow 1 kHz only
  CHECK(mentions(sim_hal::validate(pp, m), "too high for the internal step"));
  m.state_space_step_s = 2e-5;
  CHECK(sim_hal::validate(pp, m).empty());
  m = two_mass();
  m.two_mass.transmission = sim_hal::Transmission::stiffness;  // k_Npm left at 0
  CHECK(mentions(sim_hal::validate(pp, m), "stiffness k"));
  m = two_mass();
  m.two_mass.motor_friction.fc_pos_N = -1.0;
  CHECK(mentions(sim_hal::validate(pp, m), "motor friction"));
  m = two_mass();
  m.disturbances.load_random_N = 1.0;
  m.disturbances.load_random_bandwidth_Hz = 0.0;
  CHECK(mentions(sim_hal::validate(pp, m), "bandwidth"));
  CHECK(sim_hal::make_axis_plant(pp, m) == nullptr);
  CHECK_THROWS_AS(sim_hal::SimAxis(pp, m, sim_hal::SimDriveParams{}), std::invalid_argument);
}

TEST_CASE("plant model: k and c from the resonance, and back", "[plant][plant-model]") {
  sim_hal::TwoMassParams t;
  t.resonance_Hz = 45.0;
  t.damping_ratio = 0.1;
  const double jr = t.Jm_kg * t.Jl_kg / (t.Jm_kg + t.Jl_kg);
  const double w = 2.0 * std::numbers::pi * 45.0;
  CHECK(sim_hal::two_mass_stiffness_Npm(t) == Approx(jr * w * w).epsilon(1e-15));
  CHECK(sim_hal::two_mass_damping_Nspm(t) == Approx(2.0 * 0.1 * jr * w).epsilon(1e-15));
  sim_hal::TwoMassParams k = t;
  k.transmission = sim_hal::Transmission::stiffness;
  k.k_Npm = sim_hal::two_mass_stiffness_Npm(t);
  CHECK(sim_hal::two_mass_resonance_Hz(k) == Approx(45.0).epsilon(1e-14));
}

TEST_CASE("disturbances: off by default, seeded, reproducible", "[plant][plant-model][disturbance]") {
  const PlantParams pp;
  const PlantModelParams defaults;
  CHECK_FALSE(sim_hal::any_disturbance(defaults.disturbances));
  CHECK(sim_hal::is_plain_rigid(defaults));
  SECTION("a seed alone changes nothing") {
    PlantModelParams a = two_mass();
    PlantModelParams b = two_mass();
    b.disturbances.seed = 12345;
    CHECK(positions(pp, a, 300, 16.0) == positions(pp, b, 300, 16.0));
  }
  SECTION("the same seed repeats bit for bit, another seed differs") {
    for (PlantModel model : {PlantModel::rigid, PlantModel::two_mass}) {
      PlantModelParams a;
      a.model = model;
      a.disturbances.torque_noise_N = 2.0;
      a.disturbances.load_random_N = 1.0;
      a.disturbances.load_random_bandwidth_Hz = 5.0;
      a.disturbances.cogging_N = 0.5;
      const std::vector<double> first = positions(pp, a, 500, 16.0);
      CHECK(first == positions(pp, a, 500, 16.0));
      PlantModelParams b = a;
      b.disturbances.seed = 2;
      CHECK(first != positions(pp, b, 500, 16.0));
      CHECK(first != positions(pp, PlantModelParams{}, 500, 16.0));
    }
  }
  SECTION("reset restarts the disturbances from the seed") {
    PlantModelParams a = two_mass();
    a.disturbances.torque_noise_N = 2.0;
    const sim_hal::AxisPlantPtr plant = sim_hal::make_axis_plant(pp, a);
    std::vector<double> x1;
    std::vector<double> x2;
    for (int k = 0; k < 200; ++k) {
      plant->advance(15.0, kTick_s);
      x1.push_back(plant->sensed().x_m);
    }
    plant->reset(0.0);
    for (int k = 0; k < 200; ++k) {
      plant->advance(15.0, kTick_s);
      x2.push_back(plant->sensed().x_m);
    }
    CHECK(x1 == x2);
  }
  SECTION("the torque noise and the random load force have the configured standard deviation") {
    sim_hal::DisturbanceParams d;
    d.torque_noise_N = 2.0;
    d.load_random_N = 3.0;
    d.load_random_bandwidth_Hz = 20.0;
    sim_hal::Disturbance gen(d);
    double s2_noise = 0.0;
    double s2_load = 0.0;
    const int n = 200000;
    for (int k = 0; k < n; ++k) {
      gen.next(k * kTick_s, kTick_s);
      s2_noise += gen.torque_noise_N() * gen.torque_noise_N();
      s2_load += gen.load_force_N() * gen.load_force_N();
    }
    CHECK(std::sqrt(s2_noise / n) == Approx(2.0).epsilon(0.01));
    CHECK(std::sqrt(s2_load / n) == Approx(3.0).epsilon(0.05));  // correlated over ~8 ticks: fewer independent draws
  }
  SECTION("a load step against viscous damping: the speed settles at F / B") {
    PlantParams frictionless = pp;
    frictionless.friction_enabled = false;
    PlantModelParams a;
    a.disturbances.load_step_N = -3.0;
    a.disturbances.load_step_time_s = 0.5;
    const sim_hal::AxisPlantPtr plant = sim_hal::make_axis_plant(frictionless, a);
    for (int k = 0; k < 500; ++k) plant->advance(0.0, kTick_s);
    CHECK(plant->sensed().x_m == 0.0);
    for (int k = 0; k < 40000; ++k) plant->advance(0.0, kTick_s);
    CHECK(plant->sensed().v_mps == Approx(-3.0 / frictionless.B_Nspm).epsilon(1e-6));
  }
}

TEST_CASE("XY stage: X carries all of Y's moving mass", "[plant][plant-model][xy]") {
  sim_hal::XYStageParams p;
  const sim_hal::XYStagePlants s = sim_hal::xy_stage_plants(p);
  CHECK(s.x.model.two_mass.Jm_kg == p.x_motor_kg);
  CHECK(s.x.model.two_mass.Jl_kg == Approx(p.x_carriage_kg + p.y_fixed_kg + p.y_carriage_kg));
  CHECK(s.y.model.two_mass.Jm_kg == p.y_motor_kg);
  CHECK(s.y.model.two_mass.Jl_kg == p.y_carriage_kg);
  CHECK(s.x.plant.J_kg == Approx(p.x_motor_kg + p.x_carriage_kg + p.y_fixed_kg + p.y_carriage_kg));
  CHECK(s.y.plant.J_kg == Approx(p.y_motor_kg + p.y_carriage_kg));
  CHECK(s.x.model.two_mass.Bm_Nspm + s.x.model.two_mass.Bl_Nspm == Approx(p.x_damping_Nspm));
  CHECK(s.x.plant.friction.fs_pos_N == Approx(p.x_motor_friction.fs_pos_N + p.x_load_friction.fs_pos_N));
  CHECK(s.y.plant.friction.fc_neg_N == Approx(p.y_motor_friction.fc_neg_N + p.y_load_friction.fc_neg_N));
  CHECK(s.x.model.two_mass.resonance_Hz == p.x_resonance_Hz);
  CHECK(sim_hal::validate(s.x.plant, s.x.model).empty());
  CHECK(sim_hal::validate(s.y.plant, s.y.model).empty());
  // A heavier Y lowers X's resonance for the same belt: X's stiffness follows from X's masses.
  sim_hal::XYStageParams heavy = p;
  heavy.y_carriage_kg *= 2.0;
  const sim_hal::XYStagePlants h = sim_hal::xy_stage_plants(heavy);
  CHECK(sim_hal::two_mass_stiffness_Npm(h.x.model.two_mass) > sim_hal::two_mass_stiffness_Npm(s.x.model.two_mass));
}

TEST_CASE("SimAxis: the default model is today's Plant, bit for bit", "[plant][plant-model][sim-drive]") {
  const PlantParams pp;
  sim_hal::Plant ref(pp);
  sim_hal::SimAxis axis(pp, PlantModelParams{}, sim_hal::SimDriveParams{});
  REQUIRE(axis.rigid_plant() != nullptr);
  REQUIRE(axis.axis_plant() == nullptr);
  for (int k = 0; k < 2000; ++k) {
    const double u = 20.0 * std::sin(2.0 * std::numbers::pi * 5.0 * k * kTick_s);
    axis.drive().command_torque(static_cast<float>(u));
    axis.drive().advance(kTick_s);
    ref.advance(static_cast<double>(static_cast<float>(u)), kTick_s);
    REQUIRE(axis.sensed().x_m == ref.state().x_m);
  }
  SECTION("the two-mass model through the same drive reads the chosen side") {
    PlantModelParams m = two_mass();
    m.encoder_side = sim_hal::EncoderSide::load;
    sim_hal::SimAxis two(pp, m, sim_hal::SimDriveParams{});
    REQUIRE(two.axis_plant() != nullptr);
    for (int k = 0; k < 200; ++k) {
      two.drive().command_torque(20.0F);
      two.drive().advance(kTick_s);
    }
    const hal::Feedback fb = two.drive().read_feedback();
    CHECK(fb.position_counts == sim_hal::encoder_counts(two.axis_plant()->sensed().x_m, 1e-6));
    CHECK(fb.position_counts > 1000);
  }
}
