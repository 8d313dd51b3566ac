// The friction identification (firmware/axis/identification.hpp) against the simulated plant: accuracy, the
// recommendation, and its safety limits. The limits that need no plant (leaving the window, a faulted axis, bad
// configurations): tests/firmware/test_identification_safety.cpp.
#include <catch2/catch.hpp>
#include <cmath>

#include "firmware/axis/axis.hpp"
#include "identify.hpp"
#include "scenario.hpp"
#include "sim_hal/sim_drive.hpp"

using namespace firmware::axis;
using axis_sim::SimConfig;

namespace {

SimConfig plant_with(double fs_pos, double fs_neg, double fc_pos, double fc_neg, double vs) {
  SimConfig c;
  auto& f = c.plant.friction;
  f.fs_pos_N = fs_pos;
  f.fs_neg_N = fs_neg;
  f.fc_pos_N = fc_pos;
  f.fc_neg_N = fc_neg;
  f.stribeck_velocity_mps = vs;
  return c;
}

// 8/10's target for the friction: fs and fc within 5 % per direction.
void check_friction_target(const axis_sim::IdentifyErrors& e) {
  CHECK(std::fabs(e.fs_pos) < 5.0);
  CHECK(std::fabs(e.fs_neg) < 5.0);
  CHECK(std::fabs(e.fc_pos) < 5.0);
  CHECK(std::fabs(e.fc_neg) < 5.0);
}

// The simulated drive with injectable feedback faults, and an axis on it, stepped one tick at a time.
struct Rig {
  struct FaultyDrive final : hal::Drive {
    sim_hal::SimDrive& inner;
    bool fail = false;
    explicit FaultyDrive(sim_hal::SimDrive& d) : inner(d) {}
    hal::Feedback read_feedback() noexcept override {
      hal::Feedback fb = inner.read_feedback();
      if (fail) fb.valid = false;
      return fb;
    }
    void command_torque(float c) noexcept override { inner.command_torque(c); }
  };

  sim_hal::Plant plant;
  sim_hal::SimDrive sim;
  FaultyDrive drive;
  Axis axis;

  explicit Rig(const SimConfig& c = SimConfig{})
      : plant(c.plant), sim(plant, {c.encoder_resolution_m, c.torque_limit, false}), drive(sim), axis(drive) {
    REQUIRE(axis.configure(axis_sim::to_axis_params(c)) == ParamError::ok);
  }
  void tick() {
    axis.tick();
    sim.advance(1e-3);
  }
};

}  // namespace

TEST_CASE("identification: fs and fc within 5 %, B within 10 %, on symmetric and asymmetric plants",
          "[identification]") {
  const SimConfig sets[] = {plant_with(13.0, 13.0, 10.0, 10.0, 1e-3),    // the paper's plant
                            plant_with(13.0, 11.7, 10.0, 9.0, 1e-2),     // -x scaled by 0.9, slow Stribeck decay
                            plant_with(15.6, 15.6, 8.0, 8.8, 1e-2),      // largest fs - fc, -x fc by 1.1
                            plant_with(10.4, 11.44, 10.0, 11.0, 1e-3),   // fs just above fc, -x by 1.1
                            plant_with(14.3, 12.87, 12.0, 10.8, 1e-2)};  // large fc, -x by 0.9
  for (const SimConfig& c : sets) {
    const auto& f = c.plant.friction;
    CAPTURE(f.fs_pos_N, f.fs_neg_N, f.fc_pos_N, f.fc_neg_N, f.stribeck_velocity_mps);
    const IdentificationConfig id;
    const axis_sim::IdentifyRun run = axis_sim::run_identification(c, id);
    const IdentificationResult& r = run.result;
    REQUIRE(r.status == IdentStatus::done);
    const axis_sim::IdentifyErrors e = axis_sim::identify_errors(c.plant, r);
    check_friction_target(e);
    CHECK(std::fabs(e.B_pos) < 10.0);
    CHECK(std::fabs(e.B_neg) < 10.0);
    CHECK(std::fabs(e.B) < 10.0);
    CHECK(std::fabs(e.J) < 1.0);
    // What the margins rest on (identification.hpp): fs within 0.5 %, fc within 0.2 % on these plants.
    CHECK(std::fabs(e.fs_pos) < 0.5);
    CHECK(std::fabs(e.fs_neg) < 0.5);
    CHECK(std::fabs(e.fc_pos) < 0.2);
    CHECK(std::fabs(e.fc_neg) < 0.2);

    // The recommendation satisfies Eqs. (5)/(6) against the true plant, with the margin less the 0.5 % error.
    CHECK(r.eq5_eq6_hold);
    CHECK(axis_sim::recommendation_holds(c.plant, r));
    const double mo = 1.0 + static_cast<double>(id.margin_o);
    const double mu = 1.0 - static_cast<double>(id.margin_u);
    CHECK(r.fo_pos_N >= mo * f.fs_pos_N * 0.995);
    CHECK(r.fo_neg_N >= mo * f.fs_neg_N * 0.995);
    CHECK(r.fu_pos_N <= mu * f.fc_pos_N * 1.005);
    CHECK(r.fu_neg_N <= mu * f.fc_neg_N * 1.005);
    CHECK(r.fu_pos_N > 0.0F);
    CHECK(r.fu_neg_N > 0.0F);

    // Inside the window, and back near the start.
    CHECK(run.travel_max_m < static_cast<double>(id.travel_window_m));
    CHECK(run.travel_min_m > -static_cast<double>(id.travel_window_m));
    CHECK(run.duration_s < 25.0);
  }
}

