// proposed-sampled's hold-off over the transport delay (refinement 3 in compensators.hpp, docs/compensation.md "Over
// CAN: one tick of delay"): the command sequence at d = 1 (an over-compensating decision while one is in flight sends
// f_u; a held level does not rise), d = 2, reset, nothing at d = 0, fixed against float at d = 1. The closed loop on
// the simulated plant is tests/test_delay_holdoff_closed_loop.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>

#include "firmware/control/compensators.hpp"

using namespace firmware::control;

namespace {

const ProposedCompensator<float> kLaw{19.5F, 19.0F, 5.0F, 4.0F};  // fo+, fo-, fu+, fu-
const SampledProposedConfig<float> kCfg{2.0F, 0.5F, 0.5F, true};  // step 2 N, margin, backoff, pulsed

CompensatorInput<float> in(float u, int v_sign) {
  const int us = u > 0.0F ? 1 : (u < 0.0F ? -1 : 0);
  return {u, us, static_cast<float>(v_sign) * 1e-3F, v_sign};
}

CompensatorParams<float> shipped() {
  CompensatorParams<float> p;
  p.kind = CompensatorKind::proposed_sampled;
  p.fo_pos = p.fo_neg = 19.5F;
  p.fu_pos = p.fu_neg = 5.0F;
  return p;
}

}  // namespace

TEST_CASE("hold-off at d = 1: an over-compensating decision while one is in flight sends f_u",
          "[compensator][sampled][holdoff]") {
  SampledProposedCompensator<float> c(kLaw, kCfg, 1);
  CHECK(c.holdoff() == 1);
  const float u = 0.3F;
  // At rest: the ramp's start at f_u is no over-compensation and puts nothing in flight.
  CHECK(c(in(u, 0)) == 5.0F);  // start, f_u
  CHECK(c.in_flight() == 0);
  CHECK(c(in(u, 0)) == 5.0F);  // pulse off
  CHECK(c(in(u, 0)) == 7.0F);  // level 7: sent, in flight for one tick
  CHECK(c.in_flight() == 1);
  CHECK(c(in(u, 0)) == 5.0F);  // pulse off: no over-compensating decision; the level 7 has landed
  CHECK(c.in_flight() == 0);
  // With the pulsed ramp at d = 1 every level follows an off tick: none is held, the levels are the delay-0 ones.
  CHECK(c(in(u, 0)) == 9.0F);   // level 9: sent
  CHECK(c(in(u, 0)) == 5.0F);   // pulse off
  CHECK(c(in(u, 0)) == 11.0F);  // level 11
  CHECK(c(in(u, 0)) == 5.0F);
  CHECK(c(in(u, 0)) == 13.0F);
  CHECK(c(in(u, 0)) == 5.0F);
  CHECK(c(in(u, 0)) == 15.0F);  // level 15: sent; it breaks the axis away
  // Moving, u pushing the motion (Table 1 OC): learned from the last level, 0.3 + 15 - 2; OC = learned + margin.
  CHECK(c(in(u, +1)) == 5.0F);  // held: the level 15 is still in flight
  CHECK(c.learned(+1) == Approx(13.3F));
  CHECK(c(in(u, +1)) == Approx(13.8F));  // sent
  CHECK(c(in(-0.4F, +1)) == 5.0F);       // UC: unchanged; the 13.8 lands
  CHECK(c(in(0.0F, 0)) == 0.0F);         // Eq. (4) row 3: unchanged
  CHECK(c(in(u, +1)) == Approx(13.8F));  // nothing in flight: sent (ticks are counted, not decisions)
  CHECK(c(in(u, +1)) == 5.0F);           // held
  CHECK(c(in(u, +1)) == Approx(13.8F));  // sent
  // The other direction: f_u- of the same sign.
  CHECK(c(in(-1.0F, -1)) == -4.0F);   // held (the +13.8 is in flight: either sign counts)
  CHECK(c(in(-1.0F, -1)) == -19.0F);  // sent: nothing learned in -x, f_o-
  CHECK(c(in(-1.0F, -1)) == -4.0F);   // held
  CHECK(c.in_flight() == 0);
}

TEST_CASE("hold-off at d = 1, continuous ramp: a held level does not rise", "[compensator][sampled][holdoff]") {
  SampledProposedConfig<float> cfg = kCfg;
  cfg.pulsed = false;
  SampledProposedCompensator<float> c(kLaw, cfg, 1);
  const float u = 0.3F;
  CHECK(c(in(u, 0)) == 5.0F);   // start, f_u
  CHECK(c(in(u, 0)) == 7.0F);   // level 7: sent
  CHECK(c(in(u, 0)) == 5.0F);   // level 9 decided while 7 is in flight: held, and the ramp stays at 7
  CHECK(c(in(u, 0)) == 9.0F);   // so the next level is 9, not 11
  CHECK(c(in(u, 0)) == 5.0F);   // held
  CHECK(c(in(u, 0)) == 11.0F);  // sent
  // A break-away right after a sent level: learned from the last level sent, 0.3 + 11 - 2.
  CHECK(c(in(u, +1)) == 5.0F);  // held
  CHECK(c.learned(+1) == Approx(9.3F));
  CHECK(c(in(u, +1)) == Approx(9.8F));  // sent: moving OC = min(f_o, learned + margin 0.5)
}

