#include "sweep.hpp"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "json_out.hpp"
#include "options.hpp"
#include "python_script.hpp"
#include "sim_hal/sim_drive.hpp"
#include "sweep_report.hpp"

#ifndef AXIS_SOURCE_DIR
#define AXIS_SOURCE_DIR "."
#endif

namespace axis_sim {
namespace {

void print_help() {
  std::printf(
      "usage: axis-sim sweep [OPTIONS]\n"
      "\n"
      "The robustness benchmark: runs every compensator over a grid of steps from rest and real-plant frictions that\n"
      "differ from the nominal design values, with the compensators' design values fixed (f_o, f_u, f_hat, Kubo\n"
      "threshold from the parameters below: by default f_o = 19.5, f_u = 5, f_hat = 10 N, threshold 1e-3 m/s).\n"
      "\n"
      "grid (per compensator):\n"
      "  steps           +-{0.1, 0.3, 1, 3, 10, 20} mm (12)\n"
      "  friction        fs+ = fs*k and fc+ = fc*k for k in {1-X, 1-X/2, 1, 1+X/2, 1+X} each (X = --friction-spread,\n"
      "                  nominal fs, fc = --fs, --fc: 13, 10 N), pairs with fs+ <= fc+ dropped; the -x direction\n"
      "                  the same, or both scaled by 0.9, or by 1.1, clipped to [1-X, 1+X] times nominal; variants\n"
      "                  with fs- <= fc- or equal to another variant after clipping dropped (default: 64 sets)\n"
      "  Stribeck        1e-3 and 1e-2 m/s\n"
      "  drive delay     every compensator at --drive-delay-ticks (0: in process), and the shipped compensator\n"
      "                  (proposed-sampled) also at --shipped-delay-ticks (1: a CiA 402 drive over CAN, whose\n"
      "                  command computed from the feedback of tick n acts from tick n+1)\n"
      "  each run        --duration (2 s), at --control-rate (1 kHz) with the --encoder-resolution (1 um) encoder\n"
      "Exact compensation does not depend on the friction: it runs once per step and delay and stands for every grid\n"
      "point at that delay.\n"
      "\n"
      "verdicts, per compensator:\n"
      "  pass            |final error| <= 1 encoder count and no limit cycle (>= 4 velocity reversals with >= 2\n"
      "                  counts peak to peak) over the last 0.5 s\n"
      "  worst |e|, os   largest |final error| and overshoot, in counts in the table\n"
      "  t/te            settling time to +-1 count (the last time the error left the band) over exact\n"
      "                  compensation's on the same step at the same delay. A run that does not settle counts as\n"
      "                  infinite: the worst ratio is then inf (JSON null) and 'unsettled' counts such runs; the\n"
      "                  median is over all cases with unsettled ones sorted as +inf (inf if the middle falls on\n"
      "                  them; the mean of the middle two for an even count)\n"
      "  Eqs. (5)/(6)    for every case: f_o >= fs and f_u <= fc of the real plant, per direction (with symmetric\n"
      "                  f_o, f_u: f_o >= max(fs+, fs-), f_u <= min(fc+, fc-)). The headline totals are over the\n"
      "                  cases where they hold; violating cases are totalled apart (none at the default spread,\n"
      "                  19.5 >= 15.6 and 5 <= 8, nor up to a spread of 0.5: 13*1.5 = 19.5, 10*0.5 = 5;\n"
      "                  --friction-spread 0.6 has some)\n"
      "\n"
      "sweep options:\n"
      "  --friction-spread X   friction factors {1-X, 1-X/2, 1, 1+X/2, 1+X}, 0 <= X < 1 [default 0.2]\n"
      "  --plants LIST         comma-separated plants, each a sweep of the whole grid with its own exact references:\n"
      "                        rigid | two-mass:HZ:motor|load (resonance, encoder side; the base's J, B and\n"
      "                        friction split by --motor-share) [default: the base configuration's plant]\n"
      "  --disturbances LIST   comma-separated: none | cogging (1 N, 1 mm) | noise (0.2 N per tick) | load (a\n"
      "                        random load force, 1 N at 1 Hz) | all; crossed with --plants [default: the base's]\n"
      "                        With either, the output is one table per plant and disturbance set (--json:\n"
      "                        {\"variants\": [{\"plant\", \"disturbances\", \"sweep\": the sweep's object}]})\n"
      "  --drift LIST          comma-separated friction drift levels, each D (both directions) or D+/D- (per\n"
      "                        direction), in (-1, 1): every set's f_s and f_c of +x scaled by 1 + D+, of -x by\n"
      "                        1 + D-, the design values (--fo, --fu, --f-hat) left as they are; one sweep each\n"
      "  --ripple LIST         comma-separated position ripples R in [0, 0.9]: every friction force scaled by\n"
      "                        1 + R sin(2 pi x / P), P = --friction-position-period (1 mm); one sweep each.\n"
      "                        Eqs. (5)/(6) are judged at the drifted friction and at the ripple's peak\n"
      "                        (f_s (1 + R), f_c (1 - R)); drift, ripple, plants and disturbances are crossed\n"
      "                        (--json: variants[] also hold drift_pos, drift_neg and ripple)\n"
      "  --fc-min K            f_c's factors also below 1-X, in steps of X/2 down to K, for large Stribeck drops\n"
      "                        (0.6: fs/fc up to 2.6; f_u = 5 N stays <= 0.6 * 10 N) [default: none below 1-X]\n"
      "  --steps LIST          comma-separated steps, m, nonzero [default the 12 above]\n"
      "  --stribeck LIST       comma-separated Stribeck velocities, m/s [default 1e-3,1e-2]\n"
      "  --compensators LIST   comma-separated [default exact,conventional,kubo,proposed,proposed-sampled]\n"
      "  --duration S          simulated time per run [default 2]\n"
      "  --drive-delay-ticks LIST   comma-separated transport delays of the simulated drive, ticks, 0..8, for\n"
      "                        every compensator [default 0, or drive-delay-ticks of --params]\n"
      "  --shipped-delay-ticks LIST  comma-separated further delays, ticks, at which proposed-sampled also runs;\n"
      "                        'none' for none [default 1]\n"
      "  --threads N           worker threads [default: hardware concurrency, %u here]\n"
      "  --csv FILE            write every case: compensator, step_m, fs_pos, fs_neg, fc_pos, fc_neg,\n"
      "                        stribeck_velocity, eq5_eq6_hold, pass, overshoot_m, final_error_m, peak_to_peak_m,\n"
      "                        velocity_reversals, limit_cycle, settling_time_1count_s (empty: never), settling_ratio\n"
      "                        (inf: unsettled), drive_delay_ticks; flags as 0/1\n"
      "  --plot FILE.png       pass fraction over the fs+-fc+ plane, one panel per compensator and delay (named\n"
      "                        'NAME d=D' beyond the first delay), by tools/plot/sweep_plot.py from a temporary\n"
      "                        FILE.png.tmp.csv; needs python3-matplotlib (/usr/bin/python3, or $AXIS_PYTHON)\n"
      "  --json                print one JSON object instead of the table:\n"
      "                        {runs, cases, duration_s, wall_time_s, threads, grid: {...}, compensators: [{name,\n"
      "                        cases, pass_fraction, worst_final_error_m, worst_overshoot_m, median_settling_ratio,\n"
      "                        worst_settling_ratio (null: inf), unsettled, drive_delay_ticks, violating_eq5_eq6:\n"
      "                        {same}, all: {same}}] at the first --drive-delay-ticks, by_delay: [the same for every\n"
      "                        compensator and delay], certificates: [{delay_ticks, verdict, eq7, sampled_stable, k2,\n"
      "                        k2_hz, k_limit, k_limit_hz (null: inf), min_k2}] per delay}\n"
      "                        where runs counts the simulations (exact once per step and delay)\n"
      "  --params FILE         parameter file as for axis-sim run\n"
      "Every parameter of axis-sim run (axis-sim --help) sets the base configuration, e.g. --fo, --fu, --f-hat,\n"
      "--breakaway-ramp, --target-band, --sensor; the grid sets the compensator, the step and the real friction, so\n"
      "--step, --compensator, --stribeck-velocity, --fs-neg, --fc-neg are refused as flags (and overridden if they "
      "come\n"
      "from a parameter file), and --fs, --fc (or --fs-pos, --fc-pos) set the nominal friction of the grid. Each "
      "case's\n"
      "certificate assumes at least its drive delay; the table prints the certificate at every delay of the grid.\n"
      "\n"
      "Progress goes to stderr when it is a terminal. Exit status: 0 success, 2 bad usage or parameters, 1 a run or\n"
      "output failed.\n",
      std::max(1u, std::thread::hardware_concurrency()));
}

bool parse_double(const std::string& s, double& out) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && std::isfinite(out);
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t b = 0;
  for (std::size_t e; (e = s.find(',', b)) != std::string::npos; b = e + 1) out.push_back(s.substr(b, e - b));
  out.push_back(s.substr(b));
  return out;
}

std::string parse_numbers(const std::string& flag, const std::string& v, std::vector<double>& out) {
  out.clear();
  for (const auto& item : split(v)) {
    double x = 0;
    if (!parse_double(item, x)) return flag + ": not a finite number: '" + item + "'";
    out.push_back(x);
  }
  return {};
}

std::string parse_delays(const std::string& flag, const std::string& v, std::vector<int>& out) {
  out.clear();
  if (v == "none") return {};
  for (const auto& item : split(v)) {
    int d = 0;
    const auto r = std::from_chars(item.data(), item.data() + item.size(), d);
    if (r.ec != std::errc{} || r.ptr != item.data() + item.size() || d < 0 ||
        d > sim_hal::SimDriveParams::kMaxDelayTicks) {
      return flag + ": not a delay in [0, " + std::to_string(sim_hal::SimDriveParams::kMaxDelayTicks) + "] ticks: '" +
             item + "'";
    }
    if (std::find(out.begin(), out.end(), d) != out.end()) return flag + ": " + item + " twice";
    out.push_back(d);
  }
  return {};
}

// A plant of --plants or a disturbance set of --disturbances: its label and what it sets in the base configuration.
struct Variant {
  std::string label;
  std::function<void(SimConfig&)> apply;
  std::function<void(GridSpec&)> apply_grid = [](GridSpec&) {};
};

struct SweepOptions {
  GridSpec grid;
  std::vector<Variant> plants, disturbances;  // empty: the base configuration's own
  std::vector<Variant> drifts, ripples;       // empty: none
  bool delays_given = false;
  unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  Options o;
};

// "rigid" or "two-mass:F:SIDE" (F the resonance in Hz, SIDE motor or load).
std::string parse_plants(const std::string& v, std::vector<Variant>& out) {
  std::stringstream ss(v);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "rigid") {
      out.push_back({item, [](SimConfig& c) { c.plant_model = "rigid"; }});
      continue;
    }
    const auto a = item.find(':'), b = item.rfind(':');
    double f = 0.0;
    const std::string side = b == std::string::npos ? "" : item.substr(b + 1);
    if (item.rfind("two-mass:", 0) != 0 || a == b || !parse_double(item.substr(a + 1, b - a - 1), f) || !(f > 0.0) ||
        (side != "motor" && side != "load")) {
      return "--plants: not rigid or two-mass:HZ:motor|load: '" + item + "'";
    }
    out.push_back({item, [f, side](SimConfig& c) {
                     c.plant_model = "two-mass";
                     c.resonance_hz = f;
                     c.encoder_side = side;
                   }});
  }
  return out.empty() ? "--plants: empty list" : "";
}