TEST_CASE("identification: the recommendation passes the benchmark's steps wherever the paper's 19.5/5 does",
          "[identification]") {
  for (const SimConfig& plant : {plant_with(13.0, 13.0, 10.0, 10.0, 1e-3), plant_with(15.6, 14.04, 8.0, 8.0, 1e-2)}) {
    const auto run = axis_sim::run_identification(plant, IdentificationConfig{});
    REQUIRE(run.result.status == IdentStatus::done);
    for (double step_m : {1e-4, -3e-4, 1e-3, -1e-3, 1e-2, -2e-2}) {
      CAPTURE(plant.plant.friction.fs_pos_N, step_m);
      SimConfig c = plant;
      c.compensator = "proposed-sampled";
      c.step_m = step_m;
      const auto pass = [&](double fo_pos, double fo_neg, double fu_pos, double fu_neg) {
        c.fo_pos = fo_pos;
        c.fo_neg = fo_neg;
        c.fu_pos = fu_pos;
        c.fu_neg = fu_neg;
        const axis_sim::Metrics m = axis_sim::run_case(c);
        return std::fabs(m.final_error_m) <= c.encoder_resolution_m && !m.limit_cycle;  // the sweep's verdict
      };
      const IdentificationResult& r = run.result;
      if (pass(19.5, 19.5, 5.0, 5.0)) CHECK(pass(r.fo_pos_N, r.fo_neg_N, r.fu_pos_N, r.fu_neg_N));
    }
  }
}

TEST_CASE("identification: progress rises through the phases in order and the axis ends disabled at rest",
          "[identification]") {
  Rig rig;
  REQUIRE(rig.axis.start_identification(IdentificationConfig{}));
  CHECK(rig.axis.state() == AxisState::identifying);
  float progress = 0.0F;
  auto phase = IdentPhase::breakaway_pos;
  int ticks = 0;
  while (rig.axis.state() == AxisState::identifying && ticks < 30000) {
    rig.tick();
    ++ticks;
    const IdentificationResult& r = rig.axis.identification();
    REQUIRE(r.progress >= progress);
    REQUIRE(r.progress <= 1.0F);
    // Break-away ramps and sliding segments alternate; otherwise the phases only move forward.
    const bool alternating = (phase == IdentPhase::sliding_neg && r.phase == IdentPhase::sliding_pos) ||
                             (phase == IdentPhase::breakaway_neg && r.phase == IdentPhase::breakaway_pos);
    REQUIRE((r.phase >= phase || alternating));
    progress = r.progress;
    phase = r.phase;
  }
  const IdentificationResult& r = rig.axis.identification();
  CHECK(r.status == IdentStatus::done);
  CHECK(r.progress == 1.0F);
  CHECK(r.phase == IdentPhase::finished);
  CHECK(rig.axis.state() == AxisState::disabled);
  CHECK(rig.sim.command() == 0.0);
  CHECK(rig.plant.state().motion == sim_hal::Motion::stuck);
  CHECK(std::fabs(rig.plant.state().x_m) < 2e-3);  // returned to about the start
}

TEST_CASE("identification: a travel window too small aborts, and the position never leaves the window",
          "[identification]") {
  // The gate (identification.cpp) of a +-12 mm window is 4.4 mm, short of 0.2 s at 60 mm/s; +-20 mm gives 20.4 mm.
  for (float window_m : {0.005F, 0.012F, 0.02F}) {
    CAPTURE(window_m);
    IdentificationConfig id;
    id.travel_window_m = window_m;
    double worst = 0.0;
    const auto run = axis_sim::run_identification(
        SimConfig{}, id,
        [&](const sim_hal::PlantState& p, const Axis&, double) { worst = std::max(worst, std::fabs(p.x_m)); });
    if (window_m < 0.02F) {
      CHECK(run.result.status == IdentStatus::aborted);
      CHECK(run.result.reason == IdentAbort::window_too_small);
      CHECK(worst == 0.0);  // refused before anything moved
    } else {
      CHECK(run.result.status == IdentStatus::done);
      CHECK(worst < static_cast<double>(window_m) - static_cast<double>(id.brake_margin_m));
    }
  }
  // A window that fits the default speeds but not a faster one: refused at the start, before anything moves.
  IdentificationConfig id;
  id.speeds_mps[1] = 0.2F;
  Rig rig;
  CHECK_FALSE(rig.axis.start_identification(id));
  CHECK(rig.axis.identification().reason == IdentAbort::window_too_small);
  CHECK(rig.axis.state() == AxisState::disabled);
}

