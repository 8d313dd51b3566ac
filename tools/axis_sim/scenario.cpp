#include "scenario.hpp"

#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

#include "firmware/axis/axis.hpp"
#include "friction_map_run.hpp"
#include "options.hpp"
#include "sim_hal/sim_axis.hpp"
#include "sim_hal/sim_drive.hpp"

namespace axis_sim {

namespace {

template <typename Numeric>
Metrics run_with(const SimConfig& cfg, Series* series) {
  const bool exact = cfg.compensator == "exact";
  const bool ideal = cfg.sensor == "ideal";

  sim_hal::PlantParams pp = cfg.plant;
  pp.friction_enabled = pp.friction_enabled && !exact;  // the exact-compensation oracle: no net friction
  sim_hal::SimDriveParams dp;
  dp.metres_per_count = ideal ? cfg.ideal_resolution_m : cfg.encoder_resolution_m;
  dp.torque_limit = cfg.torque_limit;
  dp.report_velocity = ideal;
  dp.delay_ticks = cfg.drive_delay_ticks;
  dp.rated_torque_milli = static_cast<std::uint32_t>(cfg.drive_rated_torque_mN);
  // The default (rigid, no disturbance) runs today's Plant, bit for bit; the others sim_hal's state-space plants.
  sim_hal::SimAxis sim(pp, plant_model(cfg), dp);
  sim_hal::SimDrive& drive = sim.drive();
  // The friction the exact oracle cancels, for the report: the rigid plant's, or the contacts' sum.
  auto sliding = [&sim](int d, double speed) {
    return sim.rigid_plant() != nullptr ? sim.rigid_plant()->sliding_friction_N(d, speed)
                                        : sim.axis_plant()->sliding_friction_N(d, speed);
  };

  firmware::axis::BasicAxis<Numeric> axis(drive);
  if (axis.configure(to_axis_params(cfg)) != firmware::axis::ParamError::ok) {
    throw std::invalid_argument("firmware refused the parameters");
  }
  axis.enable();
  if (axis.set_target_m(static_cast<float>(cfg.step_m)) != firmware::axis::ParamError::ok) {
    throw std::invalid_argument("firmware refused the target");
  }

  const double dt = 1.0 / cfg.control_rate_hz;
  const auto n = static_cast<std::size_t>(std::llround(cfg.duration_s * cfg.control_rate_hz));
  std::vector<double> t, y, v;
  t.reserve(n + 1);
  y.reserve(n + 1);
  v.reserve(n + 1);
  if (series) *series = {};
  // n + 1 samples: tick k at t_k = k*dt, the plant then advances to t_{k+1}; the last tick is only observed.
  for (std::size_t k = 0; k <= n; ++k) {
    const sim_hal::PlantState s = sim.sensed();
    const double tk = static_cast<double>(k) * dt;
    t.push_back(tk);
    y.push_back(s.x_m);
    v.push_back(s.v_mps);
    axis.tick();
    if (series) {
      const auto& law = axis.telemetry().law;
      double uf = law.u_f;
      if (exact) {  // report the friction the oracle cancels: sgn(v)*F(|v|), 0 at rest
        const int d = s.v_mps > 0.0 ? 1 : (s.v_mps < 0.0 ? -1 : 0);
        uf = d == 0 ? 0.0 : d * sliding(d, std::fabs(s.v_mps));
      }
      series->t.push_back(tk);
      series->y.push_back(s.x_m);
      series->v.push_back(s.v_mps);
      series->u.push_back(law.u);
      series->u_f.push_back(uf);
      series->u_c.push_back(exact ? law.u + uf : law.u_c);
    }
    if (k < n) drive.advance(dt);
  }
  Metrics m = compute_metrics(t, y, v, cfg.step_m, cfg.encoder_resolution_m);
  m.fault = static_cast<int>(axis.fault());
  return m;
}

}  // namespace

namespace {

// friction-table calibrate: the calibration pass on the case's plant before its drift (and at time 0 of its time
// variation), once per distinct plant: the sweep's steps and compensators share it.
firmware::control::FrictionTableParams calibrated_table(const SimConfig& cfg) {
  SimConfig k = cfg;
  auto& f = k.plant.friction;
  f.fs_pos_N /= 1.0 + cfg.calibration_drift_pos;
  f.fc_pos_N /= 1.0 + cfg.calibration_drift_pos;
  f.fs_neg_N /= 1.0 + cfg.calibration_drift_neg;
  f.fc_neg_N /= 1.0 + cfg.calibration_drift_neg;
  f.time_variation = 0.0;
  k.friction_table_file = "none";
  k.calibration_drift_pos = k.calibration_drift_neg = 0.0;
  k.compensator = "none";  // the pass does not use the law; one calibration for every compensator
  k.step_m = 0.0;
  const std::string key = dump_parameters(k);
  static std::mutex mutex;
  static std::map<std::string, firmware::control::FrictionTableParams> cache;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    if (const auto it = cache.find(key); it != cache.end()) return it->second;
  }
  firmware::axis::FrictionMapConfig m;
  m.margin_N = static_cast<float>(cfg.table_margin_N);
  m.fu_fraction = static_cast<float>(cfg.table_fu_fraction);
  const FrictionMapRun run = run_friction_map(k, m);
  if (run.result.status != firmware::axis::IdentStatus::done) {
    throw std::invalid_argument(std::string("friction-table calibrate: the calibration pass ") +
                                firmware::axis::to_string(run.result.status) + " (" +
                                firmware::axis::to_string(run.result.reason) + ")");
  }
  const std::lock_guard<std::mutex> lock(mutex);
  cache.emplace(key, run.result.table);
  return run.result.table;
}

}  // namespace

Metrics run_case(const SimConfig& cfg, Series* series) {
  if (cfg.friction_table_file == "calibrate" && cfg.compensator != "exact") {
    SimConfig c = cfg;
    c.friction_table = calibrated_table(cfg);
    c.friction_table_file = "calibrated";
    return run_case(c, series);
  }
  if (const std::string err = check(cfg); !err.empty()) throw std::invalid_argument(err);
  if (cfg.numeric == "fixed") return run_with<firmware::control::FixedNumeric>(cfg, series);
  return run_with<firmware::control::FloatNumeric>(cfg, series);
}

}  // namespace axis_sim
