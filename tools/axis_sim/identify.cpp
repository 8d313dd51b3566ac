#include "identify.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "json_out.hpp"
#include "options.hpp"
#include "python_script.hpp"
#include "scenario.hpp"
#include "sim_hal/sim_axis.hpp"
#include "sim_hal/sim_drive.hpp"
#include "sweep_grid.hpp"
#include "sweep_run.hpp"
#include "sweep_stats.hpp"

namespace axis_sim {

using firmware::axis::IdentificationConfig;
using firmware::axis::IdentificationResult;
using firmware::axis::IdentStatus;
using tools_common::Json;
using tools_common::json_number;

IdentifyRun run_identification(const SimConfig& cfg, const IdentificationConfig& id, const TickObserver& observe,
                               double max_s) {
  if (const std::string err = check(cfg); !err.empty()) throw std::invalid_argument(err);
  const bool ideal = cfg.sensor == "ideal";
  sim_hal::SimDriveParams dp;
  dp.metres_per_count = ideal ? cfg.ideal_resolution_m : cfg.encoder_resolution_m;
  dp.torque_limit = cfg.torque_limit;
  dp.report_velocity = ideal;
  dp.delay_ticks = cfg.drive_delay_ticks;
  dp.rated_torque_milli = static_cast<std::uint32_t>(cfg.drive_rated_torque_mN);
  // The plant of --plant and the disturbances (the default is the rigid Plant, exactly as before).
  sim_hal::SimAxis sim(cfg.plant, plant_model(cfg), dp);
  sim_hal::SimDrive& drive = sim.drive();
  const auto truth = [&] {
    if (const sim_hal::Plant* p = sim.rigid_plant()) return p->state();
    return sim.axis_plant()->motor();
  };
  firmware::axis::Axis axis(drive);
  if (axis.configure(to_axis_params(cfg)) != firmware::axis::ParamError::ok) {
    throw std::invalid_argument("firmware refused the parameters");
  }

  IdentifyRun run;
  const double dt = 1.0 / cfg.control_rate_hz;
  const double x0 = truth().x_m;
  const auto n_max = static_cast<long>(std::ceil(max_s * cfg.control_rate_hz));
  axis.start_identification(id);
  long k = 0;
  for (; k < n_max && axis.state() == firmware::axis::AxisState::identifying; ++k) {
    const sim_hal::PlantState t = truth();
    const double x = t.x_m - x0;
    run.travel_min_m = std::min(run.travel_min_m, x);
    run.travel_max_m = std::max(run.travel_max_m, x);
    axis.tick();
    run.max_abs_command = std::max(run.max_abs_command, std::fabs(drive.command()));
    if (observe) observe(t, axis, drive.command());
    drive.advance(dt);
  }
  if (axis.state() == firmware::axis::AxisState::identifying) axis.abort_identification();  // out of time
  run.result = axis.identification();
  run.duration_s = static_cast<double>(run.result.ticks) * dt;
  return run;
}

namespace {

double pct(double measured, double truth) { return 100.0 * (measured - truth) / truth; }

}  // namespace

IdentifyErrors identify_errors(const sim_hal::PlantParams& p, const IdentificationResult& r) {
  const auto& f = p.friction;
  const double kt = p.Kt;
  return {pct(r.fs_pos_N, f.fs_pos_N / kt), pct(r.fs_neg_N, f.fs_neg_N / kt), pct(r.fc_pos_N, f.fc_pos_N / kt),
          pct(r.fc_neg_N, f.fc_neg_N / kt), pct(r.B_pos_Nspm, p.B_Nspm / kt), pct(r.B_neg_Nspm, p.B_Nspm / kt),
          pct(r.B_Nspm, p.B_Nspm / kt),     pct(r.J_kg, p.J_kg / kt)};
}

bool recommendation_holds(const sim_hal::PlantParams& p, const IdentificationResult& r) {
  const auto& f = p.friction;
  const double kt = p.Kt;
  return r.status == IdentStatus::done && r.fo_pos_N * kt >= f.fs_pos_N && r.fo_neg_N * kt >= f.fs_neg_N &&
         r.fu_pos_N * kt <= f.fc_pos_N && r.fu_neg_N * kt <= f.fc_neg_N;
}

std::vector<sim_hal::PlantParams> benchmark_plants(const sim_hal::PlantParams& base) {
  const GridSpec g;
  std::vector<sim_hal::PlantParams> out;
  for (const FrictionSet& s : friction_sets(g)) {
    for (double vs : g.stribeck_mps) {
      sim_hal::PlantParams p = base;
      p.friction.fs_pos_N = s.fs_pos_N;
      p.friction.fs_neg_N = s.fs_neg_N;
      p.friction.fc_pos_N = s.fc_pos_N;
      p.friction.fc_neg_N = s.fc_neg_N;
      p.friction.stribeck_velocity_mps = vs;
      out.push_back(p);
    }
  }
  return out;
}

// Random plants around cfg's: the mass, the damping, the friction per direction and its Stribeck velocity, the
// cogging period and the disturbances' seed drawn per plant; the disturbance amplitudes are cfg's (--cogging,
// --torque-noise, --load-random, ...).
std::vector<SimConfig> random_plants(const SimConfig& cfg, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const auto uni = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  const auto log_uni = [&](double lo, double hi) { return std::exp(uni(std::log(lo), std::log(hi))); };
  std::vector<SimConfig> out;
  for (int i = 0; i < n; ++i) {
    SimConfig c = cfg;
    auto& p = c.plant;
    p.J_kg = uni(1.5, 3.0);
    p.B_Nspm = log_uni(0.5, 5.0);
    auto& f = p.friction;
    f.fc_pos_N = uni(5.0, 10.0);
    f.fs_pos_N = f.fc_pos_N * uni(1.1, 2.3);
    const double neg = uni(0.85, 1.15);
    f.fc_neg_N = f.fc_pos_N * neg;
    f.fs_neg_N = f.fs_pos_N * neg;
    f.stribeck_velocity_mps = log_uni(1e-3, 1e-2);
    c.disturbances.cogging_period_m = uni(0.5e-3, 2e-3);
    if (c.plant_model == "two-mass") {  // the mode too, and the encoder on either side
      c.resonance_hz = log_uni(30.0, 120.0);
      c.damping_ratio = uni(0.02, 0.1);
      c.encoder_side = i % 2 == 0 ? "motor" : "load";
    }
    c.disturbances.seed = seed * 1000003ULL + static_cast<std::uint64_t>(i) + 1;
    out.push_back(c);
  }
  return out;
}

namespace {

void print_help() {
  const IdentificationConfig d;
  std::printf(
      "usage: axis-sim identify [OPTIONS]\n"
      "\n"
      "Runs the firmware's friction identification against the simulated plant: a slow torque ramp from rest in\n"
      "each direction (break-away force fs), then constant-velocity segments back and forth inside the travel\n"
      "window (Coulomb friction fc and viscous damping B per direction, from a line fit F = fc + B*v). Prints the\n"
      "measured against the plant's true values, the recommended f_o = (1 + margin-o)*fs and\n"
      "f_u = (1 - margin-u)*fc per direction (Eqs. 5 and 6 with that margin), the duration and the travel.\n"
      "Forces are in command units (N with Kt = 1).\n"
      "\n"
      "identification options:\n"
      "  --window M            travel half-width around the start position [default %g]\n"
      "  --brake-margin M      segments turn 2x this inside the window; abort within this of its edge [%g]\n"
      "  --ramp-rate N/s       break-away torque ramp [default %g]\n"
      "  --threshold COUNTS    motion seen when the position moved this far during a ramp [default %d]\n"
      "  --lag S               expected break-away-to-detection lag, subtracted as ramp-rate*lag [default %g]\n"
      "  --speeds LIST         segment speeds, m/s, comma separated, 2 to 4 distinct [default %g,%g]\n"
      "  --repeats N           segments per speed and direction, 1 or 2 [default %d]\n"
      "  --breakaways N        break-away ramps per direction, 1 to 4 (fs is their mean) [default %d]\n"
      "  --ls-window TICKS     ticks per row of the least-squares fit of J, B, fc [default %d]\n"
      "  --ls-min-speed X      rows only while faster than X times the segment's speed [default %g]\n"
      "  --resonance-tone N    the resonance probe: more segments at the fastest speed with a multisine force (32\n"
      "                        harmonics of 5 Hz, 15..250 Hz, the lowest N newtons, the others in proportion to\n"
      "                        frequency); prints the mode's frequency and damping with their 95 %% intervals.\n"
      "                        0: off [default]\n"
      "  --resonance-segments N  the probe's segments, back and forth: 2, 4, 6 or 8 [default %d]; a period in which\n"
      "                        the encoder side stopped sliding lowers the multisine by 0.7 for the next ones\n"
      "  --velocity-loop-scale X  the segments' velocity loop: Kp_v = X*Kd, Ki_v = X^2*Kp [default %g]\n"
      "  --accel M/S2          reference acceleration of a segment [default %g]\n"
      "  --settle S            time within %g %% of the speed before averaging [default %g]\n"
      "  --max-command N       |command| limit during identification (and the torque limit) [default %g]\n"
      "  --margin-o X          f_o = (1 + X)*fs [default %g]\n"
      "  --margin-u X          f_u = (1 - X)*fc [default %g]\n"
      "  --benchmark-sets      run over the robustness benchmark's plants (fs, fc in {0.8 .. 1.2} x 13 N / 10 N,\n"
      "                        fs > fc, -x scaled by 1, 0.9, 1.1 and clipped to +-20 %%, Stribeck velocity 1e-3 and\n"
      "                        1e-2 m/s) and report the worst %% error per quantity against the target (fs and fc\n"
      "                        within 5 %%, B within 10 %%); exit status 1 if missed or a run aborted\n"
      "  --benchmark-random N  run over N random plants (J 1.5..3 kg, B 0.5..5 N*s/m, fc+ 5..10 N, fs/fc 1.1..2.3,\n"
      "                        -x scaled by 0.85..1.15, vs 1e-3..1e-2 m/s, cogging period 0.5..2 mm, each its own\n"
      "                        disturbance seed) with the disturbance amplitudes given (--cogging, --torque-noise,\n"
      "                        --load-random, ...): worst and 95th percentile |error|, median 95 %% interval and\n"
      "                        how often the interval covers the truth, per quantity; exit status 1 if a target is\n"
      "                        missed (|error| within 5 %% for fs, fc, 10 %% for B, J; coverage at least 95 %%)\n"
      "  --benchmark-csv FILE  with --benchmark-random: one CSV row per plant (its truth, status, reason, the "
      "measured\n"
      "                        fs+, fc+, J, the resonance with their 95 %% intervals) for a plot or a closer look\n"
      "  --benchmark-seed S    the random plants' seed [default 1]; with --plant two-mass the resonance (30..120 Hz),\n"
      "                        its damping ratio (0.02..0.1) and the encoder side (alternately) are drawn too\n"
      "  --check-steps         also run the benchmark's 12 steps (axis-sim sweep) on the identified plant(s) with\n"
      "                        the recommended f_o, f_u and with the paper's 19.5/5, compensators proposed and\n"
      "                        proposed-sampled, and compare the verdicts (table output only)\n"
      "  --json                one JSON object: status, reason, true_*, measured_*, error_pct_* (fs_pos_N, fs_neg_N,\n"
      "                        fc_pos_N, fc_neg_N, B_pos_Nspm, B_neg_Nspm, B_Nspm, J_kg), ci95_* (95 %% interval\n"
      "                        half-widths), recommended_fo_pos_N, _fo_neg_N, with --resonance-tone\n"
      "                        resonance_found, resonance_Hz, ci95_resonance_Hz, resonance_damping_ratio,\n"
      "                        ci95_resonance_damping_ratio, resonance_periods, resonance_periods_found,\n"
      "                        _fu_pos_N, _fu_neg_N, margin_o, margin_u, eq5_eq6_hold (with the margins, measured\n"
      "                        values), eq5_eq6_hold_true_plant, duration_s, travel_min_m, travel_max_m; with\n"
      "                        --benchmark-sets: sets, aborted, recommendation_holds, worst_error_pct_*, target_met,\n"
      "                        max_duration_s, max_travel_m; with --benchmark-random: plants, aborted, seed,\n"
      "                        quantities.NAME.{worst_error_pct, p95_error_pct, median_ci95_pct, coverage_pct,\n"
      "                        target_pct, met}, with --plant two-mass and --resonance-tone resonance.{found,\n"
      "                        found_pct, worst_error_pct, p95_error_pct, median_ci95_pct, coverage_pct,\n"
      "                        damping_worst_error, damping_coverage_pct, met}, target_met, max_duration_s\n"
      "\n"
      "The plant, sensor and drive parameters of axis-sim run apply (axis-sim --help), e.g. --fs-pos, --fc-neg,\n"
      "--stribeck-velocity, --B, --J, --encoder-resolution, --torque-limit, --control-rate, --Kp and --Kd (the\n"
      "velocity loop of the segments is the axis's PD loop slowed by 2: Kp_v = Kd/2, Ki_v = Kp/4, so it needs gains\n"
      "tuned to the mass).\n"
      "\n"
      "exit status: 0 done, 2 bad usage or parameters, 1 the identification aborted (or missed the target).\n",
      static_cast<double>(d.travel_window_m), static_cast<double>(d.brake_margin_m),
      static_cast<double>(d.ramp_rate_Nps), d.motion_threshold_counts, static_cast<double>(d.breakaway_lag_s),
      static_cast<double>(d.speeds_mps[0]), static_cast<double>(d.speeds_mps[1]), d.repeats, d.breakaway_repeats,
      d.ls_window_ticks, static_cast<double>(d.ls_min_speed_fraction), d.resonance_segments,
      static_cast<double>(d.velocity_loop_scale), static_cast<double>(d.accel_mps2),
      100.0 * static_cast<double>(d.settle_band), static_cast<double>(d.settle_time_s),
      static_cast<double>(d.max_command), static_cast<double>(d.margin_o), static_cast<double>(d.margin_u));
}

bool parse_number(const std::string& s, double& out) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && std::isfinite(out);
}

struct IdentifyOptions {
  IdentificationConfig id;
  bool benchmark = false;
  bool check_steps = false;
  int random_plants = 0;  // --benchmark-random N
  std::uint64_t random_seed = 1;
  std::string csv_path;  // --benchmark-csv FILE: one row per random plant
};

// Takes the identification's own flags out of argv (into id) and leaves the rest for parse_options.
std::string take_identify_flags(int argc, char** argv, IdentifyOptions& o, std::vector<char*>& rest) {
  for (int i = 2; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--benchmark-sets" || a == "--check-steps") {
      (a == "--check-steps" ? o.check_steps : o.benchmark) = true;
      continue;
    }
    std::string name = a;
    std::string value;
    bool has_value = false;
    if (auto eq = a.find('='); eq != std::string::npos) {
      name = a.substr(0, eq);
      value = a.substr(eq + 1);
      has_value = true;
    }
    static const char* const kOwn[] = {"--window",
                                       "--brake-margin",
                                       "--ramp-rate",
                                       "--threshold",
                                       "--lag",
                                       "--speeds",
                                       "--repeats",
                                       "--accel",
                                       "--settle",
                                       "--max-command",
                                       "--margin-o",
                                       "--margin-u",
                                       "--breakaways",
                                       "--ls-window",
                                       "--ls-min-speed",
                                       "--benchmark-random",
                                       "--benchmark-seed",
                                       "--resonance-tone",
                                       "--resonance-segments",
                                       "--velocity-loop-scale",
                                       "--benchmark-csv"};
    if (std::find_if(std::begin(kOwn), std::end(kOwn), [&](const char* k) { return name == k; }) == std::end(kOwn)) {
      rest.push_back(argv[i]);
      continue;
    }
    if (!has_value) {
      if (i + 1 >= argc) return "option " + name + " needs a value";
      value = argv[++i];
    }
    auto& id = o.id;
    if (name == "--benchmark-csv") {
      if (value.empty()) return "--benchmark-csv needs a file name";
      o.csv_path = value;
      continue;
    }
    if (name == "--speeds") {
      id.speed_count = 0;
      std::stringstream ss(value);
      std::string item;
      while (std::getline(ss, item, ',')) {
        double v = 0;
        if (!parse_number(item, v)) return "--speeds: not a number: '" + item + "'";
        if (id.speed_count >= IdentificationConfig::kMaxSpeeds) return "--speeds: at most 4 speeds";
        id.speeds_mps[static_cast<std::size_t>(id.speed_count++)] = static_cast<float>(v);
      }
      continue;
    }
    double x = 0;
    if (!parse_number(value, x)) return name + ": not a finite number: '" + value + "'";
    const auto f = static_cast<float>(x);
    if (name == "--window") id.travel_window_m = f;
    if (name == "--brake-margin") id.brake_margin_m = f;
    if (name == "--ramp-rate") id.ramp_rate_Nps = f;
    if (name == "--lag") id.breakaway_lag_s = f;
    if (name == "--accel") id.accel_mps2 = f;
    if (name == "--settle") id.settle_time_s = f;
    if (name == "--max-command") id.max_command = f;
    if (name == "--margin-o") id.margin_o = f;
    if (name == "--margin-u") id.margin_u = f;
    if (name == "--ls-min-speed") id.ls_min_speed_fraction = f;
    if (name == "--resonance-tone") id.resonance_tone_N = f;
    if (name == "--velocity-loop-scale") id.velocity_loop_scale = f;
    if (name == "--threshold" || name == "--repeats" || name == "--breakaways" || name == "--ls-window" ||
        name == "--benchmark-random" || name == "--benchmark-seed" || name == "--resonance-segments") {
      if (x != std::floor(x) || std::fabs(x) > 1e6) return name + ": not an integer: '" + value + "'";
      const int n = static_cast<int>(x);
      if (name == "--threshold") id.motion_threshold_counts = n;
      if (name == "--repeats") id.repeats = n;
      if (name == "--breakaways") id.breakaway_repeats = n;
      if (name == "--resonance-segments") id.resonance_segments = n;
      if (name == "--ls-window") id.ls_window_ticks = n;
      if (name == "--benchmark-random") {
        if (n < 1) return "--benchmark-random: at least 1 plant";
        o.random_plants = n;
      }
      if (name == "--benchmark-seed") {
        if (n < 0) return "--benchmark-seed: not negative";
        o.random_seed = static_cast<std::uint64_t>(n);
      }
    }
  }
  return {};
}

