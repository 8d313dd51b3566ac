// The two number types of the control path, as policies: the laws are templates over a Numeric and are written once.
//   FloatNumeric: float throughout (the Cortex-M4F's FPU).
//   FixedNumeric: Q15.16 values (forces in N) and Q7.24 gains (N per count), saturating (fixed.hpp).
// The build option AXIS_NUMERIC (CMake: float or fixed) picks the firmware's DefaultNumeric; axis-sim runs either.
#pragma once

#include "firmware/control/fixed.hpp"

namespace firmware::control {

struct FloatNumeric {
  using Value = float;  // forces (u, u_f, u_c, f_o, f_u, limits) and velocities in counts per window
  using Gain = float;   // Kp in N per count, Kd in N per (count per window)
  static constexpr const char* kName = "float";
  static constexpr Value value(float x) noexcept { return x; }
  static constexpr Gain gain(float x) noexcept { return x; }
  static constexpr float to_float(Value v) noexcept { return v; }
  // to_float(v) * k as one product: scaled(v, raw_scale(k)), with raw_scale() computed at configure time.
  static constexpr float raw_scale(float k) noexcept { return k; }
  static constexpr float scaled(Value v, float raw_k) noexcept { return v * raw_k; }
  static constexpr Value from_counts(std::int32_t n) noexcept { return static_cast<float>(n); }
};

struct FixedNumeric {
  using Value = Torque;
  using Gain = control::Gain;
  static constexpr const char* kName = "fixed";
  static constexpr Value value(float x) noexcept { return Torque::from_float(x); }
  static constexpr Gain gain(float x) noexcept { return control::Gain::from_float(x); }
  static constexpr float to_float(Value v) noexcept { return v.to_float(); }
  // The same value as to_float(v) * k (scaling by 2^-16 is exact in float), one multiplication fewer.
  static constexpr float raw_scale(float k) noexcept { return k / static_cast<float>(1 << Torque::kFracBits); }
  static constexpr float scaled(Value v, float raw_k) noexcept { return static_cast<float>(v.raw()) * raw_k; }
  static constexpr Value from_counts(std::int32_t n) noexcept { return Torque::from_int(n); }
};

#if defined(AXIS_NUMERIC_FIXED)
using DefaultNumeric = FixedNumeric;
#else
using DefaultNumeric = FloatNumeric;
#endif

}  // namespace firmware::control
