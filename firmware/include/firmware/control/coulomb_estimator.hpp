// On-line Coulomb friction (9/10; the paper's "on-line estimation", after Canudas de Wit): the mean sliding friction of
// every slide of the axis, per direction, from the momentum balance over the slide.
//
// A slide is a run of ticks in which the count moves one way, from rest to rest. Between two of its ticks a < b at
// which the mass is moving on both sides (the count changes in (a-1, a], (a, a+1], (b-1, b] and (b, b+1]),
//   J (v_b - v_a) = sum_{j=a..b-1} (P_j - dir*F - B v) T,
// with P_j the command acting over [j, j+1) (the command of tick j - d, d the drive's delay). The velocities come from
// central differences of the count, corrected for the step of the command between the two intervals (exact for a
// rigid mass under zero-order hold): J v_a / T = kJ/2 (x_{a+1} - x_{a-1}) - (P_a - P_{a-1}) / 4. So, in N and ticks,
//   F = dir * (sum P - kB (x_b - x_a) - J (v_b - v_a) / T) / (b - a),
// with kB = B mpc rate (N per count moved) and kJ/2 = J mpc rate^2 / 2 (N tick per count). No acceleration is
// differentiated: the error is the counts' quantisation, below kJ/2 per end, 2 kJ/2 / n in all (the uncertainty
// reported). a is the slide's second tick, b the last but one; F is the mean of F(v) over the slide, which the
// Stribeck term lifts above f_c at low speed: what the sector argument needs of f_u in Table 1's UC cells is
// f_u <= F(v) at the speeds of the motion (docs/compensation.md).
//
// A slide ends at the first tick that does not move its way (a rest or a reversal); one with b - a below kMinTicks or
// above kMaxTicks is discarded. Bounded work per tick, no heap. In float in both numeric variants: it reads the
// command as the drive gets it (hal::Drive takes a float), after the law.
#pragma once

#include <array>
#include <cstdint>

namespace firmware::control {

struct CoulombEstimate {
  int direction = 0;             // +1 / -1: the direction of the slide
  float friction_N = 0.0F;       // the mean sliding friction over it (a magnitude)
  float uncertainty_N = 0.0F;    // the counts' quantisation over its length: 2 kJ/2 / n
  std::int32_t ticks = 0;        // n = b - a
  std::int32_t from_counts = 0;  // x_a and x_b: the stretch of travel the mean is over (the friction table's mean)
  std::int32_t to_counts = 0;
};

class CoulombEstimator {
 public:
  static constexpr std::int32_t kMinTicks = 5;
  // 20 s at 1 kHz: the float sum's rounding stays below 0.01 N of the mean (20000 terms of 24 bits).
  static constexpr std::int32_t kMaxTicks = 20000;
  static constexpr int kMaxDelay = 8;  // StabilitySettings::kMaxDelayTicks

  // kB_per_count: B * metres_per_count * rate (N per count); kJ_half: J * metres_per_count * rate^2 / 2 (N tick per
  // count); delay_ticks: d, 0..kMaxDelay.
  constexpr void configure(float kB_per_count, float kJ_half, int delay_ticks) noexcept {
    kB_ = kB_per_count;
    kJ_half_ = kJ_half;
    delay_ = delay_ticks < 0 ? 0 : (delay_ticks > kMaxDelay ? kMaxDelay : delay_ticks);
    reset();
  }
  // Forget the slide in progress and the commands in flight (the loop was opened).
  constexpr void reset() noexcept {
    phase_ = Phase::unprimed;
    commands_.fill(0.0F);
  }

  // Once per closed-loop tick k, after the command: x the sample of tick k, command the command it sent. True when a
  // slide ended with an estimate (estimate()). The common tick (at rest, no count change) keeps only the sample and
  // the command; the rest is out of line.
  constexpr bool update(std::int32_t x, float command) noexcept {
    bool done = false;
    if (phase_ != Phase::rest || x != x1_) [[unlikely]]
      done = step(x);
    x1_ = x;
    push(command);
    return done;
  }
  [[nodiscard]] constexpr const CoulombEstimate& estimate() const noexcept { return estimate_; }

 private:
  enum class Phase : std::uint8_t { unprimed, rest, started, anchored, measuring };
  static constexpr int kSize = 16;
  static_assert(kSize > kMaxDelay + 2, "the ring holds P_{k-1}, P_{k-2} and P_{k-3}");

