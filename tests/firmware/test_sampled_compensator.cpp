// The sampled-data refinements of Eq. (4) (proposed-sampled): rising, pulsed break-away and the learned break-away.
#include <catch2/catch.hpp>

#include "firmware/control/compensators.hpp"

using namespace firmware::control;

namespace {

const ProposedCompensator<float> kLaw{19.5F, 19.0F, 5.0F, 4.0F};  // fo+, fo-, fu+, fu-

CompensatorInput<float> in(float u, int v_sign) {
  const int us = u > 0.0F ? 1 : (u < 0.0F ? -1 : 0);
  return {u, us, static_cast<float>(v_sign) * 1e-3F, v_sign};
}

}  // namespace

TEST_CASE("proposed-sampled without a ramp is plain Eq. (4) in every cell", "[compensator][sampled]") {
  SampledProposedCompensator<float> c(kLaw, {0.0F, 0.5F, 0.5F, true});
  for (float u : {-2.0F, 0.0F, 2.0F}) {
    for (int v : {-1, 0, 1}) CHECK(c(in(u, v)) == kLaw(in(u, v)));
  }
}

TEST_CASE("proposed-sampled while moving and before learning is plain Eq. (4)", "[compensator][sampled]") {
  SampledProposedCompensator<float> c(kLaw, {2.0F, 0.5F, 0.5F, true});
  for (float u : {-2.0F, 0.0F, 2.0F}) {
    for (int v : {-1, 1}) CHECK(c(in(u, v)) == kLaw(in(u, v)));
  }
  CHECK(c(in(0.0F, 0)) == 0.0F);  // Eq. (4) row 3
}

TEST_CASE("proposed-sampled at rest: the break-away rises from f_u to f_o", "[compensator][sampled]") {
  SECTION("continuous ramp") {
    SampledProposedCompensator<float> c(kLaw, {2.0F, 0.5F, 0.5F, false});
    CHECK(c(in(0.3F, 0)) == 5.0F);  // starts at f_u+
    CHECK(c(in(0.3F, 0)) == 7.0F);
    CHECK(c(in(0.3F, 0)) == 9.0F);
    for (int k = 0; k < 20; ++k) c(in(0.3F, 0));
    CHECK(c(in(0.3F, 0)) == 19.5F);  // capped at f_o+
    // u changes sign while stuck: start again from f_u in the other direction.
    CHECK(c(in(-0.3F, 0)) == -4.0F);
    CHECK(c(in(-0.3F, 0)) == -6.0F);
  }
  SECTION("pulsed ramp: each level for one tick, f_u in between") {
    SampledProposedCompensator<float> c(kLaw, {2.0F, 0.5F, 0.5F, true});
    CHECK(c(in(0.3F, 0)) == 5.0F);
    CHECK(c(in(0.3F, 0)) == 5.0F);  // off
    CHECK(c(in(0.3F, 0)) == 7.0F);  // on
    CHECK(c(in(0.3F, 0)) == 5.0F);  // off
    CHECK(c(in(0.3F, 0)) == 9.0F);  // on
  }
  SECTION("the magnitude never exceeds f_o and always has the sign of u (Table 1: OC at rest)") {
    SampledProposedCompensator<float> c(kLaw, {3.0F, 0.5F, 0.5F, true});
    for (int k = 0; k < 50; ++k) {
      const float uf = c(in(-1.0F, 0));
      CHECK(uf < 0.0F);
      CHECK(uf >= -19.0F);
    }
  }
}