// none | cogging (1 N, 1 mm) | noise (the drive's force, 0.2 N) | load (a random force on the load, 1 N at 1 Hz) | all.
std::string parse_disturbances(const std::string& v, std::vector<Variant>& out) {
  std::stringstream ss(v);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const bool all = item == "all";
    if (item != "none" && item != "cogging" && item != "noise" && item != "load" && !all) {
      return "--disturbances: not none, cogging, noise, load or all: '" + item + "'";
    }
    out.push_back({item, [item, all](SimConfig& c) {
                     auto& d = c.disturbances;
                     if (all || item == "cogging") d.cogging_N = 1.0, d.cogging_period_m = 1e-3;
                     if (all || item == "noise") d.torque_noise_N = 0.2;
                     if (all || item == "load") d.load_random_N = 1.0, d.load_random_bandwidth_Hz = 1.0;
                   }});
  }
  return out.empty() ? "--disturbances: empty list" : "";
}

// D (both directions) or D+/D- (per direction): relative drift levels in (-1, 1), e.g. 0.3 or 0.3/-0.3.
std::string parse_drifts(const std::string& v, std::vector<Variant>& out) {
  for (const std::string& item : split(v)) {
    const auto slash = item.find('/');
    double dp = 0.0, dn = 0.0;
    const bool ok = slash == std::string::npos
                        ? parse_double(item, dp) && (dn = dp, true)
                        : parse_double(item.substr(0, slash), dp) && parse_double(item.substr(slash + 1), dn);
    if (!ok || !(std::fabs(dp) < 1.0) || !(std::fabs(dn) < 1.0)) {
      return "--drift: not D or D+/D- with each in (-1, 1): '" + item + "'";
    }
    out.push_back({item, [](SimConfig&) {},
                   [dp, dn](GridSpec& g) {
                     g.drift_pos = dp;
                     g.drift_neg = dn;
                   }});
  }
  return out.empty() ? "--drift: empty list" : "";
}

