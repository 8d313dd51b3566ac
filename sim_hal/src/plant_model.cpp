#include "sim_hal/plant_model.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace sim_hal {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Steps per resonance period below which a velocity could cross zero and back inside one step unseen (the events are
// found from the ends of each step). Ten is five times stricter than Nyquist's two.
constexpr double kStepsPerPeriod = 10.0;

double reduced_mass_kg(const TwoMassParams& p) { return p.Jm_kg * p.Jl_kg / (p.Jm_kg + p.Jl_kg); }

bool finite_nonneg(double v) { return std::isfinite(v) && v >= 0.0; }
bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }

std::string check_friction(const char* where, const FrictionParams& f) {
  std::ostringstream o;
  if (!finite_nonneg(f.fs_pos_N) || !finite_nonneg(f.fs_neg_N) || !finite_nonneg(f.fc_pos_N) ||
      !finite_nonneg(f.fc_neg_N)) {
    o << where << ": friction forces must be finite and >= 0 N";
  } else if (!finite_nonneg(f.stribeck_velocity_mps)) {
    o << where << ": the Stribeck velocity must be finite and >= 0 m/s";
  } else if (!std::isfinite(f.position_ripple) || std::fabs(f.position_ripple) >= 1.0 ||
             !finite_pos(f.position_period_m)) {
    o << where << ": position ripple must be in (-1, 1) with a period > 0 m";
  } else if (!std::isfinite(f.time_variation) || std::fabs(f.time_variation) >= 1.0 || !finite_pos(f.time_period_s)) {
    o << where << ": time variation must be in (-1, 1) with a period > 0 s";
  }
  return o.str();
}

}  // namespace

double two_mass_stiffness_Npm(const TwoMassParams& p) {
  if (p.transmission == Transmission::stiffness) return p.k_Npm;
  const double w = kTwoPi * p.resonance_Hz;
  return reduced_mass_kg(p) * w * w;
}

double two_mass_damping_Nspm(const TwoMassParams& p) {
  if (p.transmission == Transmission::stiffness) return p.c_Nspm;
  return 2.0 * p.damping_ratio * reduced_mass_kg(p) * kTwoPi * p.resonance_Hz;
}

double two_mass_resonance_Hz(const TwoMassParams& p) {
  if (p.transmission == Transmission::resonance) return p.resonance_Hz;
  return std::sqrt(p.k_Npm / reduced_mass_kg(p)) / kTwoPi;
}

std::string validate(const PlantParams& plant, const PlantModelParams& model) {
  std::ostringstream o;
  const auto fail = [&](auto&&... parts) {
    (o << ... << parts);
    return o.str();
  };
  if (!std::isfinite(plant.Kt) || plant.Kt == 0.0) return fail("Kt must be finite and non-zero (N per unit)");
  if (!finite_pos(plant.max_step_s)) return fail("max_step_s must be > 0 s");
  if (model.model == PlantModel::rigid) {
    if (!finite_pos(plant.J_kg)) return fail("J must be > 0 kg, not ", plant.J_kg);
    if (!finite_nonneg(plant.B_Nspm)) return fail("B must be >= 0 kg/s, not ", plant.B_Nspm);
    const std::string f = check_friction("friction", plant.friction);
    if (!f.empty()) return f;
  } else {
    const TwoMassParams& t = model.two_mass;
    if (!finite_pos(t.Jm_kg)) return fail("motor mass Jm must be > 0 kg, not ", t.Jm_kg);
    if (!finite_pos(t.Jl_kg)) return fail("load mass Jl must be > 0 kg, not ", t.Jl_kg);
    if (!finite_nonneg(t.Bm_Nspm) || !finite_nonneg(t.Bl_Nspm)) return fail("damping Bm, Bl must be >= 0 kg/s");
    if (t.transmission == Transmission::resonance) {
      if (!finite_pos(t.resonance_Hz)) return fail("resonance must be > 0 Hz, not ", t.resonance_Hz);
      if (!std::isfinite(t.damping_ratio) || t.damping_ratio < 0.0 || t.damping_ratio >= 1.0) {
        return fail("damping ratio must be in [0, 1), not ", t.damping_ratio);
      }
    } else {
      if (!finite_pos(t.k_Npm)) return fail("stiffness k must be > 0 N/m, not ", t.k_Npm);
      if (!finite_nonneg(t.c_Nspm)) return fail("transmission damping c must be >= 0 N s/m, not ", t.c_Nspm);
    }
    std::string f = check_friction("motor friction", t.motor_friction);
    if (f.empty()) f = check_friction("load friction", t.load_friction);
    if (!f.empty()) return f;
  }
  const double h = model.state_space_step_s;
  if (!finite_pos(h) || h > 1e-2) return fail("state_space_step_s must be in (0, 0.01] s, not ", h);
  if (model.model == PlantModel::two_mass) {
    const double fr = two_mass_resonance_Hz(model.two_mass);
    if (fr * h * kStepsPerPeriod > 1.0) {
      return fail("resonance ", fr, " Hz is too high for the internal step ", h, " s (Nyquist ", 0.5 / h,
                  " Hz): the step must be at most 1/(", kStepsPerPeriod, " f) = ", 1.0 / (kStepsPerPeriod * fr), " s");
    }
  }
  const DisturbanceParams& d = model.disturbances;
  if (!std::isfinite(d.cogging_N) || !finite_pos(d.cogging_period_m)) {
    return fail("cogging amplitude must be finite, its period > 0 m");
  }
  if (!finite_nonneg(d.torque_noise_N)) return fail("torque noise must be >= 0 N");
  if (!std::isfinite(d.load_step_N) || !std::isfinite(d.load_step_time_s)) return fail("load step must be finite");
  if (!finite_nonneg(d.load_random_N) || !finite_pos(d.load_random_bandwidth_Hz)) {
    return fail("random load force must be >= 0 N with a bandwidth > 0 Hz");
  }
  return {};
}

}  // namespace sim_hal