TEST_CASE("identification: a feedback fault aborts it, faults the axis and commands 0", "[identification]") {
  Rig rig;
  REQUIRE(rig.axis.start_identification(IdentificationConfig{}));
  for (int k = 0; k < 6000; ++k) rig.tick();  // into the segments: moving under a large command
  REQUIRE(rig.axis.state() == AxisState::identifying);
  REQUIRE(rig.sim.command() != 0.0);
  rig.drive.fail = true;
  rig.tick();
  CHECK(rig.axis.state() == AxisState::fault);
  CHECK(rig.axis.fault() == Fault::feedback_invalid);
  CHECK(rig.axis.identification().status == IdentStatus::aborted);
  CHECK(rig.axis.identification().reason == IdentAbort::feedback_invalid);
  CHECK(rig.sim.command() == 0.0);
  rig.drive.fail = false;
  for (int k = 0; k < 100; ++k) {
    rig.tick();
    CHECK(rig.sim.command() == 0.0);
  }
}

TEST_CASE("identification: abort on command, disable and enable end it at once with command 0", "[identification]") {
  for (int how = 0; how < 3; ++how) {
    CAPTURE(how);
    Rig rig;
    REQUIRE(rig.axis.start_identification(IdentificationConfig{}));
    for (int k = 0; k < 2000; ++k) rig.tick();  // on the first ramp
    REQUIRE(rig.sim.command() > 0.0);
    if (how == 0) rig.axis.abort_identification();
    if (how == 1) rig.axis.disable();
    if (how == 2) rig.axis.enable();
    CHECK(rig.sim.command() == 0.0);
    CHECK(rig.axis.identification().status == IdentStatus::aborted);
    CHECK(rig.axis.identification().reason == IdentAbort::commanded);
    CHECK(rig.axis.state() == (how == 2 ? AxisState::enabled : AxisState::disabled));
    if (how < 2) {
      for (int k = 0; k < 50; ++k) {
        rig.tick();
        CHECK(rig.sim.command() == 0.0);
      }
    }
  }
}

TEST_CASE("identification: the command never exceeds the configured maximum or the torque limit", "[identification]") {
  struct Case {
    float max_command;
    double torque_limit;
    IdentStatus status;
  };
  // 14: enough for every phase; 20 capped by a 12 N torque limit: below fs, no break-away; 11: the same.
  for (const Case k : {Case{14.0F, 100.0, IdentStatus::done}, Case{20.0F, 12.0, IdentStatus::aborted},
                       Case{11.0F, 100.0, IdentStatus::aborted}}) {
    CAPTURE(k.max_command, k.torque_limit);
    SimConfig c;
    c.torque_limit = k.torque_limit;
    IdentificationConfig id;
    id.max_command = k.max_command;
    const double lim = std::min(static_cast<double>(k.max_command), k.torque_limit);
    bool within = true;
    const auto run =
        axis_sim::run_identification(c, id, [&](const sim_hal::PlantState&, const Axis& a, double command) {
          within = within && std::fabs(command) <= lim && std::fabs(a.telemetry().law.u_c) <= lim;
        });
    CHECK(within);
    CHECK(run.max_abs_command <= lim);
    CHECK(run.result.status == k.status);
    if (k.status == IdentStatus::aborted) CHECK(run.result.reason == IdentAbort::no_breakaway);
  }

  // A torque limit below (1 + margin_o) * fs caps the recommended f_o, and the result says Eqs. (5)/(6) with the
  // margin do not hold.
  SimConfig c;
  c.torque_limit = 15.0;
  const auto run = axis_sim::run_identification(c, IdentificationConfig{});
  REQUIRE(run.result.status == IdentStatus::done);
  CHECK(run.result.fo_pos_N == 15.0F);
  CHECK(run.result.fo_neg_N == 15.0F);
  CHECK_FALSE(run.result.eq5_eq6_hold);
}

