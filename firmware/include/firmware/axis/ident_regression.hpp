// Least squares for the friction identification: the rigid axis's equation of motion over windows of ticks,
//   J*a + B_pos*v + fc_pos = F  while moving in +x,    J*a + B_neg*v - fc_neg = F  while moving in -x,
// by instrumental variables: the identification's velocity loop feeds every disturbance (torque noise, a load force)
// back into F, so that the measured a and v are correlated with the equation's error and plain least squares is
// biased (J by -40 % with 0.2 N of torque noise and a 1 N load force). The instruments z are the same regressors
// computed from the loop's reference, which no disturbance reaches: theta = (Z^T Phi)^-1 Z^T y.
// The 95 % confidence intervals stay honest when the errors of neighbouring windows are correlated (a slow load force,
// cogging): the errors are taken as independent between batches of consecutive windows only, and the covariance is
// the cluster-robust sandwich over the batches (docs/compensation.md "Friction identification").
//
// Fixed size, no heap, no exceptions: it runs in the tick with the identification: one rank-1 update per window
// (about 60 multiply-adds in double), then one 5 x 5 (or 4 x 4) LU solve per solve_step(), about 35 of them, so that
// no tick does more than one. Eigen (fixed-size LU) only in the .cpp.
#pragma once

#include <array>
#include <cstdint>

namespace firmware::axis {

class MotionRegression {
 public:
  static constexpr int kParams = 5;  // J, fc_pos, fc_neg, B_pos, B_neg
  enum Index : int { kJ = 0, kFcPos = 1, kFcNeg = 2, kBPos = 3, kBNeg = 4 };
  // The clusters of the intervals: a batch closes at end_batch() (the end of a segment) or after kBatchWindows
  // windows; past kMaxBatches every window joins the last batch, which keeps the jackknife valid with fewer, larger
  // batches. 16: the identification's most segments (4 speeds x 2 repeats x 2 directions).
  static constexpr int kBatchWindows = 1000;
  static constexpr int kMaxBatches = 16;

  using Vector = std::array<double, kParams>;

  // One window: the regressors phi (MotionRegression::Index order), their instruments z and the force sum y.
  void add(const Vector& phi, const Vector& z, double y) noexcept;
  void end_batch() noexcept;

  struct Fit {
    bool ok = false;      // enough data, a regular system, finite figures
    Vector theta{};       // the estimates, Index order: J, fc_pos, fc_neg from the common-slope fit
    Vector half_width{};  // 95 % confidence half-widths
    double B = 0.0;       // the common slope of both directions (J, fc_pos, fc_neg, B fitted together)
    double B_half_width = 0.0;
    double residual_rms = 0.0;  // per window, of the five-parameter fit
    int windows = 0;
    int batches = 0;
  };
  // The fit in steps of one LU solve each: begin_solve() closes the open batch, then solve_step() until it returns
  // true; fit() is the result (ok false until then, or when the data do not determine the parameters).
  void begin_solve() noexcept;
  bool solve_step() noexcept;
  [[nodiscard]] const Fit& fit() const noexcept { return fit_; }
  // All steps at once (tests, host tools).
  [[nodiscard]] Fit solve() noexcept;

  [[nodiscard]] int windows() const noexcept { return windows_; }

 private:
  static constexpr int kTri = kParams * (kParams + 1) / 2;  // the upper triangle of a symmetric 5 x 5
  static constexpr int kSq = kParams * kParams;
  // Z^T Phi (row-major) and Z^T y; T is double for the totals, float for the batches (whose scores,
  // Z^T y - Z^T Phi theta, keep 5 digits when the residual is 1 % of the force).
  template <class T>
  struct Sums {
    std::array<T, kSq> A{};
    std::array<T, kParams> g{};
    int n = 0;
    void add(const Vector& phi, const Vector& z, double y) noexcept;
    template <class U>
    void add(const Sums<U>& o) noexcept;
  };
  Sums<double> all_{};
  std::array<double, kTri> phiphi_{};  // Phi^T Phi, Phi^T y, y^T y: the residual
  Vector phiy_{};
  double yy_ = 0.0;
  Sums<double> open_{};
  std::array<Sums<float>, kMaxBatches> batches_{};
  int batch_count_ = 0;
  int windows_ = 0;
  // The solve in progress: step 0 the five-parameter fit, 1..G its jackknife, G+1 the common-slope fit, then its
  // jackknife; per fit the estimates, the sums of the leave-one-out estimates and of their squares, and the
  // clusters' weights for the effective number (ident_regression.cpp).
  struct Progress {
    Vector theta{}, sum{}, sum_sq{}, w_sum{}, w_sq{};
    bool regular = true;
  };
  int step_ = -1;
  Progress five_{};
  Progress four_{};
  Fit fit_{};
  void finish_solve() noexcept;
};

// The two-sided 95 % quantile of Student's t with dof degrees of freedom (dof >= 1).
double student_t95(int dof) noexcept;

// The mean of x[0..n) and its 95 % half-width, Student's t over the spread (0 for n < 2).
struct MeanInterval {
  double mean = 0.0;
  double half_width = 0.0;
};
MeanInterval mean_t95(const float* x, int n) noexcept;

}  // namespace firmware::axis
