#include <catch2/catch.hpp>

#include "firmware/control/sign.hpp"
#include "firmware/control/velocity_estimator.hpp"

using namespace firmware::control;

TEST_CASE("sign with a zero band", "[sign]") {
  CHECK(sign_with_band(0.0F, 0.0F) == 0);
  CHECK(sign_with_band(1e-30F, 0.0F) == 1);
  CHECK(sign_with_band(-1e-30F, 0.0F) == -1);
  CHECK(sign_with_band(0.5F, 0.5F) == 0);
  CHECK(sign_with_band(-0.5F, 0.5F) == 0);
  CHECK(sign_with_band(0.51F, 0.5F) == 1);
}

TEST_CASE("velocity estimator: count difference over the window and the sampled meaning of v = 0", "[velocity]") {
  VelocityEstimator e;
  SECTION("window 1, band 0: one count per tick; no change is v = 0") {
    e.configure({1, 0});
    CHECK(e.update(100).sign == 0);  // first sample: at rest
    auto v = e.update(101);
    CHECK(v.sign == 1);
    CHECK(v.delta_counts == 1);
    v = e.update(101);
    CHECK(v.sign == 0);
    CHECK(v.delta_counts == 0);
    v = e.update(98);
    CHECK(v.sign == -1);
    CHECK(v.delta_counts == -3);
  }
  SECTION("window 4, band 1: differences over 4 ticks, one count of motion still counts as rest") {
    e.configure({4, 1});
    e.update(0);
    const auto one = e.update(1);  // 1 count over the window: rest, and a zero estimate
    CHECK(one.sign == 0);
    CHECK(one.delta_counts == 0);
    CHECK(e.update(2).sign == 1);  // 2 counts
    CHECK(e.update(3).delta_counts == 3);
    CHECK(e.update(4).delta_counts == 4);
    CHECK(e.update(5).delta_counts == 4);  // 5 - 1
  }
  SECTION("largest window and wrap of the count do not overflow") {
    e.configure({VelocityEstimatorConfig::kMaxWindowTicks, 0});
    e.update(INT32_MAX);
    const auto v = e.update(INT32_MIN);
    CHECK(v.sign == -1);
    CHECK(v.delta_counts == INT32_MIN);  // saturated, not wrapped to a positive value
  }
  SECTION("reset forgets the history") {
    e.configure({1, 0});
    e.update(0);
    e.reset();
    CHECK(e.update(1000).sign == 0);
  }
}