// R: the relative position ripple of every friction force, in [0, 0.9], over the base's friction-position-period.
std::string parse_ripples(const std::string& v, std::vector<Variant>& out) {
  for (const std::string& item : split(v)) {
    double r = 0.0;
    if (!parse_double(item, r) || !(r >= 0.0 && r <= 0.9)) return "--ripple: not a number in [0, 0.9]: '" + item + "'";
    out.push_back({item, [r](SimConfig& c) { c.plant.friction.position_ripple = r; }});
  }
  return out.empty() ? "--ripple: empty list" : "";
}

std::string set_sweep_option(const std::string& name, const std::string& v, SweepOptions& so) {
  GridSpec& g = so.grid;
  if (name == "friction-spread") {
    if (!parse_double(v, g.friction_spread) || g.friction_spread < 0.0 || g.friction_spread >= 1.0) {
      return "--friction-spread must be a number in [0, 1)";
    }
  } else if (name == "plants") {
    if (auto err = parse_plants(v, so.plants); !err.empty()) return err;
  } else if (name == "disturbances") {
    if (auto err = parse_disturbances(v, so.disturbances); !err.empty()) return err;
  } else if (name == "drift") {
    if (auto err = parse_drifts(v, so.drifts); !err.empty()) return err;
  } else if (name == "ripple") {
    if (auto err = parse_ripples(v, so.ripples); !err.empty()) return err;
  } else if (name == "fc-min") {
    if (!parse_double(v, g.fc_min_factor) || g.fc_min_factor < 0.0 || g.fc_min_factor >= 1.0) {
      return "--fc-min must be a number in [0, 1)";
    }
  } else if (name == "steps") {
    if (auto err = parse_numbers("--steps", v, g.steps_m); !err.empty()) return err;
    for (double s : g.steps_m) {
      if (s == 0.0) return "--steps: a step of 0 has no settling time to compare";
    }
  } else if (name == "stribeck") {
    if (auto err = parse_numbers("--stribeck", v, g.stribeck_mps); !err.empty()) return err;
  } else if (name == "compensators") {
    g.compensators = split(v);
    static const char* known[] = {"none", "exact", "conventional", "kubo", "proposed", "proposed-sampled"};
    for (std::size_t i = 0; i < g.compensators.size(); ++i) {
      if (std::find(std::begin(known), std::end(known), g.compensators[i]) == std::end(known)) {
        return "--compensators: unknown '" + g.compensators[i] +
               "' (none, exact, conventional, kubo, proposed, proposed-sampled)";
      }
      for (std::size_t j = 0; j < i; ++j) {
        if (g.compensators[i] == g.compensators[j]) return "--compensators: '" + g.compensators[i] + "' twice";
      }
    }
  } else if (name == "drive-delay-ticks") {
    if (auto err = parse_delays("--drive-delay-ticks", v, g.drive_delays); !err.empty()) return err;
    if (g.drive_delays.empty()) return "--drive-delay-ticks: at least one delay";
    so.delays_given = true;
  } else if (name == "shipped-delay-ticks") {
    if (auto err = parse_delays("--shipped-delay-ticks", v, g.shipped_delays); !err.empty()) return err;
  } else if (name == "threads") {
    int n = 0;
    const auto r = std::from_chars(v.data(), v.data() + v.size(), n);
    if (r.ec != std::errc{} || r.ptr != v.data() + v.size() || n < 1 || n > 256) {
      return "--threads must be an integer in [1, 256]";
    }
    so.threads = static_cast<unsigned>(n);
  }
  return {};
}

