// Friction identification: the axis measures its own friction and mass on command, and recommends f_o and f_u for
// Eq. (4).
//
// Break-away force per direction: from rest, the command ramps slowly until the position has moved by
// motion_threshold_counts; fs is the command then in force, less the ramp over the expected detection lag. The ramps
// alternate +x, -x, breakaway_repeats times each (the later ones from a preload); fs is their mean, its confidence
// interval Student's t over their spread.
// Mass, Coulomb friction and viscous damping per direction: constant-velocity segments at two or more speeds, back and
// forth inside the travel window, held by a velocity PI. Every stretch of ls_window_ticks ticks in which the mass
// moves faster than ls_min_speed_fraction of the segment's speed (no sticking, no Stribeck region) is one row of a
// least-squares fit of J*a + B*v + fc*sgn(v) = F (ident_regression.hpp), exact for a rigid mass under the drive's
// zero-order hold; the accelerations of the segments identify J, their constant speeds fc and B.
// Recommendation: f_o = (1 + margin_o) * fs, f_u = (1 - margin_u) * fc per direction, which satisfies Eqs. (5) and (6)
// with that margin (see IdentificationConfig for the defaults and why).
//
// A state machine advanced once per tick by the axis: bounded work per tick, no heap, no I/O. Forces are in command
// units (N with Kt = 1, as the compensator's f_o and f_u are), the mass in command units per m/s^2 (kg with Kt = 1).
#pragma once

#include <array>
#include <cstdint>

#include "firmware/axis/ident_regression.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/axis/resonance_probe.hpp"

namespace firmware::axis {

struct IdentificationConfig {
  static constexpr int kMaxSpeeds = 4;
  static constexpr int kMaxRepeats = 2;
  static constexpr int kMaxBreakaways = 4;

