// The friction table's calibration pass (9/10; Armstrong's table-based compensation): the axis maps its friction over
// a stretch of travel, per direction, into control::FrictionTableParams.
//
// 1. Coulomb friction f_c(x): constant-velocity slides over the table's span and run_up_m beyond each end, passes
//    times each way, held by a velocity PI (the identification's, identification.hpp). Every tick at the slide's
//    speed gives a sample of the sliding friction at its position from the momentum balance over the tick,
//    f = dir (P - J a - B v), with P the mean of the two commands acting around the sample (the drive's delay d
//    taken into account), a and v the second and central differences of the count, J and B from AxisParams::plant
//    (the identification's J and B). f_c at the nodes is the least-squares fit of the piecewise-linear table to the
//    samples (hat functions: a tridiagonal system); the slides' speed sits above the Stribeck region.
// 2. Break-away force f_s(x): at every node and in each direction the axis is brought to rest at the node, then the
//    command ramps from 0.9 of the larger of the fitted f_c there and the last node's f_s until the count has moved
//    motion_threshold_counts; f_s is the command then in force, less the ramp over the detection lag and over the
//    drive's delay. A ramp that moves the mass at once (the last node's f_s was too high a start here) is repeated
//    from 0.9 f_c. f_s at the nodes is the same least-squares fit over the break-aways' positions.
//
// A state machine advanced once per tick by the axis in AxisState::identifying (BasicAxis::start_friction_map):
// bounded work per tick (the fits, O(cells), at the two stage ends), no heap, no I/O. The travel is the table's span
// plus run_up_m at each end (and the way there from where the axis starts, at most max_approach_m); it aborts once
// the position is brake_margin_m beyond that.
#pragma once

#include <array>
#include <cstdint>

#include "firmware/axis/identification.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/control/friction_table.hpp"

namespace firmware::axis {

struct FrictionMapConfig {
  // The table's geometry: node i at start_counts + i * cell_counts, i = 0..cells.
  std::int32_t start_counts = -25000;
  std::int32_t cell_counts = 1000;
  std::int32_t cells = 50;
  // The table's margin and f_u fraction (FrictionTableParams) in the result. 2 N: the break-away margin of
  // proposed-sampled; 0.5 N overshoots less over CAN and settles slower (docs/compensation.md "The friction table").
  float margin_N = 2.0F;
  float fu_fraction = 0.5F;
  // Slides: well above the Stribeck velocity (30 mm/s against vs <= 1e-2 m/s: exp(-9) of fs - fc).
  float speed_mps = 0.03F;
  int passes = 2;  // 1..8 each way
  float accel_mps2 = 1.0F;
  float run_up_m = 5e-3F;  // beyond each end: the slide turns and settles at its speed before the first node
  // Samples count only while every tick moves at least this fraction of the slide's speed.
  float min_speed_fraction = 0.6F;
  // Break-aways. Each node is approached at approach_speed_mps, and the command cut where the count reaches it: the
  // mass coasts v^2 J / (2 f_c) past it (10 um at 10 mm/s, 2 kg, 10 N), and its break-away is placed where it rests.
  float approach_speed_mps = 0.01F;
  float ramp_rate_Nps = 20.0F;
  std::int32_t motion_threshold_counts = 2;
  // The detection lag the ramp is corrected by (ramp_rate_Nps * breakaway_lag_s): the mass needs some ms to cover the
  // threshold after breaking away (measured on the paper's axis, `axis-sim friction-map`).
  float breakaway_lag_s = 0.006F;
  float rest_time_s = 0.05F;         // no count change for this long means at rest
  float velocity_loop_scale = 0.5F;  // the identification's velocity PI: Kp_v = s*Kd, Ki_v = s^2*Kp
  int velocity_window_ticks = 4;     // its count difference, 1..15 ticks
  // Safety.
  float max_approach_m = 0.1F;  // the way from the start position to the first slide's start, at most
  float brake_margin_m = 1e-3F;
  float max_command = 30.0F;     // |command| limit; the axis torque limit applies as well
  float phase_timeout_s = 5.0F;  // longest wait for rest, longest ramp, longest overrun of a move
};

enum class MapPhase : std::uint8_t {
  idle = 0,
  positioning = 1,    // to the first slide's start, unmeasured
  sliding_pos = 2,    // a measured slide in +x
  sliding_neg = 3,    // ... in -x
  breakaway_pos = 4,  // the nodes' break-aways in +x
  breakaway_neg = 5,  // ... in -x
  finished = 6,
};
const char* to_string(MapPhase p) noexcept;

struct FrictionMapResult {
  IdentStatus status = IdentStatus::idle;
  IdentAbort reason = IdentAbort::none;
  MapPhase phase = MapPhase::idle;
  float progress = 0.0F;  // 0..1
  std::uint32_t ticks = 0;
  std::int32_t travel_min_counts = 0;  // the extremes of the position (absolute counts)
  std::int32_t travel_max_counts = 0;
  // Valid once done (enabled, with the config's geometry and margin): AxisParams::friction_table as measured.
  control::FrictionTableParams table{};
  float fc_residual_rms_N = 0.0F;  // of the samples about the fitted f_c, both directions
  float fs_residual_rms_N = 0.0F;  // of the break-aways about the fitted f_s
  std::uint32_t fc_samples = 0;
  std::uint16_t breakaways = 0;  // ramps that measured f_s
  std::uint16_t repeated = 0;    // ramps repeated from 0.9 f_c
};

// A least-squares fit of a piecewise-linear curve over the table's nodes to samples (x, f): the normal equations of
// the hat functions, tridiagonal, with a small smoothness term so that a node without samples takes its neighbours'
// line. Double precision: the sums run over thousands of samples.
class HatFit {
 public:
  static constexpr int kMaxNodes = control::FrictionTableParams::kMaxNodes;
  void reset(std::int32_t start_counts, std::int32_t cell_counts, int cells) noexcept;
  void add(std::int32_t x_counts, float f) noexcept;
  // Solves into out[0..cells]; false when no sample was added.
  bool solve(std::array<float, kMaxNodes>& out) noexcept;
  // The RMS of the samples about the solution (after solve()).
  [[nodiscard]] double residual_rms() const noexcept;
  [[nodiscard]] std::uint32_t samples() const noexcept { return n_; }

