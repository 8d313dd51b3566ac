#include "friction_map_run.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "firmware/axis/axis.hpp"
#include "sim_hal/sim_axis.hpp"

namespace axis_sim {

FrictionMapRun run_friction_map(const SimConfig& cfg, const firmware::axis::FrictionMapConfig& m, double max_s) {
  if (const std::string err = check(cfg); !err.empty()) throw std::invalid_argument(err);
  sim_hal::SimDriveParams dp;
  dp.metres_per_count = cfg.encoder_resolution_m;
  dp.torque_limit = cfg.torque_limit;
  dp.delay_ticks = cfg.drive_delay_ticks;
  dp.rated_torque_milli = static_cast<std::uint32_t>(cfg.drive_rated_torque_mN);
  sim_hal::SimAxis sim(cfg.plant, plant_model(cfg), dp);
  firmware::axis::Axis axis(sim.drive());
  if (axis.configure(to_axis_params(cfg)) != firmware::axis::ParamError::ok) {
    throw std::invalid_argument("firmware refused the parameters");
  }
  FrictionMapRun run;
  const double dt = 1.0 / cfg.control_rate_hz;
  axis.tick();  // one sample, so that the mapper starts from the position the drive reports
  sim.drive().advance(dt);
  if (!axis.start_friction_map(m)) {
    run.result = axis.friction_map();
    return run;
  }
  const auto n_max = static_cast<long>(std::ceil(max_s * cfg.control_rate_hz));
  double lo = 0.0, hi = 0.0;
  for (long k = 0; k < n_max && axis.state() == firmware::axis::AxisState::identifying; ++k) {
    const double x = sim.sensed().x_m;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    axis.tick();
    sim.drive().advance(dt);
  }
  if (axis.state() == firmware::axis::AxisState::identifying) axis.abort_identification();
  run.result = axis.friction_map();
  run.duration_s = static_cast<double>(run.result.ticks) * dt;
  run.travel_m = hi - lo;
  return run;
}

NodeTruth true_friction_at(const SimConfig& cfg, double x_m) {
  const auto& f = cfg.plant.friction;
  double s = 1.0;
  if (f.position_ripple != 0.0 && f.position_period_m > 0.0) {
    s += f.position_ripple * std::sin(2.0 * std::numbers::pi * x_m / f.position_period_m);
  }
  const double kt = cfg.plant.Kt;
  return {x_m, s * f.fs_pos_N / kt, s * f.fs_neg_N / kt, s * f.fc_pos_N / kt, s * f.fc_neg_N / kt};
}

std::vector<NodeError> table_errors(const SimConfig& cfg, const firmware::control::FrictionTableParams& t) {
  std::vector<NodeError> out;
  const auto pct = [](double m, double truth) { return 100.0 * (m - truth) / truth; };
  for (int i = 0; i <= t.cells; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double x =
        (static_cast<double>(t.start_counts) + static_cast<double>(i) * t.cell_counts) * cfg.encoder_resolution_m;
    NodeError e;
    e.truth = true_friction_at(cfg, x);
    e.fs_pos_pct = pct(t.fs_pos_N[k], e.truth.fs_pos);
    e.fs_neg_pct = pct(t.fs_neg_N[k], e.truth.fs_neg);
    e.fc_pos_pct = pct(t.fc_pos_N[k], e.truth.fc_pos);
    e.fc_neg_pct = pct(t.fc_neg_N[k], e.truth.fc_neg);
    out.push_back(e);
  }
  return out;
}

double WorstErrors::worst() const { return std::max({fs_pos, fs_neg, fc_pos, fc_neg}); }

WorstErrors worst_errors(const std::vector<NodeError>& e) {
  WorstErrors w;
  for (const auto& n : e) {
    w.fs_pos = std::max(w.fs_pos, std::fabs(n.fs_pos_pct));
    w.fs_neg = std::max(w.fs_neg, std::fabs(n.fs_neg_pct));
    w.fc_pos = std::max(w.fc_pos, std::fabs(n.fc_pos_pct));
    w.fc_neg = std::max(w.fc_neg, std::fabs(n.fc_neg_pct));
  }
  return w;
}

}  // namespace axis_sim
