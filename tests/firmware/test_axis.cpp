// The axis tick and state machine against a scripted drive.
#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

#include "firmware/axis/axis.hpp"

using namespace firmware::axis;

namespace {

struct FakeDrive final : hal::Drive {
  hal::Feedback fb{};
  float last = -999.0F;
  int commands = 0;
  hal::Feedback read_feedback() noexcept override { return fb; }
  void command_torque(float c) noexcept override {
    last = c;
    ++commands;
  }
};

}  // namespace

TEST_CASE("axis: disabled commands zero, enable holds the current position", "[axis]") {
  FakeDrive d;
  Axis a(d);
  d.fb.position_counts = 500;
  a.tick();
  CHECK(a.state() == AxisState::disabled);
  CHECK(d.last == 0.0F);
  REQUIRE(a.enable());
  a.tick();
  CHECK(a.telemetry().target_counts == 500);
  CHECK(d.last == 0.0F);  // at the target and at rest: u = 0, and Eq. (4) row 3 / none give 0
}

TEST_CASE("axis tick: PD (Eq. 11) plus the proposed law, then the torque limit", "[axis]") {
  FakeDrive d;
  Axis a(d);
  AxisParams p;
  p.compensator.kind = firmware::control::CompensatorKind::proposed;
  p.compensator.fo_pos = p.compensator.fo_neg = 19.5F;
  p.compensator.fu_pos = p.compensator.fu_neg = 5.0F;
  REQUIRE(a.configure(p) == ParamError::ok);
  a.enable();
  a.set_target_counts(1000);  // 1 mm at 1 um/count
  a.tick();                   // at rest at 0: u = Kp*1e-3 > 0 -> f_o+
  CHECK(a.telemetry().law.u == Approx(28.25));
  CHECK(a.telemetry().law.u_f == 19.5F);
  CHECK(d.last == Approx(28.25 + 19.5));
  d.fb.position_counts = 3;  // moved 3 counts in one tick: v = 3 mm/s
  a.tick();
  CHECK(a.telemetry().velocity_mps == Approx(3e-3));
  CHECK(a.telemetry().law.u == Approx(2.825e4 * 997e-6 - 474 * 3e-3));

  p.torque_limit = 30.0F;
  REQUIRE(a.configure(p) == ParamError::ok);
  d.fb.position_counts = 3;
  a.tick();
  CHECK(d.last == 30.0F);
  CHECK(a.telemetry().law.saturated);
  a.set_target_counts(-1000000);
  a.tick();
  CHECK(d.last == -30.0F);
}

TEST_CASE("axis: the error does not wrap at the ends of the count range", "[axis]") {
  FakeDrive d;
  Axis a(d);
  AxisParams p;
  p.torque_limit = 1e6F;
  REQUIRE(a.configure(p) == ParamError::ok);
  a.enable();
  d.fb.position_counts = std::numeric_limits<std::int32_t>::min();
  a.set_target_counts(std::numeric_limits<std::int32_t>::max());
  a.tick();
  a.tick();
  CHECK(d.last == 1e6F);  // saturates positive, never negative
}

TEST_CASE("axis: invalid feedback faults, commands zero, and needs clear_fault", "[axis][fault]") {
  FakeDrive d;
  Axis a(d);
  a.enable();
  a.set_target_counts(1000);
  a.tick();
  CHECK(d.last != 0.0F);
  d.fb.valid = false;
  a.tick();
  CHECK(a.state() == AxisState::fault);
  CHECK(a.fault() == Fault::feedback_invalid);
  CHECK(d.last == 0.0F);
  d.fb.valid = true;
  CHECK_FALSE(a.enable());
  a.tick();
  CHECK(d.last == 0.0F);
  a.clear_fault();
  CHECK(a.state() == AxisState::disabled);
  CHECK(a.enable());
}

TEST_CASE("parameters: bad values are refused with a named reason and change nothing", "[params]") {
  FakeDrive d;
  Axis a(d);
  const AxisParams good = a.params();
  auto refused = [&](AxisParams p, ParamError expected) {
    CHECK(a.configure(p) == expected);
    CHECK(a.params().gains.kp == good.gains.kp);
    CHECK(std::string(to_string(expected)).size() > 5);
  };
  AxisParams p = good;
  p.gains.kp = std::numeric_limits<float>::quiet_NaN();
  refused(p, ParamError::gains);
  p = good;
  p.gains.kd = -1.0F;
  refused(p, ParamError::gains);
  p = good;
  p.control_rate_hz = 0.0F;
  refused(p, ParamError::control_rate);
  p = good;
  p.compensator.fo_pos = std::numeric_limits<float>::infinity();
  refused(p, ParamError::compensator_value);
  p = good;
  p.compensator.kind = static_cast<firmware::control::CompensatorKind>(42);
  refused(p, ParamError::compensator_kind);
  p = good;
  p.velocity.window_ticks = 0;
  refused(p, ParamError::velocity_window);
  p = good;
  p.torque_limit = 0.0F;
  refused(p, ParamError::torque_limit);
  p = good;
  p.metres_per_count = -1e-6F;
  refused(p, ParamError::metres_per_count);
  CHECK(a.set_target_m(std::numeric_limits<float>::quiet_NaN()) == ParamError::target);
  CHECK(a.set_target_m(1e9F) == ParamError::target);
  CHECK(a.set_target_m(1e-3F) == ParamError::ok);
}

// Found by tests/fuzz/fuzz_params: prepare() raised a negative delay_ticks to the drive's delay and accepted a set
// that validate() refuses (a delay outside [0, 8]).
TEST_CASE("axis: prepare refuses a negative certificate delay as validate does", "[axis][fuzz]") {
  FakeDrive d;
  Axis a(d);
  for (const int delay : {-1, -1728118784, StabilitySettings::kMaxDelayTicks + 1}) {
    AxisParams p;
    p.stability.delay_ticks = delay;
    REQUIRE(validate(p) == ParamError::stability_settings);
    Axis::Prepared out;
    CHECK(a.prepare(p, out) == ParamError::stability_settings);
    CHECK(a.configure(p) == ParamError::stability_settings);
  }
  AxisParams ok;
  ok.stability.delay_ticks = 0;
  Axis::Prepared out;
  CHECK(a.prepare(ok, out) == ParamError::ok);
}
