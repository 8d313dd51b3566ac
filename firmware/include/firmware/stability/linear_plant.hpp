// Any linear plant for the stability certificate (docs/stability.md "Any linear plant"): a state-space model (A, B,
// C) with the friction block's output u_n as its input, sampled under zero-order hold into the transfer functions the
// certificate evaluates. The rigid mass of Eq. (22) is one case, the two-mass axis (motor and load coupled by a
// compliant transmission) the other.
//
// Configure time only (a parameter write, a tool), never the tick. Eigen with fixed-size types only: no heap
// (EIGEN_NO_MALLOC in the firmware's builds), no exceptions; double precision.
#pragma once

#include <Eigen/Core>

#include "firmware/stability/stability.hpp"

namespace firmware::stability {

using PlantMatrix = Eigen::Matrix<double, kMaxPlantStates, kMaxPlantStates>;
using PlantColumn = Eigen::Matrix<double, kMaxPlantStates, 1>;
using PlantRow = Eigen::Matrix<double, 1, kMaxPlantStates>;

// dx/dt = A x + B u_n, the position the controller reads y = C_position x and the velocity the drive reports
// v = C_velocity x (VelocitySource::drive). Only the leading `states` rows and columns are used.
struct LinearPlant {
  int states = 0;
  PlantMatrix A = PlantMatrix::Zero();
  PlantColumn B = PlantColumn::Zero();
  PlantRow C_position = PlantRow::Zero();
  PlantRow C_velocity = PlantRow::Zero();
  // The plant has a free integrator (a stage that is not tied to ground: every model here): the sampled
  // denominator's constant term in w = z - 1 is then exactly 0 instead of a rounding residue.
  bool free_integrator = true;
  double resonance_radps = 0.0;  // a lightly damped mode the frequency grid must resolve (0: none)
};

// Eq. (22): J dv/dt = Kt u_n - B v; states (x, v).
LinearPlant rigid_plant(double J_kg, double B_Nspm, double Kt) noexcept;

enum class EncoderSide : std::uint8_t { motor, load };

// Motor (Jm) and load (Jl) coupled by a spring k and a damper c; viscous damping Bm at the motor, Bl at the load;
// the drive's force Kt u_n acts on the motor. States (x_m, v_m, x_l, v_l); the encoder on either side.
struct TwoMassParams {
  double Jm_kg = 1.0;
  double Jl_kg = 1.0;
  double k_Npm = 0.0;
  double c_Nspm = 0.0;
  double Bm_Nspm = 0.5;
  double Bl_Nspm = 0.5;
  double Kt = 1.0;
  EncoderSide encoder = EncoderSide::motor;
};
LinearPlant two_mass_plant(const TwoMassParams& p) noexcept;

// The two-mass axis from what a data sheet or a measurement gives: the total moving mass J_kg, the load's share of
// it, the free-free resonance f_res (both masses moving against each other), its damping ratio, and the total viscous
// damping B split like the mass. k = w^2 * mu and c = 2 * zeta * w * mu with w = 2 pi f_res and mu = Jm Jl / (Jm + Jl)
// the reduced mass, so that w = sqrt(k (1/Jm + 1/Jl)) and zeta = c / (2 sqrt(k mu)).
TwoMassParams two_mass_from_resonance(double J_kg, double load_fraction, double f_res_hz, double damping_ratio,
                                      double B_Nspm, double Kt, EncoderSide encoder) noexcept;

// The plant sampled under zero-order hold at period T_s. False for a plant outside what the certificate takes
// (states outside 1..kMaxPlantStates, non-finite entries, T_s <= 0).
bool sample(const LinearPlant& plant, double T_s, PlantPolys& out) noexcept;

}  // namespace firmware::stability