  // A tick inside a slide, or the one that starts it; update() then sets x1_ = x and keeps the command.
  [[gnu::noinline]] constexpr bool step(std::int32_t x) noexcept {
    const std::int32_t moved = diff(x, x1_);
    const int s = moved > 0 ? 1 : (moved < 0 ? -1 : 0);
    const float acting = acting_before(0);  // P_{k-1}: the command acting over [k-1, k), sent at tick k-1-d
    if (phase_ == Phase::measuring && s == dir_) [[likely]] {  // sliding on (the length is checked at the end)
      add(acting);
      x3_ = x2_;
      x2_ = x1_;
      return false;
    }
    bool done = false;
    switch (phase_) {
      case Phase::unprimed:  // the first sample after a reset: x1_ is not a sample yet
        phase_ = Phase::rest;
        return false;
      case Phase::rest:  // the count moved (update() calls only then): a slide starts, m = k
        start(s);
        return false;
      case Phase::started:  // the slide's first tick m was the last: this one is the anchor a = m + 1
        if (s == dir_) {
          phase_ = Phase::anchored;
        } else {
          restart(s);
        }
        break;
      case Phase::anchored:  // a + 1: v_a, and the first interval of the sum
        if (s == dir_) {
          anchor_x_ = x1_;
          jva_ = kJ_half_ * static_cast<float>(diff(x, x2_)) - 0.25F * (acting - acting_before(1));
          sum_ = 0.0F;
          adds_ = 0;
          add(acting);  // P_a
          phase_ = Phase::measuring;
        } else {
          restart(s);
        }
        break;
      case Phase::measuring:
        add(acting);
        if (s == -dir_) {  // reversed without a rest: b = k - 2 moved this way on both sides all the same
          done = finish();
          start(s);
          break;
        }
        if (s == 0) {  // rest at e = k: b = e - 2
          done = finish();
          phase_ = Phase::rest;
        }
        break;
    }
    x3_ = x2_;  // meaningful from the anchor on (at rest only x1_ is kept)
    x2_ = x1_;
    return done;
  }

  // Modulo 2^32: the true difference for any motion below 2^31 counts, also across the count's wrap.
  static constexpr std::int32_t diff(std::int32_t a, std::int32_t b) noexcept {
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) - static_cast<std::uint32_t>(b));
  }
  constexpr void start(int s) noexcept {
    dir_ = s;
    phase_ = Phase::started;
  }
  constexpr void restart(int s) noexcept {
    if (s != 0) {
      start(s);
    } else {
      phase_ = Phase::rest;
    }
  }
  // P_{k-1-back}, during step() at tick k (the ring's head is the command of tick k-1).
  [[nodiscard]] constexpr float acting_before(int back) const noexcept {
    return commands_[static_cast<std::size_t>((head_ + kSize - delay_ - back) & (kSize - 1))];
  }
  constexpr void push(float command) noexcept {
    head_ = (head_ + 1) & (kSize - 1);
    commands_[static_cast<std::size_t>(head_)] = command;
  }
  constexpr void add(float c) noexcept {
    sum_ += c;
    ++adds_;
  }
  // At the tick e that ends the slide (rare: once per slide; float in both number types). The sum holds P_a..P_{e-1}; b
  // = e - 2, so P_{e-2} = P_b and P_{e-1} leave it, and v_b comes from x_{e-1} - x_{e-3} (x1_ = x_{e-1} before the
  // shift, x3_ = x_{e-3}) with P_b - P_{b-1}; the P come from the ring of commands.
  constexpr bool finish() noexcept {
    if (adds_ < kMinTicks + 2 || adds_ > kMaxTicks + 2) return false;
    const auto n = static_cast<std::int32_t>(adds_ - 2);
    CoulombEstimate& out = estimate_;
    const float p1 = acting_before(0), p2 = acting_before(1), p3 = acting_before(2);
    const float sum = sum_ - p1 - p2;  // P_{e-1} and P_{e-2} = P_b
    const float jvb = kJ_half_ * static_cast<float>(diff(x1_, x3_)) - 0.25F * (p2 - p3);
    const float total = sum - kB_ * static_cast<float>(diff(x2_, anchor_x_)) - (jvb - jva_);
    const auto nf = static_cast<float>(n);
    out.direction = dir_;
    out.friction_N = static_cast<float>(dir_) * total / nf;
    out.uncertainty_N = 2.0F * kJ_half_ / nf;
    out.ticks = n;
    out.from_counts = anchor_x_;
    out.to_counts = x2_;
    return true;
  }

  float kB_ = 0.0F;
  float kJ_half_ = 0.0F;
  int delay_ = 0;
  std::array<float, kSize> commands_{};
  int head_ = 0;
  Phase phase_ = Phase::unprimed;
  int dir_ = 0;
  std::int32_t x1_ = 0, x2_ = 0, x3_ = 0;  // x_{k-1}, x_{k-2}, x_{k-3} (during update: before the shift)
  std::int32_t anchor_x_ = 0;              // x_a
  float jva_ = 0.0F;                       // J v_a / T, N tick
  std::uint32_t adds_ = 0;                 // unsigned: a slide of 2^32 ticks wraps (and is discarded), no overflow
  float sum_ = 0.0F;
  CoulombEstimate estimate_{};
};

}  // namespace firmware::control