struct Quantity {
  const char* name;
  const char* unit;
  double truth, measured, error_pct;
  double ci = 0.0;  // the 95 % confidence half-width (0: none)
  [[nodiscard]] bool covered() const { return std::fabs(measured - truth) <= ci; }
};

std::vector<Quantity> quantities(const sim_hal::PlantParams& p, const IdentificationResult& r) {
  const IdentifyErrors e = identify_errors(p, r);
  const auto& f = p.friction;
  const double kt = p.Kt;
  return {{"fs_pos_N", "N", f.fs_pos_N / kt, r.fs_pos_N, e.fs_pos, r.fs_pos_ci_N},
          {"fs_neg_N", "N", f.fs_neg_N / kt, r.fs_neg_N, e.fs_neg, r.fs_neg_ci_N},
          {"fc_pos_N", "N", f.fc_pos_N / kt, r.fc_pos_N, e.fc_pos, r.fc_pos_ci_N},
          {"fc_neg_N", "N", f.fc_neg_N / kt, r.fc_neg_N, e.fc_neg, r.fc_neg_ci_N},
          {"B_pos_Nspm", "N*s/m", p.B_Nspm / kt, r.B_pos_Nspm, e.B_pos, r.B_pos_ci_Nspm},
          {"B_neg_Nspm", "N*s/m", p.B_Nspm / kt, r.B_neg_Nspm, e.B_neg, r.B_neg_ci_Nspm},
          {"B_Nspm", "N*s/m", p.B_Nspm / kt, r.B_Nspm, e.B, r.B_ci_Nspm},
          {"J_kg", "kg", p.J_kg / kt, r.J_kg, e.J, r.J_ci_kg}};
}

