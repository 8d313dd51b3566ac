// axis-stability: the firmware's stability certificate (firmware/stability/stability.hpp) for one parameter set,
// and the Nyquist plot of Fig. 8 with the sampled loop beside it. See `axis-stability --help`, docs/stability.md.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli_help.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/stability/linear_plant.hpp"
#include "firmware/stability/stability.hpp"
#include "json_out.hpp"
#include "python_script.hpp"

#ifndef AXIS_SOURCE_DIR
#define AXIS_SOURCE_DIR "."
#endif

namespace {

namespace fs = firmware::stability;
using firmware::axis::AxisParams;
using firmware::axis::ParamError;

void print_help() {
  const AxisParams d;
  std::printf(
      "usage: axis-stability [OPTIONS]\n"
      "\n"
      "Prints the stability certificate that the firmware checks whenever gains or plant parameters are set\n"
      "(firmware::axis::validate, docs/stability.md), for the paper's parameters unless changed by the options:\n"
      "  continuous loop  Eq. (7): (J*Kp - B*Kd)/(Kt*Kd^2) <= 1, the circle criterion for the sector [1, inf);\n"
      "                   the margin 1 + Re(1/G(jw)) of G(s) = Kt*(Kd*s + Kp)/(s*(J*s + B)) has its infimum\n"
      "                   1 - Eq.(7) as w -> inf\n"
      "  sampled loop     the plant under zero-order hold at the control rate, the velocity estimate, the PD and\n"
      "                   the delay, with u_n = k*u: stable at k = 1?, the largest stable gain k_limit, and the\n"
      "                   largest k2 for which the discrete circle criterion certifies the sector [1, k2]\n"
      "The firmware refuses a parameter set when Eq. (7) fails, the sampled loop is unstable at k = 1, or k2 is\n"
      "below the required minimum.\n"
      "\n"
      "options (--name VALUE or --name=VALUE):\n"
      "  --Kp N/m               proportional gain [default %g]\n"
      "  --Kd N*s/m             derivative gain [default %g]\n"
      "  --J kg                 nominal mass (plant model) [default %g]\n"
      "  --B kg/s               nominal viscous damping, >= 0 [default %g]\n"
      "  --Kt N                 force per command unit [default %g]\n"
      "  --control-rate Hz      the tick rate [default %g]\n"
      "  --velocity-window N    ticks of the backward-difference velocity, 1..%d [default %d]\n"
      "  --velocity-source S    encoder (backward difference), drive (the drive's velocity at the tick, as\n"
      "                         axis-sim's ideal sensor) or observer (the velocity observer on the count)\n"
      "                         [default encoder]\n"
      "  --observer-accel-noise A  the observer's acceleration noise sigma_a, m/s^2, > 0 [default %g]\n"
      "  --delay-ticks D        ticks between the tick's command and its effect: 0 in process, 1 over CAN in\n"
      "                         cyclic synchronous mode, 0..%d [default %d]\n"
      "  --min-k2 X             required certified sector [1, k2], >= 1 [default %g]\n"
      "  --plant P              rigid (Eq. 22: the mass J) or two-mass (motor and load on a compliant transmission,\n"
      "                         of total mass J; docs/stability.md \"Any linear plant\") [default rigid]\n"
      "  --resonance-hz F       two-mass: the free-free resonance, Hz, > 0 [default 60]\n"
      "  --damping-ratio Z      two-mass: its damping ratio, 0..1 [default 0.05]\n"
      "  --load-fraction R      two-mass: the load's share of J, (0, 1) [default 0.8: the simulator's two-mass\n"
      "                         default, 20 %% motor, 80 %% load]\n"
      "  --encoder-side S       two-mass: motor or load, where the encoder (and the drive's velocity) is\n"
      "                         [default motor]\n"
      "  --two-mass-table       instead of one report: the certificate of the given gains on the two-mass plant for\n"
      "                         resonances 30, 60, 120, 250 Hz x encoder on motor and load x delay 0 and 1 (a\n"
      "                         markdown table, as docs/compensation.md prints it)\n"
      "  --json                 one JSON object: the inputs, eq7, margin_inf, continuous_stable, sampled_stable,\n"
      "                         k_limit, k_limit_hz, k2, k2_hz, min_k2, verdict, passes, message, plant (and the\n"
      "                         two-mass inputs: resonance_hz, damping_ratio, load_fraction, encoder_side) (+ "
      "check_us)\n"
      "  --plot FILE.png        the Nyquist plots: G(jw) with the circle criterion's disk of [1, inf) (the paper's\n"
      "                         Fig. 8), and the sampled loop L(e^jθ) with the disk of [1, k2]. Needs\n"
      "                         /usr/bin/python3 with matplotlib (tools/plot/nyquist_plot.py)\n"
      "  --csv FILE.csv         where --plot writes the curve points (columns kind,x,re,im; kind continuous: x = w\n"
      "                         in rad/s, G(jw); sampled: x = f in Hz, L(e^jθ)) [default: FILE.csv beside the PNG]\n"
      "  --time                 also measure the check's cost: microseconds per validate() on this host (best of 10\n"
      "                         batches of 200 calls)\n"
      "  --help                 this text\n"
      "\n"
      "exit status: 0 the certificate passes, 3 the parameter set fails it (report printed), 2 bad usage,\n"
      "1 the plot could not be written.\n",
      static_cast<double>(d.gains.kp), static_cast<double>(d.gains.kd), static_cast<double>(d.plant.J_kg),
      static_cast<double>(d.plant.B_Nspm), static_cast<double>(d.plant.Kt), static_cast<double>(d.control_rate_hz),
      firmware::control::VelocityEstimatorConfig::kMaxWindowTicks, d.velocity.window_ticks,
      static_cast<double>(d.observer.accel_noise_mps2), firmware::axis::StabilitySettings::kMaxDelayTicks,
      d.stability.delay_ticks, static_cast<double>(d.stability.min_k2));
}

struct Options {
  AxisParams p{};
  bool two_mass = false;
  double resonance_hz = 60.0, damping_ratio = 0.05, load_fraction = 0.8;  // sim_hal::TwoMassParams' split
  fs::EncoderSide encoder_side = fs::EncoderSide::motor;
  bool table = false;
  bool json = false;
  bool time = false;
  std::string plot;
  std::string csv;  // the curve points; default: next to the plot
};

bool to_double(const std::string& s, double& x) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), x);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size() && std::isfinite(x);
}