TEST_CASE("hold-off at d = 2 holds the next two ticks", "[compensator][sampled][holdoff]") {
  SampledProposedCompensator<float> c(kLaw, kCfg, 2);
  const float u = 1.0F;
  CHECK(c(in(u, +1)) == 19.5F);  // moving OC, nothing learned: f_o+
  CHECK(c.in_flight() == 2);
  CHECK(c(in(u, +1)) == 5.0F);
  CHECK(c(in(u, +1)) == 5.0F);
  CHECK(c(in(u, +1)) == 19.5F);
  CHECK(c(in(-u, -1)) == -4.0F);  // in flight for two ticks: either sign is held
  CHECK(c(in(0.0F, 0)) == 0.0F);  // u = 0 is not changed, and the tick is counted
  CHECK(c(in(u, +1)) == 19.5F);   // two ticks later: sent
}

TEST_CASE("hold-off: reset() clears the commands in flight", "[compensator][sampled][holdoff]") {
  SampledProposedCompensator<float> c(kLaw, kCfg, 1);
  CHECK(c(in(1.0F, +1)) == 19.5F);  // in flight
  CHECK(c.in_flight() == 1);
  c.reset();
  CHECK(c.in_flight() == 0);
  CHECK(c(in(1.0F, +1)) == 19.5F);  // not held
  CHECK(c(in(1.0F, +1)) == 5.0F);   // held
  // Through the dispatch (the axis's enable() resets it).
  CompensatorParams<float> p = shipped();
  Compensator<FloatNumeric> k;
  k.configure(p, 1000.0F, 1.0F, 1);
  REQUIRE(k.delayed());
  CHECK(k.compensate_delayed(in(1.0F, +1)) == 19.5F);
  k.reset();
  CHECK(k.compensate_delayed(in(1.0F, +1)) == 19.5F);
  CHECK(k.compensate_delayed(in(1.0F, +1)) == 5.0F);
}

TEST_CASE("hold-off: inactive at d = 0, bit-identical to the law without it", "[compensator][sampled][holdoff]") {
  SampledProposedCompensator<float> with0(kLaw, kCfg, 0), without(kLaw, kCfg);
  CHECK(with0.holdoff() == 0);
  // Through the dispatch: configured at d = 0, the delayed ramp is not used.
  CompensatorParams<float> p = shipped(), q = shipped();
  q.breakaway_ramp_delayed_Nps = 777.0F;
  Compensator<FloatNumeric> a, b;
  a.configure(p, 1000.0F, 1.0F);
  b.configure(q, 1000.0F, 1.0F, 0);
  CHECK_FALSE(a.delayed());
  CHECK_FALSE(b.delayed());
  SampledProposedCompensator<float> ref(
      ProposedCompensator<float>{19.5F, 19.5F, 5.0F, 5.0F},
      SampledProposedConfig<float>{2000.0F / 1000.0F, p.breakaway_margin_N, p.breakaway_backoff_N, true});
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> sign(-1, 1);
  std::uniform_real_distribution<float> mag(0.0F, 3.0F);
  for (int k = 0; k < 20000; ++k) {
    const int us = sign(rng);
    const auto x = in(static_cast<float>(us) * mag(rng), k % 7 < 4 ? 0 : sign(rng));
    const float r = without(x);
    CHECK(with0(x) == r);
    const float s = ref(x);
    CHECK(a(x) == s);
    CHECK(b(x) == s);
  }
}

TEST_CASE("hold-off: fixed point agrees with float at d = 1", "[compensator][sampled][holdoff][fixed]") {
  const CompensatorParams<float> p = shipped();
  Compensator<FloatNumeric> cf;
  Compensator<FixedNumeric> cx;
  cf.configure(p, 1000.0F, 1.0F, 1);
  cx.configure(p, 1000.0F, 1.0F, 1);
  REQUIRE(cf.delayed());
  REQUIRE(cx.delayed());
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> sign(-1, 1);
  std::uniform_int_distribution<int> q(1, 192);  // |u| in 1/64 N: exact in both
  int oc_sent = 0, held = 0;
  float last = 0.0F;
  for (int k = 0; k < 20000; ++k) {
    const int us = sign(rng);
    const float u = static_cast<float>(us * q(rng)) / 64.0F;
    const int vs = k % 9 < 5 ? 0 : sign(rng);
    const float rf = cf.compensate_delayed(CompensatorInput<float>{u, us, static_cast<float>(vs), vs});
    const auto rx = cx.compensate_delayed(CompensatorInput<FixedNumeric::Value>{
        FixedNumeric::value(u), us, FixedNumeric::value(static_cast<float>(vs)), vs});
    REQUIRE(FixedNumeric::to_float(rx) == Approx(rf).margin(1e-3));
    if (std::fabs(rf) > 5.0F) ++oc_sent;
    if (std::fabs(rf) == 5.0F && std::fabs(last) > 5.0F) ++held;
    last = rf;
  }
  CHECK(oc_sent > 100);  // the sequence exercises the hold-off
  CHECK(held > 50);
}
