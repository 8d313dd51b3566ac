// A saturating fixed-point number for the firmware's fixed-point variant: a 32-bit two's-complement value with Frac
// fractional bits (Q(31-Frac).Frac). Arithmetic saturates at the range's ends instead of wrapping, rounds to
// nearest (ties away from zero's neighbour: +half then floor), and never divides: products go through 64 bits and a
// shift. Conversions from float are for configure time (they round and saturate, NaN becomes 0).
//
// The formats the control path uses (docs/fixed-point.md):
//   Torque = Fixed<16>  Q15.16: +-32768 N, resolution 1.5e-5 N   (u, u_f, u_c, f_o, f_u, limits, bands)
//   Gain   = Fixed<24>  Q7.24:  +-128 N per count, 6.0e-8        (Kp and Kd scaled to counts)
// Position errors and count differences are plain int32 counts.
#pragma once

#include <cstdint>
#include <limits>

namespace firmware::control {

template <int Frac>
class Fixed {
  static_assert(Frac > 0 && Frac < 31, "Q format needs a sign bit and at least one integer bit");

 public:
  static constexpr int kFracBits = Frac;
  static constexpr std::int32_t kMaxRaw = std::numeric_limits<std::int32_t>::max();
  static constexpr std::int32_t kMinRaw = std::numeric_limits<std::int32_t>::min();

  constexpr Fixed() = default;
  // Integers convert exactly (saturating); 0 and small constants in generic code go through this.
  constexpr Fixed(int n) noexcept : raw_(saturate(static_cast<std::int64_t>(n) * (std::int64_t{1} << Frac))) {}

  static constexpr Fixed from_raw(std::int32_t raw) noexcept {
    Fixed f;
    f.raw_ = raw;
    return f;
  }
  static constexpr Fixed from_int(std::int32_t n) noexcept { return Fixed(static_cast<int>(n)); }
  static constexpr Fixed from_float(float x) noexcept {
    if (!(x == x)) return Fixed{};  // NaN
    const float scaled = x * static_cast<float>(std::int64_t{1} << Frac);
    if (scaled >= 2147483647.0F) return from_raw(kMaxRaw);
    if (scaled <= -2147483648.0F) return from_raw(kMinRaw);
    const float r = scaled >= 0.0F ? scaled + 0.5F : scaled - 0.5F;  // round half away from zero
    return from_raw(static_cast<std::int32_t>(r));
  }
  static constexpr Fixed max() noexcept { return from_raw(kMaxRaw); }
  static constexpr Fixed min() noexcept { return from_raw(kMinRaw); }

  [[nodiscard]] constexpr std::int32_t raw() const noexcept { return raw_; }
  [[nodiscard]] constexpr float to_float() const noexcept {
    return static_cast<float>(raw_) / static_cast<float>(std::int64_t{1} << Frac);
  }

  friend constexpr Fixed operator+(Fixed a, Fixed b) noexcept {
    return from_raw(saturate(static_cast<std::int64_t>(a.raw_) + b.raw_));
  }
  friend constexpr Fixed operator-(Fixed a, Fixed b) noexcept {
    return from_raw(saturate(static_cast<std::int64_t>(a.raw_) - b.raw_));
  }
  // Only -2^31 has no negation: it saturates to 2^31 - 1 (one compare, no 64-bit arithmetic).
  friend constexpr Fixed operator-(Fixed a) noexcept { return from_raw(a.raw_ == kMinRaw ? kMaxRaw : -a.raw_); }
  friend constexpr Fixed operator*(Fixed a, Fixed b) noexcept {
    return from_raw(saturate(round_shift(static_cast<std::int64_t>(a.raw_) * b.raw_, Frac)));
  }
  friend constexpr bool operator==(Fixed a, Fixed b) noexcept { return a.raw_ == b.raw_; }
  friend constexpr bool operator!=(Fixed a, Fixed b) noexcept { return a.raw_ != b.raw_; }
  friend constexpr bool operator<(Fixed a, Fixed b) noexcept { return a.raw_ < b.raw_; }
  friend constexpr bool operator<=(Fixed a, Fixed b) noexcept { return a.raw_ <= b.raw_; }
  friend constexpr bool operator>(Fixed a, Fixed b) noexcept { return a.raw_ > b.raw_; }
  friend constexpr bool operator>=(Fixed a, Fixed b) noexcept { return a.raw_ >= b.raw_; }

  // Shift right by s with round-to-nearest (+half, then an arithmetic shift: floor in C++20).
  static constexpr std::int64_t round_shift(std::int64_t x, int s) noexcept {
    if (s <= 0) return x;
    // x + half cannot overflow for the products used here: |x| <= 2^62.
    return (x + (std::int64_t{1} << (s - 1))) >> s;
  }
  // One compare in range (x fits when its low 32 bits, sign-extended, give x back; C++20 defines the narrowing).
  static constexpr std::int32_t saturate(std::int64_t x) noexcept {
    const auto low = static_cast<std::int32_t>(x);
    if (low == x) [[likely]]
      return low;
    return x > 0 ? kMaxRaw : kMinRaw;
  }