  // Break-away. At 5 N/s and 1 kHz one ramp step is 0.005 N, 0.04 % of 13 N; the detection lag (the mass needs some
  // ms to cover the threshold after breaking away) costs about 0.05 N more, which breakaway_lag_s takes back.
  float ramp_rate_Nps = 5.0F;
  std::int32_t motion_threshold_counts = 2;  // 2: one count of encoder jitter at rest is not taken for motion
  // Subtracted as ramp_rate_Nps * breakaway_lag_s: the lag measured on the paper's axis (2 kg, 1 um counts). It grows
  // about as cbrt(J * threshold / ramp rate); left uncorrected it errs high (+0.7 % at worst), the safe side for f_o.
  float breakaway_lag_s = 0.01F;
  float rest_time_s = 0.1F;  // no count change for this long means at rest
  // Ramps per direction (1..4), alternating +x and -x. Each later ramp of a direction starts from breakaway_preload
  // times that direction's first fs, which takes 80 % of its time off; a mass that breaks away at once under the
  // preload is a measurement too (the break-away force there is lower: cogging, a load force).
  int breakaway_repeats = 3;
  float breakaway_preload = 0.8F;
  // Constant-velocity segments. The speeds are well above the Stribeck velocity: at 30 mm/s and vs = 1e-2 m/s the
  // Stribeck term is exp(-9) = 1e-4 of (fs - fc). At least two distinct speeds.
  std::array<float, kMaxSpeeds> speeds_mps{0.03F, 0.06F, 0.0F, 0.0F};
  int speed_count = 2;
  // Each speed this many times per direction, the second pass in reverse order (A B B A), so that a friction drifting
  // linearly in time cancels in B: 5 % of fc over 200 s moves B by +145 % with one pass, +0.1 % with two.
  int repeats = 2;
  float accel_mps2 = 1.0F;           // reference acceleration and deceleration
  float settle_time_s = 0.15F;       // in the speed band at constant reference speed before the averaging starts
  float settle_band = 0.2F;          // the speed band: measured speed within this fraction of the reference
  float min_measure_s = 0.2F;        // the window must give the gate this much time at the fastest speed
  float velocity_loop_scale = 0.5F;  // velocity PI = the axis's PD loop slowed by this: Kp_v = s*Kd, Ki_v = s^2*Kp
  // The velocity loop's count difference spans this long (rounded to 1..15 ticks): long enough that one count of
  // quantisation is small in the command, short against the loop's time constant (17 ms with the paper's gains).
  float velocity_window_s = 0.004F;
  // Least squares: rows of this many ticks (2..200; 20 ms: a velocity change over the row of tens of counts), taken
  // while every tick's displacement is above ls_min_speed_fraction of the segment's speed (0.6: at vs = 1e-2 m/s and
  // 30 mm/s the Stribeck term is then below 4 % of fs - fc).
  int ls_window_ticks = 20;
  float ls_min_speed_fraction = 0.6F;
  // The excitation: at its constant speed a measured segment's reference speed is modulated by
  // excitation_fraction * sin(2 pi excitation_hz t), so that its whole stretch of travel identifies J, not only the
  // starts and stops. 5 Hz sits between a slow load force (about 1 Hz) and the velocity loop's bandwidth; 25 % keeps
  // the speed above ls_min_speed_fraction. The slowest speed is not modulated: at 30 mm/s its troughs (22 mm/s)
  // would reach into the Stribeck region of vs = 1e-2 m/s (0.7 % of fs - fc, and B is 0.5 % of the friction). The peak
  // acceleration (excitation_fraction * speed * 2 pi excitation_hz, 0.47 m/s^2 at 60 mm/s) is held to accel_mps2 by a
  // smaller fraction at a faster speed. 0: off.
  float excitation_fraction = 0.25F;
  // The largest Stribeck velocity the intervals allow for (the Stribeck term left at the slowest speed).
  float stribeck_velocity_max_mps = 0.01F;
  // The resonance probe (resonance_probe.hpp): with resonance_tone_N > 0, resonance_segments more segments (back and
  // forth) at the fastest speed with a multisine force of that amplitude per tone at harmonics of resonance_base_hz
  // from resonance_min_hz to resonance_max_hz on top of the velocity loop; the mode's frequency and damping from each
  // period. A period in which the encoder side stopped sliding lowers the multisine for the next ones (the light
  // motor mass of a compliant axis swings faster than it slides). Off by default: a rigid axis has none.
  float resonance_tone_N = 0.0F;  // the lowest tone; the others in proportion to their frequency
  int resonance_segments = 4;     // 2, 4, 6 or 8
  float resonance_base_hz = 5.0F;
  float resonance_min_hz = 15.0F;
  float resonance_max_hz = 250.0F;
  // The probe's periods count only while the encoder side moves faster than this (sliding, out of the Stribeck
  // region: friction a constant force); the multisine may swing the speed well below the segment's.
  float resonance_min_speed_mps = 0.005F;
  float excitation_hz = 5.0F;
  // Safety. The position stays within +-travel_window_m of where the identification started: segments turn
  // 2*brake_margin_m inside it, and the run aborts (command 0) once the position is brake_margin_m from its edge.
  float travel_window_m = 0.03F;
  float brake_margin_m = 1e-3F;
  float max_command = 30.0F;     // |command| limit, command units; the axis torque limit applies as well
  float phase_timeout_s = 5.0F;  // longest wait for rest, and longest overrun of a segment's planned duration
  // Recommendation: f_o = (1 + margin_o) * fs, f_u = (1 - margin_u) * fc. The margins cover the identification
  // error (fs within 0.25 %, fc within 0.03 % over the benchmark's plants: `axis-sim identify --benchmark-sets`) and
  // drift: made on the nominal plant, the recommendation still satisfies Eqs. (5)/(6) with the friction off by +-20 %,
  // f_o with up to 4 % identification error (1.25 * 0.96 = 1.2), f_u with up to 60 % (0.5 * 1.6 = 0.8). margin_o is
  // below the paper's 19.5/13 = 1.5 because f_o is the kick at every break-away that carries plain Eq. (4) past its
  // target; margin_u is the paper's 5/10, because f_u is the braking while u opposes the motion and less f_u
  // overshoots less (`axis-sim identify --benchmark-sets --check-steps` compares both with 19.5/5).
  float margin_o = 0.25F;
  float margin_u = 0.5F;
};

enum class IdentStatus : std::uint8_t { idle = 0, running = 1, done = 2, aborted = 3 };

enum class IdentPhase : std::uint8_t {
  idle = 0,
  breakaway_pos = 1,  // torque ramp in +x
  breakaway_neg = 2,  // torque ramp in -x
  positioning = 3,    // to the -x turn point, unmeasured
  sliding_pos = 4,    // a measured constant-velocity segment in +x
  sliding_neg = 5,    // ... in -x
  returning = 6,      // back to the start position, unmeasured
  finished = 7,
};

enum class IdentAbort : std::uint8_t {
  none = 0,
  commanded = 1,           // abort_identification(), disable() or enable()
  reconfigured = 2,        // the axis parameters changed
  invalid_config = 3,      // an IdentificationConfig field out of range (or the axis gains give no velocity loop)
  window_too_small = 4,    // the planned segments do not fit the travel window
  left_window = 5,         // the position came within brake_margin_m of the window's edge
  feedback_invalid = 6,    // the drive reported no valid sample (the axis faults)
  non_finite = 7,          // a computed command or result was NaN/inf
  no_breakaway = 8,        // the ramp reached the command limit without motion
  command_limit = 9,       // the velocity loop saturated while averaging
  timeout = 10,            // no rest, or a segment overran its planned duration by phase_timeout_s
  fit_failed = 11,         // the fit gave no usable line (non-positive fc)
  axis_fault = 12,         // start refused: the axis is faulted (or, while running, the drive faulted)
  drive_not_enabled = 13,  // the drive's power stage is not on (enable the axis first), or it went off
  probe_unsupported = 14,  // start refused: the resonance probe asked for on a core without a double-precision FPU
};

// The resonance probe fits each period in the tick that ends it (five 32 x 6 QR solves in double,
// resonance_probe.hpp). That is bounded on a host and not timed on a core whose double precision is emulated (the
// Cortex-M4F): there a start with resonance_tone_N > 0 is refused (probe_unsupported) rather than risking an overrun
// of the 1 ms tick, until the fit is spread over ticks or moved out of the tick.
#if defined(__arm__) && !(defined(__ARM_FP) && (__ARM_FP & 0x8))
inline constexpr bool kResonanceProbeInTick = false;
#else
inline constexpr bool kResonanceProbeInTick = true;
#endif

const char* to_string(IdentStatus s) noexcept;
const char* to_string(IdentPhase p) noexcept;
const char* to_string(IdentAbort a) noexcept;

struct IdentificationResult {
  IdentStatus status = IdentStatus::idle;
  IdentAbort reason = IdentAbort::none;
  IdentPhase phase = IdentPhase::idle;
  float progress = 0.0F;               // 0..1
  std::uint32_t ticks = 0;             // ticks since start (duration = ticks / control rate)
  std::int32_t travel_min_counts = 0;  // extremes of the position relative to the start
  std::int32_t travel_max_counts = 0;
  // Measured (valid once done; fs_* as soon as its ramp ended).
  float fs_pos_N = 0.0F;
  float fs_neg_N = 0.0F;  // magnitudes for -x
  float fc_pos_N = 0.0F;
  float fc_neg_N = 0.0F;
  float B_pos_Nspm = 0.0F;
  float B_neg_Nspm = 0.0F;
  float B_Nspm = 0.0F;  // common slope of both directions (separate intercepts)
  float J_kg = 0.0F;    // the moving mass, command units per m/s^2
  // 95 % confidence half-widths (the estimate +- this), same units.
  float fs_pos_ci_N = 0.0F;
  float fs_neg_ci_N = 0.0F;
  float fc_pos_ci_N = 0.0F;
  float fc_neg_ci_N = 0.0F;
  float B_pos_ci_Nspm = 0.0F;
  float B_neg_ci_Nspm = 0.0F;
  float B_ci_Nspm = 0.0F;
  float J_ci_kg = 0.0F;
  float residual_rms_N = 0.0F;      // of the fit: a row's work residual over the rows' mean distance (N)
  std::uint16_t ls_rows = 0;        // rows (windows) of the fit
  std::uint16_t ls_batches = 0;     // batches of rows the intervals take as independent
  std::uint8_t breakaways_pos = 0;  // ramps that measured fs, per direction
  std::uint8_t breakaways_neg = 0;
  // The resonance probe's result (resonance_tone_N > 0): found when most of its periods found a mode in the band.
  bool resonance_found = false;
  float resonance_Hz = 0.0F;
  float resonance_ci_Hz = 0.0F;
  float resonance_damping = 0.0F;
  float resonance_damping_ci = 0.0F;
  std::uint8_t resonance_periods = 0;  // periods fitted, and of them with a mode in the band
  std::uint8_t resonance_found_in = 0;
  // Recommended for Eq. (4), per direction, and the margins used.
  float fo_pos_N = 0.0F;
  float fo_neg_N = 0.0F;
  float fu_pos_N = 0.0F;
  float fu_neg_N = 0.0F;
  float margin_o = 0.0F;
  float margin_u = 0.0F;
  // Eqs. (5)/(6) with the margins for the measured values: f_o >= (1 + margin_o) * fs and 0 <= f_u <=
  // (1 - margin_u) * fc per direction. False when the axis torque limit capped an f_o.
  bool eq5_eq6_hold = false;
};

class Identifier {
 public:
  // Validates cfg against the axis parameters and starts at the next step(). False (status aborted, reason
  // invalid_config or window_too_small) when it cannot run.
  bool start(const IdentificationConfig& cfg, const AxisParams& axis) noexcept;
  // One tick: the position just read, and the command to apply. 0 unless running.
  float step(std::int32_t position_counts) noexcept;
  void abort(IdentAbort reason) noexcept;
  // Not started (status aborted) for a reason found outside, e.g. the axis is faulted.
  void refuse(IdentAbort reason) noexcept;