// The sweep's own flags are taken here; everything else goes to parse_options.
std::string parse(int argc, char** argv, SweepOptions& so) {
  static const char* own[] = {"friction-spread",
                              "fc-min",
                              "plants",
                              "disturbances",
                              "drift",
                              "ripple",
                              "steps",
                              "stribeck",
                              "compensators",
                              "drive-delay-ticks",
                              "shipped-delay-ticks",
                              "threads"};
  static const char* grid_set[] = {"step", "compensator", "stribeck-velocity", "fs-neg", "fc-neg"};
  std::vector<std::string> rest;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    std::string name = a.rfind("--", 0) == 0 ? a.substr(2) : std::string();
    const auto eq = name.find('=');
    if (eq != std::string::npos) name.resize(eq);
    bool mine = false;
    for (const char* n : own) mine = mine || name == n;
    for (const char* n : grid_set) {
      if (name == n) return "--" + name + " is set by the sweep's grid (see axis-sim sweep --help)";
    }
    if (!mine) {
      rest.push_back(a);
      continue;
    }
    std::string value;
    if (eq != std::string::npos) {
      value = a.substr(eq + 3);
    } else if (i + 1 < argc) {
      value = argv[++i];
    } else {
      return "option --" + name + " needs a value";
    }
    if (auto err = set_sweep_option(name, value, so); !err.empty()) return err;
  }
  std::vector<char*> rargv;
  for (auto& s : rest) rargv.push_back(s.data());
  if (auto err = parse_options(static_cast<int>(rargv.size()), rargv.data(), 0, so.o); !err.empty()) return err;
  if (auto err = check(so.o.cfg); !err.empty()) return err;
  if (!so.delays_given) so.grid.drive_delays = {so.o.cfg.drive_delay_ticks};
  so.grid.fs_nominal_N = so.o.cfg.plant.friction.fs_pos_N;
  so.grid.fc_nominal_N = so.o.cfg.plant.friction.fc_pos_N;
  if (so.grid.steps_m.empty()) so.grid.steps_m = default_steps_m();
  if (so.grid.stribeck_mps.empty() || so.grid.compensators.empty()) return "empty --stribeck or --compensators";
  return {};
}

