// Feed-forward in the law (firmware/axis/feedforward.hpp): float and fixed point agree per tick within the fixed
// point's documented rounding, the terms are what the documentation says, and off it is the point-to-point law.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "fake_drive.hpp"
#include "firmware/axis/axis.hpp"
#include "firmware/axis/control_law_ff.hpp"

using namespace firmware;
using control::FixedNumeric;
using control::FloatNumeric;

namespace {

template <typename N>
axis::LawConfig<N> law(axis::FfSignSource src) {
  axis::LawConfig<N> c;
  c.kp_per_count = N::gain(2.825e4F * 1e-6F);
  c.kd_per_cpw = N::gain(474.0F * 1e-6F * 1000.0F);
  c.torque_limit = N::value(100.0F);
  c.neg_torque_limit = N::value(-100.0F);
  c.kv_ff_per_cpw = N::gain(1.0F * 1e-6F * 1000.0F);             // B = 1 N/(m/s)
  c.ka_ff_per_cpt2 = N::gain(2.0F * 1e-6F * 1000.0F * 1000.0F);  // J = 2 kg
  c.ff_sign_source = src;
  return c;
}

template <typename N>
control::Compensator<N> proposed() {
  control::CompensatorParams<float> p;
  p.kind = control::CompensatorKind::proposed;
  p.fo_pos = p.fo_neg = 19.5F;
  p.fu_pos = p.fu_neg = 5.0F;
  control::Compensator<N> c;
  c.configure(p, 1000.0F, 1000.0F, 0);
  return c;
}

}  // namespace

TEST_CASE("feed-forward: the terms are Kp e + Kd (v_ref - v) and B v_ref + J a_ref", "[feedforward]") {
  auto c = law<FloatNumeric>(axis::FfSignSource::pd);
  control::Compensator<FloatNumeric> none;
  const axis::LawReference<float> ref{50.0F, 0.25F};  // 50 counts/tick = 0.05 m/s, 0.25 counts/tick^2 = 0.25 m/s^2
  const auto o = axis::control_law_ff<FloatNumeric, false>(c, none, 10, 48.0F, 1, ref);
  const double u = 2.825e4 * 10e-6 + 474.0 * (0.050 - 0.048);
  CHECK(o.u == Approx(u).epsilon(1e-5));
  CHECK(o.u_c == Approx(u + 1.0 * 0.05 + 2.0 * 0.25).epsilon(1e-5));
  CHECK(o.u_f == 0.0F);
}

TEST_CASE("feed-forward: float and fixed point agree per tick", "[feedforward][fixed]") {
  std::mt19937 rng(14);
  std::uniform_int_distribution<int> err(-3000, 3000);
  std::uniform_real_distribution<float> vel(-200.0F, 200.0F), acc(-2.0F, 2.0F);
  for (auto src : {axis::FfSignSource::pd, axis::FfSignSource::sum, axis::FfSignSource::feedforward}) {
    auto cf = law<FloatNumeric>(src);
    auto cx = law<FixedNumeric>(src);
    auto pf = proposed<FloatNumeric>();
    auto px = proposed<FixedNumeric>();
    double worst = 0.0;
    int sign_disagreements = 0;
    for (int k = 0; k < 20000; ++k) {
      const int e = err(rng);
      const float v = std::round(vel(rng));  // the count difference: whole counts
      const float vr = vel(rng), ar = acc(rng);
      const int vs = v > 0 ? 1 : (v < 0 ? -1 : 0);
      const auto of = axis::control_law_ff<FloatNumeric, false>(cf, pf, e, v, vs, {vr, ar});
      const auto ox = axis::control_law_ff<FixedNumeric, false>(cx, px, e, FixedNumeric::value(v), vs,
                                                                {FixedNumeric::value(vr), FixedNumeric::value(ar)});
      if (of.u_sign != ox.u_sign) {
        ++sign_disagreements;  // only where the sign's signal is within rounding of 0
        continue;
      }
      worst = std::fmax(worst, std::fabs(static_cast<double>(of.u_c) - ox.u_c.to_float()));
    }
    INFO("sign source " << static_cast<int>(src));
    // Kp*e up to 85 N: gains rounded to 2^-25 relative to their LSB (Q7.24), five products and two constants to
    // 2^-17 N, float to 2^-24 relative: a few 1e-4 N at these magnitudes.
    CHECK(worst < 1e-3);
    CHECK(sign_disagreements < 20);
  }
}

