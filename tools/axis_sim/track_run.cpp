#include "track_run.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "firmware/axis/axis.hpp"
#include "sim_hal/sim_axis.hpp"
#include "sim_hal/state_space_plant.hpp"
#include "sim_hal/xy_stage.hpp"

namespace axis_sim {
namespace {

// One axis of the stage: its plant, its firmware and its stream, and the host's side of the stream.
template <typename N>
struct AxisRig {
  std::unique_ptr<sim_hal::SimAxis> sim;
  std::unique_ptr<firmware::axis::BasicAxis<N>> axis;
  firmware::axis::SetpointStream<64> stream;
  const sim_hal::StateSpacePlant<2>* two_mass = nullptr;
  int next = 0;  // the next setpoint the host sends
  std::uint32_t first_active = 0;

  // The tool's side: the load of a two-mass axis (or its motor, measure_motor), the one mass of the rigid one (the
  // true position, not the count).
  [[nodiscard]] double position_m() const {
    if (two_mass != nullptr) return two_mass->body_state(1).x_m;
    return sim->axis_plant() != nullptr ? sim->axis_plant()->motor().x_m : sim->sensed().x_m;
  }
};

firmware::axis::FfSignSource ff_sign(const std::string& s) {
  if (s == "pd") return firmware::axis::FfSignSource::pd;
  if (s == "sum") return firmware::axis::FfSignSource::sum;
  if (s == "ff") return firmware::axis::FfSignSource::feedforward;
  throw std::invalid_argument("ff-sign must be pd, sum or ff");
}

StageAxisSetup make_setup(const TrackConfig& tc, const sim_hal::AxisPlantSetup& s, double friction_scale) {
  SimConfig c = tc.base;
  c.plant = s.plant;
  if (tc.fs_equals_fc) {  // an experiment: the stage's friction without its break-away hump
    c.plant.friction.fs_pos_N = c.plant.friction.fc_pos_N;
    c.plant.friction.fs_neg_N = c.plant.friction.fc_neg_N;
  }
  c.plant.max_step_s = tc.base.plant.max_step_s;
  if (tc.mass_scaled_gains) {  // the same closed loop on every axis: Kp and Kd in proportion to the axis's mass
    c.kp *= s.plant.J_kg / tc.base.plant.J_kg;
    c.kd *= s.plant.J_kg / tc.base.plant.J_kg;
  }
  // The two-mass axis of 8/10 (sim_config's plant_model: motor_share, resonance_hz, damping_ratio) on this axis's
  // mass and friction; the certificate's model is the rigid one either way.
  c.plant_model = tc.plant;
  StageAxisSetup out;
  out.model = plant_model(c);
  c.plant_model = "rigid";
  for (double* f : {&c.fo_pos, &c.fo_neg, &c.fu_pos, &c.fu_neg, &c.f_hat_pos, &c.f_hat_neg}) *f *= friction_scale;
  if (const std::string err = check(c); !err.empty()) throw std::invalid_argument(err);
  out.model.encoder_side = c.encoder_side == "load" ? sim_hal::EncoderSide::load : sim_hal::EncoderSide::motor;
  out.plant = c.plant;
  out.drive.metres_per_count = c.encoder_resolution_m;
  out.drive.torque_limit = c.torque_limit;
  out.drive.delay_ticks = c.drive_delay_ticks;
  out.drive.rated_torque_milli = static_cast<std::uint32_t>(c.drive_rated_torque_mN);
  firmware::axis::AxisParams& a = out.axis;
  a = to_axis_params(c);
  a.feedforward.enabled = tc.feedforward;
  a.feedforward.viscous_Nspm = static_cast<float>(s.plant.B_Nspm / s.plant.Kt);
  a.feedforward.inertia_kg = static_cast<float>(s.plant.J_kg / s.plant.Kt);
  a.feedforward.sign_source = ff_sign(tc.ff_sign);
  a.feedforward.sliding_bracket_N = static_cast<float>(tc.sliding_bracket_N * friction_scale);
  a.feedforward.sliding_speed_mps = static_cast<float>(tc.sliding_speed_mps);
  return out;
}

template <typename N>
void setup(AxisRig<N>& rig, const TrackConfig& tc, const StageAxisSetup& s) {
  rig.sim = std::make_unique<sim_hal::SimAxis>(s.plant, s.model, s.drive);
  rig.two_mass = tc.measure_motor ? nullptr : dynamic_cast<const sim_hal::StateSpacePlant<2>*>(rig.sim->axis_plant());
  rig.axis = std::make_unique<firmware::axis::BasicAxis<N>>(rig.sim->drive());
  if (const auto e = rig.axis->configure(s.axis); e != firmware::axis::ParamError::ok) {
    throw std::invalid_argument(std::string("the firmware refused the parameters: ") + firmware::axis::to_string(e));
  }
  rig.axis->enable();
  rig.stream.set_tick_rate_hz(s.axis.control_rate_hz);
}

template <typename N>
TrackResult run_with(const TrackConfig& tc) {
  if (tc.plant != "rigid" && tc.plant != "two-mass") throw std::invalid_argument("plant must be rigid or two-mass");
  if (tc.base.sensor != "encoder") throw std::invalid_argument("track needs the encoder sensor");
  const double rate = tc.base.control_rate_hz;
  const double ratio = rate / tc.stream_rate_hz;
  const auto period = static_cast<std::int32_t>(std::llround(ratio));
  if (!(tc.stream_rate_hz > 0.0) || period < 1 || std::fabs(ratio - static_cast<double>(period)) > 1e-9 ||
      period > firmware::axis::StreamConfig::kMaxPeriodTicks) {
    throw std::invalid_argument("stream-rate must divide the control rate (1 to 1000 ticks per setpoint)");
  }
  if (tc.lead_periods < 2 || tc.lead_periods > 30) throw std::invalid_argument("lead-periods must be in [2, 30]");
  if (tc.can_velocity_shift > 15) throw std::invalid_argument("the CAN velocity shift must be in [0, 15]");
  if (tc.start_tick < 1 || tc.start_tick > 100000) throw std::invalid_argument("start-tick must be in [1, 100000]");
  const Path path(tc.path);
  AxisRig<N> rx, ry;
  setup(rx, tc, stage_axis_setup(tc, 'x'));
  setup(ry, tc, stage_axis_setup(tc, 'y'));

  const double count = tc.base.encoder_resolution_m, dt = 1.0 / rate, t_setpoint = period * dt;
  const int last = static_cast<int>(std::ceil(path.duration_s() / t_setpoint - 1e-9));
  const bool derivatives = tc.send_velocity && tc.path.kind != "csv";
  firmware::axis::StreamConfig sc;
  sc.start_tick = static_cast<std::uint32_t>(tc.start_tick);
  sc.period_ticks = period;
  sc.timeout_ticks = static_cast<std::int32_t>(std::llround(0.1 * rate));  // the node's shipped 100 ms
  if (rx.stream.begin(sc) != firmware::axis::StreamPush::ok || ry.stream.begin(sc) != firmware::axis::StreamPush::ok) {
    throw std::invalid_argument("stream refused its configuration");
  }
  const auto send = [&](AxisRig<N>& rig, int i, bool is_x) {
    const PathSample p = path.at(std::min(i * t_setpoint, path.duration_s()));
    firmware::axis::StreamSetpoint s;
    s.sequence = static_cast<std::uint16_t>(i);
    s.position_counts = static_cast<std::int32_t>(std::llround((is_x ? p.x_m : p.y_m) / count));
    s.has_velocity = s.has_acceleration = derivatives;
    s.velocity_cps = static_cast<float>((is_x ? p.vx_mps : p.vy_mps) / count);
    s.accel_cps2 = static_cast<float>((is_x ? p.ax_mps2 : p.ay_mps2) / count);
    if (tc.can_velocity_shift >= 0) {  // as the node converts a STREAM_POINT (firmware/src/axis_node.cpp)
      s.has_acceleration = false;
      s.accel_cps2 = 0.0F;
      s.velocity_cps = static_cast<float>(can_velocity_field(s.velocity_cps, tc.can_velocity_shift)) *
                       static_cast<float>(1U << static_cast<unsigned>(tc.can_velocity_shift));
    }
    s.last = i == last;
    return rig.stream.push(s);
  };

  TrackResult res;
  res.count_m = count;
  res.centre_x_m = path.centre_x_m();
  res.centre_y_m = path.centre_y_m();
  const auto ticks =
      static_cast<long>(tc.start_tick) + static_cast<long>(std::ceil((path.duration_s() + tc.settle_s) * rate));
  for (long k = 1; k <= ticks; ++k) {
    for (auto* rig : {&rx, &ry}) {
      const bool is_x = rig == &rx;
      while (rig->next <= last &&
             tc.start_tick + static_cast<long>(rig->next) * period <= k + tc.lead_periods * period) {
        if (send(*rig, rig->next, is_x) != firmware::axis::StreamPush::ok) break;  // full: again next tick
        rig->next++;
      }
    }
    res.t.push_back(static_cast<double>(k - 1) * dt);
    for (auto* rig : {&rx, &ry}) {
      AxisSeries& s = rig == &rx ? res.x : res.y;
      const std::uint32_t tick = rig->axis->telemetry().tick + 1;  // the number of the tick about to run
      const firmware::axis::StreamReference r = rig->stream.step(tick);
      if (r.timed_out) rig->axis->raise_fault(firmware::axis::Fault::stream_timeout);
      if (r.active) {
        if (rig->first_active == 0) rig->first_active = tick;
        rig->axis->set_reference(r.position_counts, r.velocity_cps, r.accel_cps2);
      }
      s.pos_m.push_back(rig->position_m());
      rig->axis->tick();
      const auto& law = rig->axis->telemetry().law;
      s.ref_m.push_back(static_cast<double>(rig->axis->telemetry().target_counts) * count);
      s.u.push_back(law.u);
      s.u_f.push_back(law.u_f);
      s.u_c.push_back(law.u_c);
    }
    rx.sim->drive().advance(dt);
    ry.sim->drive().advance(dt);
  }
  // The measured part: tick k runs the path at (k - start_tick) * dt.
  const auto index_of = [&](double tau) {
    return static_cast<std::size_t>(std::max(0L, tc.start_tick - 1 + std::lround(tau * rate)));
  };
  res.measure_begin = index_of(path.measure_from_s());
  res.measure_end = std::min(res.t.size(), index_of(path.measure_to_s()) + 1);
  (void)report_measured(res, path, tc.path);
  res.fault_x = static_cast<int>(rx.axis->fault());
  res.fault_y = static_cast<int>(ry.axis->fault());
  res.stream_x = rx.stream.counters();
  res.stream_y = ry.stream.counters();
  res.first_stream_tick_x = rx.first_active;
  res.first_stream_tick_y = ry.first_active;
  return res;
}

}  // namespace

StageAxisSetup stage_axis_setup(const TrackConfig& tc, char axis) {
  if (axis != 'x' && axis != 'y') throw std::invalid_argument("the stage's axes are x and y");
  const sim_hal::XYStagePlants stage = sim_hal::xy_stage_plants(sim_hal::XYStageParams{});
  const double fx = stage.x.plant.friction.fc_pos_N;
  if (axis == 'x') return make_setup(tc, stage.x, 1.0);
  return make_setup(tc, stage.y, stage.y.plant.friction.fc_pos_N / fx);
}

std::int16_t can_velocity_field(double velocity_cps, int shift) {
  const double v = std::nearbyint(velocity_cps / std::ldexp(1.0, shift));
  return static_cast<std::int16_t>(std::clamp(v, -32768.0, 32767.0));
}

int can_velocity_shift_for(double max_velocity_cps) {
  int k = 0;
  while (k < 15 && std::fabs(max_velocity_cps) / std::ldexp(1.0, k) > 32767.0) k++;
  return k;
}

bool report_measured(TrackResult& res, const Path& path, const PathSpec& spec) {
  if (res.measure_end < res.measure_begin + 4 || res.measure_end > res.x.pos_m.size()) return false;
  const auto slice = [&](const std::vector<double>& v) {
    return std::vector<double>(v.begin() + static_cast<long>(res.measure_begin),
                               v.begin() + static_cast<long>(res.measure_end));
  };
  const auto xs = slice(res.x.pos_m), ys = slice(res.y.pos_m);
  if (spec.kind == "circle") {
    res.circle = circle_report(xs, ys, path.centre_x_m(), path.centre_y_m(), spec.radius_m, spec.ccw);
    res.contour = {res.circle.rms_contour_error_m, res.circle.max_contour_error_m};
  } else {
    res.contour = contour_error(xs, ys, slice(res.x.ref_m), slice(res.y.ref_m), 300);
  }
  return true;
}

TrackResult run_track(const TrackConfig& cfg) {
  if (cfg.base.numeric == "fixed") return run_with<firmware::control::FixedNumeric>(cfg);
  return run_with<firmware::control::FloatNumeric>(cfg);
}

}  // namespace axis_sim