std::string describe(const SweepCase& c) {
  char b[200];
  std::snprintf(b, sizeof b, "%s, step %g m, fs %g/%g N, fc %g/%g N, Stribeck %g m/s, drive delay %d",
                c.compensator.c_str(), c.step_m, c.friction.fs_pos_N, c.friction.fs_neg_N, c.friction.fc_pos_N,
                c.friction.fc_neg_N, c.stribeck_mps, c.drive_delay_ticks);
  return b;
}

int plot(const std::string& csv, const std::string& png, const SweepResult& r) {
  std::string delays;
  for (int d : r.grid.drive_delays) delays += (delays.empty() ? "" : ",") + std::to_string(d);
  std::string extra;
  for (int d : compensator_delays(r.grid, kShippedCompensator)) {
    if (std::find(r.grid.drive_delays.begin(), r.grid.drive_delays.end(), d) != r.grid.drive_delays.end()) continue;
    extra += (extra.empty() ? "" : ",") + std::to_string(d);
  }
  if (std::find(r.grid.compensators.begin(), r.grid.compensators.end(), kShippedCompensator) ==
      r.grid.compensators.end()) {
    extra.clear();
  }
  if (!extra.empty()) delays += std::string(" (") + kShippedCompensator + " also " + extra + ")";
  char title[300];
  std::snprintf(title, sizeof title,
                "axis-sim sweep: %zu steps, fs = %g N and fc = %g N +-%g %%, %zu Stribeck velocities, %g Hz, "
                "drive delay %s tick(s)",
                r.grid.steps_m.size(), r.grid.fs_nominal_N, r.grid.fc_nominal_N, r.grid.friction_spread * 100.0,
                r.grid.stribeck_mps.size(), r.base.control_rate_hz, delays.c_str());
  return tools_common::run_python_script(
      "axis-sim sweep", tools_common::script_path("AXIS_SWEEP_PLOT_SCRIPT", "tools/plot/sweep_plot.py"),
      {"--csv", csv, "--out", png, "--title", title, "--fs-nominal", std::to_string(r.grid.fs_nominal_N),
       "--fc-nominal", std::to_string(r.grid.fc_nominal_N)});
}

