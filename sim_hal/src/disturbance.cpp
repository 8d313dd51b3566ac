#include "sim_hal/disturbance.hpp"

#include <cmath>
#include <numbers>

namespace sim_hal {

Disturbance::Disturbance(const DisturbanceParams& p) : p_(p) {
  if (p_.cogging_N != 0.0 && p_.cogging_period_m > 0.0) cogging_k_ = 2.0 * std::numbers::pi / p_.cogging_period_m;
  reset();
}

void Disturbance::reset() {
  state_ = p_.seed;
  has_spare_ = false;
  random_N_ = 0.0;
  random_started_ = false;
  noise_N_ = 0.0;
  load_N_ = 0.0;
}

double Disturbance::uniform() {
  // splitmix64 (Steele, Lea, Flood 2014): a full-period 64-bit generator that any seed, 0 included, starts well.
  state_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = state_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // the 53 top bits, centred: never 0 or 1
}

double Disturbance::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  const double a = 2.0 * std::numbers::pi * uniform();
  spare_ = r * std::sin(a);
  has_spare_ = true;
  return r * std::cos(a);
}

void Disturbance::next(double t_s, double duration_s) {
  noise_N_ = p_.torque_noise_N != 0.0 ? p_.torque_noise_N * gaussian() : 0.0;
  double load = p_.load_step_N != 0.0 && t_s >= p_.load_step_time_s ? p_.load_step_N : 0.0;
  if (p_.load_random_N != 0.0) {
    // Exact discretisation of the first-order (Ornstein-Uhlenbeck) process, started in its stationary distribution:
    // the standard deviation is load_random_N at every tick whatever the tick's length.
    if (!random_started_) {
      random_N_ = p_.load_random_N * gaussian();
      random_started_ = true;
    } else {
      const double a = std::exp(-2.0 * std::numbers::pi * p_.load_random_bandwidth_Hz * duration_s);
      random_N_ = a * random_N_ + std::sqrt(1.0 - a * a) * p_.load_random_N * gaussian();
    }
    load += random_N_;
  }
  load_N_ = load;
}

double Disturbance::cogging_N(double motor_position_m) const {
  return cogging_k_ != 0.0 ? p_.cogging_N * std::sin(cogging_k_ * motor_position_m) : 0.0;
}

}  // namespace sim_hal