  [[nodiscard]] bool running() const noexcept { return r_.status == IdentStatus::running; }
  [[nodiscard]] const IdentificationResult& result() const noexcept { return r_; }

 private:
  static constexpr int kHistory = 16;  // > the longest velocity window (15 ticks), a power of two
  enum class Stage : std::uint8_t { wait_rest, ramp, move, solving };

  float step_running(std::int32_t position_counts) noexcept;
  void begin_step() noexcept;
  float step_ramp(std::int32_t rel_counts) noexcept;
  float step_move(std::int32_t pos_counts) noexcept;
  void regress(std::int32_t pos_counts) noexcept;
  float probe(std::int32_t pos_counts) noexcept;
  void finish() noexcept;
  [[nodiscard]] IdentPhase phase_of(int step) const noexcept;
  [[nodiscard]] float limit(float command) const noexcept;

  IdentificationConfig cfg_{};
  IdentificationResult r_{};
  // From the axis parameters at start.
  float metres_per_count_ = 0.0F;
  float dt_s_ = 0.0F;
  float command_limit_ = 0.0F;     // min(max_command, torque limit)
  float torque_limit_ = 0.0F;      // caps the recommended f_o
  float kp_v_ = 0.0F;              // velocity PI: N per m/s of velocity error
  float ki_v_ = 0.0F;              // N per m of integrated velocity error (the position error against the reference)
  std::int32_t abort_counts_ = 0;  // |position - start| beyond this aborts
  float turn_m_ = 0.0F;            // segments turn at +-turn_m_ from the start
  std::int32_t gate_from_counts_ = 0;  // averaging stretch, along the motion, relative to the start
  std::int32_t gate_to_counts_ = 0;
  std::uint32_t rest_ticks_ = 0;
  std::uint32_t settle_ticks_ = 0;
  int velocity_window_ticks_ = 1;
  std::uint32_t timeout_ticks_ = 0;
  int steps_ = 0;  // the ramps, positioning, the measured segments, return

