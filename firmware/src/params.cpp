#include "firmware/axis/params.hpp"

#include <cmath>

#include "firmware/axis/run_checks.hpp"
#include "firmware/control/velocity_observer.hpp"
#include "firmware/stability/stability.hpp"

namespace firmware::axis {
namespace {

using detail::in_range;

ParamError validate_feedforward(const FeedForwardParams& f) noexcept {
  if (!in_range(f.viscous_Nspm, 0.0F, 1e6F) || !in_range(f.inertia_kg, 0.0F, 1e6F) ||
      !in_range(f.sliding_bracket_N, 0.0F, 1e6F) || !in_range(f.sliding_speed_mps, 0.0F, 100.0F)) {
    return ParamError::feedforward;
  }
  switch (f.sign_source) {
    case FfSignSource::pd:
    case FfSignSource::sum:
    case FfSignSource::feedforward: return ParamError::ok;
  }
  return ParamError::feedforward;
}

}  // namespace

const char* to_string(ParamError e) noexcept {
  switch (e) {
    case ParamError::ok: return "ok";
    case ParamError::control_rate: return "control_rate_hz must be finite and in [10, 1e6]";
    case ParamError::metres_per_count: return "metres_per_count must be finite and in (0, 1e-2]";
    case ParamError::gains: return "Kp and Kd must be finite and in [0, 1e9]";
    case ParamError::compensator_kind: return "unknown compensator kind";
    case ParamError::compensator_value: return "f_o, f_u, f_hat and the Kubo threshold must be finite and in [0, 1e6]";
    case ParamError::velocity_window: return "velocity window must be in [1, 31] ticks";
    case ParamError::velocity_zero_band: return "velocity zero band must be finite and non-negative";
    case ParamError::u_zero_band: return "u zero band must be finite and in [0, 1e6]";
    case ParamError::torque_limit: return "torque limit must be finite and in (0, 1e6]";
    case ParamError::target: return "target must be finite and inside the 32-bit count range";
    case ParamError::target_band: return "target band must be in [0, 1e6] counts";
    case ParamError::fixed_range:
      return "fixed point: Kp*metres_per_count and Kd*metres_per_count*rate/window must be below 127 N/count, forces "
             "below 32000 N";
    case ParamError::breakaway_ramp:
      return "break-away ramp must be in [0, 1e9] N/s, its margin and backoff in [0, 1e6] N";
    case ParamError::plant_model: return "plant model: J and Kt must be finite and in (0, 1e9], B in [0, 1e9]";
    case ParamError::stability_settings:
      return "stability settings: delay_ticks must be in [0, 8], min_k2 finite and in [1, 1e6]";
    case ParamError::eq7_violated:
      return "Eq. (7) violated: (J*Kp - B*Kd)/(Kt*Kd^2) must be <= 1 (circle criterion, continuous loop)";
    case ParamError::sampled_unstable:
      return "sampled linear loop unstable at the control rate (k = 1): lower the gains, raise the rate or shorten "
             "the velocity window";
    case ParamError::sector_too_small:
      return "sampled loop: the sector [1, k2] certified by the discrete circle criterion has k2 below "
             "stability.min_k2 (default 2)";
    case ParamError::following_error_limits:
      return "following error: the limit must be in [0, 1e9] counts, its time in [0, 60000] ms";
    case ParamError::stall_time: return "stall time must be in [0, 60000] ms";
    case ParamError::encoder_glitch_limit: return "max_counts_per_tick must be in [0, 1e9] counts";
    case ParamError::coulomb_estimate: return "coulomb_margin_N and coulomb_rise_N must be in [0, 1e6] N";
    case ParamError::friction_table:
      return "friction table: cells in [1, 64], cell_counts in [1, 1e8], its end inside the 32-bit count range, the "
             "margin and every used node's f_s and f_c in [0, 1e6] N";
    case ParamError::feedforward:
      return "feed-forward: viscous_Nspm and inertia_kg must be finite and in [0, 1e6], sign_source pd, sum or "
             "feedforward";
    case ParamError::velocity_observer:
      return "velocity observer: accel_noise_mps2 must be finite and in (0, 1e6] m/s^2, zero_band_mps in [0, 1e6], "
             "and the tracking index sigma_a*T^2/(metres_per_count*sqrt(1/12)) in [1e-4, 1e3]";
  }
  return "unknown error";
}

ParamError validate(const AxisParams& p) noexcept {
  if (!in_range(p.control_rate_hz, 10.0F, 1e6F)) return ParamError::control_rate;
  if (!in_range(p.metres_per_count, 1e-15F, 1e-2F)) return ParamError::metres_per_count;
  if (!in_range(p.gains.kp, 0.0F, 1e9F) || !in_range(p.gains.kd, 0.0F, 1e9F)) return ParamError::gains;
  const auto& c = p.compensator;
  switch (c.kind) {
    case control::CompensatorKind::none:
    case control::CompensatorKind::conventional:
    case control::CompensatorKind::kubo:
    case control::CompensatorKind::proposed:
    case control::CompensatorKind::proposed_sampled: break;
    default: return ParamError::compensator_kind;
  }
  for (float f :
       {c.conventional_f_pos, c.conventional_f_neg, c.kubo_threshold_mps, c.fo_pos, c.fo_neg, c.fu_pos, c.fu_neg}) {
    if (!in_range(f, 0.0F, 1e6F)) return ParamError::compensator_value;
  }
  if (p.velocity.window_ticks < 1 || p.velocity.window_ticks > control::VelocityEstimatorConfig::kMaxWindowTicks) {
    return ParamError::velocity_window;
  }
  if (p.velocity.zero_band_counts < 0 || p.velocity.zero_band_counts > 1000000 ||
      !in_range(p.velocity_zero_band_mps, 0.0F, 1e6F)) {
    return ParamError::velocity_zero_band;
  }
  if (p.velocity_source != VelocitySource::encoder_difference && p.velocity_source != VelocitySource::drive &&
      p.velocity_source != VelocitySource::observer) {
    return ParamError::velocity_zero_band;
  }
  if (!in_range(c.breakaway_ramp_Nps, 0.0F, 1e9F) || !in_range(c.breakaway_ramp_delayed_Nps, 0.0F, 1e9F) ||
      !in_range(c.breakaway_margin_N, 0.0F, 1e6F) || !in_range(c.breakaway_backoff_N, 0.0F, 1e6F) ||
      !in_range(c.breakaway_ceiling_ratio, 1.0F, 10.0F)) {
    return ParamError::breakaway_ramp;
  }
  if (!in_range(c.coulomb_margin_N, 0.0F, 1e6F) || !in_range(c.coulomb_rise_N, 0.0F, 1e6F)) {
    return ParamError::coulomb_estimate;
  }
  if (!control::friction_table_valid(p.friction_table)) return ParamError::friction_table;
  if (const ParamError e = validate_feedforward(p.feedforward); e != ParamError::ok) return e;
  if (!in_range(p.u_zero_band, 0.0F, 1e6F)) return ParamError::u_zero_band;
  if (p.target_band_counts < 0 || p.target_band_counts > 1000000) return ParamError::target_band;
  if (!in_range(p.torque_limit, 1e-9F, 1e6F)) return ParamError::torque_limit;
  if (!in_range(p.plant.J_kg, 1e-9F, 1e9F) || !in_range(p.plant.B_Nspm, 0.0F, 1e9F) ||
      !in_range(p.plant.Kt, 1e-9F, 1e9F)) {
    return ParamError::plant_model;
  }
  const auto& f = p.faults;
  if (f.following_error_limit_counts < 0 || f.following_error_limit_counts > 1000000000 ||
      f.following_error_time_ms < 0 || f.following_error_time_ms > 60000) {
    return ParamError::following_error_limits;
  }
  if (f.stall_time_ms < 0 || f.stall_time_ms > 60000) return ParamError::stall_time;
  if (f.max_counts_per_tick < 0 || f.max_counts_per_tick > 1000000000) return ParamError::encoder_glitch_limit;
  if (!in_range(p.observer.accel_noise_mps2, 1e-30F, 1e6F) || !in_range(p.observer.zero_band_mps, 0.0F, 1e6F)) {
    return ParamError::velocity_observer;
  }
  if (p.velocity_source == VelocitySource::observer) {
    const double lambda =
        control::tracking_index(static_cast<double>(p.observer.accel_noise_mps2),
                                static_cast<double>(p.metres_per_count), static_cast<double>(p.control_rate_hz));
    if (!(lambda >= control::kMinTrackingIndex && lambda <= control::kMaxTrackingIndex) ||
        !control::observer_gains(lambda).converged) {
      return ParamError::velocity_observer;
    }
  }
  const auto& s = p.stability;
  if (s.delay_ticks < 0 || s.delay_ticks > StabilitySettings::kMaxDelayTicks || !in_range(s.min_k2, 1.0F, 1e6F)) {
    return ParamError::stability_settings;
  }
  return s.check ? stability::check(p) : ParamError::ok;
}

}  // namespace firmware::axis
