#include "firmware/axis/ident_regression.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace firmware::axis {
namespace {

constexpr int N = MotionRegression::kParams;
using Mat = Eigen::Matrix<double, N, N>;
using Vec = Eigen::Matrix<double, N, 1>;

template <class S>
Mat mat(const S& s) noexcept {
  Mat m;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) m(i, j) = static_cast<double>(s.A[static_cast<std::size_t>(i * N + j)]);
  }
  return m;
}

template <class S>
Vec vec(const S& s) noexcept {
  Vec v;
  for (int i = 0; i < N; ++i) v(i) = static_cast<double>(s.g[static_cast<std::size_t>(i)]);
  return v;
}

// P maps the five parameters to the fit's M: the identity, or B_pos and B_neg merged into one column (the
// instruments alike).
template <int M>
Eigen::Matrix<double, N, M> mapping() noexcept {
  Eigen::Matrix<double, N, M> P = Eigen::Matrix<double, N, M>::Zero();
  if constexpr (M == N) {
    P.setIdentity();
  } else {
    P(MotionRegression::kJ, 0) = P(MotionRegression::kFcPos, 1) = P(MotionRegression::kFcNeg, 2) = 1.0;
    P(MotionRegression::kBPos, 3) = P(MotionRegression::kBNeg, 3) = 1.0;
  }
  return P;
}

// theta = (P^T A P)^-1 P^T g, false when singular.
template <int M>
bool solve_iv(const Mat& A5, const Vec& g5, Eigen::Matrix<double, M, 1>& theta) noexcept {
  using MM = Eigen::Matrix<double, M, M>;
  const Eigen::Matrix<double, N, M> P = mapping<M>();
  Eigen::FullPivLU<MM> lu(MM(P.transpose() * A5 * P));
  lu.setThreshold(1e-10);
  if (lu.rank() < M) return false;
  theta = lu.solve(Eigen::Matrix<double, M, 1>(P.transpose() * g5));
  return theta.allFinite();
}

}  // namespace

double student_t95(int dof) noexcept {
  static constexpr double kTable[] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                      2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                      2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) return kTable[0];
  if (dof <= 30) return kTable[dof - 1];
  // Cornish-Fisher expansion about the normal quantile: within 1e-4 of the table above 30.
  const double z = 1.959964;
  const double v = dof;
  return z + (z * z * z + z) / (4.0 * v) + (5.0 * z * z * z * z * z + 16.0 * z * z * z + 3.0 * z) / (96.0 * v * v);
}

MeanInterval mean_t95(const float* x, int n) noexcept {
  MeanInterval r;
  if (n < 1) return r;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += static_cast<double>(x[i]);
  r.mean = sum / n;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = static_cast<double>(x[i]) - r.mean;
    ss += d * d;
  }
  r.half_width = n < 2 ? 0.0 : student_t95(n - 1) * std::sqrt(ss / (n - 1) / n);
  return r;
}

template <class T>
void MotionRegression::Sums<T>::add(const Vector& phi, const Vector& z, double y) noexcept {
  for (int i = 0; i < kParams; ++i) {
    const double zi = z[static_cast<std::size_t>(i)];
    if (zi == 0.0) continue;  // most instruments of a window are 0 (the other direction's columns)
    for (int j = 0; j < kParams; ++j) {
      A[static_cast<std::size_t>(i * kParams + j)] += static_cast<T>(zi * phi[static_cast<std::size_t>(j)]);
    }
    g[static_cast<std::size_t>(i)] += static_cast<T>(zi * y);
  }
  ++n;
}

template <class T>
template <class U>
void MotionRegression::Sums<T>::add(const Sums<U>& o) noexcept {
  for (int k = 0; k < kSq; ++k) A[static_cast<std::size_t>(k)] += static_cast<T>(o.A[static_cast<std::size_t>(k)]);
  for (int i = 0; i < kParams; ++i) g[static_cast<std::size_t>(i)] += static_cast<T>(o.g[static_cast<std::size_t>(i)]);
  n += o.n;
}

void MotionRegression::add(const Vector& phi, const Vector& z, double y) noexcept {
  for (int i = 0; i < kParams; ++i) {
    if (!std::isfinite(phi[static_cast<std::size_t>(i)]) || !std::isfinite(z[static_cast<std::size_t>(i)])) return;
  }
  if (!std::isfinite(y)) return;
  all_.add(phi, z, y);
  open_.add(phi, z, y);
  int k = 0;
  for (int i = 0; i < kParams; ++i) {
    for (int j = i; j < kParams; ++j) {
      phiphi_[static_cast<std::size_t>(k++)] += phi[static_cast<std::size_t>(i)] * phi[static_cast<std::size_t>(j)];
    }
    phiy_[static_cast<std::size_t>(i)] += phi[static_cast<std::size_t>(i)] * y;
  }
  yy_ += y * y;
  ++windows_;
  if (open_.n >= kBatchWindows) end_batch();
}

void MotionRegression::end_batch() noexcept {
  if (open_.n == 0) return;
  Sums<float>& b = batches_[static_cast<std::size_t>(batch_count_ < kMaxBatches ? batch_count_++ : kMaxBatches - 1)];
  b.add(open_);  // a new batch starts from zero; past kMaxBatches this merges into the last one
  open_ = Sums<double>{};
}

void MotionRegression::begin_solve() noexcept {
  end_batch();
  step_ = 0;
  five_ = Progress{};
  four_ = Progress{};
  fit_ = Fit{};
  fit_.windows = windows_;
  fit_.batches = batch_count_;
  if (batch_count_ < 3 || windows_ < 2 * kParams) step_ = -1;  // too little: fit_.ok stays false
}

