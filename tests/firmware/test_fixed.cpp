// The fixed-point type: rounding, saturation (never wrap-around), the mixed products of the PD law.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <random>

#include "firmware/control/fixed.hpp"

using namespace firmware::control;

TEST_CASE("fixed: conversions round to nearest and saturate", "[fixed]") {
  CHECK(Torque::from_float(1.0F).raw() == 65536);
  CHECK(Torque::from_float(-1.5F).raw() == -98304);
  CHECK(Torque::from_float(0.6F / 65536.0F).raw() == 1);  // 0.6 LSB rounds up
  CHECK(Torque::from_float(0.4F / 65536.0F).raw() == 0);  // 0.4 LSB rounds down
  CHECK(Torque::from_float(-0.6F / 65536.0F).raw() == -1);
  CHECK(Torque::from_float(1e9F) == Torque::max());
  CHECK(Torque::from_float(-1e9F) == Torque::min());
  CHECK(Torque::from_float(std::nanf("")).raw() == 0);
  CHECK(Torque(3).to_float() == 3.0F);
  CHECK(Torque(100000) == Torque::max());  // integers saturate too
  CHECK(Gain::from_float(0.02825F).to_float() == Approx(0.02825).margin(6e-8));
}

TEST_CASE("fixed: arithmetic saturates at the extremes, never wraps", "[fixed][saturation]") {
  const Torque big = Torque::max();
  CHECK(big + Torque(1) == Torque::max());
  CHECK(Torque::min() - Torque(1) == Torque::min());
  CHECK(-Torque::min() == Torque::max());  // -(-2^31) does not fit: saturates
  CHECK(big * Torque(2) == Torque::max());
  CHECK(big * Torque(-2) == Torque::min());
  CHECK(Torque::min() * Torque::min() == Torque::max());
  // Mixed products at their extremes: the largest gain times the largest count.
  CHECK(mul(Gain::max(), INT32_MAX) == Torque::max());
  CHECK(mul(Gain::max(), INT32_MIN) == Torque::min());
  CHECK(mul(Gain::min(), INT32_MIN) == Torque::max());
  CHECK(mul(Gain::max(), Torque::max()) == Torque::max());
  CHECK(mul(Gain::min(), Torque::max()) == Torque::min());
}

TEST_CASE("fixed: products agree with exact arithmetic to half an LSB", "[fixed]") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::int32_t> g(-(1 << 27), 1 << 27);  // gains up to +-8 N/count
  std::uniform_int_distribution<std::int32_t> n(-200000, 200000);
  for (int i = 0; i < 20000; ++i) {
    const Gain k = Gain::from_raw(g(rng));
    const std::int32_t c = n(rng);
    const double exact = static_cast<double>(k.raw()) / (1 << 24) * c;
    const double got = mul(k, c).to_float();
    if (std::fabs(exact) < 30000.0) {
      REQUIRE(std::fabs(got - exact) <= 0.5 / 65536.0 + std::fabs(exact) * 1e-7);  // + the float readout
    } else {
      REQUIRE(std::fabs(got) >= 30000.0);  // saturated, same sign
      REQUIRE((got > 0) == (exact > 0));
    }
  }
}