// The robustness benchmark's step verdicts (sweep_stats.hpp) on one plant, for the recommended design and for the
// paper's hand-picked f_o = 19.5, f_u = 5, with plain and sampled Eq. (4).
constexpr const char* kCheckCompensators[] = {"proposed", "proposed-sampled"};

struct StepCheck {
  std::vector<Outcome> outcomes[2][2];  // [recommended, hand-picked][compensator]
};

void check_steps(const SimConfig& cfg, const IdentificationResult& r, StepCheck& out) {
  const auto& f = cfg.plant.friction;
  const FrictionSet fs{f.fs_pos_N, f.fs_neg_N, f.fc_pos_N, f.fc_neg_N};
  for (int d = 0; d < 2; ++d) {
    SimConfig base = cfg;
    if (d == 0) {
      base.fo_pos = r.fo_pos_N;
      base.fo_neg = r.fo_neg_N;
      base.fu_pos = r.fu_pos_N;
      base.fu_neg = r.fu_neg_N;
    } else {
      base.fo_pos = base.fo_neg = 19.5;
      base.fu_pos = base.fu_neg = 5.0;
    }
    std::vector<SweepCase> cases;
    for (const char* comp : kCheckCompensators) {
      for (double step : default_steps_m()) {
        cases.push_back({comp, step, fs, f.stribeck_velocity_mps, eq5_eq6_hold(base, fs)});
      }
    }
    const SweepRun run = run_sweep(base, cases, 2, false);
    for (std::size_t i = 0; i < cases.size(); ++i) {
      const int c = cases[i].compensator == kCheckCompensators[0] ? 0 : 1;
      out.outcomes[d][c].push_back(outcome(run.metrics[i], run.exact[i], cfg.encoder_resolution_m));
    }
  }
}

