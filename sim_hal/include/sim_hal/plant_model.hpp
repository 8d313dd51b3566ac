// Which plant an axis simulates and with what, beside the rigid plant's PlantParams (plant.hpp): the model (rigid or
// two-mass), the two-mass parameters, the encoder's side and the disturbances a real axis adds. Plain data, no Eigen,
// so that every user of the simulated drives can carry it. Units are SI throughout; an axis coordinate is linear (m),
// so "mass" and "inertia" are the same thing here (a rotary inertia is reflected to the axis's linear coordinate).
#pragma once

#include <cstdint>
#include <string>

#include "sim_hal/plant.hpp"

namespace sim_hal {

enum class PlantModel : std::uint8_t {
  rigid,     // Eq. (22): one mass J, viscous B, one friction contact (PlantParams)
  two_mass,  // motor and load masses joined by a spring and damper, a friction contact at each (TwoMassParams)
};

enum class EncoderSide : std::uint8_t { motor, load };  // which mass the drive's position and velocity are read from

// How the transmission's stiffness and damping are given.
enum class Transmission : std::uint8_t {
  resonance,  // from resonance_Hz and damping_ratio (k and c derived, see two_mass_stiffness_Npm())
  stiffness,  // k_Npm and c_Nspm as given
};

// The two-mass plant: Jm dv_m/dt = Kt u - Bm v_m - k (x_m - x_l) - c (v_m - v_l) - F_m(v_m) + cogging,
//                     Jl dv_l/dt =      - Bl v_l + k (x_m - x_l) + c (v_m - v_l) - F_l(v_l) + load force.
// The defaults split the paper's axis (J = 2 kg, B = 1 kg/s, fc = 10 N, fs = 13 N) 20 % motor / 80 % load, so that its
// rigid limit (k -> inf) is the paper's plant; Kt, friction_enabled come from PlantParams.
struct TwoMassParams {
  double Jm_kg = 0.4;    // motor side: rotor, coupling, pulley or screw, reflected
  double Jl_kg = 1.6;    // load side: carriage and what it carries
  double Bm_Nspm = 0.2;  // viscous damping at the motor's bearings, N/(m/s)
  double Bl_Nspm = 0.8;  // viscous damping at the load's guides, N/(m/s)
  Transmission transmission = Transmission::resonance;
  double resonance_Hz = 60.0;   // the free-free mode's undamped frequency, sqrt(k (1/Jm + 1/Jl)) / (2 pi)
  double damping_ratio = 0.05;  // that mode's damping ratio from c alone, in [0, 1)
  double k_Npm = 0.0;           // Transmission::stiffness: stiffness, N/m
  double c_Nspm = 0.0;          // Transmission::stiffness: damping across the spring, N/(m/s)
  FrictionParams motor_friction{2.6, 2.6, 2.0, 2.0};   // bearings: a fifth of the paper's friction
  FrictionParams load_friction{10.4, 10.4, 8.0, 8.0};  // guides: the rest
};

// k and c of a two-mass plant. From the resonance: with the reduced mass Jr = Jm Jl / (Jm + Jl) the relative motion
// x_m - x_l obeys Jr e'' + c e' + k e = ..., so w_r = 2 pi f_r = sqrt(k / Jr) and zeta = c / (2 sqrt(k Jr)), that is
// k = Jr w_r^2 and c = 2 zeta Jr w_r (Bm, Bl add a little damping of their own, not counted in zeta).
double two_mass_stiffness_Npm(const TwoMassParams& p);
double two_mass_damping_Nspm(const TwoMassParams& p);
double two_mass_resonance_Hz(const TwoMassParams& p);  // from k, whichever way it is given

// What a real axis adds; every one is off (zero) by default. The random ones draw from one generator seeded with
// `seed` (a generator of the simulator's own, so runs repeat bit for bit on every platform).
struct DisturbanceParams {
  std::uint64_t seed = 1;
  // Cogging on the motor mass: cogging_N * sin(2 pi x_m / cogging_period_m), a position-periodic force.
  double cogging_N = 0.0;
  double cogging_period_m = 1e-3;
  // The drive's torque noise: a Gaussian force of this standard deviation, drawn per advance() (per tick) and held
  // over it, so white up to the tick's Nyquist frequency.
  double torque_noise_N = 0.0;
  // A force on the load: a step of load_step_N from load_step_time_s on, plus a random force of standard deviation
  // load_random_N low-pass filtered at load_random_bandwidth_Hz (first order, exact per tick).
  double load_step_N = 0.0;
  double load_step_time_s = 0.0;
  double load_random_N = 0.0;
  double load_random_bandwidth_Hz = 1.0;
};

// Everything beyond PlantParams. The default is today's rigid plant, exactly.
struct PlantModelParams {
  PlantModel model = PlantModel::rigid;
  TwoMassParams two_mass{};
  EncoderSide encoder_side = EncoderSide::motor;  // rigid: both sides are the one mass
  DisturbanceParams disturbances{};
  // Internal step of the state-space plant (s): its transition matrices are computed for it once. The rigid model
  // without cogging is today's Plant and steps by PlantParams::max_step_s instead.
  double state_space_step_s = 1e-4;
};

[[nodiscard]] inline bool any_disturbance(const DisturbanceParams& d) {
  return d.cogging_N != 0.0 || d.torque_noise_N != 0.0 || d.load_step_N != 0.0 || d.load_random_N != 0.0;
}
// True where the model is exactly today's Plant (rigid, no disturbance): the simulated drives then run it directly.
[[nodiscard]] inline bool is_plain_rigid(const PlantModelParams& m) {
  return m.model == PlantModel::rigid && !any_disturbance(m.disturbances);
}

// Empty when the parameters make a plant, otherwise what is wrong, in one line naming the parameter (for the tools'
// command lines): non-positive or non-finite masses, negative damping or friction, a damping ratio outside [0, 1), a
// resonance too high for the internal step, disturbance periods or bandwidths that are not positive.
[[nodiscard]] std::string validate(const PlantParams& plant, const PlantModelParams& model);

}  // namespace sim_hal
