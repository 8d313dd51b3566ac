#include "sim_config.hpp"

#include <algorithm>
#include <cmath>

#include "firmware/stability/stability.hpp"
#include "sim_hal/sim_drive.hpp"

namespace axis_sim {
namespace {

bool finite_in(double x, double lo, double hi) { return std::isfinite(x) && x >= lo && x <= hi; }

}  // namespace

sim_hal::PlantModelParams plant_model(const SimConfig& c) {
  sim_hal::PlantModelParams m;
  m.model = c.plant_model == "two-mass" ? sim_hal::PlantModel::two_mass : sim_hal::PlantModel::rigid;
  m.encoder_side = c.encoder_side == "load" ? sim_hal::EncoderSide::load : sim_hal::EncoderSide::motor;
  m.disturbances = c.disturbances;
  auto& t = m.two_mass;
  const double a = c.motor_share, b = 1.0 - c.motor_share;
  t.Jm_kg = c.plant.J_kg * a;
  t.Jl_kg = c.plant.J_kg * b;
  t.Bm_Nspm = c.plant.B_Nspm * a;
  t.Bl_Nspm = c.plant.B_Nspm * b;
  t.resonance_Hz = c.resonance_hz;
  t.damping_ratio = c.damping_ratio;
  auto split = [](const sim_hal::FrictionParams& f, double k) {
    sim_hal::FrictionParams g = f;
    g.fs_pos_N *= k, g.fs_neg_N *= k, g.fc_pos_N *= k, g.fc_neg_N *= k;
    return g;
  };
  t.motor_friction = split(c.plant.friction, a);
  t.load_friction = split(c.plant.friction, b);
  return m;
}

std::string check(const SimConfig& c) {
  const auto& p = c.plant;
  const auto& f = p.friction;
  if (!finite_in(p.J_kg, 1e-9, 1e9)) return "J must be in (0, 1e9] kg";
  if (!finite_in(p.B_Nspm, 0.0, 1e9)) return "B must be in [0, 1e9] kg/s";
  if (!finite_in(p.Kt, 1e-9, 1e9)) return "Kt must be in (0, 1e9]";
  if (!finite_in(f.fc_pos_N, 0.0, 1e6) || !finite_in(f.fc_neg_N, 0.0, 1e6)) return "fc must be in [0, 1e6] N";
  if (!finite_in(f.fs_pos_N, f.fc_pos_N, 1e6)) return "fs-pos must be >= fc-pos (and <= 1e6 N)";
  if (!finite_in(f.fs_neg_N, f.fc_neg_N, 1e6)) return "fs-neg must be >= fc-neg (and <= 1e6 N)";
  if (!finite_in(f.stribeck_velocity_mps, 1e-9, 10.0)) return "stribeck-velocity must be in (0, 10] m/s";
  if (!finite_in(f.position_ripple, 0.0, 0.9)) return "friction-position-ripple must be in [0, 0.9]";
  if (!finite_in(f.position_period_m, 1e-9, 10.0)) return "friction-position-period must be in (0, 10] m";
  if (!finite_in(f.time_variation, 0.0, 0.9)) return "friction-time-variation must be in [0, 0.9]";
  if (!finite_in(f.time_period_s, 1e-3, 1e9)) return "friction-time-period must be in [1e-3, 1e9] s";
  if (c.sensor != "encoder" && c.sensor != "ideal") return "sensor must be encoder or ideal";
  if (c.velocity_source != "encoder" && c.velocity_source != "observer") {
    return "velocity-source must be encoder or observer";
  }
  if (c.observer_sign != 0 && c.observer_sign != 1) return "observer-sign must be 0 or 1";
  if (!finite_in(c.observer_zero_band_mps, 0.0, 1e6)) return "observer-zero-band must be in [0, 1e6] m/s";
  if (c.plant_model != "rigid" && c.plant_model != "two-mass") return "plant must be rigid or two-mass";
  if (c.encoder_side != "motor" && c.encoder_side != "load") return "encoder-side must be motor or load";
  if (!finite_in(c.motor_share, 1e-3, 0.999)) return "motor-share must be in [0.001, 0.999]";
  if (const std::string why = sim_hal::validate(c.plant, plant_model(c)); !why.empty()) return why;
  if (c.numeric != "float" && c.numeric != "fixed") return "numeric must be float or fixed";
  if (!finite_in(c.encoder_resolution_m, 1e-9, 1e-3)) return "encoder-resolution must be in [1e-9, 1e-3] m";
  if (!finite_in(c.torque_limit, 1e-6, 1e6)) return "torque-limit must be in (0, 1e6] N";
  if (c.drive_rated_torque_mN < 0) return "drive-rated-torque-mN must be >= 0 (mN; 0: exact commands)";
  if (c.drive_delay_ticks < 0 || c.drive_delay_ticks > sim_hal::SimDriveParams::kMaxDelayTicks) {
    return "drive-delay-ticks must be in [0, " + std::to_string(sim_hal::SimDriveParams::kMaxDelayTicks) + "] ticks";
  }
  // Checked here: to_axis_params raises the delay to drive-delay-ticks, which would hide a negative one.
  if (c.delay_ticks < 0 || c.delay_ticks > firmware::axis::StabilitySettings::kMaxDelayTicks) {
    return "delay-ticks must be in [0, " + std::to_string(firmware::axis::StabilitySettings::kMaxDelayTicks) +
           "] ticks";
  }
  if (!finite_in(c.control_rate_hz, 10.0, 1e6)) return "control-rate must be in [10, 1e6] Hz";
  if (!finite_in(p.max_step_s, 1e-9, 1e-3)) return "sim-step must be in [1e-9, 1e-3] s";
  if (c.compensator != "none" && c.compensator != "exact" && c.compensator != "conventional" &&
      c.compensator != "kubo" && c.compensator != "proposed" && c.compensator != "proposed-sampled") {
    return "compensator must be none, exact, conventional, kubo, proposed or proposed-sampled";
  }
  if (!finite_in(c.step_m, -1.0, 1.0)) return "step must be in [-1, 1] m";
  if (!finite_in(c.duration_s, 0.6, 3600.0)) return "duration must be in [0.6, 3600] s (metrics use the last 0.5 s)";
  const double range_m = c.sensor == "ideal" ? c.ideal_resolution_m * 2e9 : c.encoder_resolution_m * 2e9;
  if (std::fabs(c.step_m) * 1.5 > range_m) return "step too large for the 32-bit position count";
  const auto a = to_axis_params(c);
  const auto e = firmware::axis::validate(a);
  if (e == firmware::axis::ParamError::eq7_violated || e == firmware::axis::ParamError::sampled_unstable ||
      e == firmware::axis::ParamError::sector_too_small) {
    char report[1024];  // the certificate's figures (tools/axis-stability prints the same)
    firmware::stability::format(firmware::stability::analyse(a), report, sizeof report);
    std::string text = std::string("the firmware's stability certificate refuses the parameters:\n") + report;
    if (!text.empty() && text.back() == '\n') text.pop_back();
    return text;
  }
  if (e != firmware::axis::ParamError::ok) return firmware::axis::to_string(e);
  return {};
}

firmware::axis::AxisParams to_axis_params(const SimConfig& c) {
  using firmware::control::CompensatorKind;
  firmware::axis::AxisParams a;
  a.control_rate_hz = static_cast<float>(c.control_rate_hz);
  const bool ideal = c.sensor == "ideal";
  a.metres_per_count = static_cast<float>(ideal ? c.ideal_resolution_m : c.encoder_resolution_m);
  a.velocity_source = ideal                             ? firmware::axis::VelocitySource::drive
                      : c.velocity_source == "observer" ? firmware::axis::VelocitySource::observer
                                                        : firmware::axis::VelocitySource::encoder_difference;
  a.observer.accel_noise_mps2 = static_cast<float>(c.observer_accel_noise_mps2);
  a.observer.sign_from_observer = c.observer_sign != 0;
  a.observer.zero_band_mps = static_cast<float>(c.observer_zero_band_mps);
  a.gains = {static_cast<float>(c.kp), static_cast<float>(c.kd)};
  auto& k = a.compensator;
  if (c.compensator == "conventional") k.kind = CompensatorKind::conventional;
  if (c.compensator == "kubo") k.kind = CompensatorKind::kubo;
  if (c.compensator == "proposed") k.kind = CompensatorKind::proposed;
  if (c.compensator == "proposed-sampled") k.kind = CompensatorKind::proposed_sampled;
  k.breakaway_ramp_Nps = static_cast<float>(c.breakaway_ramp_Nps);
  k.breakaway_ramp_delayed_Nps = static_cast<float>(c.breakaway_ramp_delayed_Nps);
  k.breakaway_margin_N = static_cast<float>(c.breakaway_margin_N);
  k.breakaway_backoff_N = static_cast<float>(c.breakaway_backoff_N);
  k.breakaway_ceiling_ratio = static_cast<float>(c.breakaway_ceiling_ratio);
  k.breakaway_pulsed = c.breakaway_pulsed != 0;
  k.coulomb_online = c.coulomb_online != 0;
  k.coulomb_margin_N = static_cast<float>(c.coulomb_margin_N);
  k.coulomb_rise_N = static_cast<float>(c.coulomb_rise_N);
  a.target_band_counts = c.target_band_counts;
  a.friction_table = c.friction_table;
  k.conventional_f_pos = static_cast<float>(c.f_hat_pos);
  k.conventional_f_neg = static_cast<float>(c.f_hat_neg);
  k.kubo_threshold_mps = static_cast<float>(c.kubo_threshold_mps);
  k.fo_pos = static_cast<float>(c.fo_pos);
  k.fo_neg = static_cast<float>(c.fo_neg);
  k.fu_pos = static_cast<float>(c.fu_pos);
  k.fu_neg = static_cast<float>(c.fu_neg);
  a.velocity.window_ticks = c.velocity_window_ticks;
  a.velocity.zero_band_counts = c.velocity_zero_band_counts;
  a.u_zero_band = static_cast<float>(c.u_zero_band);
  a.torque_limit = static_cast<float>(c.torque_limit);
  // The stability certificate is computed for the simulated plant, and for at least the simulated drive's transport
  // delay (--drive-delay-ticks; 0 by default), as Axis::configure does with hal::Drive::transport_delay_ticks().
  a.plant = {static_cast<float>(c.plant.J_kg), static_cast<float>(c.plant.B_Nspm), static_cast<float>(c.plant.Kt)};
  a.stability.check = c.stability_check != 0;
  a.stability.delay_ticks = std::max(c.delay_ticks, c.drive_delay_ticks);
  a.stability.min_k2 = static_cast<float>(c.min_k2);
  // The shipped fault limits are counts and counts per tick at 1 um/count and 1 kHz (5 mm, 2 m/s): the same distance
  // and speed in this run's counts and ticks (the ideal sensor's 1 nm at 100 kHz has 1000 times the counts).
  const firmware::axis::FaultLimits shipped{};
  const double mpc = static_cast<double>(a.metres_per_count);
  const auto counts = [](double x) {
    return static_cast<std::int32_t>(std::clamp(std::llround(x), 1LL, 1000000000LL));
  };
  a.faults.following_error_limit_counts = counts(shipped.following_error_limit_counts * 1e-6 / mpc);
  a.faults.max_counts_per_tick = counts(shipped.max_counts_per_tick * 1e-6 * 1000.0 / (mpc * c.control_rate_hz));
  return a;
}

}  // namespace axis_sim
