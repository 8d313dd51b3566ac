// Zero-order and first-order hold of a linear system dx/dt = A x + B w by the matrix exponential, on fixed-size Eigen
// types (no heap). The plant advances its linear part with these between friction events, so that a step's length
// changes nothing where the inputs are constant.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace sim_hal {

// exp(M) by scaling and squaring with a Taylor series: M is scaled by 2^-s until its 1-norm is at most 1/4, where 18
// terms leave a truncation error below 0.25^19 / 19! ~ 2e-29 (relative), then squared s times. Taylor rather than
// Pade: no linear solve, and the matrices here are small and mostly stable (no large cancellations).
template <int N>
Eigen::Matrix<double, N, N> expm(const Eigen::Matrix<double, N, N>& m) {
  using Mat = Eigen::Matrix<double, N, N>;
  const double norm = m.cwiseAbs().colwise().sum().maxCoeff();
  int s = 0;
  if (norm > 0.25) s = static_cast<int>(std::ceil(std::log2(norm / 0.25)));
  const Mat a = m * std::ldexp(1.0, -s);
  Mat term = Mat::Identity();
  Mat sum = Mat::Identity();
  for (int k = 1; k <= 18; ++k) {
    term = (term * a) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < s; ++i) sum = sum * sum;
  return sum;
}

// The hold of a polynomial input over a step of length T from x0:
//   x(T) = phi x0 + gamma0 w0 + gamma1 w1 + gamma2 w2   for   w(t) = w0 + w1 t + w2 t^2 / 2
// (w1 = w2 = 0: zero-order hold), with gamma0 = int_0^T e^(A s) ds B, gamma1 = int_0^T e^(A (T - s)) B s ds and
// gamma2 = int_0^T e^(A (T - s)) B s^2 / 2 ds.
template <int N, int M>
struct Hold {
  Eigen::Matrix<double, N, N> phi;
  Eigen::Matrix<double, N, M> gamma0;
  Eigen::Matrix<double, N, M> gamma1;
  Eigen::Matrix<double, N, M> gamma2;
};

// All four blocks from one exponential of the augmented matrix [[A, B, 0, 0], [0, 0, I, 0], [0, 0, 0, I], 0] * T
// (Van Loan): the flow over T of x' = A x + B w, w' = r1, r1' = r2, r2' = 0.
template <int N, int M>
Hold<N, M> hold(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, M>& b, double t_s) {
  constexpr int K = N + 3 * M;
  Eigen::Matrix<double, K, K> aug = Eigen::Matrix<double, K, K>::Zero();
  aug.template block<N, N>(0, 0) = a * t_s;
  aug.template block<N, M>(0, N) = b * t_s;
  aug.template block<M, M>(N, N + M) = Eigen::Matrix<double, M, M>::Identity() * t_s;
  aug.template block<M, M>(N + M, N + 2 * M) = Eigen::Matrix<double, M, M>::Identity() * t_s;
  const Eigen::Matrix<double, K, K> e = expm<K>(aug);
  Hold<N, M> h;
  h.phi = e.template block<N, N>(0, 0);
  h.gamma0 = e.template block<N, M>(0, N);
  h.gamma1 = e.template block<N, M>(0, N + M);
  h.gamma2 = e.template block<N, M>(0, N + 2 * M);
  return h;
}

}  // namespace sim_hal