  // Progress through the plan.
  bool first_tick_ = true;
  std::int32_t start_counts_ = 0;
  int step_ = 0;
  Stage stage_ = Stage::wait_rest;
  std::uint32_t stage_ticks_ = 0;
  std::int32_t last_counts_ = 0;
  std::uint32_t still_ticks_ = 0;
  float command_ = 0.0F;
  // Ramp.
  std::int32_t ramp_from_counts_ = 0;
  // Move: reference relative to the move's start, along dir_.
  int dir_ = 0;
  float speed_mps_ = 0.0F;
  bool measured_ = false;
  std::int32_t move_from_counts_ = 0;
  float distance_m_ = 0.0F;
  float x_ref_m_ = 0.0F;
  float v_ref_mps_ = 0.0F;
  bool decelerating_ = false;
  bool cruising_ = false;    // the reference reached the segment's speed (then modulated)
  bool modulated_ = false;   // the excitation is on in this segment
  float modulation_ = 0.0F;  // its amplitude, a fraction of the speed
  bool resonating_ = false;  // a resonance probe segment
  bool probing_ = false;     // its lock-in is running (cruising, sliding)
  bool resonance_on_ = false;
  int measured_end_ = 0;  // the step after the last measured segment
  ResonanceProbe probe_{};
  std::uint32_t cruise_ticks_ = 0;
  std::uint32_t at_speed_ticks_ = 0;
  std::uint32_t planned_ticks_ = 0;
  std::array<std::int32_t, kHistory> history_{};
  int head_ = 0;
  // The gate: the steady part of a measured segment, where a saturated loop aborts (command_limit).
  bool averaging_ = false;
  // Break-away ramps: the fs of each.
  int breakaway_steps_ = 2;  // 2 * breakaway_repeats
  std::array<float, IdentificationConfig::kMaxBreakaways> fs_pos_{};
  std::array<float, IdentificationConfig::kMaxBreakaways> fs_neg_{};
  // Least squares. forces_ holds the commands of the last ticks, the force in effect over a tick is the one sent
  // delay_ticks_ earlier (the drive's delay, AxisParams::stability.delay_ticks).
  MotionRegression reg_{};
  std::array<float, kHistory> forces_{};
  int delay_ticks_ = 0;
  std::int32_t min_step_counts_ = 1;   // along dir_, per tick, for a row
  std::int32_t probe_min_counts_ = 1;  // for the resonance probe
  std::int32_t prev_counts_ = 0;       // the position of the tick before
  // A run: consecutive ticks fast enough, with running sums from its first tick: the work of the force, sum F dp,
  // and sum dp^2, of the positions and of the velocity loop's reference r (counts, not rounded: the instruments).
  // Rows are cut at boundaries every ls_window_ticks ticks; a boundary's velocity is the central difference over
  // +-smooth_ticks_, so it is known smooth_ticks_ later (identification.cpp, regress()).
  struct Boundary {
    std::int32_t p = 0;         // p(B)
    double r = 0.0;             // r(B)
    std::int32_t p_before = 0;  // p(B - L), r(B - L)
    double r_before = 0.0;
    double work = 0.0;   // sum F dp up to B, counts * N
    std::int64_t q = 0;  // sum dp^2 up to B
    double qr = 0.0;     // sum dr^2 up to B
  };
  struct BoundaryValue {
    Boundary b{};
    double v2 = 0.0, vr2 = 0.0;  // squared velocities at B, (m/s)^2
  };
  int smooth_ticks_ = 1;
  std::array<double, kHistory> ref_history_{};
  bool run_open_ = false;
  std::uint32_t run_ticks_ = 0;
  double work_ = 0.0;
  std::int64_t q_ = 0;
  double qr_ = 0.0;
  double prev_ref_ = 0.0;
  Boundary pending_{};
  std::uint32_t pending_tick_ = 0;
  bool pending_open_ = false;
  BoundaryValue last_{};
  bool have_last_ = false;
  double row_distance_m_ = 0.0;  // the rows' distances summed
};

}  // namespace firmware::axis