namespace {

// |measured - truth| <= half-width, per quantity, in command units (Kt = 1 here).
struct Covered {
  bool fs_pos, fs_neg, fc_pos, fc_neg, B, J;
};
Covered covered(const sim_hal::PlantParams& p, const IdentificationResult& r) {
  const auto in = [](double measured, double truth, double half) { return std::fabs(measured - truth) <= half; };
  const auto& f = p.friction;
  return {in(r.fs_pos_N, f.fs_pos_N, r.fs_pos_ci_N), in(r.fs_neg_N, f.fs_neg_N, r.fs_neg_ci_N),
          in(r.fc_pos_N, f.fc_pos_N, r.fc_pos_ci_N), in(r.fc_neg_N, f.fc_neg_N, r.fc_neg_ci_N),
          in(r.B_Nspm, p.B_Nspm, r.B_ci_Nspm),       in(r.J_kg, p.J_kg, r.J_ci_kg)};
}

}  // namespace

TEST_CASE("identification: J by least squares, and every interval covers the truth on the paper's plant",
          "[identification]") {
  const SimConfig c;
  const auto run = axis_sim::run_identification(c, IdentificationConfig{});
  const IdentificationResult& r = run.result;
  REQUIRE(r.status == IdentStatus::done);
  CHECK(std::fabs(r.J_kg - 2.0F) < 0.02F);
  const Covered k = covered(c.plant, r);
  CHECK(k.fs_pos);
  CHECK(k.fs_neg);
  CHECK(k.fc_pos);
  CHECK(k.fc_neg);
  CHECK(k.B);
  CHECK(k.J);
  // The intervals are informative: well inside the targets on a noise-free plant.
  CHECK(r.fc_pos_ci_N < 0.05F * r.fc_pos_N);
  CHECK(r.J_ci_kg < 0.05F * r.J_kg);
  CHECK(r.breakaways_pos == 3);
  CHECK(r.breakaways_neg == 3);
  CHECK(r.ls_rows > 100);
  CHECK(r.ls_batches >= 3);
}

TEST_CASE(
    "identification: with cogging, torque noise and a load force, J and fc within target and the intervals "
    "cover the truth",
    "[identification]") {
  // 30 of --benchmark-random's plants (docs/compensation.md measures 200): deterministic, seeded.
  SimConfig base;
  base.disturbances.cogging_N = 0.2;
  base.disturbances.torque_noise_N = 0.05;
  base.disturbances.load_random_N = 0.2;
  base.disturbances.load_random_bandwidth_Hz = 1.0;
  const auto plants = axis_sim::random_plants(base, 30, 7);
  int n = 0, fs = 0, fc = 0, J = 0;
  for (const SimConfig& c : plants) {
    const auto run = axis_sim::run_identification(c, IdentificationConfig{});
    const IdentificationResult& r = run.result;
    CAPTURE(c.plant.J_kg, c.plant.B_Nspm, c.plant.friction.fs_pos_N, c.plant.friction.fc_pos_N);
    REQUIRE(r.status == IdentStatus::done);
    const axis_sim::IdentifyErrors e = axis_sim::identify_errors(c.plant, r);
    check_friction_target(e);
    CHECK(std::fabs(e.J) < 10.0);
    const Covered k = covered(c.plant, r);
    ++n;
    fs += (k.fs_pos ? 1 : 0) + (k.fs_neg ? 1 : 0);
    fc += (k.fc_pos ? 1 : 0) + (k.fc_neg ? 1 : 0);
    J += k.J ? 1 : 0;
  }
  // At least 90 % here (95 % is the target over 200 plants); a narrower interval would show at once.
  CHECK(fs >= 54);
  CHECK(fc >= 54);
  CHECK(J >= 27);
}

TEST_CASE("identification: the resonance probe finds the two-mass mode on either side, and none on a rigid axis",
          "[identification]") {
  IdentificationConfig id;
  id.resonance_tone_N = 0.05F;
  for (const char* side : {"motor", "load"}) {
    CAPTURE(side);
    SimConfig c;
    c.plant_model = "two-mass";
    c.resonance_hz = 60.0;
    c.encoder_side = side;
    c.kp = 7000.0;  // gains the certificate passes on this plant (docs/compensation.md)
    c.kd = 150.0;
    c.stability_check = 0;
    const auto run = axis_sim::run_identification(c, id);
    const IdentificationResult& r = run.result;
    REQUIRE(r.status == IdentStatus::done);
    REQUIRE(r.resonance_found);
    CHECK(std::fabs(r.resonance_Hz - 60.0F) < 3.0F);
    CHECK(std::fabs(r.resonance_Hz - 60.0F) <= r.resonance_ci_Hz);
    CHECK(std::fabs(r.resonance_damping - 0.05F) < 0.02F);
    CHECK(r.resonance_found_in >= 3);
  }
  const auto rigid = axis_sim::run_identification(SimConfig{}, id);
  REQUIRE(rigid.result.status == IdentStatus::done);
  CHECK_FALSE(rigid.result.resonance_found);
  CHECK(rigid.result.resonance_periods >= 3);
}