TEST_CASE("feed-forward: the axis with feed-forward on and a zero reference is the point-to-point law",
          "[feedforward]") {
  for (int numeric = 0; numeric < 2; ++numeric) {
    fakes::FakeDrive d1, d2;
    axis::AxisParams p;
    p.compensator.kind = control::CompensatorKind::proposed;
    p.compensator.fo_pos = p.compensator.fo_neg = 19.5F;
    p.compensator.fu_pos = p.compensator.fu_neg = 5.0F;
    axis::AxisParams q = p;
    q.feedforward.enabled = true;
    q.feedforward.inertia_kg = 2.0F;
    q.feedforward.viscous_Nspm = 1.0F;
    auto run = [&](auto& a1, auto& a2) {
      REQUIRE(a1.configure(p) == axis::ParamError::ok);
      REQUIRE(a2.configure(q) == axis::ParamError::ok);
      a1.enable();
      a2.enable();
      a1.tick();
      a2.tick();
      a1.set_target_counts(1000);
      a2.set_reference(1000, 0.0F, 0.0F);
      for (int k = 0; k < 500; ++k) {
        a1.tick();
        a2.tick();
        REQUIRE(a1.telemetry().law.u_c == a2.telemetry().law.u_c);
        d1.advance(1e-3);
        d2.advance(1e-3);
      }
    };
    if (numeric == 0) {
      axis::BasicAxis<FloatNumeric> a1(d1), a2(d2);
      run(a1, a2);
    } else {
      axis::BasicAxis<FixedNumeric> a1(d1), a2(d2);
      run(a1, a2);
    }
  }
}

TEST_CASE("feed-forward: its parameters are validated", "[feedforward]") {
  axis::AxisParams p;
  p.feedforward.enabled = true;
  p.feedforward.inertia_kg = -1.0F;
  CHECK(axis::validate(p) == axis::ParamError::feedforward);
  p.feedforward.inertia_kg = std::nanf("");
  CHECK(axis::validate(p) == axis::ParamError::feedforward);
  p.feedforward.inertia_kg = 2.0F;
  p.feedforward.sign_source = static_cast<axis::FfSignSource>(7);
  CHECK(axis::validate(p) == axis::ParamError::feedforward);
  p.feedforward.sign_source = axis::FfSignSource::sum;
  CHECK(axis::validate(p) == axis::ParamError::ok);
  // Fixed point: a gain beyond Q7.24 is refused (J = 2e5 kg at 1 um and 1 kHz is 2e5 N per count/tick^2).
  fakes::FakeDrive d;
  axis::BasicAxis<FixedNumeric> a(d);
  p.feedforward.inertia_kg = 2e5F;
  CHECK(a.configure(p) == axis::ParamError::fixed_range);
}