bool to_int(const std::string& s, int& x) {
  auto r = std::from_chars(s.data(), s.data() + s.size(), x);
  return r.ec == std::errc{} && r.ptr == s.data() + s.size();
}

// A value refused by its option's check: "bad value for NAME: 'VALUE'".
struct BadValue : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Empty on success, else the message. The command line on CLI11 (tools/common/cli_help.hpp's conventions); the
// checks run as each option is read (trigger_on_parse), so the first bad value is the one reported. The help text is
// print_help()'s, which also gives the defaults.
std::string parse(int argc, char** argv, Options& o) {
  using Setter = std::function<bool(const std::string&)>;
  auto real = [](float& field) -> Setter {
    return [&field](const std::string& v) {
      double x = 0.0;
      if (!to_double(v, x)) return false;
      field = static_cast<float>(x);
      return true;
    };
  };
  auto integer = [](int& field) -> Setter { return [&field](const std::string& v) { return to_int(v, field); }; };
  auto text = [](std::string& field) -> Setter {
    return [&field](const std::string& v) {
      field = v;
      return !v.empty();
    };
  };
  CLI::App app{"", "axis-stability"};
  tools_common::configure_app(app, 25);
  const auto valued = [&app](const std::string& name, Setter set) {
    app.add_option_function<std::string>(name,
                                         [name, set](const std::string& v) {
                                           if (!set(v)) throw BadValue("bad value for " + name + ": '" + v + "'");
                                         })
        ->trigger_on_parse();
  };
  auto& p = o.p;
  valued("--Kp", real(p.gains.kp));
  valued("--Kd", real(p.gains.kd));
  valued("--J", real(p.plant.J_kg));
  valued("--B", real(p.plant.B_Nspm));
  valued("--Kt", real(p.plant.Kt));
  valued("--control-rate", real(p.control_rate_hz));
  valued("--min-k2", real(p.stability.min_k2));
  valued("--velocity-window", integer(p.velocity.window_ticks));
  valued("--delay-ticks", integer(p.stability.delay_ticks));
  valued("--plot", text(o.plot));
  valued("--csv", text(o.csv));
  valued("--plant", [&o](const std::string& v) {
    o.two_mass = v == "two-mass";
    return v == "rigid" || v == "two-mass";
  });
  valued("--resonance-hz", [&o](const std::string& v) { return to_double(v, o.resonance_hz) && o.resonance_hz > 0.0; });
  valued("--damping-ratio", [&o](const std::string& v) {
    return to_double(v, o.damping_ratio) && o.damping_ratio >= 0.0 && o.damping_ratio <= 1.0;
  });
  valued("--load-fraction", [&o](const std::string& v) {
    return to_double(v, o.load_fraction) && o.load_fraction > 0.0 && o.load_fraction < 1.0;
  });
  valued("--encoder-side", [&o](const std::string& v) {
    o.encoder_side = v == "load" ? fs::EncoderSide::load : fs::EncoderSide::motor;
    return v == "motor" || v == "load";
  });
  valued("--velocity-source", [&p](const std::string& v) {
    p.velocity_source = v == "drive"      ? firmware::axis::VelocitySource::drive
                        : v == "observer" ? firmware::axis::VelocitySource::observer
                                          : firmware::axis::VelocitySource::encoder_difference;
    return v == "encoder" || v == "drive" || v == "observer";
  });
  valued("--observer-accel-noise", real(p.observer.accel_noise_mps2));
  app.add_flag("--json", o.json);
  app.add_flag("--time", o.time);
  app.add_flag("--two-mass-table", o.table);
  try {
    app.parse(argc, argv);
  } catch (const BadValue& e) {
    return e.what();
  } catch (const CLI::ParseError& e) {
    return tools_common::cli_error_text(e);
  }
  if (const auto rest = app.remaining(); !rest.empty()) {
    std::string name = rest.front();
    if (const auto eq = name.find('='); eq != std::string::npos) name.resize(eq);
    return "unknown option '" + name + "' (see --help)";
  }
  AxisParams ranges = o.p;
  ranges.stability.check = false;  // the range checks only: the certificate is what we report
  if (const ParamError e = firmware::axis::validate(ranges); e != ParamError::ok) return firmware::axis::to_string(e);
  return {};
}

// The two-mass plant of the options (total mass, damping and Kt from the parameter set), sampled at the tick rate.
bool two_mass_polys(const AxisParams& p, double f_hz, double zeta, double share, fs::EncoderSide side,
                    fs::PlantPolys& out) {
  const fs::TwoMassParams q =
      fs::two_mass_from_resonance(p.plant.J_kg, share, f_hz, zeta, p.plant.B_Nspm, p.plant.Kt, side);
  return fs::sample(fs::two_mass_plant(q), 1.0 / static_cast<double>(p.control_rate_hz), out);
}

const char* verdict_name(ParamError v) {
  return v == ParamError::ok                 ? "ok"
         : v == ParamError::eq7_violated     ? "eq7_violated"
         : v == ParamError::sampled_unstable ? "sampled_unstable"
                                             : "sector_too_small";
}

// The markdown table of --two-mass-table.
int print_table(const Options& o) {
  std::printf(
      "| resonance | encoder | delay | sampled loop at k = 1 | k_limit | certified sector [1, k2] | verdict |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (double f : {30.0, 60.0, 120.0, 250.0}) {
    for (auto side : {fs::EncoderSide::motor, fs::EncoderSide::load}) {
      for (int d : {0, 1}) {
        AxisParams p = o.p;
        p.stability.delay_ticks = d;
        fs::PlantPolys polys;
        if (!two_mass_polys(p, f, o.damping_ratio, o.load_fraction, side, polys)) return 2;
        const fs::StabilityReport r = fs::analyse(fs::loop_model(p), polys, static_cast<double>(p.stability.min_k2));
        char kl[32] = "-", k2[32] = "-";
        if (r.sampled_stable) {
          std::snprintf(kl, sizeof kl, "%.3g (%.0f Hz)", r.k_limit, r.k_limit_hz);
          std::snprintf(k2, sizeof k2, "[1, %.3g]", r.k2);
        }
        std::printf("| %g Hz | %s | %d | %s | %s | %s | %s |\n", f, side == fs::EncoderSide::motor ? "motor" : "load",
                    d, r.sampled_stable ? "stable" : "**unstable**", kl, k2, verdict_name(r.verdict));
      }
    }
  }
  return 0;
}

// A figure for the plot script's arguments ("null" for inf and NaN, which it reads as absent).
std::string num(double x) {
  if (!std::isfinite(x)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", x);
  return b;
}

// The best of 10 batches of 200 validate() calls: the cost without the noise of other processes.
double check_cost_us(const AxisParams& p) {
  double best = 1e300;
  int sink = 0;
  for (int batch = 0; batch < 10; ++batch) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 200; ++i) sink += static_cast<int>(firmware::axis::validate(p));
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count() / 200.0);
  }
  if (sink < 0) std::puts("");
  return best;
}

