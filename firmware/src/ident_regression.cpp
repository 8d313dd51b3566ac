#include "firmware/axis/ident_regression.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace firmware::axis {
namespace {

constexpr int N = MotionRegression::kParams;
constexpr int kMaxClusters = MotionRegression::kMaxBatches + 1;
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

template <int M>
struct Solved {
  Eigen::Matrix<double, M, 1> theta;
  Eigen::Matrix<double, M, 1> half;
  bool ok = false;
};

// The instrumental-variable fit for the parameters p with phi_p = P^T phi (P is 5 x M: the identity, or B_pos and
// B_neg merged into one column; the instruments alike), and its 95 % half-widths: batches[0..count) and the open one
// (when it holds windows) are the clusters.
template <int M, class Batches, class Open>
Solved<M> robust(const Eigen::Matrix<double, N, M>& P, const Mat& A5, const Vec& g5, const Batches& batches, int count,
                 const Open& open) noexcept {
  using MM = Eigen::Matrix<double, M, M>;
  using MV = Eigen::Matrix<double, M, 1>;
  Solved<M> out;
  const MM A = P.transpose() * A5 * P;
  const MV g = P.transpose() * g5;
  Eigen::FullPivLU<MM> lu(A);
  lu.setThreshold(1e-10);
  if (lu.rank() < M) return out;
  out.theta = lu.solve(g);
  // The cluster jackknife: the fit again without each batch in turn, Var = (G - 1) / G * sum (theta_-b - mean)^2.
  // Conservative where the sandwich's G / (G - 1) correction is not: with the parameters informed by subsets of the
  // batches (fc_pos only by +x segments) the sandwich covered the truth in about 90 % of the benchmark's plants.
  Eigen::Matrix<MV, 1, kMaxClusters> drop;
  int G = 0;
  bool regular = true;
  // How many clusters bear on each parameter: Kish's effective number (sum w)^2 / sum w^2 of the clusters' weights
  // w = |z_i^T phi_i| (fc_pos: the +x segments only; J: mostly the excited ones).
  MV w_sum = MV::Zero();
  MV w_sq = MV::Zero();
  const auto leave_out = [&](const auto& s) {
    const MM As = P.transpose() * mat(s) * P;
    for (int i = 0; i < M; ++i) {
      w_sum(i) += std::fabs(As(i, i));
      w_sq(i) += As(i, i) * As(i, i);
    }
    const Eigen::FullPivLU<MM> l(MM(A - As));
    if (l.rank() < M) {
      regular = false;
      return;
    }
    drop(G++) = l.solve(MV(g - P.transpose() * vec(s)));
  };
  for (int b = 0; b < count; ++b) leave_out(batches[static_cast<std::size_t>(b)]);
  if (open.n > 0) leave_out(open);
  if (!regular || G < 3) return out;
  MV mean = MV::Zero();
  for (int b = 0; b < G; ++b) mean += drop(b);
  mean /= G;
  MV var = MV::Zero();
  for (int b = 0; b < G; ++b) var += (drop(b) - mean).cwiseAbs2();
  var *= static_cast<double>(G - 1) / G;
  // Student's t with one degree of freedom less than that number, rounded down.
  for (int i = 0; i < M; ++i) {
    const double n_eff = w_sq(i) > 0.0 ? w_sum(i) * w_sum(i) / w_sq(i) : 1.0;
    out.half(i) = student_t95(static_cast<int>(n_eff) - 1) * std::sqrt(var(i));
  }
  out.ok = out.theta.allFinite() && out.half.allFinite();
  return out;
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

MotionRegression::Fit MotionRegression::solve() const noexcept {
  Fit f;
  f.windows = windows_;
  f.batches = batch_count_ + (open_.n > 0 ? 1 : 0);
  if (f.batches < 3 || f.windows < 2 * kParams) return f;
  const Mat A = mat(all_);
  const Vec g = vec(all_);
  const Mat I = Mat::Identity();
  const Solved<N> five = robust<N>(I, A, g, batches_, batch_count_, open_);
  // The common slope: B_pos and B_neg become one column.
  Eigen::Matrix<double, N, N - 1> P = Eigen::Matrix<double, N, N - 1>::Zero();
  P(kJ, 0) = P(kFcPos, 1) = P(kFcNeg, 2) = P(kBPos, 3) = P(kBNeg, 3) = 1.0;
  const Solved<N - 1> four = robust<N - 1>(P, A, g, batches_, batch_count_, open_);
  if (!five.ok || !four.ok) return f;
  for (int i = 0; i < N; ++i) {
    f.theta[static_cast<std::size_t>(i)] = five.theta(i);
    f.half_width[static_cast<std::size_t>(i)] = five.half(i);
  }
  // J and fc from the common-slope fit: a slope per direction is the least certain figure (B * v is 0.5 % of the
  // friction) and its error leaks into fc through the extrapolation to v = 0; one slope for both halves that leak.
  for (int i : {kJ, kFcPos, kFcNeg}) {
    f.theta[static_cast<std::size_t>(i)] = four.theta(i);
    f.half_width[static_cast<std::size_t>(i)] = four.half(i);
  }
  f.B = four.theta(3);
  f.B_half_width = four.half(3);
  // The residual sum of squares y^T y - 2 theta^T Phi^T y + theta^T Phi^T Phi theta.
  Mat H;
  int k = 0;
  for (int i = 0; i < N; ++i) {
    for (int j = i; j < N; ++j) H(i, j) = H(j, i) = phiphi_[static_cast<std::size_t>(k++)];
  }
  Vec py;
  for (int i = 0; i < N; ++i) py(i) = phiy_[static_cast<std::size_t>(i)];
  const double rss = yy_ - 2.0 * five.theta.dot(py) + five.theta.dot(H * five.theta);
  f.residual_rms = std::sqrt((rss > 0.0 ? rss : 0.0) / f.windows);
  f.ok = std::isfinite(f.residual_rms);
  return f;
}

}  // namespace firmware::axis
