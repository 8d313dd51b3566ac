#include "options.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <sstream>

#include "table_file.hpp"

namespace axis_sim {
namespace {

struct Param {
  const char* name;
  const char* unit;
  const char* help;
  std::function<std::string(SimConfig&, const std::string&)> set;
  std::function<std::string(const SimConfig&)> get;
};

// The shortest text that reads back as the same double (std::to_chars): a dumped file reproduces the run bit for
// bit, and round values stay readable ("0.1", "28250"). 10 significant digits lost the rest.
std::string fmt(double x) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

bool parse_double(const std::string& s, double& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  auto r = std::from_chars(b, e, out);
  return r.ec == std::errc{} && r.ptr == e && std::isfinite(out);
}

template <typename Get>
Param numref(const char* name, const char* unit, const char* help, Get field) {
  return {name, unit, help,
          [field](SimConfig& c, const std::string& v) -> std::string {
            double x = 0;
            if (!parse_double(v, x)) return "not a finite number: '" + v + "'";
            for (double* f : field(c)) *f = x;
            return {};
          },
          [field](const SimConfig& c) { return fmt(*field(const_cast<SimConfig&>(c)).front()); }};
}

// A numeric parameter bound to one or more top-level fields (a symmetric name like "f-hat" sets both directions).
Param num(const char* name, const char* unit, const char* help, std::vector<double SimConfig::*> fields) {
  return numref(name, unit, help, [fields](SimConfig& c) {
    std::vector<double*> out;
    for (auto f : fields) out.push_back(&(c.*f));
    return out;
  });
}

Param integer(const char* name, const char* unit, const char* help, int SimConfig::*field) {
  return {name, unit, help,
          [field](SimConfig& c, const std::string& v) -> std::string {
            int x = 0;
            auto r = std::from_chars(v.data(), v.data() + v.size(), x);
            if (r.ec != std::errc{} || r.ptr != v.data() + v.size()) return "not an integer: '" + v + "'";
            c.*field = x;
            return {};
          },
          [field](const SimConfig& c) { return std::to_string(c.*field); }};
}

Param word(const char* name, const char* unit, const char* help, std::string SimConfig::*field) {
  return {name, unit, help,
          [field](SimConfig& c, const std::string& v) -> std::string {
            c.*field = v;
            return {};
          },
          [field](const SimConfig& c) { return c.*field; }};
}

using V = std::vector<double*>;

const std::vector<Param>& table() {
  static const std::vector<Param> t = {
      // Plant, Eq. (22) with the corrected A, and its friction.
      numref("J", "kg", "inertia (moving mass)", [](SimConfig& c) { return V{&c.plant.J_kg}; }),
      numref("B", "kg/s", "viscous damping", [](SimConfig& c) { return V{&c.plant.B_Nspm}; }),
      numref("Kt", "N/unit", "force per command unit", [](SimConfig& c) { return V{&c.plant.Kt}; }),
      numref("fs", "N", "static (break-away) friction, both directions",
             [](SimConfig& c) {
               return V{&c.plant.friction.fs_pos_N, &c.plant.friction.fs_neg_N};
             }),
      numref("fs-pos", "N", "static friction, motion in +x",
             [](SimConfig& c) { return V{&c.plant.friction.fs_pos_N}; }),
      numref("fs-neg", "N", "static friction, motion in -x",
             [](SimConfig& c) { return V{&c.plant.friction.fs_neg_N}; }),
      numref("fc", "N", "Coulomb friction, both directions",
             [](SimConfig& c) {
               return V{&c.plant.friction.fc_pos_N, &c.plant.friction.fc_neg_N};
             }),
      numref("fc-pos", "N", "Coulomb friction, motion in +x",
             [](SimConfig& c) { return V{&c.plant.friction.fc_pos_N}; }),
      numref("fc-neg", "N", "Coulomb friction, motion in -x",
             [](SimConfig& c) { return V{&c.plant.friction.fc_neg_N}; }),
      numref("stribeck-velocity", "m/s", "Stribeck velocity vs of F(v) = fc + (fs - fc)*exp(-(v/vs)^2)",
             [](SimConfig& c) { return V{&c.plant.friction.stribeck_velocity_mps}; }),
      numref("friction-position-ripple", "1", "relative friction ripple over position (0: none)",
             [](SimConfig& c) { return V{&c.plant.friction.position_ripple}; }),
      numref("friction-position-period", "m", "period of the position ripple",
             [](SimConfig& c) { return V{&c.plant.friction.position_period_m}; }),
      numref("friction-time-variation", "1", "relative slow friction variation over time (0: none)",
             [](SimConfig& c) { return V{&c.plant.friction.time_variation}; }),
      numref("friction-time-period", "s", "period of the time variation",
             [](SimConfig& c) { return V{&c.plant.friction.time_period_s}; }),
      numref("sim-step", "s", "largest integration step of the plant (results do not depend on it)",
             [](SimConfig& c) { return V{&c.plant.max_step_s}; }),
      // The plant model (8/10): rigid or two-mass, and what a real axis adds.
      word("plant", "", "rigid (Eq. 22) | two-mass (motor and load on a compliant transmission)",
           &SimConfig::plant_model),
      num("motor-share", "1", "two-mass: the motor's share of J, B and the friction (the load has the rest)",
          {&SimConfig::motor_share}),
      num("resonance-hz", "Hz", "two-mass: the transmission's free-free resonance", {&SimConfig::resonance_hz}),
      num("damping-ratio", "1", "two-mass: its damping ratio, [0, 1)", {&SimConfig::damping_ratio}),
      word("encoder-side", "", "two-mass: motor | load, the mass the encoder reads", &SimConfig::encoder_side),
      numref("cogging", "N", "cogging force amplitude on the motor, position-periodic (0: none)",
             [](SimConfig& c) { return V{&c.disturbances.cogging_N}; }),
      numref("cogging-period", "m", "period of the cogging force",
             [](SimConfig& c) { return V{&c.disturbances.cogging_period_m}; }),
      numref("torque-noise", "N", "the drive's force noise, Gaussian standard deviation per tick (0: none)",
             [](SimConfig& c) { return V{&c.disturbances.torque_noise_N}; }),
      numref("load-step", "N", "a step of force on the load (0: none)",
             [](SimConfig& c) { return V{&c.disturbances.load_step_N}; }),
      numref("load-step-time", "s", "when the load's force step starts",
             [](SimConfig& c) { return V{&c.disturbances.load_step_time_s}; }),
      numref("load-random", "N", "a random force on the load, standard deviation (0: none)",
             [](SimConfig& c) { return V{&c.disturbances.load_random_N}; }),
      numref("load-random-bandwidth", "Hz", "bandwidth of the random load force (first order)",
             [](SimConfig& c) { return V{&c.disturbances.load_random_bandwidth_Hz}; }),
      Param{"disturbance-seed", "", "seed of the torque noise and the random load force",
            [](SimConfig& c, const std::string& v) -> std::string {
              std::uint64_t x = 0;
              auto r = std::from_chars(v.data(), v.data() + v.size(), x);
              if (r.ec != std::errc{} || r.ptr != v.data() + v.size()) return "not an integer: '" + v + "'";
              c.disturbances.seed = x;
              return {};
            },
            [](const SimConfig& c) { return std::to_string(c.disturbances.seed); }},
      // Sensor and drive.
      word("sensor", "", "encoder (counts, velocity estimated from them) | ideal (true position and velocity)",
           &SimConfig::sensor),
      num("encoder-resolution", "m/count", "encoder resolution (also the count of the metrics)",
          {&SimConfig::encoder_resolution_m}),
      num("torque-limit", "N", "clamp on |u_c| (drive and firmware)", {&SimConfig::torque_limit}),
      integer("drive-delay-ticks", "ticks",
              "simulated drive's transport delay d, 0..8: the command of tick k acts from tick k+d (0 in process, "
              "1 a CiA 402 drive in cyclic synchronous torque mode over CAN); the certificate assumes at least d",
              &SimConfig::drive_delay_ticks),
      integer("drive-rated-torque-mN", "mN",
              "simulated drive's torque unit: > 0 rounds each command to per mille of this rated torque, as a CiA "
              "402 drive over CAN does (sim-drive's default 10000: 0.01 N); 0: exact",
              &SimConfig::drive_rated_torque_mN),
      // Controller.
      num("control-rate", "Hz", "rate of the firmware tick", {&SimConfig::control_rate_hz}),
      integer("stability-check", "0|1", "1: the firmware refuses gains its stability certificate fails",
              &SimConfig::stability_check),
      integer("delay-ticks", "ticks", "loop delay the certificate assumes at least (0 in process, 1 over CAN)",
              &SimConfig::delay_ticks),
      num("min-k2", "1", "smallest certified sector [1, k2] the firmware accepts", {&SimConfig::min_k2}),
      word("numeric", "", "the firmware's number type: float | fixed (Q15.16 forces, Q7.24 gains)",
           &SimConfig::numeric),
      num("Kp", "N/m", "proportional gain, Eq. (11)", {&SimConfig::kp}),
      num("Kd", "N*s/m", "derivative gain, Eq. (11)", {&SimConfig::kd}),
      word("compensator", "",
           "none | exact (simulator oracle) | conventional (Eq. 1) | kubo | proposed (plain Eq. 4) | "
           "proposed-sampled (Eq. 4 with the sampled-data refinements)",
           &SimConfig::compensator),
      Param{"friction-table", "FILE",
            "the friction table (axis-sim friction-map --write-table): every compensator's estimate at the position "
            "instead of f-hat/fo/fu; calibrate: measured first by the calibration pass on the plant (before any "
            "sweep drift), as axis-sim friction-map does; none: off",
            [](SimConfig& c, const std::string& v) -> std::string {
              c.friction_table_file = v;
              if (v == "none" || v == "calibrate") {
                c.friction_table = {};
                return {};
              }
              return read_table(v, c.friction_table);
            },
            [](const SimConfig& c) { return c.friction_table_file; }},
      num("friction-table-margin", "N",
          "friction-table calibrate: the table's margin, f_o(x) = f_s(x) + margin, f_u(x) <= f_c(x) - margin",
          {&SimConfig::table_margin_N}),
      num("friction-table-fu-fraction", "1", "friction-table calibrate: f_u(x) <= this * f_c(x), in [0, 1]",
          {&SimConfig::table_fu_fraction}),
      num("f-hat", "N", "conventional/Kubo friction estimate, both directions",
          {&SimConfig::f_hat_pos, &SimConfig::f_hat_neg}),
      num("f-hat-pos", "N", "conventional/Kubo estimate, +x", {&SimConfig::f_hat_pos}),
      num("f-hat-neg", "N", "conventional/Kubo estimate, -x", {&SimConfig::f_hat_neg}),
      num("fo", "N", "Eq. (4) over-compensation f_o, both directions", {&SimConfig::fo_pos, &SimConfig::fo_neg}),
      num("fo-pos", "N", "Eq. (4) f_o+", {&SimConfig::fo_pos}),
      num("fo-neg", "N", "Eq. (4) f_o-", {&SimConfig::fo_neg}),
      num("fu", "N", "Eq. (4) under-compensation f_u, both directions", {&SimConfig::fu_pos, &SimConfig::fu_neg}),
      num("fu-pos", "N", "Eq. (4) f_u+", {&SimConfig::fu_pos}),
      num("fu-neg", "N", "Eq. (4) f_u-", {&SimConfig::fu_neg}),
      num("kubo-threshold", "m/s", "Kubo: below this speed use the sign of u", {&SimConfig::kubo_threshold_mps}),
      integer("velocity-window", "ticks", "velocity = count difference over this many ticks (1..31)",
              &SimConfig::velocity_window_ticks),
      integer("velocity-zero-band", "counts", "a count change of at most this over the window means v = 0",
              &SimConfig::velocity_zero_band_counts),
      word("velocity-source", "",
           "with --sensor encoder: encoder (the count difference over --velocity-window) | observer (the firmware's "
           "steady-state Kalman velocity observer on the count)",
           &SimConfig::velocity_source),
      num("observer-accel-noise", "m/s^2",
          "observer: the model's white-noise acceleration sigma_a per tick (larger: faster, noisier; its tracking "
          "index sigma_a/(rate^2*resolution)*sqrt(12) must be in [1e-4, 1e3])",
          {&SimConfig::observer_accel_noise_mps2}),
      integer("observer-sign", "0|1",
              "observer: 0 the compensator's v sign from the count difference (window, zero band), whose v = 0 "
              "also zeroes the PD's velocity; 1 from the observer's estimate with --observer-zero-band",
              &SimConfig::observer_sign),
      num("observer-zero-band", "m/s", "observer with --observer-sign 1: |v_hat| at most this means v = 0",
          {&SimConfig::observer_zero_band_mps}),
      num("u-zero-band", "N", "|u| at most this means u = 0", {&SimConfig::u_zero_band}),
      integer("target-band", "counts", "|e| at most this means u = 0 for the compensator (0: off)",
              &SimConfig::target_band_counts),
      num("breakaway-ramp", "N/s", "proposed-sampled: rise of the compensation from f_u to f_o while stuck",
          {&SimConfig::breakaway_ramp_Nps}),
      num("breakaway-ramp-delayed", "N/s",
          "proposed-sampled: the ramp instead of --breakaway-ramp when the loop's delay is >= 1 (with the hold-off)",
          {&SimConfig::breakaway_ramp_delayed_Nps}),
      num("breakaway-margin", "N", "proposed-sampled: moving over-compensation = min(fo, learned break-away + this)",
          {&SimConfig::breakaway_margin_N}),
      integer("breakaway-pulsed", "0|1", "proposed-sampled: 1 applies the ramp's levels as one-tick pulses",
              &SimConfig::breakaway_pulsed),
      num("breakaway-backoff", "N", "proposed-sampled: a new ramp starts this far below the learned break-away",
          {&SimConfig::breakaway_backoff_N}),
      num("breakaway-ceiling", "1",
          "proposed-sampled: while stuck the ramp may rise past fo up to this multiple of fo (1: capped at fo)",
          {&SimConfig::breakaway_ceiling_ratio}),
      integer("coulomb-online", "0|1",
              "proposed, proposed-sampled: 1 bounds f_u by the sliding friction measured over every rest-to-rest "
              "slide (Eq. 6 on-line)",
              &SimConfig::coulomb_online),
      num("coulomb-margin", "N", "the on-line bound: f_u <= measured friction - its quantisation - this",
          {&SimConfig::coulomb_margin_N}),
      num("coulomb-rise", "N", "the on-line bound: f_u rises by at most this per slide (it falls at once)",
          {&SimConfig::coulomb_rise_N}),
      // Scenario.
      num("step", "m", "reference step from rest at 0", {&SimConfig::step_m}),
      num("duration", "s", "simulated time per case", {&SimConfig::duration_s}),
  };
  return t;
}

const Param* find(const std::string& name) {
  for (const auto& p : table()) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string read_param_file(const std::string& path, Options& o) {
  std::ifstream in(path);
  if (!in) return "cannot open parameter file '" + path + "'";
  return read_parameters(in, path, o);
}

}  // namespace

std::string read_parameters(std::istream& in, const std::string& path, Options& o) {
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    line = trim(line);
    if (line.empty()) continue;
    auto sep = line.find('=');
    if (sep == std::string::npos) sep = line.find_first_of(" \t");
    if (sep == std::string::npos) return path + ":" + std::to_string(n) + ": expected 'name = value'";
    const std::string name = trim(line.substr(0, sep));
    const std::string value = trim(line.substr(sep + 1));
    if (auto err = set_parameter(o.cfg, name, value); !err.empty()) {
      return path + ":" + std::to_string(n) + ": " + err;
    }
    o.explicitly_set.push_back(name);
  }
  return {};
}

std::string set_parameter(SimConfig& cfg, const std::string& name, const std::string& value) {
  const Param* p = find(name);
  if (!p) return "unknown parameter '" + name + "' (see axis-sim --help)";
  if (auto err = p->set(cfg, value); !err.empty()) return name + ": " + err;
  return {};
}

std::string parse_options(int argc, char** argv, int first, Options& out) {
  // First pass: the parameter file, so that flags override it wherever they stand.
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--params" && i + 1 < argc) {
      if (auto err = read_param_file(argv[i + 1], out); !err.empty()) return err;
    } else if (a.rfind("--params=", 0) == 0) {
      if (auto err = read_param_file(a.substr(9), out); !err.empty()) return err;
    }
  }
  for (int i = first; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) return "unexpected argument '" + a + "'";
    std::string name = a.substr(2);
    std::string value;
    bool has_value = false;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.resize(eq);
      has_value = true;
    }
    if (name == "json") {
      out.json = true;
      continue;
    }
    if (!has_value) {
      if (i + 1 >= argc) return "option --" + name + " needs a value";
      value = argv[++i];
    }
    if (name == "params") continue;  // read in the first pass
    if (name == "csv") {
      out.csv_dir = value;
      continue;
    }
    if (name == "plot") {
      out.plot_dir = value;
      continue;
    }
    if (auto err = set_parameter(out.cfg, name, value); !err.empty()) return err;
    out.explicitly_set.push_back(name);
  }
  return {};
}

std::string parameter_help() {
  std::ostringstream s;
  const SimConfig defaults;
  for (const auto& p : table()) {
    std::string left = std::string("  --") + p.name + " " + (p.unit[0] ? p.unit : "WORD");
    if (left.size() < 36) left.resize(36, ' ');
    s << left << p.help << " [default " << p.get(defaults) << "]\n";
  }
  return s.str();
}

std::string dump_parameters(const SimConfig& cfg) {
  std::ostringstream s;
  for (const auto& p : table()) {
    if (std::string(p.name) == "fs" || std::string(p.name) == "fc" || std::string(p.name) == "f-hat" ||
        std::string(p.name) == "fo" || std::string(p.name) == "fu") {
      continue;  // the per-direction names carry the values
    }
    s << p.name << " = " << p.get(cfg) << "\n";
  }
  return s.str();
}

}  // namespace axis_sim
