// The MOVE profile: lands exactly on the target, respects the velocity and acceleration limits, replans mid-move.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "firmware/control/trajectory.hpp"

using firmware::control::TrapezoidalProfile;

namespace {

struct Run {
  int ticks = 0;
  double max_v_cpt = 0.0;
  double max_a_cpt2 = 0.0;
  std::int32_t final_counts = 0;
  bool monotonic = true;
};

Run run(TrapezoidalProfile& p, int max_ticks = 100000) {
  Run r;
  std::int32_t prev = p.setpoint_counts();
  double prev_v = 0.0;
  const std::int32_t target = p.target_counts();
  const int dir = target > prev ? 1 : -1;
  while (p.active() && r.ticks < max_ticks) {
    const std::int32_t s = p.step();
    const double v = static_cast<double>(s) - static_cast<double>(prev);
    if (v * dir < 0) r.monotonic = false;
    r.max_v_cpt = std::max(r.max_v_cpt, std::fabs(v));
    r.max_a_cpt2 = std::max(r.max_a_cpt2, std::fabs(v - prev_v));  // the landing tick included
    prev_v = v;
    prev = s;
    r.ticks++;
  }
  r.final_counts = prev;
  return r;
}

}  // namespace

TEST_CASE("profile: no limits is a step", "[trajectory]") {
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  p.reset(0);
  p.move_to(1000, 0.0F, 0.0F);
  CHECK(p.step() == 1000);
  CHECK_FALSE(p.active());
}

TEST_CASE("profile: trapezoid lands on the target within its limits", "[trajectory]") {
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);  // 0.1 m/s = 100 counts/tick, 2 m/s^2 = 2 counts/tick^2
  for (std::int32_t target : {1, 7, 999, 10000, 123457, -50000, -3}) {
    p.reset(0);
    p.move_to(target, 0.1F, 2.0F);
    const Run r = run(p);
    INFO("target " << target);
    CHECK(r.final_counts == target);
    CHECK(r.monotonic);
    CHECK(r.max_v_cpt <= 100.0 + 1.0);  // rounding of the offset to counts: +-1 count per tick
    CHECK(r.max_a_cpt2 <= 2.0 + 2.0);
  }
  // The time of a long move is the trapezoid's: d/v + v/a = 100000/100 + 100/2 = 1050 ticks (+ a few).
  p.reset(0);
  p.move_to(100000, 0.1F, 2.0F);
  const Run r = run(p);
  CHECK(r.ticks >= 1050);
  CHECK(r.ticks <= 1053);
}

TEST_CASE("profile: replanning mid-move reverses at the acceleration limit", "[trajectory]") {
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  p.reset(0);
  p.move_to(100000, 0.1F, 2.0F);
  for (int i = 0; i < 200; ++i) p.step();  // cruising at 100 counts/tick
  const std::int32_t here = p.setpoint_counts();
  p.move_to(0, 0.1F, 2.0F);
  std::int32_t prev = here;
  double prev_v = p.velocity_counts_per_tick();
  std::int32_t furthest = here;
  while (p.active()) {
    const std::int32_t s = p.step();
    const double v = s - prev;
    if (p.active()) CHECK(std::fabs(v - prev_v) <= 4.0);
    furthest = std::max(furthest, s);
    prev_v = v;
    prev = s;
  }
  CHECK(prev == 0);
  // Braking from 100 counts/tick at 2 counts/tick^2 takes 100^2/(2*2) = 2500 counts beyond the turn point.
  CHECK(furthest - here == Approx(2500).margin(110));
}

TEST_CASE("profile: stop brakes and holds", "[trajectory]") {
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  p.reset(500);
  p.move_to(500 + 100000, 0.1F, 2.0F);
  for (int i = 0; i < 200; ++i) p.step();
  const std::int32_t here = p.setpoint_counts();
  p.stop();
  const Run r = run(p);
  CHECK(r.final_counts - here == Approx(2500).margin(110));
  CHECK(r.monotonic);
  // Unlimited acceleration: stops where it is.
  p.move_to(0, 0.1F, 0.0F);
  p.step();
  const std::int32_t at = p.setpoint_counts();
  p.stop();
  CHECK_FALSE(p.active());
  CHECK(p.setpoint_counts() == at);
}

TEST_CASE("profile: extreme targets do not wrap", "[trajectory]") {
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  p.reset(2147483000);
  p.move_to(2147483647, 0.0F, 0.0F);
  CHECK(p.step() == 2147483647);
  p.reset(-2147483647 - 1);
  p.move_to(-2147483000, 1.0F, 0.0F);
  const Run r = run(p);
  CHECK(r.final_counts == -2147483000);
}

TEST_CASE("profile: a stop while decelerating never ends past the move's target", "[trajectory]") {
  // Fuzzing found stop() braking over v^2/2a while the per-tick braking covers v^2/2a - v/2: a stop in the
  // deceleration phase landed about v/2 counts past the target (past a soft limit when the target sat at it).
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);  // 100 counts/tick, 2 counts/tick^2
  for (const std::int32_t target : {10000, -10000, 3001, -777}) {
    for (int stop_tick = 1; stop_tick < 200; ++stop_tick) {
      p.reset(0);
      p.move_to(target, 0.1F, 2.0F);
      for (int i = 0; i < stop_tick && p.active(); ++i) p.step();
      const float v = p.velocity_counts_per_tick();
      p.stop();
      std::int32_t furthest = p.setpoint_counts();
      double prev_v = v;
      std::int32_t prev = furthest;
      int ticks = 0;
      while (p.active() && ticks++ < 10000) {
        const std::int32_t s = p.step();
        furthest = target > 0 ? std::max(furthest, s) : std::min(furthest, s);
        // Braking at the move's limit: the rounding to counts and the landing tick aside.
        if (p.active()) CHECK(std::fabs((s - prev) - prev_v) <= 2.0 + 1.0);
        prev_v = s - prev;
        prev = s;
      }
      INFO("target " << target << ", stop at tick " << stop_tick << ", v " << v);
      REQUIRE_FALSE(p.active());
      if (target > 0) REQUIRE(furthest <= target);
      if (target < 0) REQUIRE(furthest >= target);
    }
  }
}