// One sweep over the grid on the base configuration; prints its table (or returns its JSON in `json`).
int run_one(const SweepOptions& so, const GridSpec& grid, const SimConfig& base, std::string* json) {
  SweepResult r;
  r.grid = grid;
  r.base = base;
  r.threads = so.threads;
  r.friction_sets = friction_sets(r.grid);
  r.cases = build_cases(r.grid, r.base);
  if (r.cases.empty()) {
    std::fprintf(stderr, "axis-sim sweep: the grid is empty (no friction set with fs > fc)\n");
    return 2;
  }
  for (const auto& c : r.cases) {  // cheap, and a bad case should stop the sweep before it starts
    if (auto err = check(case_config(r.base, c)); !err.empty()) {
      std::fprintf(stderr, "axis-sim sweep: %s: %s\n", describe(c).c_str(), err.c_str());
      return 2;
    }
  }
  try {
    r.run = run_sweep(r.base, r.cases, r.threads, isatty(STDERR_FILENO) != 0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "axis-sim sweep: %s\n", e.what());
    return 1;
  }
  for (std::size_t i = 0; i < r.cases.size(); ++i) {
    r.outcomes.push_back(outcome(r.run.metrics[i], r.run.exact[i], r.base.encoder_resolution_m));
  }
  r.summary = summarize(r.grid.compensators, r.cases, r.outcomes);

  const std::string& png = so.o.plot_dir;
  const std::string& csv = so.o.csv_dir;
  // The plot reads its own copy, with the delay in the compensator's name, so that each delay gets its panel.
  const std::string plot_csv = png.empty() ? std::string() : png + ".tmp.csv";
  for (const auto& [path, labelled] : {std::pair{csv, false}, std::pair{plot_csv, true}}) {
    if (path.empty()) continue;
    if (auto err = write_sweep_csv(path, r, labelled); !err.empty()) {
      std::fprintf(stderr, "axis-sim sweep: %s\n", err.c_str());
      return 1;
    }
  }
  if (json != nullptr) {
    *json = sweep_json(r);
  } else {
    std::fputs(so.o.json ? sweep_json(r).c_str() : sweep_table(r).c_str(), stdout);
  }
  if (!png.empty()) {
    const int rc = plot(plot_csv, png, r);
    std::remove(plot_csv.c_str());
    if (rc != 0) return rc;
    if (!so.o.json) std::printf("plot: %s\n", png.c_str());
  }
  return 0;
}

}  // namespace

