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

TEST_CASE("velocity estimator: backward difference and the sampled meaning of v = 0", "[velocity]") {
  VelocityEstimator<float> e;
  SECTION("window 1, band 0: one count per tick at 1 kHz and 1 um is 1 mm/s; no change is v = 0") {
    e.configure({1, 0}, 1e-6F * 1000.0F);
    CHECK(e.update(100).sign == 0);  // first sample: at rest
    auto v = e.update(101);
    CHECK(v.sign == 1);
    CHECK(v.velocity_mps == Approx(1e-3));
    v = e.update(101);
    CHECK(v.sign == 0);
    CHECK(v.velocity_mps == 0.0F);
    v = e.update(98);
    CHECK(v.sign == -1);
    CHECK(v.velocity_mps == Approx(-3e-3));
  }
  SECTION("window 4, band 1: differences over 4 ticks, one count of motion still counts as rest") {
    e.configure({4, 1}, 1e-6F * 1000.0F);
    e.update(0);
    CHECK(e.update(1).sign == 0);  // 1 count over the window: rest
    CHECK(e.update(2).sign == 1);  // 2 counts
    CHECK(e.update(3).velocity_mps == Approx(3e-3 / 4));
    CHECK(e.update(4).velocity_mps == Approx(4e-3 / 4));
    CHECK(e.update(5).velocity_mps == Approx(4e-3 / 4));  // 5 - 1
  }
  SECTION("largest window and wrap of the count do not overflow") {
    e.configure({VelocityEstimatorConfig::kMaxWindowTicks, 0}, 1.0F);
    e.update(INT32_MAX);
    const auto v = e.update(INT32_MIN);
    CHECK(v.sign == -1);
    CHECK(v.velocity_mps < 0.0F);
  }
  SECTION("reset forgets the history") {
    e.configure({1, 0}, 1.0F);
    e.update(0);
    e.reset();
    CHECK(e.update(1000).sign == 0);
  }
}