// Numbers to 6 significant digits (as printed before the move to nlohmann-json); null for inf and NaN.
void print_json(const Options& o, const fs::StabilityReport& r, const char* message, double cost_us) {
  using tools_common::json_number;
  const fs::LoopModel& m = r.model;
  tools_common::Json j{{"Kp", json_number(m.Kp, 6)},
                       {"Kd", json_number(m.Kd, 6)},
                       {"J_kg", json_number(m.J_kg, 6)},
                       {"B_Nspm", json_number(m.B_Nspm, 6)},
                       {"Kt", json_number(m.Kt, 6)},
                       {"control_rate_hz", json_number(m.control_rate_hz, 6)},
                       {"velocity_window", m.velocity_window},
                       {"velocity_source", m.observer ? "observer" : (m.measured_velocity ? "drive" : "encoder")},
                       {"delay_ticks", m.delay_ticks},
                       {"eq7", json_number(r.eq7, 6)},
                       {"margin_inf", json_number(r.margin_inf, 6)},
                       {"continuous_stable", r.continuous_stable},
                       {"sampled_stable", r.sampled_stable},
                       {"k_limit", json_number(r.k_limit, 6)},
                       {"k_limit_hz", json_number(r.k_limit_hz, 6)},
                       {"k2", json_number(r.k2, 6)},
                       {"k2_hz", json_number(r.k2_hz, 6)},
                       {"min_k2", json_number(r.min_k2, 6)},
                       {"verdict", verdict_name(r.verdict)},
                       {"passes", r.verdict == ParamError::ok},
                       {"message", message}};
  j["plant"] = o.two_mass ? "two-mass" : "rigid";
  if (o.two_mass) {
    j["resonance_hz"] = json_number(o.resonance_hz, 6);
    j["damping_ratio"] = json_number(o.damping_ratio, 6);
    j["load_fraction"] = json_number(o.load_fraction, 6);
    j["encoder_side"] = o.encoder_side == fs::EncoderSide::motor ? "motor" : "load";
  }
  if (cost_us > 0.0) j["check_us"] = json_number(cost_us, 6);
  std::printf("%s\n", tools_common::json_text(j).c_str());
}