void print_step_check(const StepCheck& sc, double count_m) {
  std::printf(
      "\nstep check on the identified plant(s): the benchmark's 12 steps, pass = |final error| <= 1 count\n"
      "and no limit cycle; t/te = settling to 1 count over exact compensation's\n");
  std::printf("%-14s %-17s %6s %7s %10s %10s %8s %8s\n", "design", "compensator", "cases", "pass", "worst |e|",
              "worst os", "med t/te", "max t/te");
  for (int d = 0; d < 2; ++d) {
    for (int c = 0; c < 2; ++c) {
      const Totals t = totals(sc.outcomes[d][c]);
      std::printf("%-14s %-17s %6zu %6.1f%% %10.2f %10.2f %8.2f %8.2f\n", d == 0 ? "recommended" : "19.5/5",
                  kCheckCompensators[c], t.cases, 100.0 * t.pass_fraction(), t.worst_final_error_m / count_m,
                  t.worst_overshoot_m / count_m, t.median_settling_ratio, t.worst_settling_ratio);
    }
  }
}

int single(const Options& o, const IdentificationConfig& id, bool steps) {
  const IdentifyRun run = run_identification(o.cfg, id);
  const IdentificationResult& r = run.result;
  const bool done = r.status == IdentStatus::done;
  const bool holds_true = recommendation_holds(o.cfg.plant, r);
  const auto q = quantities(o.cfg.plant, r);
  if (o.json) {
    // Identified values to 6 significant digits, the errors to 4 (as printed before the move to nlohmann-json).
    Json j{{"status", to_string(r.status)}, {"reason", to_string(r.reason)}};
    for (const auto& x : q) j[std::string("true_") + x.name] = json_number(x.truth, 6);
    for (const auto& x : q) j[std::string("measured_") + x.name] = json_number(x.measured, 6);
    for (const auto& x : q) j[std::string("error_pct_") + x.name] = json_number(x.error_pct, 4);
    for (const auto& x : q) j[std::string("ci95_") + x.name] = json_number(x.ci, 4);
    j["recommended_fo_pos_N"] = json_number(r.fo_pos_N, 6);
    j["recommended_fo_neg_N"] = json_number(r.fo_neg_N, 6);
    j["recommended_fu_pos_N"] = json_number(r.fu_pos_N, 6);
    j["recommended_fu_neg_N"] = json_number(r.fu_neg_N, 6);
    j["margin_o"] = json_number(r.margin_o, 6);
    j["margin_u"] = json_number(r.margin_u, 6);
    if (id.resonance_tone_N > 0.0F) {
      j["resonance_found"] = r.resonance_found;
      j["resonance_Hz"] = json_number(r.resonance_Hz, 6);
      j["ci95_resonance_Hz"] = json_number(r.resonance_ci_Hz, 4);
      j["resonance_damping_ratio"] = json_number(r.resonance_damping, 6);
      j["ci95_resonance_damping_ratio"] = json_number(r.resonance_damping_ci, 4);
      j["resonance_periods"] = r.resonance_periods;
      j["resonance_periods_found"] = r.resonance_found_in;
    }
    j["eq5_eq6_hold"] = r.eq5_eq6_hold;
    j["eq5_eq6_hold_true_plant"] = holds_true;
    j["duration_s"] = json_number(run.duration_s, 6);
    j["travel_min_m"] = json_number(run.travel_min_m, 6);
    j["travel_max_m"] = json_number(run.travel_max_m, 6);
    std::fputs((tools_common::json_text(j) + "\n").c_str(), stdout);
    return done ? 0 : 1;
  }
  std::printf("axis-sim identify: %s sensor, control rate %g Hz, 1 count = %g um, window +-%g mm\n",
              o.cfg.sensor.c_str(), o.cfg.control_rate_hz, o.cfg.encoder_resolution_m * 1e6,
              static_cast<double>(id.travel_window_m) * 1e3);
  std::printf("status %s%s%s, phase %s\n", to_string(r.status), done ? "" : ": ", done ? "" : to_string(r.reason),
              to_string(r.phase));
  if (!done) {  // what was measured before the abort
    std::printf("measured fs+ %.4f N, fs- %.4f N (0: not reached); duration %.2f s, travel %+.2f .. %+.2f mm\n",
                static_cast<double>(r.fs_pos_N), static_cast<double>(r.fs_neg_N), run.duration_s,
                run.travel_min_m * 1e3, run.travel_max_m * 1e3);
    return 1;
  }
  std::printf("%-12s %7s %11s %11s %11s %9s\n", "quantity", "unit", "true", "measured", "95 % CI +-", "error");
  for (const auto& x : q) {
    std::printf("%-12s %7s %11.4f %11.4f %11.4f %+8.2f %%%s\n", x.name, x.unit, x.truth, x.measured, x.ci, x.error_pct,
                x.covered() ? "" : "  (truth outside the interval)");
  }
  if (id.resonance_tone_N > 0.0F) {
    const sim_hal::PlantModelParams pm = plant_model(o.cfg);
    const double truth = pm.model == sim_hal::PlantModel::two_mass ? sim_hal::two_mass_resonance_Hz(pm.two_mass) : 0.0;
    if (r.resonance_found) {
      std::printf(
          "resonance: %.2f +- %.2f Hz (true %.2f Hz, %+.2f %%), damping ratio %.4f +- %.4f (true %.4f); %u of %u "
          "periods\n",
          static_cast<double>(r.resonance_Hz), static_cast<double>(r.resonance_ci_Hz), truth,
          truth > 0.0 ? 100.0 * (static_cast<double>(r.resonance_Hz) - truth) / truth : 0.0,
          static_cast<double>(r.resonance_damping), static_cast<double>(r.resonance_damping_ci),
          pm.two_mass.damping_ratio, static_cast<unsigned>(r.resonance_found_in),
          static_cast<unsigned>(r.resonance_periods));
    } else {
      std::printf("resonance: none found in %g..%g Hz (%u of %u periods found one)\n",
                  static_cast<double>(id.resonance_min_hz), static_cast<double>(id.resonance_max_hz),
                  static_cast<unsigned>(r.resonance_found_in), static_cast<unsigned>(r.resonance_periods));
    }
  }
  std::printf("least squares: %u rows in %u batches, residual %.4f N rms; fs from %u + %u ramps\n",
              static_cast<unsigned>(r.ls_rows), static_cast<unsigned>(r.ls_batches),
              static_cast<double>(r.residual_rms_N), static_cast<unsigned>(r.breakaways_pos),
              static_cast<unsigned>(r.breakaways_neg));
  std::printf("recommended (margin_o %.0f %%, margin_u %.0f %%): fo+ %.3f  fo- %.3f  fu+ %.3f  fu- %.3f N\n",
              100.0 * r.margin_o, 100.0 * r.margin_u, static_cast<double>(r.fo_pos_N), static_cast<double>(r.fo_neg_N),
              static_cast<double>(r.fu_pos_N), static_cast<double>(r.fu_neg_N));
  std::printf("Eqs. (5)/(6) with the margin for the measured values: %s; against the true plant: %s\n",
              r.eq5_eq6_hold ? "hold" : "DO NOT hold", holds_true ? "hold" : "DO NOT hold");
  std::printf("duration %.2f s, travel %+.2f .. %+.2f mm\n", run.duration_s, run.travel_min_m * 1e3,
              run.travel_max_m * 1e3);
  if (steps && done) {
    StepCheck sc;
    check_steps(o.cfg, r, sc);
    print_step_check(sc, o.cfg.encoder_resolution_m);
  }
  return done ? 0 : 1;
}

