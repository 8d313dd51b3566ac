// axis-sim: the firmware's axis against the simulated plant. See `axis-sim --help` and docs/paper-reproduction.md.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "drift_run.hpp"
#include "friction_map_cmd.hpp"
#include "identify.hpp"
#include "options.hpp"
#include "paper_cases.hpp"
#include "python_script.hpp"
#include "report.hpp"
#include "scenario.hpp"
#include "sweep.hpp"
#include "track.hpp"

namespace {

using namespace axis_sim;

void print_help() {
  std::printf(
      "usage: axis-sim COMMAND [OPTIONS]\n"
      "\n"
      "Runs the axis firmware (PD, Eq. 11, plus a friction compensator) against the simulated plant of the paper\n"
      "(Eq. 22, stick-slip friction with a Stribeck curve), a step from rest at 0, and reports the response.\n"
      "\n"
      "commands:\n"
      "  run       one scenario with the compensator of --compensator; prints its metrics (--json: one case object)\n"
      "  paper     the cases of the paper's Table 2 plus Kubo's variant of cases (2) and (3):\n"
      "            exact, over (conventional f=14), over_kubo, under (conventional f=9), under_kubo,\n"
      "            proposed (f_u=5, f_o=19.5); the compensator options are set per case\n"
      "  sweep     the robustness benchmark: a grid of steps and friction errors per compensator (sweep --help)\n"
      "  identify  the firmware's friction identification against the simulated plant (identify --help)\n"
      "  drift-run a long run of moves on a plant whose friction drifts: what the law's estimates follow\n"
      "            (drift-run --help)\n"
      "  friction-map the friction table's calibration pass against the simulated plant (friction-map --help)\n"
      "  track     the XY stage's two axes following a streamed circle, rounded square or CSV path: the\n"
      "            circular test's report (track --help, docs/tracking.md)\n"
      "  help      this text\n"
      "\n"
      "output options:\n"
      "  --json              print JSON instead of a table\n"
      "  --csv DIR           write DIR/<case>.csv with columns t,y,v,u,u_f,u_c (s, m, m/s, N) per tick\n"
      "  --plot DIR          write PNG plots: DIR/fig9_y.png (y(t) of every case, the paper's Fig. 9) and\n"
      "                      DIR/fig10_uc.png (u_c(t), Fig. 10); needs python3 with matplotlib\n"
      "  --params FILE       read parameters from FILE: 'name = value' per line, '#' comments, names as below\n"
      "                      without the dashes; flags given on the command line override the file\n"
      "\n"
      "parameters (--name VALUE or --name=VALUE; SI units):\n%s"
      "\n"
      "metrics (from the plant's true position, never the encoder's): overshoot past the target; final error\n"
      "y(T) - y_r; peak-to-peak of y and velocity reversals over the last 0.5 s; limit cycle = at least 4 reversals\n"
      "with a peak-to-peak of at least 2 counts; settling time = the last time the error left its band (2 %% of the\n"
      "step, or one count), null if outside at the end. In the table, lengths are in encoder counts.\n"
      "\n"
      "exit status: 0 success, 2 bad usage or parameters, 1 a run or output failed.\n",
      parameter_help().c_str());
}

int plot(const std::string& csv_dir, const std::string& plot_dir, const std::vector<CaseReport>& cases,
         const SimConfig& cfg) {
  std::vector<std::string> args{
      "--csv-dir", csv_dir,
      "--out-dir", plot_dir,
      "--title",   cfg.sensor + " sensor, " + std::to_string(static_cast<long>(cfg.control_rate_hz)) + " Hz",
      "--count",   std::to_string(cfg.encoder_resolution_m),
      "--step",    std::to_string(cfg.step_m)};
  for (const auto& c : cases) args.push_back(c.name);
  return tools_common::run_python_script(
      "axis-sim", tools_common::script_path("AXIS_PLOT_SCRIPT", "tools/plot/paper_figures.py"), args);
}

int run(const Options& o, std::vector<std::pair<std::string, SimConfig>> cases, bool paper) {
  std::vector<CaseReport> reports;
  const bool want_series = !o.csv_dir.empty() || !o.plot_dir.empty();
  const std::string csv_dir = !o.csv_dir.empty() ? o.csv_dir : (want_series ? o.plot_dir + "/csv" : std::string());
  for (auto& [name, cfg] : cases) {
    Series s;
    CaseReport r{name, cfg.compensator, {}};
    try {
      r.metrics = run_case(cfg, want_series ? &s : nullptr);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "axis-sim: %s\n", e.what());
      return 2;
    }
    if (want_series) {
      if (auto err = write_csv(csv_dir, name, s); !err.empty()) {
        std::fprintf(stderr, "axis-sim: %s\n", err.c_str());
        return 1;
      }
    }
    reports.push_back(r);
  }
  const SimConfig& cfg = cases.front().second;
  if (o.json) {
    std::fputs(paper ? paper_json(cfg, reports).c_str() : (case_json(reports.front()) + "\n").c_str(), stdout);
  } else {
    std::printf("axis-sim %s: %s sensor, control rate %g Hz, step %g mm, %g s per case, 1 count = %g um\n",
                paper ? "paper" : "run", cfg.sensor.c_str(), cfg.control_rate_hz, cfg.step_m * 1e3, cfg.duration_s,
                cfg.encoder_resolution_m * 1e6);
    std::fputs(metrics_table(reports, cfg.encoder_resolution_m).c_str(), stdout);
  }
  if (!o.plot_dir.empty()) {
    if (int rc = plot(csv_dir, o.plot_dir, reports, cfg); rc != 0) return rc;
    if (!o.json) std::printf("plots: %s/fig9_y.png %s/fig10_uc.png\n", o.plot_dir.c_str(), o.plot_dir.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    print_help();
    return 2;
  }
  const std::string cmd = argv[1];
  if (cmd == "help" || cmd == "--help" || cmd == "-h") {
    print_help();
    return 0;
  }
  // These parse their own options (and their own --help).
  if (cmd == "sweep") return axis_sim::sweep_main(argc, argv);
  if (cmd == "identify") return axis_sim::identify_main(argc, argv);
  if (cmd == "drift-run") return axis_sim::drift_run_main(argc, argv);
  if (cmd == "friction-map") return axis_sim::friction_map_main(argc, argv);
  if (cmd == "track") return axis_sim::track_main(argc, argv);
  if (tools_common::wants_help(argc, argv, 2)) {
    print_help();
    return 0;
  }
  if (cmd != "run" && cmd != "paper") {
    std::fprintf(stderr, "axis-sim: unknown command '%s' (see axis-sim --help)\n", cmd.c_str());
    return 2;
  }
  Options o;
  if (auto err = parse_options(argc, argv, 2, o); !err.empty()) {
    std::fprintf(stderr, "axis-sim: %s\n", err.c_str());
    return 2;
  }
  if (auto err = check(o.cfg); !err.empty()) {
    std::fprintf(stderr, "axis-sim: %s\n", err.c_str());
    return 2;
  }
  std::vector<std::pair<std::string, SimConfig>> cases;
  if (cmd == "run") {
    cases.emplace_back(o.cfg.compensator, o.cfg);
  } else {
    for (auto& c : paper_cases(o.cfg)) cases.emplace_back(c.name, c.cfg);
  }
  return run(o, cases, cmd == "paper");
}