// The curve points: G(jw) over w (log-spaced), and L(e^jθ) over θ in (0, pi] as f = θ/(2*pi*T).
bool write_csv(const std::string& path, const fs::StabilityReport& r, const fs::PlantPolys* plant) {
  std::ofstream f(path);
  f << "kind,x,re,im\n";
  char b[128];
  for (int i = 0; i <= 1200; ++i) {
    const double w = std::pow(10.0, -1.0 + 8.0 * i / 1200.0);
    const auto g = fs::continuous_response(r.model, w);
    std::snprintf(b, sizeof b, "continuous,%.9g,%.9g,%.9g\n", w, g.real(), g.imag());
    f << b;
  }
  const fs::SampledLoop s = plant != nullptr ? fs::discretise(r.model, *plant) : fs::discretise(r.model);
  for (int i = 0; i <= 3000; ++i) {
    const double t = i < 1000 ? 1e-5 * std::pow(1e4, i / 1000.0) : 0.1 + (std::numbers::pi - 0.1) * (i - 1000) / 2000.0;
    const auto l = fs::loop_response(s, t);
    std::snprintf(b, sizeof b, "sampled,%.9g,%.9g,%.9g\n", t / (2.0 * std::numbers::pi * s.T), l.real(),
                  i == 3000 ? 0.0 : l.imag());
    f << b;
  }
  return static_cast<bool>(f);
}

