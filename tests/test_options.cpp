// axis-sim's parameter names: flags, parameter files, and their errors.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "options.hpp"
#include "scenario.hpp"

using namespace axis_sim;

namespace {

std::string parse(std::vector<std::string> args, Options& o) {
  std::vector<char*> argv{const_cast<char*>("axis-sim"), const_cast<char*>("run")};
  for (auto& a : args) argv.push_back(a.data());
  return parse_options(static_cast<int>(argv.size()), argv.data(), 2, o);
}

}  // namespace

TEST_CASE("options: every documented parameter can be set by flag and by file", "[options]") {
  Options o;
  REQUIRE(parse({"--J", "3.5", "--fs-pos=14", "--fc", "9", "--compensator", "kubo", "--velocity-window", "4", "--json"},
                o) == "");
  CHECK(o.cfg.plant.J_kg == 3.5);
  CHECK(o.cfg.plant.friction.fs_pos_N == 14.0);
  CHECK(o.cfg.plant.friction.fs_neg_N == 13.0);
  CHECK(o.cfg.plant.friction.fc_pos_N == 9.0);
  CHECK(o.cfg.plant.friction.fc_neg_N == 9.0);
  CHECK(o.cfg.compensator == "kubo");
  CHECK(o.cfg.velocity_window_ticks == 4);
  CHECK(o.json);

  // A file with every parameter as dumped, read back, gives the same configuration; flags override the file.
  SimConfig c;
  c.plant.B_Nspm = 2.5;
  c.fo_neg = 21.0;
  c.control_rate_hz = 2000.0;
  const std::string path = "/tmp/axis_sim_test_params.txt";
  {
    std::ofstream f(path);
    f << "# comment\n" << dump_parameters(c);
  }
  Options o2;
  REQUIRE(parse({"--control-rate", "500", "--params", path}, o2) == "");
  CHECK(o2.cfg.plant.B_Nspm == 2.5);
  CHECK(o2.cfg.fo_neg == 21.0);
  CHECK(o2.cfg.control_rate_hz == 500.0);
  std::remove(path.c_str());
}

TEST_CASE("options: bad names and values are refused with a clear message", "[options]") {
  Options o;
  CHECK(parse({"--no-such-thing", "1"}, o).find("unknown parameter 'no-such-thing'") != std::string::npos);
  CHECK(parse({"--Kp", "abc"}, o).find("Kp: not a finite number") != std::string::npos);
  CHECK(parse({"--Kp", "nan"}, o).find("Kp") != std::string::npos);
  CHECK(parse({"--Kp"}, o).find("needs a value") != std::string::npos);
  CHECK(parse({"--params", "/nonexistent/file"}, o).find("cannot open") != std::string::npos);
  SimConfig c;
  c.plant.friction.fs_pos_N = 5.0;  // below fc
  CHECK(check(c).find("fs-pos") != std::string::npos);
  c = SimConfig{};
  c.compensator = "magic";
  CHECK_FALSE(check(c).empty());
  c = SimConfig{};
  c.plant.max_step_s = 0.01;  // longer than a control period
  CHECK(check(c).find("sim-step") != std::string::npos);
  CHECK(check(SimConfig{}).empty());
}

TEST_CASE("options: a dumped parameter file reproduces the run bit for bit", "[options]") {
  // Fuzzing found the dump keeping 10 significant digits: a file dumped from a run did not reproduce it. Values
  // that 10 digits cannot carry (one ulp off a round number, thirds), dumped, loaded, compared bit for bit, and run.
  SimConfig c;
  c.plant.J_kg = std::nextafter(2.0, 3.0);
  c.plant.B_Nspm = 1.0 / 3.0;
  c.plant.friction.fs_pos_N = std::nextafter(c.plant.friction.fs_pos_N, 100.0);
  c.plant.friction.fc_neg_N = c.plant.friction.fc_neg_N * (1.0 + 3e-12);
  c.kp = 28250.000000123;
  c.fo_pos = 19.5 + 1e-11;
  c.step_m = 1e-3 / 3.0;
  c.duration_s = 1.0;
  const std::string path = "/tmp/axis_sim_test_roundtrip.txt";
  {
    std::ofstream f(path);
    f << dump_parameters(c);
  }
  Options o;
  REQUIRE(parse({"--params", path}, o) == "");
  std::remove(path.c_str());
  CHECK(dump_parameters(o.cfg) == dump_parameters(c));
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  const SimConfig& l = o.cfg;
  const auto& fa = c.plant.friction;
  const auto& fb = l.plant.friction;
  CHECK(same(l.plant.J_kg, c.plant.J_kg));
  CHECK(same(l.plant.B_Nspm, c.plant.B_Nspm));
  CHECK(same(l.plant.Kt, c.plant.Kt));
  CHECK(same(fb.fs_pos_N, fa.fs_pos_N));
  CHECK(same(fb.fs_neg_N, fa.fs_neg_N));
  CHECK(same(fb.fc_pos_N, fa.fc_pos_N));
  CHECK(same(fb.fc_neg_N, fa.fc_neg_N));
  CHECK(same(fb.stribeck_velocity_mps, fa.stribeck_velocity_mps));
  CHECK(same(l.kp, c.kp));
  CHECK(same(l.kd, c.kd));
  CHECK(same(l.fo_pos, c.fo_pos));
  CHECK(same(l.fo_neg, c.fo_neg));
  CHECK(same(l.step_m, c.step_m));
  CHECK(same(l.duration_s, c.duration_s));
  CHECK(same(l.encoder_resolution_m, c.encoder_resolution_m));
  CHECK(same(l.breakaway_ramp_Nps, c.breakaway_ramp_Nps));
  // The run from the file equals the original run exactly.
  const Metrics a = run_case(c);
  const Metrics b = run_case(l);
  CHECK(same(a.overshoot_m, b.overshoot_m));
  CHECK(same(a.final_error_m, b.final_error_m));
  CHECK(same(a.peak_to_peak_m, b.peak_to_peak_m));
  CHECK(a.velocity_reversals == b.velocity_reversals);
  CHECK(a.limit_cycle == b.limit_cycle);
  CHECK(a.settling_time_2pct_s == b.settling_time_2pct_s);
  CHECK(a.settling_time_1count_s == b.settling_time_1count_s);
}