TEST_CASE("proposed-sampled learns the break-away and uses it", "[compensator][sampled]") {
  SampledProposedCompensator<float> c(kLaw, {2.0F, 0.5F, 0.5F, false});
  const float u = 0.2F;
  CHECK(c(in(u, 0)) == 5.0F);
  CHECK(c(in(u, 0)) == 7.0F);
  CHECK(c(in(u, 0)) == 9.0F);
  CHECK(c(in(u, 0)) == 11.0F);
  CHECK(c(in(u, 0)) == 13.0F);  // the command u + 13 breaks the axis away...
  // ...and the encoder sees it one tick later. Learned: the lower of the last two levels, u + 13 - 2.
  const float moving_oc = c(in(u, +1));
  CHECK(c.learned(+1) == Approx(u + 11.0F));
  CHECK(c.learned(-1) == 0.0F);
  // Moving with u pushing the motion (Table 1 OC): min(f_o, learned + margin) instead of f_o.
  CHECK(moving_oc == Approx(u + 11.0F + 0.5F));
  // Moving with u opposing it (UC): f_u, unchanged.
  CHECK(c(in(-0.4F, +1)) == 5.0F);
  // The next stop's ramp starts backoff below the learned break-away (as a total command).
  const float u2 = 0.1F;
  CHECK(c(in(u2, 0)) == Approx(u + 11.0F - 0.5F - u2));
  CHECK(c(in(u2, 0)) == Approx(u + 11.0F - 0.5F - u2 + 2.0F));
  // reset() forgets what was learned.
  c.reset();
  CHECK(c.learned(+1) == 0.0F);
  CHECK(c(in(u2, 0)) == 5.0F);
}

TEST_CASE("proposed-sampled with a ceiling: a stuck ramp rises past f_o and the learned break-away keeps Eq. (5)",
          "[compensator][sampled][drift]") {
  // The friction drifted above f_o+ = 19.5 N: the ramp may rise to the ceiling, 1.5 f_o+ = 29.25 N.
  SampledProposedConfig<float> cfg{2.0F, 0.5F, 0.5F, false};
  cfg.ceiling_pos = 1.5F * 19.5F;
  cfg.ceiling_neg = 1.5F * 19.0F;
  SampledProposedCompensator<float> c(kLaw, cfg);
  const float u = 0.2F;
  float uf = 0.0F;
  for (int k = 0; k < 8; ++k) uf = c(in(u, 0));  // 5, 7, ..., 19
  CHECK(uf == 19.0F);
  CHECK(c(in(u, 0)) == 21.0F);  // past f_o = 19.5 N: no cap at f_o any more
  CHECK(c(in(u, 0)) == 23.0F);  // the command u + 23 breaks the axis away
  const float moving_oc = c(in(u, +1));
  CHECK(c.learned(+1) == Approx(u + 21.0F));
  // The level below (21 N) held the axis: the friction is above f_o, so the moving over-compensation is the learned
  // break-away plus the margin, above f_o (Eq. 5 with the learned f_s), not min(f_o, ...).
  CHECK(moving_oc == Approx(u + 21.0F + 0.5F));
  // The next stop's ramp may start above f_o: backoff below the learned value.
  CHECK(c(in(u, 0)) == Approx(u + 21.0F - 0.5F - u));
  // Never above the ceiling, however long the axis stays stuck.
  SampledProposedCompensator<float> stuck(kLaw, cfg);
  for (int k = 0; k < 100; ++k) CHECK(stuck(in(-1.0F, 0)) >= -1.5F * 19.0F);
  CHECK(stuck(in(-1.0F, 0)) == Approx(-1.5F * 19.0F));
}

TEST_CASE("proposed-sampled with a ceiling behaves as without one while its ramp stays below f_o",
          "[compensator][sampled][drift]") {
  SampledProposedConfig<float> with{2.0F, 0.5F, 0.5F, true};
  with.ceiling_pos = with.ceiling_neg = 40.0F;
  SampledProposedCompensator<float> a(kLaw, with), b(kLaw, {2.0F, 0.5F, 0.5F, true});
  // A stop that breaks away below f_o, a learned value, moving, a stop with a large u (the learned total above f_o
  // although no level was: no evidence of friction above f_o, so the next ramp still starts at most at f_o):
  // identical commands.
  const float us[] = {0.2F, 0.2F, 0.2F, 0.2F, 0.2F, 0.2F, 0.2F, 0.2F, 3.0F, -0.5F, 15.0F, 15.0F, 15.0F, 15.0F};
  const int vs[] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 1};
  for (int k = 0; k < 14; ++k) CHECK(a(in(us[k], vs[k])) == b(in(us[k], vs[k])));
  CHECK(a.learned(+1) == b.learned(+1));
}