int benchmark(const Options& o, const IdentificationConfig& id, bool steps) {
  StepCheck sc;
  const auto plants = benchmark_plants(o.cfg.plant);
  std::vector<double> worst(8, 0.0);
  std::vector<Quantity> worst_q(8, Quantity{"", "", 0, 0, 0});
  std::size_t aborted = 0, holds = 0;
  double max_duration = 0.0, max_travel = 0.0;
  for (const auto& p : plants) {
    SimConfig c = o.cfg;
    c.plant = p;
    const IdentifyRun run = run_identification(c, id);
    if (run.result.status != IdentStatus::done) {
      ++aborted;
      continue;
    }
    holds += recommendation_holds(p, run.result) ? 1 : 0;
    if (steps) check_steps(c, run.result, sc);
    max_duration = std::max(max_duration, run.duration_s);
    max_travel = std::max({max_travel, -run.travel_min_m, run.travel_max_m});
    const auto q = quantities(p, run.result);
    for (std::size_t i = 0; i < q.size(); ++i) {
      if (std::fabs(q[i].error_pct) >= std::fabs(worst[i])) {
        worst[i] = q[i].error_pct;
        worst_q[i] = q[i];
      }
    }
  }
  const auto q0 = quantities(o.cfg.plant, IdentificationResult{});
  bool met = aborted == 0;
  for (std::size_t i = 0; i < worst.size(); ++i) met = met && std::fabs(worst[i]) <= (i < 4 ? 5.0 : 10.0);
  if (o.json) {
    Json j{{"sets", plants.size()}, {"aborted", aborted}, {"recommendation_holds", holds}};
    for (std::size_t i = 0; i < worst.size(); ++i) {
      j[std::string("worst_error_pct_") + q0[i].name] = json_number(worst[i], 6);
    }
    j["target_met"] = met;
    j["max_duration_s"] = json_number(max_duration, 6);
    j["max_travel_m"] = json_number(max_travel, 6);
    std::fputs((tools_common::json_text(j) + "\n").c_str(), stdout);
    return met ? 0 : 1;
  }
  std::printf(
      "axis-sim identify --benchmark-sets: %zu plants, %zu aborted, the recommendation satisfies\n"
      "Eqs. (5)/(6) against the true plant in %zu\n",
      plants.size(), aborted, holds);
  std::printf("%-12s %12s %8s   (target)\n", "quantity", "worst error", "at true");
  for (std::size_t i = 0; i < worst.size(); ++i) {
    std::printf("%-12s %+10.2f %% %8.3f   (%s %.0f %%)\n", q0[i].name, worst[i], worst_q[i].truth,
                std::fabs(worst[i]) <= (i < 4 ? 5.0 : 10.0) ? "within" : "OUTSIDE", i < 4 ? 5.0 : 10.0);
  }
  std::printf("longest run %.2f s, largest travel %.2f mm; target %s\n", max_duration, max_travel * 1e3,
              met ? "met" : "MISSED");
  if (steps) print_step_check(sc, o.cfg.encoder_resolution_m);
  return met ? 0 : 1;
}

