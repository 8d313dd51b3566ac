// Fakes of hal::Drive for the firmware's tests (tests/firmware/): a linear mass-damper, written in a few lines so
// that the firmware's tests need no simulator (no friction, no stick-slip: those tests live in tests/).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "hal/drive.hpp"

namespace fakes {

// J*dv/dt = Kt*u - B*v (B = 0: a double integrator), advanced by the closed-form solution over a held command, so
// the result does not depend on a step size (and is written apart from the firmware's own discretisation).
struct MassDamper {
  double J_kg = 2.0;
  double B_Nspm = 1.0;
  double Kt = 1.0;
  double x_m = 0.0;
  double v_mps = 0.0;

  void reset(double x, double v = 0.0) {
    x_m = x;
    v_mps = v;
  }
  void advance(double u, double dt) {
    const double force = Kt * u;
    if (B_Nspm == 0.0) {
      x_m += v_mps * dt + 0.5 * force / J_kg * dt * dt;
      v_mps += force / J_kg * dt;
      return;
    }
    const double v_end = force / B_Nspm;  // the velocity it tends to
    const double tau = J_kg / B_Nspm;
    const double decay = std::exp(-dt / tau);
    x_m += v_end * dt + (v_mps - v_end) * tau * (1.0 - decay);
    v_mps = v_end + (v_mps - v_end) * decay;
  }
};

// An ideal drive in process on a MassDamper: an encoder (round(x / resolution)), the drive's torque clamp, the
// zero-order hold, no delay (as the firmware sees a SimDrive). `fail` makes the feedback invalid while set. Scripted
// sensor and plant faults: `offset_counts` is added to the reported position (an encoder glitch is a step of it),
// `frozen` repeats the last reported position, `blocked` holds the mass where it is (an end stop, a jam).
class FakeDrive final : public hal::Drive {
 public:
  explicit FakeDrive(double metres_per_count = 1e-6, double torque_limit = 100.0)
      : metres_per_count_(metres_per_count), torque_limit_(torque_limit) {}

  hal::Feedback read_feedback() noexcept override {
    hal::Feedback fb;
    if (!frozen) last_counts_ = static_cast<std::int32_t>(std::lround(plant.x_m / metres_per_count_)) + offset_counts;
    fb.position_counts = last_counts_;
    fb.valid = !fail;
    return fb;
  }
  void command_torque(float command) noexcept override {
    const double c = std::isfinite(command) ? static_cast<double>(command) : 0.0;
    command_ = std::clamp(c, -torque_limit_, torque_limit_);
  }

  // One control period with the latest command held.
  void advance(double dt_s) {
    if (blocked) {
      plant.v_mps = 0.0;
      return;
    }
    plant.advance(command_, dt_s);
  }
  [[nodiscard]] double command() const noexcept { return command_; }

  MassDamper plant;
  bool fail = false;
  std::int32_t offset_counts = 0;
  bool frozen = false;
  bool blocked = false;

 private:
  std::int32_t last_counts_ = 0;
  double metres_per_count_;
  double torque_limit_;
  double command_ = 0.0;
};

}  // namespace fakes