TEST_CASE("profile: a stop never ends outside the soft limits", "[trajectory]") {
  // Reversing at a low acceleration next to the upper limit, then stopped: the braking at that acceleration would
  // need 9000 counts, the limit leaves far fewer; the stop ends at the limit, not beyond.
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  p.set_limits(-5000, 5000);
  p.reset(0);
  p.move_to(5000, 0.1F, 2.0F);
  for (int i = 0; i < 60; ++i) p.step();
  p.move_to(-5000, 0.1F, 0.5F);
  p.step();
  REQUIRE(p.velocity_counts_per_tick() > 50.0F);
  p.stop();
  std::int32_t furthest = p.setpoint_counts();
  for (int i = 0; i < 10000 && p.active(); ++i) furthest = std::max(furthest, p.step());
  CHECK_FALSE(p.active());
  CHECK(furthest <= 5000);
  CHECK(p.setpoint_counts() == 5000);
  // A target outside the limits is clamped into them.
  p.move_to(9000, 0.1F, 2.0F);
  CHECK(p.target_counts() == 5000);
}

TEST_CASE("profile: random replans never output a setpoint outside the soft limits (property)", "[trajectory]") {
  // A MOVE that replanned a fast move with a lower acceleration (or to a target behind it) carried the setpoint past
  // the soft limit: it could not brake in time. Random limits, start positions, fast moves towards the limits,
  // replans at random ticks with lower accelerations to targets at, near or behind the limits: every setpoint stays
  // inside, the deceleration exceeds the move's limit only while braking for a limit, and every move still ends on
  // its target.
  std::mt19937 rng(7U);
  auto uniform = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto pick = [&rng](std::int32_t lo, std::int32_t hi) {
    return std::uniform_int_distribution<std::int32_t>(lo, hi)(rng);
  };
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  long outside = 0, steps = 0, over_limit_braking = 0, not_landed = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const std::int32_t base = trial % 4 == 0 ? pick(-2000000000, 2000000000) : 0;  // far from 0 too
    const std::int32_t lo = base - pick(0, 30000);
    const std::int32_t hi = base + pick(0, 30000);
    p.set_limits(lo, hi);
    p.reset(pick(lo, hi));
    const int moves = pick(2, 6);
    for (int m = 0; m < moves; ++m) {
      std::int32_t target = 0;
      switch (pick(0, 4)) {
        case 0: target = hi; break;
        case 1: target = lo; break;
        case 2: target = hi - pick(0, 20); break;
        case 3: target = lo + pick(0, 20); break;
        default: target = pick(lo, hi); break;
      }
      const auto v = static_cast<float>(m == 0 || pick(0, 3) == 0 ? uniform(0.2, 5.0) : uniform(0.001, 1.0));
      const auto a = static_cast<float>(m == 0 ? uniform(5.0, 200.0) : uniform(0.001, 20.0));
      const float a_cpt2 = pick(0, 9) == 0 ? 0.0F : a;  // 1 um, 1 kHz: m/s^2 = counts/tick^2; 0 = unlimited
      p.move_to(target, v, a_cpt2);
      const int ticks = m + 1 < moves ? pick(1, 300) : 2000000;
      std::int32_t prev = p.setpoint_counts();
      float prev_v = p.velocity_counts_per_tick();
      for (int i = 0; i < ticks && p.active(); ++i) {
        const std::int32_t s = p.step();
        steps++;
        if (s < lo || s > hi) outside++;
        const float vel = p.velocity_counts_per_tick();
        // Braking beyond the move's limit (the landing tick and count rounding aside) only next to a limit.
        if (p.active() && a_cpt2 > 0.0F && std::fabs(vel - prev_v) > a_cpt2 * 1.001F + 1e-3F) {
          const bool towards_hi = prev_v > 0.0F;
          const double room = towards_hi ? static_cast<double>(hi) - prev : static_cast<double>(prev) - lo;
          const double need = static_cast<double>(prev_v) * prev_v / (2.0 * a_cpt2);
          if (room > need + std::fabs(prev_v) + 2.0) over_limit_braking++;
        }
        prev = s;
        prev_v = vel;
      }
      if (m + 1 == moves && (p.active() || p.setpoint_counts() != target)) not_landed++;
    }
  }
  INFO(steps << " steps: " << outside << " setpoints outside, " << over_limit_braking
             << " over-limit braking away from the limits, " << not_landed << " moves not ended on their target");
  CHECK(steps > 1000000);
  CHECK(outside == 0);
  CHECK(over_limit_braking == 0);
  CHECK(not_landed == 0);
}

TEST_CASE("profile: a setpoint outside the soft limits only moves back towards them", "[trajectory]") {
  TrapezoidalProfile p;
  p.configure(1e-6F, 1000.0F);
  p.set_limits(0, 1000);
  p.reset(5000);  // e.g. enabled outside the limits
  p.move_to(9000, 0.1F, 2.0F);
  CHECK(p.target_counts() == 1000);
  std::int32_t prev = p.setpoint_counts();
  while (p.active()) {
    const std::int32_t s = p.step();
    REQUIRE(s <= prev);
    prev = s;
  }
  CHECK(prev == 1000);
}