TEST_CASE("feed-forward: the sliding bracket runs Table 1 with f_hat +- m only while the reference is fast",
          "[feedforward]") {
  for (int fixed = 0; fixed < 2; ++fixed) {
    const auto run = [&](auto tag, int e, float v, int v_sign, float v_ref) {
      using N = decltype(tag);
      auto c = law<N>(axis::FfSignSource::pd);
      c.slide_on = true;
      c.slide_speed_cpw = N::value(5.0F);  // 5 counts per tick = 5 mm/s at 1 um, 1 kHz
      c.slide_fo_pos = N::value(10.5F);
      c.slide_fu_pos = N::value(9.5F);
      c.slide_fo_neg = N::value(8.5F);
      c.slide_fu_neg = N::value(7.5F);
      auto p = proposed<N>();
      const axis::LawReference<typename N::Value> ref{N::value(v_ref), {}};
      auto o = axis::control_law_ff<N, false>(c, p, e, N::value(v), v_sign, ref);
      axis::apply_sliding_bracket(c, o, v_sign, ref);
      return N::to_float(o.u_f);
    };
    const auto u_f = [&](int e, float v, int v_sign, float v_ref) {
      return fixed != 0 ? run(FixedNumeric{}, e, v, v_sign, v_ref) : run(FloatNumeric{}, e, v, v_sign, v_ref);
    };
    INFO((fixed != 0 ? "fixed" : "float"));
    // Fast, moving its way: u > 0 with v > 0 over-compensates at f_hat + m, u < 0 under at f_hat - m (Eq. 4 rows 1, 2).
    CHECK(u_f(100, 6.0F, 1, 6.0F) == Approx(10.5F).margin(1e-4));
    CHECK(u_f(-100, 6.0F, 1, 6.0F) == Approx(9.5F).margin(1e-4));
    CHECK(u_f(-100, -6.0F, -1, -6.0F) == Approx(-8.5F).margin(1e-4));  // rows 4, 5 with the -x bracket
    CHECK(u_f(100, -6.0F, -1, -6.0F) == Approx(-7.5F).margin(1e-4));
    // Slow reference, at rest, or moving against the reference: the configured bracket (19.5 / 5 N).
    CHECK(u_f(100, 6.0F, 1, 4.0F) == Approx(19.5F).margin(1e-4));
    CHECK(u_f(-100, 6.0F, 1, 4.0F) == Approx(5.0F).margin(1e-4));
    CHECK(u_f(100, 0.0F, 0, 6.0F) == Approx(19.5F).margin(1e-4));
    CHECK(u_f(100, -6.0F, -1, 6.0F) == Approx(-5.0F).margin(1e-4));
  }
  axis::AxisParams p;
  p.feedforward.enabled = true;
  p.feedforward.sliding_bracket_N = -0.1F;
  CHECK(axis::validate(p) == axis::ParamError::feedforward);
  p.feedforward.sliding_bracket_N = 0.5F;
  p.feedforward.sliding_speed_mps = 101.0F;
  CHECK(axis::validate(p) == axis::ParamError::feedforward);
  p.feedforward.sliding_speed_mps = 0.002F;
  CHECK(axis::validate(p) == axis::ParamError::ok);
}

TEST_CASE("feed-forward: on the axis, the sliding bracket replaces Table 1's force while the reference is fast",
          "[feedforward]") {
  for (int numeric = 0; numeric < 2; ++numeric) {
    fakes::FakeDrive d;
    axis::AxisParams p;
    p.compensator.kind = control::CompensatorKind::proposed;
    p.compensator.fo_pos = p.compensator.fo_neg = 19.5F;
    p.compensator.fu_pos = p.compensator.fu_neg = 5.0F;
    p.compensator.conventional_f_pos = p.compensator.conventional_f_neg = 10.0F;
    p.feedforward.enabled = true;
    p.feedforward.inertia_kg = 2.0F;
    p.feedforward.viscous_Nspm = 1.0F;
    p.feedforward.sliding_bracket_N = 0.5F;
    p.feedforward.sliding_speed_mps = 0.002F;
    int narrow = 0, wide = 0, other = 0;
    auto run = [&](auto& a) {
      REQUIRE(a.configure(p) == axis::ParamError::ok);
      a.enable();
      a.tick();
      for (int k = 0; k < 400; ++k) {
        // A ramp at 10 mm/s (10 counts per tick) after 100 ticks at rest.
        const bool moving = k >= 100;
        a.set_reference(moving ? 10 * (k - 100) : 0, moving ? 10000.0F : 0.0F, 0.0F);
        a.tick();
        const auto& t = a.telemetry();
        const float f = t.law.u_f;
        if (moving && t.v_sign > 0 && k > 110) {
          (std::fabs(f - (t.law.u_sign > 0 ? 10.5F : 9.5F)) < 1e-3F ? narrow : other)++;
        } else if (t.v_sign > 0 && !moving) {
          wide++;
        }
        d.advance(1e-3);
      }
    };
    if (numeric == 0) {
      axis::BasicAxis<FloatNumeric> a(d);
      run(a);
    } else {
      axis::BasicAxis<FixedNumeric> a(d);
      run(a);
    }
    INFO("numeric " << numeric);
    CHECK(narrow > 250);  // every fast, sliding tick takes f_hat +- m
    CHECK(other == 0);
  }
}
