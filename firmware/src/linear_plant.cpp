#include "firmware/stability/linear_plant.hpp"

#include <cmath>

namespace firmware::stability {
namespace {

constexpr int kAug = kMaxPlantStates + 1;  // [A B; 0 0]: the zero-order hold in one exponential
using AugMatrix = Eigen::Matrix<double, kAug, kAug>;
constexpr int kTaylorTerms = 20;  // for a norm <= 0.5: the remainder is below 0.5^21/21!, far below double's epsilon

// exp(M) - I without forming exp(M): the Taylor series of a scaled M, then (e^X - I) -> (e^X - I)(e^X - I + 2I) per
// squaring. Kept as the difference from I throughout, so that a near-identity transition (every ZOH at 1 kHz) loses
// no digits: Phi - I and Gamma are read off it directly.
AugMatrix expm1(const AugMatrix& m) noexcept {
  const double norm = m.cwiseAbs().colwise().sum().maxCoeff();  // the 1-norm
  int squarings = 0;
  double scale = 1.0;
  while (norm * scale > 0.5 && squarings < 60) scale *= 0.5, ++squarings;
  const AugMatrix a = m * scale;
  AugMatrix term = a, sum = a;
  for (int k = 2; k <= kTaylorTerms; ++k) {
    term = (term * a) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = (sum * (sum + 2.0 * AugMatrix::Identity())).eval();
  return sum;
}

bool finite(const LinearPlant& p) noexcept {
  return p.A.allFinite() && p.B.allFinite() && p.C_position.allFinite() && p.C_velocity.allFinite() &&
         std::isfinite(p.resonance_radps);
}

}  // namespace

LinearPlant rigid_plant(double J_kg, double B_Nspm, double Kt) noexcept {
  LinearPlant p;
  p.states = 2;
  p.A(0, 1) = 1.0;
  p.A(1, 1) = -B_Nspm / J_kg;
  p.B(1) = Kt / J_kg;
  p.C_position(0) = 1.0;
  p.C_velocity(1) = 1.0;
  return p;
}

LinearPlant two_mass_plant(const TwoMassParams& q) noexcept {
  LinearPlant p;
  p.states = 4;  // x_m, v_m, x_l, v_l
  p.A(0, 1) = 1.0;
  p.A(1, 0) = -q.k_Npm / q.Jm_kg;
  p.A(1, 1) = -(q.c_Nspm + q.Bm_Nspm) / q.Jm_kg;
  p.A(1, 2) = q.k_Npm / q.Jm_kg;
  p.A(1, 3) = q.c_Nspm / q.Jm_kg;
  p.A(2, 3) = 1.0;
  p.A(3, 0) = q.k_Npm / q.Jl_kg;
  p.A(3, 1) = q.c_Nspm / q.Jl_kg;
  p.A(3, 2) = -q.k_Npm / q.Jl_kg;
  p.A(3, 3) = -(q.c_Nspm + q.Bl_Nspm) / q.Jl_kg;
  p.B(1) = q.Kt / q.Jm_kg;
  const int x = q.encoder == EncoderSide::motor ? 0 : 2;
  p.C_position(x) = 1.0;
  p.C_velocity(x + 1) = 1.0;
  const double mu = q.Jm_kg * q.Jl_kg / (q.Jm_kg + q.Jl_kg);
  p.resonance_radps = q.k_Npm > 0.0 ? std::sqrt(q.k_Npm / mu) : 0.0;
  return p;
}

TwoMassParams two_mass_from_resonance(double J_kg, double load_fraction, double f_res_hz, double damping_ratio,
                                      double B_Nspm, double Kt, EncoderSide encoder) noexcept {
  TwoMassParams q;
  q.Jl_kg = J_kg * load_fraction;
  q.Jm_kg = J_kg - q.Jl_kg;
  const double mu = q.Jm_kg * q.Jl_kg / J_kg;
  const double w = 2.0 * 3.14159265358979323846 * f_res_hz;
  q.k_Npm = w * w * mu;
  q.c_Nspm = 2.0 * damping_ratio * w * mu;
  q.Bm_Nspm = B_Nspm * (1.0 - load_fraction);
  q.Bl_Nspm = B_Nspm * load_fraction;
  q.Kt = Kt;
  q.encoder = encoder;
  return q;
}

bool sample(const LinearPlant& plant, double T_s, PlantPolys& out) noexcept {
  const int n = plant.states;
  if (n < 1 || n > kMaxPlantStates || !(T_s > 0.0) || !finite(plant)) return false;
  AugMatrix m = AugMatrix::Zero();
  m.topLeftCorner(kMaxPlantStates, kMaxPlantStates) = plant.A * T_s;
  m.topRightCorner(kMaxPlantStates, 1) = plant.B * T_s;
  const AugMatrix x = expm1(m);
  if (!x.allFinite()) return false;
  // Only the leading n states: the unused rows and columns are zero and would add roots at w = 0.
  PlantMatrix psi = PlantMatrix::Zero();  // Phi - I
  psi.topLeftCorner(n, n) = x.topLeftCorner(n, n);
  PlantColumn gamma = PlantColumn::Zero();
  gamma.head(n) = x.block(0, kMaxPlantStates, n, 1);

  // Faddeev-LeVerrier on psi: det(w I - psi) = sum c_i w^i, adj(w I - psi) = sum_{k=1..n} M_k w^(n-k), with
  // M_1 = I, M_k = psi M_(k-1) + c_(n-k+1) I, c_(n-k) = -tr(psi M_k)/k. Exact enough for n <= 4.
  out = PlantPolys{};
  out.degree = n;
  out.den[n] = 1.0;
  PlantMatrix mk = PlantMatrix::Zero();
  mk.topLeftCorner(n, n).setIdentity();
  for (int k = 1; k <= n; ++k) {
    if (k > 1) {
      mk = (psi * mk).eval();
      for (int i = 0; i < n; ++i) mk(i, i) += out.den[n - k + 1];
    }
    out.num_y[n - k] = (plant.C_position * mk * gamma).value();
    out.num_v[n - k] = (plant.C_velocity * mk * gamma).value();
    out.den[n - k] = -(psi * mk).trace() / static_cast<double>(k);
  }
  if (plant.free_integrator) out.den[0] = 0.0;
  out.resonance_theta = plant.resonance_radps * T_s;
  for (int i = 0; i <= n; ++i) {
    if (!std::isfinite(out.den[i] + out.num_y[i] + out.num_v[i])) return false;
  }
  return true;
}

}  // namespace firmware::stability
