// The axis against a drive with a power stage: the enable sequence, drive faults with their codes, fault reset, and
// the stability certificate taking the backend's transport delay (hal::Drive as widened for CiA 402 drives).
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "firmware/axis/axis.hpp"

using namespace firmware::axis;

namespace {

// A drive whose state the test scripts, like a CiA 402 drive that takes a few frames to enable.
struct StagedDrive final : hal::Drive {
  hal::Feedback fb{};
  hal::DriveStatus st{hal::DriveState::disabled, hal::DriveFault::none, 0, 0, 0};
  float last = -999.0F;
  int enables = 0, disables = 0, resets = 0;
  int delay = 0;
  hal::Feedback read_feedback() noexcept override { return fb; }
  void command_torque(float c) noexcept override { last = c; }
  void enable() noexcept override {
    ++enables;
    if (st.state == hal::DriveState::disabled) st.state = hal::DriveState::enabling;
  }
  void disable() noexcept override {
    ++disables;
    if (st.state != hal::DriveState::fault) st.state = hal::DriveState::disabled;
  }
  void reset_fault() noexcept override {
    ++resets;
    st = {hal::DriveState::not_ready, hal::DriveFault::none, 0, 0, 0};
  }
  [[nodiscard]] hal::DriveStatus status() const noexcept override { return st; }
  [[nodiscard]] int transport_delay_ticks() const noexcept override { return delay; }
};

}  // namespace

TEST_CASE("axis: enabling waits for the drive, then holds the position the drive reports", "[axis][drive]") {
  StagedDrive d;
  Axis a(d);
  d.fb.position_counts = 0;
  a.tick();
  REQUIRE(a.enable());
  CHECK(d.enables == 1);
  CHECK(a.state() == AxisState::enabling);
  REQUIRE(a.enable());  // again while enabling: nothing more
  CHECK(d.enables == 1);
  for (int i = 0; i < 3; ++i) {  // the drive's sequence: the axis commands 0 meanwhile
    d.fb.position_counts = 10'000 + i;
    a.tick();
    CHECK(a.state() == AxisState::enabling);
    CHECK(d.last == 0.0F);
  }
  d.st.state = hal::DriveState::enabled;
  d.fb.position_counts = 10'004;
  a.tick();
  CHECK(a.state() == AxisState::enabled);
  CHECK(a.telemetry().target_counts == 10'004);  // held where the drive is now, not where it was at enable()
  CHECK(std::fabs(d.last) < 1.0F);               // only the damping of the last count's motion (e = 0)
  a.disable();
  CHECK(d.disables == 1);
  CHECK(a.state() == AxisState::disabled);
}

TEST_CASE("axis: a drive fault latches with the drive's code, and clear_fault resets the drive", "[axis][drive]") {
  StagedDrive d;
  d.st.state = hal::DriveState::enabled;
  Axis a(d);
  REQUIRE(a.enable());
  CHECK(a.state() == AxisState::enabled);  // an enabled drive: at once
  a.tick();
  d.fb.position_counts = 5;
  a.tick();
  CHECK(d.last != 0.0F);
  d.st = {hal::DriveState::fault, hal::DriveFault::drive_reported, 0x2310, 0, 0};
  a.tick();
  CHECK(a.state() == AxisState::fault);
  CHECK(a.fault() == Fault::drive_reported);
  CHECK(a.telemetry().drive.error_code == 0x2310);
  CHECK(d.last == 0.0F);
  CHECK_FALSE(a.enable());
  a.clear_fault();
  CHECK(d.resets == 1);
  CHECK(a.state() == AxisState::disabled);
  a.tick();  // the drive is resetting (not_ready): no fault
  CHECK(a.state() == AxisState::disabled);
  d.st = {hal::DriveState::fault, hal::DriveFault::boot_failed, 0, 0x606100U, 0x06090030U};
  a.tick();  // still faulted after the reset: faults again, with the new detail
  CHECK(a.fault() == Fault::drive_boot_failed);
  CHECK(a.telemetry().drive.object == 0x606100U);
  CHECK(a.telemetry().drive.abort_code == 0x06090030U);
  for (auto f : {hal::DriveFault::heartbeat_lost, hal::DriveFault::feedback_timeout, hal::DriveFault::bus_off,
                 hal::DriveFault::enable_timeout, hal::DriveFault::state_lost}) {
    CHECK(to_string(fault_of(f)) == std::string("drive_") + hal::to_string(f));
  }
}

TEST_CASE("axis: a drive that stops applying commands while enabled faults the axis", "[axis][drive]") {
  StagedDrive d;
  d.st.state = hal::DriveState::enabled;
  Axis a(d);
  REQUIRE(a.enable());
  a.tick();
  d.st.state = hal::DriveState::disabled;
  a.tick();
  CHECK(a.fault() == Fault::drive_state_lost);
}

TEST_CASE("axis: the certificate is computed for at least the backend's transport delay", "[axis][drive]") {
  StagedDrive d;
  d.delay = 1;
  Axis a(d);
  CHECK(a.params().stability.delay_ticks == 1);  // the defaults, raised to the backend's delay
  AxisParams p = a.params();
  p.stability.delay_ticks = 0;  // asking for less is raised, never certified below the real delay
  REQUIRE(a.configure(p) == ParamError::ok);
  CHECK(a.params().stability.delay_ticks == 1);
  // The paper's gains certify k2 = 5.53 at d = 0 and 2.74 at d = 1 (docs/stability.md): min_k2 = 4 passes only at 0.
  p.stability.min_k2 = 4.0F;
  CHECK(validate(p) == ParamError::ok);
  CHECK(a.configure(p) == ParamError::sector_too_small);
  StagedDrive d0;
  Axis a0(d0);
  CHECK(a0.configure(p) == ParamError::ok);
}

TEST_CASE("axis: no sample while the drive boots is not a fault, an enable waits for the boot", "[axis][drive]") {
  StagedDrive d;
  d.st.state = hal::DriveState::not_ready;
  d.fb.valid = false;
  Axis a(d);
  a.tick();
  CHECK(a.state() == AxisState::disabled);
  REQUIRE(a.enable());
  for (int i = 0; i < 5; ++i) a.tick();
  CHECK(a.state() == AxisState::enabling);
  CHECK(d.last == 0.0F);
  d.st.state = hal::DriveState::enabled;  // booted and enabled: the first sample
  d.fb = {12'345, 0.0F, false, true};
  a.tick();
  CHECK(a.state() == AxisState::enabled);
  CHECK(a.telemetry().target_counts == 12'345);
  d.fb.valid = false;  // a drive that is running and has no sample: a fault
  a.tick();
  CHECK(a.fault() == Fault::feedback_invalid);
}