int sweep_main(int argc, char** argv) {
  if (tools_common::wants_help(argc, argv, 2)) {
    print_help();
    return 0;
  }
  SweepOptions so;
  so.grid.shipped_delays = {1};  // the CAN path's delay (docs/compensation.md, "Over CAN: one tick of delay")
  if (auto err = parse(argc, argv, so); !err.empty()) {
    std::fprintf(stderr, "axis-sim sweep: %s\n", err.c_str());
    return 2;
  }
  if (so.plants.empty() && so.disturbances.empty() && so.drifts.empty() && so.ripples.empty()) {
    return run_one(so, so.grid, so.o.cfg, nullptr);
  }
  // The plant, disturbance, drift and ripple dimensions: one sweep of the grid per combination, each against its own
  // exact references.
  const auto or_base = [](const std::vector<Variant>& v) {
    return v.empty() ? std::vector<Variant>{{"base", [](SimConfig&) {}}} : v;
  };
  const std::vector<Variant> plants = or_base(so.plants), dists = or_base(so.disturbances);
  const std::vector<Variant> drifts = so.drifts.empty() ? std::vector<Variant>{{"0", [](SimConfig&) {}}} : so.drifts;
  const std::vector<Variant> ripples =
      so.ripples.empty() ? std::vector<Variant>{{"base", [](SimConfig&) {}}} : so.ripples;
  if ((plants.size() * dists.size() * drifts.size() * ripples.size() > 1) &&
      (!so.o.csv_dir.empty() || !so.o.plot_dir.empty())) {
    std::fprintf(stderr,
                 "axis-sim sweep: --csv and --plot take one plant, disturbance set, drift and ripple at a time\n");
    return 2;
  }
  tools_common::Json variants = tools_common::Json::array();
  for (const auto& p : plants) {
    for (const auto& d : dists) {
      for (const auto& dr : drifts) {
        for (const auto& rp : ripples) {
          SimConfig base = so.o.cfg;
          GridSpec grid = so.grid;
          for (const Variant* v : {&p, &d, &dr, &rp}) {
            v->apply(base);
            v->apply_grid(grid);
          }
          const std::string label =
              "plant " + p.label + ", disturbances " + d.label + ", drift " + dr.label + ", ripple " + rp.label;
          if (auto err = check(base); !err.empty()) {
            std::fprintf(stderr, "axis-sim sweep: %s: %s\n", label.c_str(), err.c_str());
            return 2;
          }
          if (!so.o.json) std::printf("== %s\n", label.c_str());
          std::string json;
          if (const int rc = run_one(so, grid, base, so.o.json ? &json : nullptr); rc != 0) return rc;
          if (so.o.json) {
            variants.push_back({{"plant", p.label},
                                {"disturbances", d.label},
                                {"drift_pos", grid.drift_pos},
                                {"drift_neg", grid.drift_neg},
                                {"ripple", base.plant.friction.position_ripple},
                                {"sweep", tools_common::Json::parse(json)}});
          }
          if (!so.o.json) std::printf("\n");
        }
      }
    }
  }
  if (so.o.json) std::printf("%s\n", tools_common::json_text(tools_common::Json{{"variants", variants}}, 1).c_str());
  return 0;
}

}  // namespace axis_sim
