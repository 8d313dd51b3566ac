#include "firmware/control/velocity_observer.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

namespace firmware::control {
namespace {

using M2 = Eigen::Matrix2d;
constexpr int kMaxDoublings = 64;
constexpr double kTolerance = 1e-14;  // relative change of the Riccati solution that ends the doubling

}  // namespace

double tracking_index(double accel_noise_mps2, double metres_per_count, double control_rate_hz) noexcept {
  // sigma_a in counts per tick^2 over the quantisation noise's standard deviation sqrt(1/12) count.
  return accel_noise_mps2 / (metres_per_count * control_rate_hz * control_rate_hz) * std::sqrt(12.0);
}

ObserverGains observer_gains(double lambda) noexcept {
  ObserverGains g;
  if (!(lambda >= kMinTrackingIndex && lambda <= kMaxTrackingIndex)) return g;
  // In counts and ticks, normalised by the measurement noise (R = 1): Q = lambda^2 * G*G^T, G = (1/2, 1) (the
  // acceleration held over a tick). The a-priori covariance P solves the filter's Riccati equation
  //   P = A P A^T - A P C^T (C P C^T + R)^-1 C P A^T + Q,
  // the control one for (A^T, C^T): the structured doubling algorithm's H_k converges to P quadratically.
  M2 a;
  a << 1.0, 0.0, 1.0, 1.0;  // A^T
  M2 gm = M2::Zero();
  gm(0, 0) = 1.0;  // C^T R^-1 C
  Eigen::Vector2d gv(0.5, 1.0);
  M2 h = lambda * lambda * (gv * gv.transpose());
  for (int k = 0; k < kMaxDoublings; ++k) {
    const M2 w_inv = (M2::Identity() + gm * h).inverse();
    const M2 a_next = a * w_inv * a;
    const M2 g_next = gm + a * w_inv * gm * a.transpose();
    const M2 h_next = h + a.transpose() * h * w_inv * a;
    const double change = (h_next - h).cwiseAbs().maxCoeff();
    a = a_next, gm = g_next, h = h_next;
    g.iterations = k + 1;
    if (!h.allFinite()) return ObserverGains{};
    if (change <= kTolerance * h.cwiseAbs().maxCoeff()) {
      g.converged = true;
      break;
    }
  }
  if (!g.converged) return ObserverGains{};
  // The a-posteriori gain L = P C^T / (C P C^T + R).
  const double s = h(0, 0) + 1.0;
  g.alpha = h(0, 0) / s;
  g.beta = h(1, 0) / s;
  if (!(g.alpha > 0.0 && g.alpha < 1.0 && g.beta > 0.0 && g.beta < 2.0)) g.converged = false;
  return g;
}

ObserverGains kalata_gains(double lambda) noexcept {
  ObserverGains g;
  const double r = std::sqrt(lambda * lambda + 8.0 * lambda);
  g.alpha = -(lambda * lambda + 8.0 * lambda - (lambda + 4.0) * r) / 8.0;
  g.beta = (lambda * lambda + 4.0 * lambda - lambda * r) / 4.0;
  g.converged = true;
  return g;
}

}  // namespace firmware::control