// The same hole as Axis::prepare's (tests/fuzz/fuzz_params): check() validated the delay after to_axis_params had
// raised it to drive-delay-ticks, so a negative --delay-ticks was taken as 0.
TEST_CASE("options: a delay-ticks outside [0, 8] is refused by check", "[options][fuzz]") {
  for (const char* v : {"-1", "9", "-2147483648"}) {
    Options o;
    REQUIRE(parse({"--delay-ticks", v}, o) == "");
    CHECK(check(o.cfg).find("delay-ticks must be in [0, 8]") != std::string::npos);
  }
  Options o;
  REQUIRE(parse({"--delay-ticks", "1"}, o) == "");
  CHECK(check(o.cfg).find("delay-ticks") == std::string::npos);
}

TEST_CASE("options: the plant model, its split and the disturbances (8/10)", "[options][plant]") {
  Options o;
  REQUIRE(parse({"--plant", "two-mass", "--motor-share", "0.25", "--resonance-hz", "120", "--damping-ratio", "0.1",
                 "--encoder-side", "load", "--cogging", "0.5", "--torque-noise", "0.2", "--load-step", "3",
                 "--disturbance-seed", "42"},
                o) == "");
  const sim_hal::PlantModelParams m = plant_model(o.cfg);
  CHECK(m.model == sim_hal::PlantModel::two_mass);
  CHECK(m.encoder_side == sim_hal::EncoderSide::load);
  CHECK(m.two_mass.Jm_kg == Approx(0.5));  // 0.25 of J = 2 kg
  CHECK(m.two_mass.Jl_kg == Approx(1.5));
  CHECK(m.two_mass.Bm_Nspm + m.two_mass.Bl_Nspm == Approx(o.cfg.plant.B_Nspm));
  CHECK(m.two_mass.motor_friction.fs_pos_N + m.two_mass.load_friction.fs_pos_N == Approx(13.0));
  CHECK(m.two_mass.motor_friction.fc_neg_N + m.two_mass.load_friction.fc_neg_N == Approx(10.0));
  CHECK(m.two_mass.resonance_Hz == 120.0);
  CHECK(m.two_mass.damping_ratio == 0.1);
  CHECK(m.disturbances.cogging_N == 0.5);
  CHECK(m.disturbances.torque_noise_N == 0.2);
  CHECK(m.disturbances.load_step_N == 3.0);
  CHECK(m.disturbances.seed == 42);
  CHECK(check(o.cfg).empty());

  // The default is today's rigid plant, exactly (sim_hal runs the same Plant).
  CHECK(sim_hal::is_plain_rigid(plant_model(SimConfig{})));
  // Refused with the parameter's name.
  Options bad;
  REQUIRE(parse({"--plant", "three-mass"}, bad) == "");
  CHECK(check(bad.cfg).find("plant") != std::string::npos);
  Options bad2;
  REQUIRE(parse({"--plant", "two-mass", "--damping-ratio", "1.5"}, bad2) == "");
  CHECK_FALSE(check(bad2.cfg).empty());
  Options bad3;
  REQUIRE(parse({"--encoder-side", "middle"}, bad3) == "");
  CHECK(check(bad3.cfg).find("encoder-side") != std::string::npos);
}

TEST_CASE("options: a stiff two-mass plant settles as the rigid one does", "[options][plant]") {
  SimConfig rigid;
  rigid.compensator = "proposed-sampled";
  rigid.step_m = 1e-3;
  SimConfig stiff = rigid;
  stiff.plant_model = "two-mass";
  stiff.resonance_hz = 1000.0;  // far above the loop (~20 Hz), within the internal step's limit
  stiff.damping_ratio = 0.2;
  const Metrics a = run_case(rigid), b = run_case(stiff);
  INFO("rigid final " << a.final_error_m << " stiff final " << b.final_error_m);
  CHECK(std::fabs(b.final_error_m) <= 1e-6);
  CHECK_FALSE(b.limit_cycle);
  REQUIRE(a.settling_time_1count_s.has_value());
  REQUIRE(b.settling_time_1count_s.has_value());
  CHECK(*b.settling_time_1count_s == Approx(*a.settling_time_1count_s).margin(0.05));
}
