// The emulator image's scenarios, one source for the image and its host twin (tools/emu_cases): the paper's cases
// and a few sweep-like ones, each a step from rest of the axis against the simulated plant, with a one-line summary
// (final position, overshoot, settling tick and a hash over every tick's position and command bits). Portable: no
// heap, no iostream, no exceptions; the caller runs tick() and after_tick() (on the target from the SysTick
// interrupt and the main loop, on the host in a plain loop) and gets its line through a buffer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "firmware/axis/axis.hpp"
#include "sim_hal/sim_drive.hpp"

namespace sim_hal::emu {

// A plant integration step coarser than the simulator's 2e-5 s: the emulator runs the double-precision plant in
// software on the M4F, and must finish a period's integration within the period. The same on host and target.
inline constexpr double kMaxStep_s = 1e-4;

struct Case {
  const char* name;
  firmware::control::CompensatorKind kind;
  bool exact;     // the "exact compensation" oracle: no plant friction, no compensator
  float f_hat_N;  // conventional and Kubo estimate (0: the shipped value)
  float fo_N;     // proposed f_o and f_u (0: the shipped values)
  float fu_N;
  double fs_pos_N, fc_pos_N, fs_neg_N, fc_neg_N;
  double J_kg;
  std::int32_t step_counts;
  std::uint32_t ticks;
  bool force_float;  // float even when the image's default numeric is fixed
};

std::size_t case_count() noexcept;
const Case& case_at(std::size_t i) noexcept;

// A fixed-size text line: the only formatting the summary and the image's measurement lines need.
class Line {
 public:
  Line& str(const char* s) noexcept;
  Line& num(std::int64_t v) noexcept;
  Line& hex64(std::uint64_t v) noexcept;
  Line& fixed1(double v) noexcept;  // one decimal, for non-negative figures below 2^31 / 10
  Line& end() noexcept { return str("\n"); }
  [[nodiscard]] const char* c_str() const noexcept { return buf_; }

 private:
  char buf_[200] = {};
  std::size_t n_ = 0;
};

// A down-counting timestamp (the image passes SysTick VAL); null: no measurement.
using Probe = std::uint32_t (*)();

// Forwards to the simulated drive and, with a probe, adds up the time spent in it: the image subtracts it from the
// tick's, since the plant's software double (the encoder model, the command's conversion) is not the firmware's cost.
class ProbedDrive final : public hal::Drive {
 public:
  ProbedDrive(hal::Drive& inner, Probe probe) noexcept : inner_(inner), probe_(probe) {}
  hal::Feedback read_feedback() noexcept override;
  void command_torque(float command) noexcept override;
  void enable() noexcept override { inner_.enable(); }
  void disable() noexcept override { inner_.disable(); }
  void reset_fault() noexcept override { inner_.reset_fault(); }
  [[nodiscard]] hal::DriveStatus status() const noexcept override { return inner_.status(); }
  [[nodiscard]] int transport_delay_ticks() const noexcept override { return inner_.transport_delay_ticks(); }
  std::uint32_t take_counts() noexcept {
    const std::uint32_t c = counts_;
    counts_ = 0;
    return c;
  }

 private:
  hal::Drive& inner_;
  Probe probe_;
  std::uint32_t counts_ = 0;
};

class Runner {
 public:
  // Builds the plant, the drive and the axis for case c; image_fixed: the image's default numeric is fixed point.
  // False if the firmware refuses the parameters (the line then says so).
  bool start(const Case& c, bool image_fixed, Probe probe = nullptr) noexcept;
  // The control tick: axis.tick(). The image calls it from the SysTick interrupt.
  void tick() noexcept;
  // After each tick: records the tick's sample and advances the plant by one period. False when the case is done.
  bool after_tick() noexcept;
  // The summary line ("case NAME numeric=... ticks=... final=... overshoot=... settle=... hash=...").
  [[nodiscard]] Line summary() const noexcept;
  [[nodiscard]] bool fixed() const noexcept { return fixed_; }
  // With a probe: the probe's counts spent inside the simulated drive during the last tick (then reset).
  std::uint32_t take_drive_counts() noexcept { return probed_ ? probed_->take_counts() : 0U; }

 private:
  const Case* case_ = nullptr;
  bool fixed_ = false;
  bool refused_ = false;
  std::optional<Plant> plant_;
  std::optional<SimDrive> drive_;
  std::optional<ProbedDrive> probed_;
  std::optional<firmware::axis::BasicAxis<firmware::control::FloatNumeric>> axis_float_;
  std::optional<firmware::axis::BasicAxis<firmware::control::FixedNumeric>> axis_fixed_;
  double dt_s_ = 1e-3;
  std::uint32_t k_ = 0;  // ticks recorded
  std::int32_t final_ = 0;
  std::int32_t overshoot_ = 0;
  std::int64_t last_outside_ = -1;  // last tick with |position - target| > 1 count
  std::uint64_t hash_ = 0;
};

}  // namespace sim_hal::emu
