// axis-sim friction-map: runs the firmware's calibration pass (firmware/axis/friction_map.hpp) on the simulated plant
// and compares the table it measured with the plant's true friction at every node. docs/compensation.md "The
// friction table".
#include "friction_map_cmd.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "friction_map_run.hpp"
#include "options.hpp"
#include "python_script.hpp"
#include "table_file.hpp"

namespace axis_sim {
namespace {

void print_help() {
  std::printf(
      "usage: axis-sim friction-map [OPTIONS]\n"
      "\n"
      "The friction table's calibration pass on the simulated plant: constant-velocity slides over the table's span\n"
      "(f_c per node, least squares over the momentum balance of every tick), then a slow force ramp at rest at every\n"
      "node in each direction (f_s per node). Prints the table beside the plant's true friction at each node, the\n"
      "largest error per quantity, the pass's time and travel.\n"
      "\n"
      "options (besides every parameter of axis-sim --help; its defaults change here as stated):\n"
      "  --map-start M           node 0's position [default -0.025]\n"
      "  --map-cell M            the nodes' spacing [default 0.001]\n"
      "  --map-cells N           cells, 1..64 [default 50]\n"
      "  --map-passes N          slides each way, 1..8 [default 2]\n"
      "  --map-speed M/S         the slides' speed [default 0.03]\n"
      "  --map-ramp N/S          the break-away ramps' rate [default 20]\n"
      "  --map-margin N          the table's margin (f_o = f_s + margin, f_u <= f_c - margin) [default 2]\n"
      "  --friction-position-ripple R  [default here 0.2]\n"
      "  --friction-position-period M  [default here 0.02]\n"
      "  --torque-noise N              [default here 0.2: the drive's force noise on]\n"
      "  --write-table FILE      the measured table, for --friction-table FILE of run, sweep, drift-run\n"
      "  --csv FILE              one row per node: x_m, the table's fs_pos, fs_neg, fc_pos, fc_neg (N), the true "
      "ones,\n"
      "                          and the errors (%%)\n"
      "  --plot FILE.png         the table over the true profile and the errors, by tools/plot/friction_map_plot.py\n"
      "  --json                  the summary as JSON: status, reason, duration_s, travel_m, nodes, breakaways,\n"
      "                          repeated, worst_pct {fs_pos, fs_neg, fc_pos, fc_neg}, within_5pct\n"
      "exit status: 0 done (whatever the errors), 1 the pass aborted or an output failed, 2 bad usage.\n");
}

bool parse_number(const char* s, double lo, double hi, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return *end == '\0' && out >= lo && out <= hi;
}

}  // namespace

int friction_map_main(int argc, char** argv) {
  if (tools_common::wants_help(argc, argv, 2)) {
    print_help();
    return 0;
  }
  firmware::axis::FrictionMapConfig m;
  double start_m = -0.025, cell_m = 0.001;
  std::string table_out, csv, png;
  std::vector<char*> rest{argv[0], argv[1]};
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const bool ours = a == "--map-start" || a == "--map-cell" || a == "--map-cells" || a == "--map-passes" ||
                      a == "--map-speed" || a == "--map-ramp" || a == "--map-margin" || a == "--write-table" ||
                      a == "--csv" || a == "--plot";
    if (!ours) {
      rest.push_back(argv[i]);
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "axis-sim friction-map: %s needs a value\n", a.c_str());
      return 2;
    }
    const char* v = argv[++i];
    double x = 0.0;
    bool ok = true;
    if (a == "--map-start") ok = parse_number(v, -1.0, 1.0, start_m);
    if (a == "--map-cell") ok = parse_number(v, 1e-6, 1.0, cell_m);
    if (a == "--map-cells") ok = parse_number(v, 1, 64, x) && (m.cells = static_cast<int>(x)) == x;
    if (a == "--map-passes") ok = parse_number(v, 1, 8, x) && (m.passes = static_cast<int>(x)) == x;
    if (a == "--map-speed") ok = parse_number(v, 1e-4, 1.0, x) && (m.speed_mps = static_cast<float>(x)) > 0.0F;
    if (a == "--map-ramp") ok = parse_number(v, 0.01, 1e4, x) && (m.ramp_rate_Nps = static_cast<float>(x)) > 0.0F;
    if (a == "--map-margin") ok = parse_number(v, 0.0, 1e3, x) && (m.margin_N = static_cast<float>(x)) >= 0.0F;
    if (a == "--write-table") table_out = v;
    if (a == "--csv") csv = v;
    if (a == "--plot") png = v;
    if (!ok) {
      std::fprintf(stderr, "axis-sim friction-map: %s: '%s' is not a valid value (see --help)\n", a.c_str(), v);
      return 2;
    }
  }
  Options o;
  o.cfg.plant.friction.position_ripple = 0.2;
  o.cfg.plant.friction.position_period_m = 0.02;
  o.cfg.disturbances.torque_noise_N = 0.2;
  if (auto err = parse_options(static_cast<int>(rest.size()), rest.data(), 2, o); !err.empty()) {
    std::fprintf(stderr, "axis-sim friction-map: %s\n", err.c_str());
    return 2;
  }
  if (auto err = check(o.cfg); !err.empty()) {
    std::fprintf(stderr, "axis-sim friction-map: %s\n", err.c_str());
    return 2;
  }
  const double mpc = o.cfg.encoder_resolution_m;
  m.start_counts = static_cast<std::int32_t>(std::lround(start_m / mpc));
  m.cell_counts = static_cast<std::int32_t>(std::lround(cell_m / mpc));
  FrictionMapRun run;
  try {
    run = run_friction_map(o.cfg, m);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "axis-sim friction-map: %s\n", e.what());
    return 2;
  }
  const auto& r = run.result;
  const bool done = r.status == firmware::axis::IdentStatus::done;
  if (!done) {
    std::fprintf(stderr, "axis-sim friction-map: the pass %s (%s) in phase %s after %.2f s\n",
                 firmware::axis::to_string(r.status), firmware::axis::to_string(r.reason),
                 firmware::axis::to_string(r.phase), run.duration_s);
    return 1;
  }
  const auto errors = table_errors(o.cfg, r.table);
  const WorstErrors w = worst_errors(errors);
  const bool within = w.worst() <= 5.0;
  if (o.json) {
    std::printf(
        "{\"status\": \"%s\", \"reason\": \"%s\", \"duration_s\": %.3f, \"travel_m\": %.6g, \"nodes\": %d, "
        "\"breakaways\": %d, \"repeated\": %d, \"fc_residual_rms_N\": %.4g, \"fs_residual_rms_N\": %.4g, "
        "\"worst_pct\": {\"fs_pos\": %.3f, \"fs_neg\": %.3f, \"fc_pos\": %.3f, \"fc_neg\": %.3f}, \"within_5pct\": "
        "%s}\n",
        firmware::axis::to_string(r.status), firmware::axis::to_string(r.reason), run.duration_s, run.travel_m,
        r.table.cells + 1, r.breakaways, r.repeated, static_cast<double>(r.fc_residual_rms_N),
        static_cast<double>(r.fs_residual_rms_N), w.fs_pos, w.fs_neg, w.fc_pos, w.fc_neg, within ? "true" : "false");
  } else {
    std::printf(
        "axis-sim friction-map: %d nodes every %g mm from %g mm; friction x (1 + %g sin(2 pi x / %g mm)), torque noise "
        "%g N\n",
        r.table.cells + 1, cell_m * 1e3, start_m * 1e3, o.cfg.plant.friction.position_ripple,
        o.cfg.plant.friction.position_period_m * 1e3, o.cfg.disturbances.torque_noise_N);
    std::printf("  time %.2f s, travel %.1f mm, %d break-aways (%d repeated), %u sliding samples\n", run.duration_s,
                run.travel_m * 1e3, r.breakaways, r.repeated, r.fc_samples);
    std::printf("  node  x_mm    fs+ (true)        fs- (true)        fc+ (true)        fc- (true)\n");
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const auto& e = errors[i];
      std::printf("  %4zu %6.2f  %6.3f (%6.3f)  %6.3f (%6.3f)  %6.3f (%6.3f)  %6.3f (%6.3f)\n", i, e.truth.x_m * 1e3,
                  static_cast<double>(r.table.fs_pos_N[i]), e.truth.fs_pos, static_cast<double>(r.table.fs_neg_N[i]),
                  e.truth.fs_neg, static_cast<double>(r.table.fc_pos_N[i]), e.truth.fc_pos,
                  static_cast<double>(r.table.fc_neg_N[i]), e.truth.fc_neg);
    }
    std::printf("  worst error per cell: fs+ %.2f %%, fs- %.2f %%, fc+ %.2f %%, fc- %.2f %%: %s 5 %%\n", w.fs_pos,
                w.fs_neg, w.fc_pos, w.fc_neg, within ? "within" : "NOT within");
  }
  if (!table_out.empty()) {
    if (auto err = write_table(table_out, r.table); !err.empty()) {
      std::fprintf(stderr, "axis-sim friction-map: %s\n", err.c_str());
      return 1;
    }
  }
  const std::string out_csv = !csv.empty() ? csv : (png.empty() ? std::string() : png + ".csv");
  if (!out_csv.empty()) {
    std::ofstream f(out_csv);
    f << "x_m,fs_pos,fs_neg,fc_pos,fc_neg,fs_pos_true,fs_neg_true,fc_pos_true,fc_neg_true,fs_pos_pct,fs_neg_pct,"
         "fc_pos_pct,fc_neg_pct\n";
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const auto& e = errors[i];
      char line[512];
      std::snprintf(line, sizeof line, "%.9g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,%.4f,%.4f,%.4f\n",
                    e.truth.x_m, static_cast<double>(r.table.fs_pos_N[i]), static_cast<double>(r.table.fs_neg_N[i]),
                    static_cast<double>(r.table.fc_pos_N[i]), static_cast<double>(r.table.fc_neg_N[i]), e.truth.fs_pos,
                    e.truth.fs_neg, e.truth.fc_pos, e.truth.fc_neg, e.fs_pos_pct, e.fs_neg_pct, e.fc_pos_pct,
                    e.fc_neg_pct);
      f << line;
    }
    if (!f) {
      std::fprintf(stderr, "axis-sim friction-map: cannot write %s\n", out_csv.c_str());
      return 1;
    }
  }
  if (!png.empty()) {
    char title[200];
    std::snprintf(title, sizeof title, "%d nodes, %.1f s, %.0f mm of travel, torque noise %g N", r.table.cells + 1,
                  run.duration_s, run.travel_m * 1e3, o.cfg.disturbances.torque_noise_N);
    const int rc = tools_common::run_python_script(
        "axis-sim", tools_common::script_path("AXIS_FRICTION_MAP_PLOT_SCRIPT", "tools/plot/friction_map_plot.py"),
        {"--csv", out_csv, "--out", png, "--title", title});
    if (csv.empty()) std::remove(out_csv.c_str());
    if (rc != 0) return rc;
    if (!o.json) std::printf("plot: %s\n", png.c_str());
  }
  return 0;
}

}  // namespace axis_sim