// Targets: fs and fc within 5 %, B and J within 10 %; the intervals cover the truth in 95 % of the plants.
double target_pct(const std::string& name) { return name[0] == 'f' ? 5.0 : 10.0; }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size()))) - 1;
  return v[std::min(k, v.size() - 1)];
}

int benchmark_random(const Options& o, const IdentifyOptions& io) {
  const auto configs = random_plants(o.cfg, io.random_plants, io.random_seed);
  const auto names = quantities(o.cfg.plant, IdentificationResult{});
  const std::size_t nq = names.size();
  std::vector<std::vector<double>> err(nq), ci(nq);
  std::vector<std::size_t> covered(nq, 0);
  std::size_t aborted = 0;
  double max_duration = 0.0;
  // The resonance (two-mass plants with --resonance-tone): found, |error| and coverage of frequency and damping.
  const bool resonance = o.cfg.plant_model == "two-mass" && io.id.resonance_tone_N > 0.0F;
  std::vector<double> res_err, res_ci, zeta_err;
  std::size_t res_found = 0, res_covered = 0, zeta_covered = 0;
  std::FILE* csv = nullptr;
  if (!io.csv_path.empty()) {
    csv = std::fopen(io.csv_path.c_str(), "w");
    if (csv == nullptr) throw std::runtime_error("cannot write " + io.csv_path);
    std::fprintf(csv,
                 "plant,encoder_side,J_kg,B_Nspm,fs_pos_N,fc_pos_N,resonance_Hz,damping_ratio,status,reason,"
                 "measured_fs_pos_N,measured_fc_pos_N,measured_J_kg,ci95_J_kg,resonance_found,measured_resonance_Hz,"
                 "ci95_resonance_Hz,measured_damping_ratio,ci95_damping_ratio,resonance_periods\n");
  }
  int plant_index = 0;
  for (const SimConfig& c : configs) {
    const IdentifyRun run = run_identification(c, io.id);
    if (csv != nullptr) {
      const auto& r = run.result;
      const bool two_mass = c.plant_model == "two-mass";
      std::fprintf(csv, "%d,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%s,%s,%.6g,%.6g,%.6g,%.6g,%d,%.6g,%.6g,%.6g,%.6g,%u\n",
                   plant_index++, two_mass ? c.encoder_side.c_str() : "rigid", c.plant.J_kg, c.plant.B_Nspm,
                   c.plant.friction.fs_pos_N, c.plant.friction.fc_pos_N,
                   two_mass ? sim_hal::two_mass_resonance_Hz(plant_model(c).two_mass) : 0.0,
                   two_mass ? c.damping_ratio : 0.0, firmware::axis::to_string(r.status),
                   firmware::axis::to_string(r.reason), static_cast<double>(r.fs_pos_N),
                   static_cast<double>(r.fc_pos_N), static_cast<double>(r.J_kg), static_cast<double>(r.J_ci_kg),
                   r.resonance_found ? 1 : 0, static_cast<double>(r.resonance_Hz),
                   static_cast<double>(r.resonance_ci_Hz), static_cast<double>(r.resonance_damping),
                   static_cast<double>(r.resonance_damping_ci), static_cast<unsigned>(r.resonance_periods));
    }
    if (resonance && run.result.resonance_found) {
      const auto& r = run.result;
      const double truth = sim_hal::two_mass_resonance_Hz(plant_model(c).two_mass);
      ++res_found;
      res_err.push_back(100.0 * std::fabs(static_cast<double>(r.resonance_Hz) - truth) / truth);
      res_ci.push_back(100.0 * static_cast<double>(r.resonance_ci_Hz) / truth);
      res_covered += std::fabs(static_cast<double>(r.resonance_Hz) - truth) <= static_cast<double>(r.resonance_ci_Hz);
      zeta_err.push_back(std::fabs(static_cast<double>(r.resonance_damping) - c.damping_ratio));
      zeta_covered += std::fabs(static_cast<double>(r.resonance_damping) - c.damping_ratio) <=
                      static_cast<double>(r.resonance_damping_ci);
    }
    if (run.result.status != IdentStatus::done) {
      ++aborted;
      continue;
    }
    max_duration = std::max(max_duration, run.duration_s);
    const auto q = quantities(c.plant, run.result);
    for (std::size_t i = 0; i < nq; ++i) {
      err[i].push_back(std::fabs(q[i].error_pct));
      ci[i].push_back(100.0 * q[i].ci / q[i].truth);
      covered[i] += q[i].covered() ? 1 : 0;
    }
  }
  if (csv != nullptr) std::fclose(csv);
  const std::size_t done = configs.size() - aborted;
  bool met = aborted == 0 && done > 0;
  Json j{{"plants", configs.size()}, {"aborted", aborted}, {"seed", io.random_seed}};
  Json per = Json::object();
  for (std::size_t i = 0; i < nq; ++i) {
    const double worst = percentile(err[i], 1.0);
    const double coverage = done ? 100.0 * static_cast<double>(covered[i]) / static_cast<double>(done) : 0.0;
    const bool ok = worst <= target_pct(names[i].name) && coverage >= 95.0;
    met = met && ok;
    per[names[i].name] = {{"worst_error_pct", json_number(worst, 4)},
                          {"p95_error_pct", json_number(percentile(err[i], 0.95), 4)},
                          {"median_ci95_pct", json_number(percentile(ci[i], 0.5), 4)},
                          {"coverage_pct", json_number(coverage, 4)},
                          {"target_pct", target_pct(names[i].name)},
                          {"met", ok}};
  }
  j["quantities"] = per;
  if (resonance) {
    const double n = static_cast<double>(configs.size());
    const double coverage = res_found ? 100.0 * static_cast<double>(res_covered) / static_cast<double>(res_found) : 0.0;
    const bool ok = res_found == configs.size() && percentile(res_err, 1.0) <= 5.0 && coverage >= 95.0;
    met = met && ok;
    j["resonance"] = {
        {"found", res_found},
        {"found_pct", json_number(100.0 * static_cast<double>(res_found) / n, 4)},
        {"worst_error_pct", json_number(percentile(res_err, 1.0), 4)},
        {"p95_error_pct", json_number(percentile(res_err, 0.95), 4)},
        {"median_ci95_pct", json_number(percentile(res_ci, 0.5), 4)},
        {"coverage_pct", json_number(coverage, 4)},
        {"damping_worst_error", json_number(percentile(zeta_err, 1.0), 4)},
        {"damping_coverage_pct",
         json_number(res_found ? 100.0 * static_cast<double>(zeta_covered) / static_cast<double>(res_found) : 0.0, 4)},
        {"met", ok}};
  }
  j["target_met"] = met;
  j["max_duration_s"] = json_number(max_duration, 6);
  if (o.json) {
    std::fputs((tools_common::json_text(j) + "\n").c_str(), stdout);
    return met ? 0 : 1;
  }
  const auto& d = o.cfg.disturbances;
  std::printf(
      "axis-sim identify --benchmark-random %d (seed %llu): %zu plants, %zu aborted; J 1.5..3 kg, B 0.5..5 N*s/m,\n"
      "fc+ 5..10 N, fs/fc 1.1..2.3, -x x0.85..1.15, vs 1e-3..1e-2 m/s, cogging period 0.5..2 mm; disturbances:\n"
      "cogging %g N, torque noise %g N, load random %g N at %g Hz, load step %g N\n",
      io.random_plants, static_cast<unsigned long long>(io.random_seed), configs.size(), aborted, d.cogging_N,
      d.torque_noise_N, d.load_random_N, d.load_random_bandwidth_Hz, d.load_step_N);
  std::printf("%-12s %12s %12s %12s %10s   %s\n", "quantity", "worst |err|", "95th |err|", "median CI", "coverage",
              "target");
  for (std::size_t i = 0; i < nq; ++i) {
    const auto& x = per[names[i].name];
    std::printf("%-12s %10.2f %% %10.2f %% %10.2f %% %8.1f %%   %s (|err| <= %.0f %%, coverage >= 95 %%)\n",
                names[i].name, x["worst_error_pct"].get<double>(), x["p95_error_pct"].get<double>(),
                x["median_ci95_pct"].get<double>(), x["coverage_pct"].get<double>(),
                x["met"].get<bool>() ? "met" : "MISSED", target_pct(names[i].name));
  }
  if (resonance) {
    const auto& x = j["resonance"];
    std::printf(
        "resonance (30..120 Hz, damping 0.02..0.1, encoder on motor and load alternately): found in %zu of %zu; "
        "|error| worst %.2f %%, 95th %.2f %%, median CI %.2f %%, coverage %.1f %% (%s: found in all, within 5 %%, "
        "coverage >= 95 %%); damping |error| worst %.4f, coverage %.1f %%\n",
        res_found, configs.size(), x["worst_error_pct"].get<double>(), x["p95_error_pct"].get<double>(),
        x["median_ci95_pct"].get<double>(), x["coverage_pct"].get<double>(), x["met"].get<bool>() ? "met" : "MISSED",
        x["damping_worst_error"].get<double>(), x["damping_coverage_pct"].get<double>());
  }
  std::printf("longest run %.2f s; target %s\n", max_duration, met ? "met" : "MISSED");
  return met ? 0 : 1;
}

}  // namespace

int identify_main(int argc, char** argv) {
  if (tools_common::wants_help(argc, argv, 2)) {
    print_help();
    return 0;
  }
  IdentifyOptions io;
  std::vector<char*> rest{argv[0], argv[1]};
  if (auto err = take_identify_flags(argc, argv, io, rest); !err.empty()) {
    std::fprintf(stderr, "axis-sim identify: %s\n", err.c_str());
    return 2;
  }
  Options o;
  if (auto err = parse_options(static_cast<int>(rest.size()), rest.data(), 2, o); !err.empty()) {
    std::fprintf(stderr, "axis-sim identify: %s\n", err.c_str());
    return 2;
  }
  if (auto err = check(o.cfg); !err.empty()) {
    std::fprintf(stderr, "axis-sim identify: %s\n", err.c_str());
    return 2;
  }
  try {
    if (io.random_plants > 0) return benchmark_random(o, io);
    return io.benchmark ? benchmark(o, io.id, io.check_steps) : single(o, io.id, io.check_steps);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "axis-sim identify: %s\n", e.what());
    return 2;
  }
}

}  // namespace axis_sim
