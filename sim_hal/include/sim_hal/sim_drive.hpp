// The simulated drive: the plant behind a hal::Drive, with an encoder, the drive's own torque limit, a zero-order
// hold and an optional transport delay. The runner alternates axis.tick() and advance(dt), one advance per control
// period. With delay_ticks = d the command given at tick k acts over [t_{k+d}, t_{k+d+1}), and zero acts before the
// first command has come through: d = 0 is the in-process case (the command of tick k acts over [t_k, t_{k+1})),
// d = 1 models a CiA 402 drive in cyclic synchronous torque mode (the command computed from the feedback of SYNC n
// is applied from SYNC n+1).
#pragma once

#include <array>
#include <cstdint>

#include "hal/drive.hpp"
#include "sim_hal/axis_plant.hpp"
#include "sim_hal/plant.hpp"

namespace sim_hal {

// An incremental encoder read as an absolute count from the power-on position: counts = round(x / resolution),
// saturated to the 32-bit range. Rounding (edges half a count either side of zero) keeps x = 1 mm at exactly
// 1000 counts of 1 um, which truncation would miss by one through floating-point error.
std::int32_t encoder_counts(double x_m, double metres_per_count) noexcept;

struct SimDriveParams {
  static constexpr int kMaxDelayTicks = 8;
  double metres_per_count = 1e-6;  // encoder resolution
  double torque_limit = 100.0;     // the drive's own clamp on |command|, in command units
  // Ideal sensor: also report the plant's true velocity (velocity_valid), for the paper's continuous-time setting.
  bool report_velocity = false;
  // Transport delay d in control periods, [0, kMaxDelayTicks] (clamped): the command given at tick k acts over
  // [t_{k+d}, t_{k+d+1}). Reported by transport_delay_ticks().
  int delay_ticks = 0;
  // The torque unit of a CiA 402 drive: > 0 rounds each command to per mille of this rated torque (mN, or mN*m) with
  // the master's and the drive's own conversions (hal/cia402/cia402.hpp), so that the in-process model of the CAN
  // path sees the same forces as a drive on the bus; 0 (default) applies the command exactly.
  std::uint32_t rated_torque_milli = 0;
};

class SimDrive final : public hal::Drive {
 public:
  // On today's rigid Plant (called directly: the results of before, bit for bit).
  SimDrive(Plant& plant, const SimDriveParams& params) noexcept;
  // On any plant model (make_axis_plant(), or SimAxis in sim_axis.hpp which owns both); the encoder reads the
  // plant's sensed() side.
  SimDrive(AxisPlant& plant, const SimDriveParams& params) noexcept;

  hal::Feedback read_feedback() noexcept override;
  void command_torque(float command) noexcept override;
  [[nodiscard]] int transport_delay_ticks() const noexcept override { return delay_; }

  // Advance the plant by one control period dt: the command given delay_ticks periods ago (zero until then) acts,
  // held, over the period; the latest command enters the delay line.
  void advance(double dt_s);
  // The latest command given (after the drive's clamp), which acts delay_ticks periods later.
  [[nodiscard]] double command() const noexcept { return command_; }
  // The command that acted over the last advance() (0 before the first): command() of delay_ticks periods before.
  [[nodiscard]] double applied_command() const noexcept { return applied_; }
  // The rigid Plant of the first constructor (only for a drive made on one: null otherwise).
  [[nodiscard]] const Plant* rigid_plant() const noexcept { return plant_; }
  [[nodiscard]] const Plant& plant() const noexcept { return *plant_; }
  // What the encoder reads, whichever plant it is.
  [[nodiscard]] PlantState sensed() const noexcept { return plant_ != nullptr ? plant_->state() : model_->sensed(); }

 private:
  Plant* plant_ = nullptr;  // exactly one of the two is set
  AxisPlant* model_ = nullptr;
  SimDriveParams params_;
  int delay_ = 0;
  double command_ = 0.0;
  double applied_ = 0.0;
  // The last delay_ commands in order of their periods, ring_[head_] the oldest (used only for delay_ > 0).
  std::array<double, SimDriveParams::kMaxDelayTicks> ring_{};
  int head_ = 0;
};

}  // namespace sim_hal
