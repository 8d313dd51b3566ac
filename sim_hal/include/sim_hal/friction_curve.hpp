// One friction contact's curve (FrictionParams) as the state-space plants evaluate it: the same formulas as Plant's
// (plant.cpp), with the per-direction values, the Stribeck term, the position ripple and the time variation.
#pragma once

#include <cmath>
#include <numbers>

#include "sim_hal/plant.hpp"

namespace sim_hal {

class FrictionCurve {
 public:
  // exp(-6^2) * (fs - fc) is below half an ulp of fc for any sane fs/fc: beyond 6 vs the curve is fc exactly.
  static constexpr double kFlatRatio = 6.0;

  FrictionCurve() = default;
  explicit FrictionCurve(const FrictionParams& f) {
    const double vs = f.stribeck_velocity_mps;
    fs_[0] = f.fs_pos_N;
    fs_[1] = f.fs_neg_N;
    fc_[0] = f.fc_pos_N;
    fc_[1] = f.fc_neg_N;
    inv_vs_ = vs > 0.0 ? 1.0 / vs : 0.0;
    for (int i = 0; i < 2; ++i) dF_[i] = vs > 0.0 ? fs_[i] - fc_[i] : 0.0;
    flat_above_mps_ = vs > 0.0 ? kFlatRatio * vs : 0.0;
    vs_ = vs > 0.0 ? vs : 0.0;
    if (f.position_ripple != 0.0 && f.position_period_m > 0.0) {
      ripple_ = f.position_ripple;
      ripple_k_ = 2.0 * std::numbers::pi / f.position_period_m;
      ripple_period_m_ = f.position_period_m;
    }
    if (f.time_variation != 0.0 && f.time_period_s > 0.0) {
      variation_ = f.time_variation;
      variation_w_ = 2.0 * std::numbers::pi / f.time_period_s;
      variation_period_s_ = f.time_period_s;
    }
  }

  [[nodiscard]] double scale(double x_m, double t_s) const {
    const double sx = ripple_ == 0.0 ? 1.0 : 1.0 + ripple_ * std::sin(ripple_k_ * x_m);
    return sx * (variation_ == 0.0 ? 1.0 : 1.0 + variation_ * std::sin(variation_w_ * t_s));
  }
  // Magnitude while sliding in direction dir (+1/-1) at speed |v_mps|.
  [[nodiscard]] double sliding_N(int dir, double v_mps, double x_m, double t_s) const {
    const int i = dir > 0 ? 0 : 1;
    const double q = v_mps * inv_vs_;
    const double q2 = q * q;
    double f = fc_[i];
    if (q2 < kFlatRatio * kFlatRatio) f += dF_[i] * std::exp(-q2);
    return scale(x_m, t_s) * f;
  }
  [[nodiscard]] double breakaway_N(int dir, double x_m, double t_s) const {
    return scale(x_m, t_s) * fs_[dir > 0 ? 0 : 1];
  }
  // On the flat (Coulomb) part of the curve at this speed.
  [[nodiscard]] bool flat(double v_mps) const { return std::fabs(v_mps) >= flat_above_mps_; }
  [[nodiscard]] bool constant_scale() const { return ripple_ == 0.0 && variation_ == 0.0; }
  [[nodiscard]] bool time_varying() const { return variation_ != 0.0; }
  [[nodiscard]] double stribeck_velocity_mps() const { return vs_; }
  [[nodiscard]] double ripple_period_m() const { return ripple_period_m_; }        // 0 when off
  [[nodiscard]] double variation_period_s() const { return variation_period_s_; }  // 0 when off

 private:
  double fs_[2] = {0.0, 0.0};
  double fc_[2] = {0.0, 0.0};
  double dF_[2] = {0.0, 0.0};
  double inv_vs_ = 0.0;
  double vs_ = 0.0;
  double flat_above_mps_ = 0.0;
  double ripple_ = 0.0;
  double ripple_k_ = 0.0;
  double ripple_period_m_ = 0.0;
  double variation_ = 0.0;
  double variation_w_ = 0.0;
  double variation_period_s_ = 0.0;
};

}  // namespace sim_hal
