// Every branch of Eq. (1), Kubo's scheme, and Eq. (4) / Table 1, with distinct per-direction values so that a wrong
// branch cannot pass by coincidence.
#include <catch2/catch.hpp>

#include "firmware/control/compensators.hpp"

using namespace firmware::control;

namespace {

CompensatorInput<float> in(int u_sign, int v_sign, float v = 0.0F) {
  return {static_cast<float>(u_sign) * 3.0F, u_sign, v, v_sign};
}

}  // namespace

TEST_CASE("proposed law: Eq. (4) rows and boundary cases exactly as printed", "[compensator][eq4]") {
  const ProposedCompensator<float> p{19.5F, 21.0F, 5.0F, 4.0F};  // fo+, fo-, fu+, fu-
  // Row 1: v >= 0 and u > 0 -> f_o+
  CHECK(p(in(+1, +1)) == 19.5F);
  CHECK(p(in(+1, 0)) == 19.5F);
  // Row 2: v > 0 and u <= 0 -> f_u+
  CHECK(p(in(0, +1)) == 5.0F);
  CHECK(p(in(-1, +1)) == 5.0F);
  // Row 3: v = 0 and u = 0 -> 0
  CHECK(p(in(0, 0)) == 0.0F);
  // Row 4: v < 0 and u >= 0 -> -f_u-
  CHECK(p(in(0, -1)) == -4.0F);
  CHECK(p(in(+1, -1)) == -4.0F);
  // Row 5: v <= 0 and u < 0 -> -f_o-
  CHECK(p(in(-1, -1)) == -21.0F);
  CHECK(p(in(-1, 0)) == -21.0F);
}

TEST_CASE("proposed law realises Table 1: OC/UC per sign of u and v", "[compensator][table1]") {
  // Against a true friction with fc <= f_u... no: UC means |u_f| <= fc, OC means |u_f| >= fs. Use fs = 13, fc = 10.
  const ProposedCompensator<float> p{19.5F, 19.5F, 5.0F, 5.0F};
  const float fs = 13.0F, fc = 10.0F;
  auto oc = [&](float uf, int dir) { return uf * static_cast<float>(dir) >= fs; };
  auto uc = [&](float uf, int dir) {
    return uf * static_cast<float>(dir) >= 0.0F && uf * static_cast<float>(dir) <= fc;
  };
  // v > 0: u < 0 UC, u = 0 UC (or OC), u > 0 OC (direction of the friction being compensated: +x)
  CHECK(uc(p(in(-1, +1)), +1));
  CHECK(uc(p(in(0, +1)), +1));
  CHECK(oc(p(in(+1, +1)), +1));
  // v = 0: u < 0 OC (in -x), u = 0 nothing, u > 0 OC (in +x)
  CHECK(oc(p(in(-1, 0)), -1));
  CHECK(p(in(0, 0)) == 0.0F);
  CHECK(oc(p(in(+1, 0)), +1));
  // v < 0: u < 0 OC, u = 0 UC, u > 0 UC (friction in -x)
  CHECK(oc(p(in(-1, -1)), -1));
  CHECK(uc(p(in(0, -1)), -1));
  CHECK(uc(p(in(+1, -1)), -1));
}

TEST_CASE("proposed law keeps the friction block in the sector 1..inf against the true friction",
          "[compensator][sector]") {
  // Net input u_n = u + u_f - F, with F the friction the plant applies: while sliding -sgn(v)*F(|v|) with
  // fc <= F <= fs; at rest the mass moves only if |u + u_f| > fs. The sector [1, inf) means u_n/u >= 1 while sliding.
  const ProposedCompensator<float> p{19.5F, 19.5F, 5.0F, 5.0F};
  for (float u : {-50.0F, -3.0F, -0.01F, 0.01F, 3.0F, 50.0F}) {
    for (int v : {-1, +1}) {
      for (float F : {10.0F, 11.5F, 13.0F}) {
        const int us = u > 0 ? 1 : -1;
        const float un = u + p(in(us, v)) - static_cast<float>(v) * F;
        INFO("u=" << u << " v_sign=" << v << " F=" << F);
        CHECK(un / u >= 1.0F);
      }
    }
  }
}

TEST_CASE("conventional law, Eq. (1), with sgn(0) = 0", "[compensator][eq1]") {
  const ConventionalCompensator<float> c{14.0F, 12.0F};
  for (int u : {-1, 0, 1}) {
    CHECK(c(in(u, +1)) == 14.0F);
    CHECK(c(in(u, 0)) == 0.0F);
    CHECK(c(in(u, -1)) == -12.0F);
  }
}

TEST_CASE("Kubo's scheme: sign of v above the threshold, sign of u at or below it", "[compensator][kubo]") {
  const KuboCompensator<float> k{14.0F, 12.0F, 1e-3F, -1e-3F};
  // Fast: the velocity decides, whatever u.
  CHECK(k(in(-1, +1, 2e-3F)) == 14.0F);
  CHECK(k(in(+1, -1, -2e-3F)) == -12.0F);
  CHECK(k(in(0, +1, 2e-3F)) == 14.0F);
  // Slow (|v| <= threshold, including rest): the sign of u decides.
  CHECK(k(in(-1, +1, 1e-3F)) == -12.0F);
  CHECK(k(in(+1, -1, -5e-4F)) == 14.0F);
  CHECK(k(in(+1, 0, 0.0F)) == 14.0F);
  CHECK(k(in(-1, 0, 0.0F)) == -12.0F);
  CHECK(k(in(0, 0, 0.0F)) == 0.0F);
}

TEST_CASE("compensate() dispatches on the kind", "[compensator]") {
  CompensatorParams<float> p;
  p.conventional_f_pos = 14.0F;
  p.conventional_f_neg = 14.0F;
  p.kubo_threshold_mps = 1e-3F;
  p.fo_pos = p.fo_neg = 19.5F;
  p.fu_pos = p.fu_neg = 5.0F;
  const auto x = in(+1, 0);  // at rest, u > 0
  p.kind = CompensatorKind::none;
  CHECK(compensate<FloatNumeric>(p, x) == 0.0F);
  p.kind = CompensatorKind::conventional;
  CHECK(compensate<FloatNumeric>(p, x) == 0.0F);  // sgn(0) = 0
  p.kind = CompensatorKind::kubo;
  CHECK(compensate<FloatNumeric>(p, x) == 14.0F);  // sign of u
  p.kind = CompensatorKind::proposed;
  CHECK(compensate<FloatNumeric>(p, x) == 19.5F);  // Eq. (4) row 1
}
