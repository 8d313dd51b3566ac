// A velocity observer on the encoder count: the steady-state Kalman filter of a constant-velocity model driven by
// white-noise acceleration (the discrete white-noise acceleration model), measured by the count with the
// quantisation noise of one count, variance 1/12 count^2. States: position [counts] and velocity [counts per tick].
//
//   predict  x- = A x,            A = [1 1; 0 1]
//   correct  x  = x- + L (y - x-_position),   L = (alpha, beta): the steady-state (a-posteriori) Kalman gain
//
// The gain depends on one number, the tracking index lambda = sigma_a * T^2 / (metres_per_count * sqrt(1/12)) (the
// acceleration noise's standard deviation in counts per tick^2 over the measurement's): it is computed at configure
// time (observer_gains(): the discrete Riccati equation, iterated by doubling on fixed-size Eigen 2x2 matrices,
// bounded), never in the tick. The tick (VelocityObserver::update) runs predict + correct in the loop's number type
// N (numeric.hpp), input-free: the estimate is a linear function of the counts only, so that the stability
// certificate models it as V_hat(z) = H(z) Y(z) with
//
//   H(z) = beta * z * (z - 1) / (z^2 - (2 - alpha - beta) * z + (1 - alpha))   [counts per tick per count]
//
// alpha = beta = 1 is the count difference over one tick (H = 1 - 1/z); a smaller lambda smooths more (and lags).
// The position state is kept relative to the last count (e = x_position - y), so that it stays small whatever the
// absolute count: in fixed point all of (e, v, innovation) are Q15.16 counts, the gains Q7.24, every step saturates.
#pragma once

#include <cstdint>

#include "firmware/control/fixed.hpp"
#include "firmware/control/numeric.hpp"

namespace firmware::control {

// The observer's tuning and the gains it gives. Configure time only (double; the tick sees N's gains).
struct ObserverGains {
  double alpha = 1.0;  // position gain, (0, 1)
  double beta = 1.0;   // velocity gain [counts per tick per count of innovation], (0, 2)
  int iterations = 0;  // doubling steps taken
  bool converged = false;
};

inline constexpr double kMinTrackingIndex = 1e-4;
inline constexpr double kMaxTrackingIndex = 1e3;

// lambda from the SI tuning: sigma_a [m/s^2], the encoder's metres per count and the control rate [Hz].
double tracking_index(double accel_noise_mps2, double metres_per_count, double control_rate_hz) noexcept;
// The steady-state Kalman gain for tracking index lambda in [kMinTrackingIndex, kMaxTrackingIndex], by the
// structured doubling algorithm on the Riccati equation (Eigen, fixed-size 2x2; at most 64 steps). Outside the range,
// or not converged: converged = false.
ObserverGains observer_gains(double lambda) noexcept;
// The same in closed form (Kalata 1984, the alpha-beta filter's tracking index): for the tests.
ObserverGains kalata_gains(double lambda) noexcept;

// The tick's part, in the number type N. The output is the velocity in counts per tick, in N::Value.
template <typename N>
class VelocityObserver {
 public:
  using V = typename N::Value;
  using G = typename N::Gain;

  // alpha in (0, 1], beta in (0, 2) (observer_gains()).
  void configure(G alpha, G beta) noexcept {
    alpha_ = alpha;
    alpha_m1_ = alpha - G(1);
    beta_ = beta;
    primed_ = false;
  }
  // Forget the state: the next sample starts at rest, at that count (enable after a fault, a re-based encoder).
  void reset() noexcept { primed_ = false; }

  V update(std::int32_t counts) noexcept {
    if (!primed_) {
      last_ = counts;
      e_ = V(0);
      v_ = V(0);
      primed_ = true;
    }
    // The count change modulo 2^32: the true change for any jump below 2^31 counts (a wrapping count included;
    // larger jumps are the encoder-glitch fault's), in 32 bits. N saturates it to its range (fixed: +-32767 counts
    // per tick, 33 m/s at 1 um/count and 1 kHz).
    const auto d = static_cast<std::int32_t>(static_cast<std::uint32_t>(counts) - static_cast<std::uint32_t>(last_));
    last_ = counts;
    delta_ = d;
    // Innovation y_k - (x_position + v) with x_position = y_{k-1} + e: r = dy - e - v (one saturation in fixed).
    const V r = innovation(d, e_, v_);
    e_ = mul_minus_self(alpha_, alpha_m1_, r);  // x_position + v + alpha*r - y_k = (alpha - 1)*r
    v_ = add_mul(v_, beta_, r);
    return v_;
  }
  [[nodiscard]] V velocity() const noexcept { return v_; }
  // The count change of the last update (0 on the first): the one-tick count difference, for its sign.
  [[nodiscard]] std::int32_t delta_counts() const noexcept { return delta_; }

 private:
  G alpha_{};
  G alpha_m1_{};  // alpha - 1
  G beta_{};
  V e_{};  // position estimate minus the last count [counts]
  V v_{};  // velocity estimate [counts per tick]
  std::int32_t last_ = 0;
  std::int32_t delta_ = 0;
  bool primed_ = false;
};

}  // namespace firmware::control