 private:
  std::int32_t start_ = 0, cell_ = 1;
  int cells_ = 1;
  std::array<double, kMaxNodes> diag_{}, off_{}, rhs_{};  // off_[i]: (i, i+1)
  double ff_ = 0.0;                                       // sum f^2
  std::array<double, kMaxNodes> sol_{};
  std::uint32_t n_ = 0;
};

class FrictionMapper {
 public:
  // Validates cfg against the axis parameters (the geometry as FrictionTableParams wants it, the travel from
  // start_counts) and starts at the next step(). False (status aborted, reason invalid_config or window_too_small)
  // when it cannot run.
  bool start(const FrictionMapConfig& cfg, const AxisParams& axis, std::int32_t start_counts) noexcept;
  float step(std::int32_t position_counts) noexcept;
  void abort(IdentAbort reason) noexcept;
  void refuse(IdentAbort reason) noexcept;
  [[nodiscard]] bool running() const noexcept { return r_.status == IdentStatus::running; }
  [[nodiscard]] const FrictionMapResult& result() const noexcept { return r_; }

 private:
  static constexpr int kHistory = 16;
  enum class Stage : std::uint8_t { move, wait_rest, ramp };

  void next_step(std::int32_t pos) noexcept;
  void begin_move(std::int32_t pos, std::int32_t target_counts, bool measured) noexcept;
  // Command 0 until the count has not moved for rest_time_s; then the node's ramp (then_ramp) or the next step.
  void rest(bool then_ramp) noexcept;
  float step_move(std::int32_t pos) noexcept;
  float step_ramp(std::int32_t pos) noexcept;
  void sample(std::int32_t pos) noexcept;
  void end_slides() noexcept;
  void finish() noexcept;
  [[nodiscard]] float limit(float c) const noexcept;
  [[nodiscard]] std::int32_t node_counts(int i) const noexcept { return cfg_.start_counts + i * cfg_.cell_counts; }
  [[nodiscard]] float acting(int back) const noexcept;  // the command acting over [k-1-back, k-back)

  FrictionMapConfig cfg_{};
  FrictionMapResult r_{};
  float mpc_ = 0.0F, rate_ = 0.0F, dt_ = 0.0F;
  float kp_v_ = 0.0F, ki_v_ = 0.0F;
  float command_limit_ = 0.0F;
  float kJ_ = 0.0F, kB_ = 0.0F;  // J mpc rate^2 (N per count/tick^2), B mpc rate (N per count/tick)
  int delay_ = 0;
  std::int32_t lo_counts_ = 0, hi_counts_ = 0;  // the slides' turn points
  std::int32_t abort_lo_ = 0, abort_hi_ = 0;
  std::uint32_t rest_ticks_ = 0, timeout_ticks_ = 0, lag_ticks_ = 0;
  int steps_ = 0, step_ = 0;
  Stage stage_ = Stage::move;
  std::uint32_t stage_ticks_ = 0;
  std::uint32_t still_ticks_ = 0;
  std::int32_t last_counts_ = 0;
  // The move: a trapezoidal reference from move_from_ to move_to_.
  std::int32_t move_from_ = 0, move_to_ = 0;
  int dir_ = 0;
  bool measured_ = false;
  float x_ref_m_ = 0.0F, v_ref_mps_ = 0.0F, distance_m_ = 0.0F;
  bool decelerating_ = false;
  bool reached_ = false;
  bool approach_ = false;  // a move to a node: cut where the count reaches it
  float v_max_mps_ = 0.0F;
  // The ramp.
  int node_ = 0;
  std::int32_t ramp_from_ = 0;
  float ramp_start_N_ = 0.0F;
  float last_fs_N_ = 0.0F;
  bool repeat_ = false;  // this node's ramp is the repeat from 0.9 f_c
  std::array<std::int32_t, kHistory> history_{};
  std::array<float, kHistory> commands_{};
  int head_ = 0;
  std::uint32_t primed_ = 0;  // ticks of history
  HatFit fit_pos_{}, fit_neg_{};
  std::array<float, HatFit::kMaxNodes> fc_pos_{}, fc_neg_{};
};

}  // namespace firmware::axis