int plot(const std::string& png, std::string csv, const fs::StabilityReport& r, const fs::PlantPolys* plant) {
  if (csv.empty()) {
    csv = png;
    if (csv.size() > 4 && csv.substr(csv.size() - 4) == ".png") csv.resize(csv.size() - 4);
    csv += ".csv";
  }
  if (!write_csv(csv, r, plant)) {
    std::fprintf(stderr, "axis-stability: cannot write %s\n", csv.c_str());
    return 1;
  }
  const fs::LoopModel& m = r.model;
  char title[200];
  std::snprintf(title, sizeof title, "Kp = %g, Kd = %g, J = %g, B = %g, Kt = %g; %g Hz, %s, d = %d", m.Kp, m.Kd, m.J_kg,
                m.B_Nspm, m.Kt, m.control_rate_hz,
                m.observer            ? "observer"
                : m.measured_velocity ? "drive velocity"
                                      : ("N = " + std::to_string(m.velocity_window)).c_str(),
                m.delay_ticks);
  return tools_common::run_python_script("axis-stability",
                                         tools_common::script_path("AXIS_PLOT_SCRIPT", "tools/plot/nyquist_plot.py"),
                                         {"--csv", csv, "--out", png, "--eq7", num(r.eq7), "--k2", num(r.k2),
                                          "--k-limit", num(r.k_limit), "--min-k2", num(r.min_k2), "--title", title});
}

}  // namespace

int main(int argc, char** argv) {
  if (tools_common::wants_help(argc, argv, 1)) {
    print_help();
    return 0;
  }
  Options o;
  if (const std::string err = parse(argc, argv, o); !err.empty()) {
    std::fprintf(stderr, "axis-stability: %s\n", err.c_str());
    return 2;
  }
  if (o.table) return print_table(o);
  fs::PlantPolys polys;
  if (o.two_mass && !two_mass_polys(o.p, o.resonance_hz, o.damping_ratio, o.load_fraction, o.encoder_side, polys)) {
    std::fprintf(stderr, "axis-stability: the two-mass plant cannot be sampled at this rate\n");
    return 2;
  }
  const fs::StabilityReport r = o.two_mass
                                    ? fs::analyse(fs::loop_model(o.p), polys, static_cast<double>(o.p.stability.min_k2))
                                    : fs::analyse(o.p);
  char text[1024];
  fs::format(r, text, sizeof text);
  const double cost = o.time ? check_cost_us(o.p) : 0.0;
  if (o.json) {
    print_json(o, r, r.verdict == ParamError::ok ? "" : firmware::axis::to_string(r.verdict), cost);
  } else {
    if (o.two_mass) {
      std::printf(
          "plant: two-mass, total J = %g kg, load share %g, resonance %g Hz, damping ratio %g, encoder on the %s\n",
          static_cast<double>(o.p.plant.J_kg), o.load_fraction, o.resonance_hz, o.damping_ratio,
          o.encoder_side == fs::EncoderSide::motor ? "motor" : "load");
    }
    std::fputs(text, stdout);
    if (o.time) std::printf("check cost: %.1f us per validate() (host, best of 10 batches of 200)\n", cost);
  }
  if (!o.plot.empty()) {
    if (plot(o.plot, o.csv, r, o.two_mass ? &polys : nullptr) != 0) return 1;
    if (!o.json) std::printf("plot: %s\n", o.plot.c_str());
  }
  return r.verdict == ParamError::ok ? 0 : 3;
}
