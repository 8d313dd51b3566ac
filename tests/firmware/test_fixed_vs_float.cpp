// The fixed-point control path against the float one: per tick within a stated bound, and saturation (never
// wrap-around) at the extremes. Both run the same templates (control_law.hpp). In closed loop on the simulated plant:
// tests/test_fixed_vs_float_closed_loop.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "firmware/axis/control_law.hpp"

using namespace firmware;
using control::FixedNumeric;
using control::FloatNumeric;

namespace {

template <typename N>
axis::LawConfig<N> law(float kp_c, float kd_c, float limit) {
  axis::LawConfig<N> c;
  c.kp_per_count = N::gain(kp_c);
  c.kd_per_cpw = N::gain(kd_c);
  c.torque_limit = N::value(limit);
  c.neg_torque_limit = N::value(-limit);
  return c;
}

control::CompensatorParams<float> comp(control::CompensatorKind k) {
  control::CompensatorParams<float> p;
  p.kind = k;
  p.conventional_f_pos = p.conventional_f_neg = 14.0F;
  p.kubo_threshold_mps = 1.0F;  // in counts per window here (mps_to_velocity = 1)
  p.fo_pos = p.fo_neg = 19.5F;
  p.fu_pos = p.fu_neg = 5.0F;
  return p;
}

// The documented per-tick bound (docs/fixed-point.md): each gain is rounded to half an LSB of Q7.24 (2^-25), each
// product to half an LSB of Q15.16 (2^-17), each force constant to 2^-17; the float path itself rounds to 2^-24
// relative per operation.
double bound(double kp_c, double kd_c, double e, double v) {
  const double terms = std::fabs(kp_c * e) + std::fabs(kd_c * v);
  return (std::fabs(e) + std::fabs(v)) * std::ldexp(1.0, -25) + 4.0 * std::ldexp(1.0, -17) + 4.0 * terms * 6e-8;
}

}  // namespace

TEST_CASE("fixed vs float, per tick: u and u_c within the bound over randomised inputs", "[fixed][agreement]") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> gain_kp(0.0F, 2.0F);   // N per count: Kp up to 2e6 N/m at 1 um
  std::uniform_real_distribution<float> gain_kd(0.0F, 20.0F);  // N per count per tick
  std::uniform_int_distribution<std::int32_t> err(-1000000, 1000000);
  std::uniform_int_distribution<std::int32_t> vel(-2000, 2000);
  using control::CompensatorKind;
  for (auto kind : {CompensatorKind::none, CompensatorKind::conventional, CompensatorKind::kubo,
                    CompensatorKind::proposed, CompensatorKind::proposed_sampled}) {
    for (int i = 0; i < 20000; ++i) {
      const float kp = gain_kp(rng), kd = gain_kd(rng);
      const std::int32_t e = err(rng) >> (i % 20);  // spread over magnitudes, down to single counts
      const std::int32_t v = vel(rng) >> (i % 12);
      const int vs = v > 0 ? 1 : (v < 0 ? -1 : 0);
      control::Compensator<FloatNumeric> cf;
      control::Compensator<FixedNumeric> cx;
      cf.configure(comp(kind), 1000.0F, 1.0F);
      cx.configure(comp(kind), 1000.0F, 1.0F);
      const auto lf = law<FloatNumeric>(kp, kd, 30000.0F);
      const auto lx = law<FixedNumeric>(kp, kd, 30000.0F);
      const auto of = axis::control_law(lf, cf, e, static_cast<float>(v), vs);
      const auto ox = axis::control_law(lx, cx, e, control::Torque::from_int(v), vs);
      const double b = bound(kp, kd, e, v);
      INFO("kind " << static_cast<int>(kind) << " kp " << kp << " kd " << kd << " e " << e << " v " << v);
      if (std::fabs(of.u) < 30000.0) REQUIRE(std::fabs(ox.u.to_float() - of.u) <= b);
      // The compensator branches on the sign of u: where u is within the bound of zero the two may branch apart
      // (a difference of up to f_o + f_u); everywhere else u_c agrees within the bound plus one force LSB.
      // Only where u is inside the Q15.16 range: beyond it fixed point saturates u (at 32768 N) before the limit.
      if (std::fabs(of.u) > b && std::fabs(of.u) < 32000.0) {
        REQUIRE(ox.u_sign == of.u_sign);
        REQUIRE(std::fabs(ox.u_c.to_float() - of.u_c) <= b + std::ldexp(1.0, -16));
      }
    }
  }
}

TEST_CASE("fixed point saturates at the extremes, never wraps", "[fixed][saturation]") {
  // The largest error and velocity, with the largest gains the format holds (127 N per count).
  const auto lx = law<FixedNumeric>(126.9F, 126.9F, 30000.0F);
  control::Compensator<FixedNumeric> c;
  c.configure(comp(control::CompensatorKind::proposed), 1000.0F, 1.0F);
  for (std::int32_t e : {INT32_MAX, INT32_MIN, 1000000, -1000000}) {
    for (std::int32_t v : {INT32_MAX, INT32_MIN, 0}) {
      const auto o = axis::control_law(lx, c, e, control::Torque::from_int(v), v > 0 ? 1 : (v < 0 ? -1 : 0));
      // Eq. (11): u = kp*e - kd*v; every term saturates with its own sign, and the limit clamps u_c.
      const double exact = 126.9 * e - 126.9 * (v == INT32_MIN ? -32768.0 : (v == INT32_MAX ? 32768.0 : 0.0));
      INFO("e " << e << " v " << v << " u " << o.u.to_float());
      if (exact > 40000.0) CHECK(o.u == control::Torque::max());
      if (exact < -40000.0) CHECK(o.u == control::Torque::min());
      CHECK(std::fabs(o.u_c.to_float()) <= 30000.0F);
      CHECK((o.u_c.to_float() >= 0.0F) == (o.u.to_float() + o.u_f.to_float() >= 0.0F));
    }
  }
}
