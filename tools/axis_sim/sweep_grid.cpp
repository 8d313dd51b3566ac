#include "sweep_grid.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/axis/friction_map.hpp"

namespace axis_sim {

std::vector<double> default_steps_m() {
  std::vector<double> s;
  for (double mm : {0.1, 0.3, 1.0, 3.0, 10.0, 20.0}) {
    s.push_back(mm * 1e-3);
    s.push_back(-mm * 1e-3);
  }
  return s;
}

std::vector<double> friction_levels(double spread) {
  std::vector<double> l{1.0 - spread, 1.0 - spread / 2.0, 1.0, 1.0 + spread / 2.0, 1.0 + spread};
  l.erase(std::unique(l.begin(), l.end()), l.end());
  return l;
}

std::vector<double> fc_levels(double spread, double fc_min) {
  std::vector<double> l = friction_levels(spread);
  const double step = spread / 2.0;
  if (step <= 0.0 || !(fc_min > 0.0)) return l;  // 0: f_c's factors are f_s's
  std::vector<double> below;
  for (int i = 1;; ++i) {  // 1 - spread - i*step, down to fc_min (within rounding)
    const double k = 1.0 - spread - step * i;
    if (k < fc_min - 1e-9 || k <= 0.0) break;
    below.insert(below.begin(), k);
  }
  below.insert(below.end(), l.begin(), l.end());
  return below;
}

std::vector<FrictionSet> friction_sets(const GridSpec& g) {
  const std::vector<double> kcs = fc_levels(g.friction_spread, g.fc_min_factor);
  const double lo = 1.0 - g.friction_spread, hi = 1.0 + g.friction_spread;
  const double fc_lo = std::min(lo, kcs.front());
  std::vector<FrictionSet> out;
  for (double ks : friction_levels(g.friction_spread)) {
    for (double kc : kcs) {
      const double fs = g.fs_nominal_N * ks, fc = g.fc_nominal_N * kc;
      if (fs <= fc) continue;
      std::vector<FrictionSet> variants;
      for (double a : kAsymmetries) {
        const FrictionSet f{fs, std::clamp(fs * a, g.fs_nominal_N * lo, g.fs_nominal_N * hi), fc,
                            std::clamp(fc * a, g.fc_nominal_N * fc_lo, g.fc_nominal_N * hi)};
        if (f.fs_neg_N <= f.fc_neg_N) continue;
        if (std::find(variants.begin(), variants.end(), f) != variants.end()) continue;
        variants.push_back(f);
      }
      out.insert(out.end(), variants.begin(), variants.end());
    }
  }
  for (auto& f : out) {  // the drift's level, per direction
    f.fs_pos_N *= 1.0 + g.drift_pos;
    f.fc_pos_N *= 1.0 + g.drift_pos;
    f.fs_neg_N *= 1.0 + g.drift_neg;
    f.fc_neg_N *= 1.0 + g.drift_neg;
  }
  return out;
}

bool eq5_eq6_hold(const SimConfig& d, const FrictionSet& f) {
  const double r = std::fabs(d.plant.friction.position_ripple);
  const double up = 1.0 + r, down = 1.0 - r;
  return d.fo_pos >= f.fs_pos_N * up && d.fo_neg >= f.fs_neg_N * up && d.fu_pos <= f.fc_pos_N * down &&
         d.fu_neg <= f.fc_neg_N * down;
}

bool table_eq5_eq6_hold(const SimConfig& d, const FrictionSet& f, const GridSpec& g) {
  // The table holds f_s(x) and f_c(x) as calibrated before the drift (taken as exact), the margin m and the fraction
  // q: Eq. (5) f_s(x) + m >= (1 + drift) f_s(x) iff drift f_s(x) <= m; Eq. (6) min(f_c(x) - m, q f_c(x)) <=
  // (1 + drift) f_c(x) iff q <= 1 + drift or -drift f_c(x) <= m. Everywhere on the travel: at the ripple's peak.
  const double m = d.table_margin_N, q = d.table_fu_fraction;
  const double up = 1.0 + std::fabs(d.plant.friction.position_ripple);
  const auto holds = [&](double fs_drifted, double fc_drifted, double drift) {
    const double fs = fs_drifted / (1.0 + drift) * up, fc = fc_drifted / (1.0 + drift) * up;
    return drift * fs <= m && (q <= 1.0 + drift || -drift * fc <= m);
  };
  return holds(f.fs_pos_N, f.fc_pos_N, g.drift_pos) && holds(f.fs_neg_N, f.fc_neg_N, g.drift_neg);
}

std::vector<int> compensator_delays(const GridSpec& g, const std::string& compensator) {
  std::vector<int> d;
  auto add = [&d](int x) {
    if (std::find(d.begin(), d.end(), x) == d.end()) d.push_back(x);
  };
  for (int x : g.drive_delays) add(x);
  if (compensator == kShippedCompensator) {
    for (int x : g.shipped_delays) add(x);
  }
  return d;
}

std::vector<int> all_delays(const GridSpec& g) {
  std::vector<int> d = g.drive_delays;
  for (int x : compensator_delays(g, kShippedCompensator)) {
    if (std::find(d.begin(), d.end(), x) == d.end()) d.push_back(x);
  }
  return d;
}

std::vector<SweepCase> build_cases(const GridSpec& g, const SimConfig& base) {
  const std::vector<double> steps = g.steps_m.empty() ? default_steps_m() : g.steps_m;
  const std::vector<FrictionSet> sets = friction_sets(g);
  std::vector<SweepCase> out;
  out.reserve(g.compensators.size() * all_delays(g).size() * steps.size() * sets.size() * g.stribeck_mps.size());
  for (const auto& comp : g.compensators) {
    for (int d : compensator_delays(g, comp)) {
      for (double step : steps) {
        for (const auto& f : sets) {
          for (double vs : g.stribeck_mps) {
            const bool hold =
                base.friction_table_file == "calibrate" ? table_eq5_eq6_hold(base, f, g) : eq5_eq6_hold(base, f);
            out.push_back({comp, step, f, vs, hold, d, g.drift_pos, g.drift_neg});
          }
        }
      }
    }
  }
  return out;
}

SimConfig case_config(const SimConfig& base, const SweepCase& c) {
  SimConfig cfg = base;
  cfg.compensator = c.compensator;
  cfg.step_m = c.step_m;
  auto& f = cfg.plant.friction;
  f.fs_pos_N = c.friction.fs_pos_N;
  f.fs_neg_N = c.friction.fs_neg_N;
  f.fc_pos_N = c.friction.fc_pos_N;
  f.fc_neg_N = c.friction.fc_neg_N;
  f.stribeck_velocity_mps = c.stribeck_mps;
  cfg.drive_delay_ticks = c.drive_delay_ticks;
  cfg.calibration_drift_pos = c.drift_pos;
  cfg.calibration_drift_neg = c.drift_neg;
  return cfg;
}

}  // namespace axis_sim
