// axis-sim drift-run: a long run of back-and-forth moves on a plant whose friction drifts in time, recording at the
// end of every move what the firmware's law has adapted to (the learned break-away, the on-line Coulomb estimate and
// the f_u in force, per direction) beside the plant's true f_s(t) and f_c(t). docs/compensation.md "Following a
// drifting plant".
#include "drift_run.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "options.hpp"
#include "python_script.hpp"
#include "sim_hal/sim_axis.hpp"

namespace axis_sim {
namespace {

struct MoveRecord {
  double t_s = 0.0;
  double target_m = 0.0;
  double final_error_m = 0.0;
  int direction = 0;                        // of the move
  double fs_true[2] = {}, fc_true[2] = {};  // [0]: +x, [1]: -x
  double learned[2] = {}, estimate[2] = {}, fu[2] = {};
};

void print_help() {
  std::printf(
      "usage: axis-sim drift-run [OPTIONS]\n"
      "\n"
      "A long run on a plant whose friction drifts: moves of --step back and forth (0 -> step -> 0 ...), a new one\n"
      "every --move-period, for --duration, while every friction force of the plant is scaled by\n"
      "1 + V sin(2 pi t / P) (V = --friction-time-variation, P = --friction-time-period). At the end of each move it\n"
      "records the plant's true f_s(t), f_c(t) and what the firmware's law holds per direction: the learned\n"
      "break-away (refinements 3/4), the on-line Coulomb estimate and the f_u in force (refinement 5).\n"
      "\n"
      "options (besides every parameter of axis-sim --help; its defaults change here as stated):\n"
      "  --duration S            run length [default here 120]\n"
      "  --step M                move length [default 0.001]\n"
      "  --move-period S         time per move [default 0.5]\n"
      "  --friction-time-variation V   [default here 0.3]\n"
      "  --friction-time-period S      [default here 60]\n"
      "  --compensator WORD      [default here proposed-sampled]\n"
      "  --csv FILE              one row per move: t_s, target_m, final_error_m, direction, fs_pos_true, fs_neg_true,\n"
      "                          fc_pos_true, fc_neg_true, learned_pos, learned_neg, coulomb_pos, coulomb_neg,\n"
      "                          fu_pos, fu_neg (s, m, N)\n"
      "  --plot FILE.png         the estimates over time beside the true friction, and each move's final error, by\n"
      "                          tools/plot/drift_plot.py; needs python3-matplotlib\n"
      "  --json                  the summary as JSON\n"
      "\n"
      "summary: moves, the share that ended within one count, the worst final error, and the moves at whose end\n"
      "Eq. (6) held for the f_u in force (f_u <= f_c(t) of that direction).\n"
      "exit status: 0 success, 2 bad usage or parameters, 1 a run or output failed.\n");
}

template <typename Numeric>
std::vector<MoveRecord> run(const SimConfig& cfg, double move_period_s) {
  sim_hal::SimDriveParams dp;
  dp.metres_per_count = cfg.encoder_resolution_m;
  dp.torque_limit = cfg.torque_limit;
  dp.delay_ticks = cfg.drive_delay_ticks;
  dp.rated_torque_milli = static_cast<std::uint32_t>(cfg.drive_rated_torque_mN);
  sim_hal::SimAxis sim(cfg.plant, plant_model(cfg), dp);
  firmware::axis::BasicAxis<Numeric> axis(sim.drive());
  std::vector<MoveRecord> out;
  if (axis.configure(to_axis_params(cfg)) != firmware::axis::ParamError::ok) return out;
  axis.enable();
  const double dt = 1.0 / cfg.control_rate_hz;
  const auto ticks_per_move = static_cast<long>(std::llround(move_period_s * cfg.control_rate_hz));
  const auto moves = static_cast<long>(std::floor(cfg.duration_s / move_period_s));
  const sim_hal::Plant* plant = sim.rigid_plant();
  const sim_hal::AxisPlant* model = sim.axis_plant();
  const auto fc_true = [&](int d) {  // far above any Stribeck velocity: the Coulomb level now
    return plant ? plant->sliding_friction_N(d, 1.0) : model->sliding_friction_N(d, 1.0);
  };
  double target = 0.0;
  for (long m = 0; m < moves; ++m) {
    target = (m % 2 == 0) ? cfg.step_m : 0.0;
    axis.set_target_m(static_cast<float>(target));
    for (long k = 0; k < ticks_per_move; ++k) {
      axis.tick();
      sim.drive().advance(dt);
    }
    MoveRecord r;
    r.t_s = static_cast<double>((m + 1) * ticks_per_move) * dt;
    r.target_m = target;
    r.final_error_m = sim.sensed().x_m - target;
    r.direction = (m % 2 == 0) == (cfg.step_m > 0.0) ? 1 : -1;
    const auto& c = axis.compensator();
    for (int i = 0; i < 2; ++i) {
      const int d = i == 0 ? 1 : -1;
      r.fc_true[i] = fc_true(d);
      r.fs_true[i] = plant ? plant->breakaway_N(d) : model->breakaway_N(d);
      r.learned[i] = c.learned_breakaway(d);
      r.estimate[i] = c.coulomb_estimate(d);
      r.fu[i] = c.fu_in_force(d);
    }
    out.push_back(r);
    if (axis.state() != firmware::axis::AxisState::enabled) break;  // a fault ends the run (reported below)
  }
  return out;
}

}  // namespace

int drift_run_main(int argc, char** argv) {
  if (tools_common::wants_help(argc, argv, 2)) {
    print_help();
    return 0;
  }
  // drift-run's own flags, taken out before the shared parameters are parsed.
  double move_period_s = 0.5;
  std::string csv, png;
  std::vector<char*> rest{argv[0], argv[1]};
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_next = i + 1 < argc;
    if ((a == "--move-period" || a == "--csv" || a == "--plot") && !has_next) {
      std::fprintf(stderr, "axis-sim drift-run: %s needs a value\n", a.c_str());
      return 2;
    }
    if (a == "--move-period") {
      char* end = nullptr;
      move_period_s = std::strtod(argv[++i], &end);
      if (*end != '\0' || !(move_period_s >= 0.01 && move_period_s <= 3600.0)) {
        std::fprintf(stderr, "axis-sim drift-run: --move-period must be in [0.01, 3600] s\n");
        return 2;
      }
    } else if (a == "--csv") {
      csv = argv[++i];
    } else if (a == "--plot") {
      png = argv[++i];
    } else {
      rest.push_back(argv[i]);
    }
  }
  Options o;
  o.cfg.duration_s = 120.0;
  o.cfg.plant.friction.time_variation = 0.3;
  o.cfg.plant.friction.time_period_s = 60.0;
  o.cfg.compensator = "proposed-sampled";
  if (auto err = parse_options(static_cast<int>(rest.size()), rest.data(), 2, o); !err.empty()) {
    std::fprintf(stderr, "axis-sim drift-run: %s\n", err.c_str());
    return 2;
  }
  if (auto err = check(o.cfg); !err.empty()) {
    std::fprintf(stderr, "axis-sim drift-run: %s\n", err.c_str());
    return 2;
  }
  if (o.cfg.compensator == "exact" || o.cfg.sensor == "ideal") {
    std::fprintf(stderr, "axis-sim drift-run: needs a firmware compensator and the encoder sensor\n");
    return 2;
  }
  const auto recs = o.cfg.numeric == "fixed" ? run<firmware::control::FixedNumeric>(o.cfg, move_period_s)
                                             : run<firmware::control::FloatNumeric>(o.cfg, move_period_s);
  if (recs.empty()) {
    std::fprintf(stderr,
                 "axis-sim drift-run: the firmware refused the parameters, or the run is shorter than a move\n");
    return 2;
  }
  const double count = o.cfg.encoder_resolution_m;
  int within = 0, eq6 = 0;
  double worst = 0.0;
  for (const auto& r : recs) {
    within += std::fabs(r.final_error_m) <= count;
    worst = std::fmax(worst, std::fabs(r.final_error_m));
    eq6 += r.fu[0] <= r.fc_true[0] && r.fu[1] <= r.fc_true[1];
  }
  const auto n = static_cast<int>(recs.size());
  if (o.json) {
    std::printf("{\"moves\": %d, \"within_one_count\": %d, \"worst_final_error_m\": %.9g, \"eq6_held\": %d}\n", n,
                within, worst, eq6);
  } else {
    std::printf(
        "axis-sim drift-run: %d moves of %g mm every %g s, friction x (1 + %g sin(2 pi t / %g s)), %s, %s\n"
        "  ended within one count: %d (%.1f %%); worst final error %.2f counts\n"
        "  Eq. (6) held for the f_u in force at the end of: %d moves (%.1f %%)\n",
        n, o.cfg.step_m * 1e3, move_period_s, o.cfg.plant.friction.time_variation, o.cfg.plant.friction.time_period_s,
        o.cfg.compensator.c_str(), o.cfg.numeric.c_str(), within, 100.0 * within / n, worst / count, eq6,
        100.0 * eq6 / n);
  }
  const std::string out_csv = !csv.empty() ? csv : (png.empty() ? std::string() : png + ".csv");
  if (!out_csv.empty()) {
    std::ofstream f(out_csv);
    f << "t_s,target_m,final_error_m,direction,fs_pos_true,fs_neg_true,fc_pos_true,fc_neg_true,learned_pos,"
         "learned_neg,coulomb_pos,coulomb_neg,fu_pos,fu_neg\n";
    for (const auto& r : recs) {
      char line[512];
      std::snprintf(line, sizeof line, "%.3f,%.9g,%.9g,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", r.t_s,
                    r.target_m, r.final_error_m, r.direction, r.fs_true[0], r.fs_true[1], r.fc_true[0], r.fc_true[1],
                    r.learned[0], r.learned[1], r.estimate[0], r.estimate[1], r.fu[0], r.fu[1]);
      f << line;
    }
    if (!f) {
      std::fprintf(stderr, "axis-sim drift-run: cannot write %s\n", out_csv.c_str());
      return 1;
    }
  }
  if (!png.empty()) {
    const std::string title =
        o.cfg.compensator + ", " + o.cfg.numeric + ", delay " + std::to_string(o.cfg.drive_delay_ticks) + " tick(s)";
    const int rc = tools_common::run_python_script(
        "axis-sim", tools_common::script_path("AXIS_DRIFT_PLOT_SCRIPT", "tools/plot/drift_plot.py"),
        {"--csv", out_csv, "--out", png, "--title", title, "--count", std::to_string(count)});
    if (csv.empty()) std::remove(out_csv.c_str());
    if (rc != 0) return rc;
    if (!o.json) std::printf("plot: %s\n", png.c_str());
  }
  return 0;
}

}  // namespace axis_sim