 private:
  std::int32_t raw_ = 0;
};

using Torque = Fixed<16>;
using Gain = Fixed<24>;

// Mixed products for the PD law, into Q15.16: a gain (Q7.24) times a count (int32), or times a Q15.16 value.
constexpr Torque mul(Gain gain, std::int32_t counts) noexcept {
  const std::int64_t p = static_cast<std::int64_t>(gain.raw()) * counts;
  return Torque::from_raw(Torque::saturate(Torque::round_shift(p, Gain::kFracBits - Torque::kFracBits)));
}
constexpr Torque mul(Gain gain, Torque x) noexcept {
  const std::int64_t p = static_cast<std::int64_t>(gain.raw()) * x.raw();
  return Torque::from_raw(Torque::saturate(Torque::round_shift(p, Gain::kFracBits)));
}

// The PD law's kp*e - kd*v with a single saturation of the exact sum: both products are formed in 64 bits at the
// output's scale (|kp*e| < 2^55, |kd*v| < 2^39) and subtracted there, so that two large terms of opposite sign
// cannot each saturate and cancel into a wrong result.
constexpr Torque mul_sub(Gain kp, std::int32_t counts, Gain kd, Torque x) noexcept {
  const std::int64_t p =
      Torque::round_shift(static_cast<std::int64_t>(kp.raw()) * counts, Gain::kFracBits - Torque::kFracBits);
  const std::int64_t d = Torque::round_shift(static_cast<std::int64_t>(kd.raw()) * x.raw(), Gain::kFracBits);
  return Torque::from_raw(Torque::saturate(p - d));
}

// min(a + b, cap) for b >= 0, equal to min(a + b saturated, cap) without its saturation: the sum is exact in 64 bits,
// cannot fall below a (b >= 0), and above the range the cap (a Q15.16 value) wins either way.
constexpr Torque add_capped(Torque a, Torque b, Torque cap) noexcept {
  const std::int64_t sum = static_cast<std::int64_t>(a.raw()) + b.raw();
  return sum > cap.raw() ? cap : Torque::from_raw(static_cast<std::int32_t>(sum));
}

// a + b limited to [lo, hi] (lo tested first, as the torque limit does), equal to the limit of a + b saturated: the sum
// is exact in 64 bits, and beyond the 32-bit range the limit (a Q15.16 value) is what either form returns.
constexpr Torque add_clamped(Torque a, Torque b, Torque lo, Torque hi) noexcept {
  const std::int64_t sum = static_cast<std::int64_t>(a.raw()) + b.raw();
  const std::int64_t capped = sum > hi.raw() ? hi.raw() : sum;
  return Torque::from_raw(static_cast<std::int32_t>(sum < lo.raw() ? lo.raw() : capped));
}

// The velocity observer's steps (velocity_observer.hpp), each with a single saturation of the exact result: the
// innovation counts - e - v (|counts| < 2^31, so the sum is exact in 64 bits), e' = g*r - r and v' = v + g*r.
constexpr Torque innovation(std::int32_t counts, Torque e, Torque v) noexcept {
  return Torque::from_raw(
      Torque::saturate(static_cast<std::int64_t>(counts) * (std::int64_t{1} << Torque::kFracBits) - e.raw() - v.raw()));
}
constexpr Torque mul_minus_self(Gain g, Torque r) noexcept {
  const std::int64_t p = Torque::round_shift(static_cast<std::int64_t>(g.raw()) * r.raw(), Gain::kFracBits);
  return Torque::from_raw(Torque::saturate(p - r.raw()));
}
// The same e' = g*r - r from gm1 = g - 1 (exact in Q7.24): one product, and for 0 <= g <= 1 (|gm1| <= 1) the result
// is no larger than r, so it needs no saturation; bit for bit the value of mul_minus_self(g, r).
constexpr Torque mul_minus_self(Gain /*g*/, Gain gm1, Torque r) noexcept {
  return Torque::from_raw(
      static_cast<std::int32_t>(Torque::round_shift(static_cast<std::int64_t>(gm1.raw()) * r.raw(), Gain::kFracBits)));
}
constexpr Torque add_mul(Torque a, Gain g, Torque r) noexcept {
  const std::int64_t p = Torque::round_shift(static_cast<std::int64_t>(g.raw()) * r.raw(), Gain::kFracBits);
  return Torque::from_raw(Torque::saturate(a.raw() + p));
}

// The same operations in float, so that the laws are written once for both.
constexpr float mul_sub(float kp, std::int32_t counts, float kd, float x) noexcept {
  return kp * static_cast<float>(counts) - kd * x;
}
constexpr float mul(float gain, std::int32_t counts) noexcept { return gain * static_cast<float>(counts); }
constexpr float mul(float gain, float x) noexcept { return gain * x; }
constexpr float add_clamped(float a, float b, float lo, float hi) noexcept {
  const float sum = a + b;
  if (sum < lo) return lo;
  if (sum > hi) return hi;
  return sum;
}
constexpr float innovation(std::int32_t counts, float e, float v) noexcept {
  return static_cast<float>(counts) - e - v;
}
constexpr float mul_minus_self(float g, float r) noexcept { return g * r - r; }
constexpr float mul_minus_self(float g, float /*gm1*/, float r) noexcept { return g * r - r; }
constexpr float add_mul(float a, float g, float r) noexcept { return a + g * r; }
constexpr float add_capped(float a, float b, float cap) noexcept {
  const float sum = a + b;
  return sum > cap ? cap : sum;
}

}  // namespace firmware::control
