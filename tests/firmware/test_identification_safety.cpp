// The friction identification's safety limits that need no plant (firmware/axis/identification.hpp): leaving the
// travel window aborts with command 0; it never runs on a faulted axis; bad configurations are refused and a
// reconfiguration ends a run. Against the simulated stick-slip plant: tests/test_identification.cpp.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>

#include "fake_drive.hpp"
#include "firmware/axis/axis.hpp"
#include "firmware/axis/shipped.hpp"

using namespace firmware::axis;

namespace {

// An axis with the shipped set and the proposed law (the simulator's default) on the fake drive, one tick at a time.
struct Rig {
  fakes::FakeDrive drive{1e-6, 100.0};
  Axis axis{drive};

  Rig() { REQUIRE(axis.configure(shipped_params(firmware::control::CompensatorKind::proposed)) == ParamError::ok); }
  void tick() {
    axis.tick();
    drive.advance(1e-3);
  }
};

}  // namespace

TEST_CASE("identification: leaving the window aborts with command 0", "[identification]") {
  // A drive whose position runs away whatever the command (a slipping coupling, a wrong scale).
  struct RunawayDrive final : hal::Drive {
    std::int32_t counts = 0;
    float last = 0.0F;
    hal::Feedback read_feedback() noexcept override {
      hal::Feedback fb;
      fb.position_counts = counts;
      counts += 50;  // 50 mm/s from the first tick
      return fb;
    }
    void command_torque(float c) noexcept override { last = c; }
  } d;
  Axis axis(d);
  IdentificationConfig id;
  REQUIRE(axis.start_identification(id));
  const auto abort_counts = static_cast<std::int32_t>((id.travel_window_m - id.brake_margin_m) / 1e-6F);
  int ticks = 0;
  while (axis.state() == AxisState::identifying && ticks < 10000) {
    axis.tick();
    ++ticks;
    if (axis.state() == AxisState::identifying) REQUIRE(d.counts - 50 <= abort_counts);
  }
  CHECK(axis.identification().status == IdentStatus::aborted);
  CHECK(axis.identification().reason == IdentAbort::left_window);
  CHECK(axis.state() == AxisState::disabled);
  CHECK(d.last == 0.0F);
  CHECK(d.counts - 50 <= abort_counts + 50);  // aborted on the first sample past the line
}

TEST_CASE("identification: never runs while the axis is faulted, bad configurations are refused", "[identification]") {
  Rig rig;
  rig.drive.fail = true;
  rig.tick();
  REQUIRE(rig.axis.state() == AxisState::fault);
  rig.drive.fail = false;
  CHECK_FALSE(rig.axis.start_identification(IdentificationConfig{}));
  CHECK(rig.axis.state() == AxisState::fault);
  CHECK(rig.axis.identification().status == IdentStatus::aborted);
  CHECK(rig.axis.identification().reason == IdentAbort::axis_fault);
  for (int k = 0; k < 100; ++k) {
    rig.tick();
    CHECK(rig.drive.command() == 0.0);
    CHECK(rig.axis.state() == AxisState::fault);
  }

  rig.axis.clear_fault();
  IdentificationConfig bad;
  bad.speeds_mps[1] = bad.speeds_mps[0];  // one speed cannot give a line
  CHECK_FALSE(rig.axis.start_identification(bad));
  CHECK(rig.axis.identification().reason == IdentAbort::invalid_config);
  bad = IdentificationConfig{};
  bad.ramp_rate_Nps = std::nanf("");
  CHECK_FALSE(rig.axis.start_identification(bad));
  CHECK(rig.axis.identification().reason == IdentAbort::invalid_config);
  CHECK(rig.axis.state() == AxisState::disabled);

  // Reconfiguring the axis mid-run ends the run.
  REQUIRE(rig.axis.start_identification(IdentificationConfig{}));
  rig.tick();
  REQUIRE(rig.axis.configure(AxisParams{}) == ParamError::ok);
  CHECK(rig.axis.identification().reason == IdentAbort::reconfigured);
  CHECK(rig.axis.state() == AxisState::disabled);
}