namespace {

// One step of a fit with M parameters: k == 0 the fit itself, k >= 1 the fit without cluster k - 1.
template <int M, class Progress, class Batches>
void fit_step(int k, const Mat& A, const Vec& g, const Batches& batches, Progress& pr) noexcept {
  Eigen::Matrix<double, M, 1> theta;
  if (k == 0) {
    pr.regular = solve_iv<M>(A, g, theta);
    if (pr.regular) {
      for (int i = 0; i < M; ++i) pr.theta[static_cast<std::size_t>(i)] = theta(i);
    }
    return;
  }
  if (!pr.regular) return;
  const auto& b = batches[static_cast<std::size_t>(k - 1)];
  const Mat Ab = mat(b);
  const Eigen::Matrix<double, N, M> P = mapping<M>();
  const Eigen::Matrix<double, M, M> Am = P.transpose() * Ab * P;
  for (int i = 0; i < M; ++i) {
    pr.w_sum[static_cast<std::size_t>(i)] += std::fabs(Am(i, i));
    pr.w_sq[static_cast<std::size_t>(i)] += Am(i, i) * Am(i, i);
  }
  pr.regular = solve_iv<M>(Mat(A - Ab), Vec(g - vec(b)), theta);
  if (!pr.regular) return;
  for (int i = 0; i < M; ++i) {
    pr.sum[static_cast<std::size_t>(i)] += theta(i);
    pr.sum_sq[static_cast<std::size_t>(i)] += theta(i) * theta(i);
  }
}

// The cluster jackknife's 95 % half-width: Var = (G - 1) / G * sum (theta_-b - mean)^2, with Student's t for the
// effective number of clusters that bear on the parameter, Kish's (sum w)^2 / sum w^2 of their weights
// w = |z_i^T phi_i| (fc_pos: the +x segments only; J: mostly the excited ones), less one, rounded down. The
// jackknife is conservative where the sandwich with a G / (G - 1) correction is not: with the parameters informed by
// subsets of the segments the sandwich covered the truth in about 90 % of the benchmark's plants.
template <class Progress>
double half_width(const Progress& pr, int i, int G) noexcept {
  const auto k = static_cast<std::size_t>(i);
  const double mean = pr.sum[k] / G;
  const double ss = pr.sum_sq[k] - G * mean * mean;
  const double var = (ss > 0.0 ? ss : 0.0) * (G - 1) / G;
  const double n_eff = pr.w_sq[k] > 0.0 ? pr.w_sum[k] * pr.w_sum[k] / pr.w_sq[k] : 1.0;
  return student_t95(static_cast<int>(n_eff) - 1) * std::sqrt(var);
}

}  // namespace

bool MotionRegression::solve_step() noexcept {
  if (step_ < 0) return true;
  const int G = batch_count_;
  const Mat A = mat(all_);
  const Vec g = vec(all_);
  if (step_ <= G) {
    fit_step<N>(step_, A, g, batches_, five_);
  } else if (step_ <= 2 * G + 1) {
    fit_step<N - 1>(step_ - G - 1, A, g, batches_, four_);
  }
  if (++step_ <= 2 * G + 1) return false;
  step_ = -1;
  finish_solve();
  return true;
}

void MotionRegression::finish_solve() noexcept {
  const int G = batch_count_;
  if (!five_.regular || !four_.regular) return;
  for (int i = 0; i < N; ++i) {
    fit_.theta[static_cast<std::size_t>(i)] = five_.theta[static_cast<std::size_t>(i)];
    fit_.half_width[static_cast<std::size_t>(i)] = half_width(five_, i, G);
  }
  // J and fc from the common-slope fit: a slope per direction is the least certain figure (B * v is 0.5 % of the
  // friction) and its error leaks into fc through the extrapolation to v = 0; one slope for both halves that leak.
  for (int i : {kJ, kFcPos, kFcNeg}) {
    fit_.theta[static_cast<std::size_t>(i)] = four_.theta[static_cast<std::size_t>(i)];
    fit_.half_width[static_cast<std::size_t>(i)] = half_width(four_, i, G);
  }
  fit_.B = four_.theta[3];
  fit_.B_half_width = half_width(four_, 3, G);
  // The residual sum of squares y^T y - 2 theta^T Phi^T y + theta^T Phi^T Phi theta, of the five-parameter fit.
  Mat H;
  int k = 0;
  for (int i = 0; i < N; ++i) {
    for (int j = i; j < N; ++j) H(i, j) = H(j, i) = phiphi_[static_cast<std::size_t>(k++)];
  }
  Vec py;
  Vec th;
  for (int i = 0; i < N; ++i) {
    py(i) = phiy_[static_cast<std::size_t>(i)];
    th(i) = five_.theta[static_cast<std::size_t>(i)];
  }
  const double rss = yy_ - 2.0 * th.dot(py) + th.dot(H * th);
  fit_.residual_rms = std::sqrt((rss > 0.0 ? rss : 0.0) / fit_.windows);
  bool finite = std::isfinite(fit_.residual_rms) && std::isfinite(fit_.B) && std::isfinite(fit_.B_half_width);
  for (int i = 0; i < N; ++i) {
    finite = finite && std::isfinite(fit_.theta[static_cast<std::size_t>(i)]) &&
             std::isfinite(fit_.half_width[static_cast<std::size_t>(i)]);
  }
  fit_.ok = finite;
}

MotionRegression::Fit MotionRegression::solve() noexcept {
  begin_solve();
  while (!solve_step()) {
  }
  return fit_;
}

}  // namespace firmware::axis
