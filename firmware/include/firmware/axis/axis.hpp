// The axis: its state machine and the 1 kHz tick. The tick runs feedback -> velocity estimate -> PD -> compensator ->
// limit -> command against a hal::Drive, in bounded time, with no allocation, no I/O of its own and no exceptions.
// Who calls tick() (a simulation loop, a timer interrupt, a SYNC frame) is the runner's business, not the axis's.
#pragma once

#include <cstdint>

#include "firmware/axis/control_law.hpp"
#include "firmware/axis/friction_map.hpp"
#include "firmware/axis/identification.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/control/coulomb_estimator.hpp"
#include "firmware/control/numeric.hpp"
#include "firmware/control/velocity_estimator.hpp"
#include "firmware/control/velocity_observer.hpp"
#include "hal/drive.hpp"

namespace firmware::axis {

// identifying: the friction identification drives the axis (start_identification); it ends in disabled (done or
// aborted) or, on a fault, in fault. enabling: enable() was accepted and the drive's enable sequence is under way
// (a CiA 402 drive takes several frames); the axis commands 0 and becomes enabled, holding the position the drive
// then reports, at the first tick that sees the drive enabled.
enum class AxisState : std::uint8_t { disabled = 0, enabled = 1, fault = 2, identifying = 3, enabling = 4 };

enum class Fault : std::uint8_t {
  none = 0,
  feedback_invalid = 1,   // the drive reported no valid sample
  non_finite_output = 2,  // the law produced NaN/inf (cannot happen with validated parameters; checked anyway)
  host_timeout = 3,       // raised by the node: the host heartbeat stopped and the timeout action is "fault"
  // The drive reported a fault (hal::DriveFault, in the same order; Telemetry::drive keeps its code and detail):
  drive_reported = 4,          // the drive's own fault (CiA 402 statusword bit 3 or an EMCY): error_code
  drive_heartbeat_lost = 5,    // the drive's heartbeat stopped
  drive_feedback_timeout = 6,  // the drive's feedback (TPDO) did not arrive within its window
  drive_boot_failed = 7,       // the drive refused its configuration: object and SDO abort code
  drive_bus_off = 8,           // the drive's CAN controller is bus-off
  drive_enable_timeout = 9,    // the drive did not reach "enabled" in time
  drive_state_lost = 10,       // the drive left operation on its own while the axis was enabled
  // Found by the axis itself (AxisParams::faults):
  following_error = 11,  // |target - position| above the limit for longer than its time, while enabled
  stall = 12,            // saturated command and no motion for stall_time_ms (also what frozen feedback looks like)
  encoder_glitch = 13,   // the position jumped by more than max_counts_per_tick between two samples
  // Raised by the node:
  stream_timeout = 14,  // the setpoint stream underran and held longer than its timeout (setpoint_stream.hpp)
};
// The axis fault for a drive fault (none for DriveFault::none).
Fault fault_of(hal::DriveFault f) noexcept;

const char* to_string(AxisState s) noexcept;
const char* to_string(Fault f) noexcept;

// What the last tick saw and did, for telemetry and tests.
struct Telemetry {
  std::uint32_t tick = 0;
  std::int32_t position_counts = 0;
  std::int32_t target_counts = 0;
  float velocity_mps = 0.0F;
  int v_sign = 0;
  LawOutput<float> law{};
  hal::DriveStatus drive{};  // the drive's status at this tick (kept as it was when a drive fault was latched)
};

// AxisParams::faults in the tick's units: counts and ticks (prepare() rounds the times once).
struct FaultTicks {
  std::int32_t following_error_limit_counts = 0;  // 0: off
  std::int32_t following_error_ticks = 0;         // trips when over the limit for this many ticks after the first
  std::int32_t stall_ticks = 0;                   // 0: off
  std::int32_t max_counts_per_tick = 0;           // 0: off
};

// How long a condition has held, in consecutive ticks: bounded (saturates once tripped), no history.
struct Persistence {
  std::int32_t ticks = 0;
  // True from the tick at which `holds` has been true `limit` ticks after the first tick that saw it.
  constexpr bool update(bool holds, std::int32_t limit) noexcept {
    if (!holds) {
      ticks = 0;
      return false;
    }
    if (ticks <= limit) ticks++;
    return ticks > limit;
  }
};

// A parameter set validated (stability certificate included) and turned into what the tick runs: prepared in the
// main loop, taken over by the tick with BasicAxis::apply (docs/architecture.md "Contexts").
template <typename N>
struct PreparedConfig {
  AxisParams params{};
  LawConfig<N> law{};
  float cpw_to_mps = 0.0F;  // one count per velocity window (per tick with the observer), in m/s
  control::Compensator<N> compensator{};
  // VelocitySource::observer: its gains, and the zero band of its estimate (sign_from_observer) in counts per tick.
  typename N::Gain observer_alpha{};
  typename N::Gain observer_beta{};
  typename N::Value observer_zero_band{};
  typename N::Value observer_neg_zero_band{};
  control::CoulombEstimator coulomb{};  // run by the tick when compensator.coulomb_online()
  bool delayed = false;                 // the tick runs control_law_delayed (proposed-sampled at d >= 1)
  FaultTicks faults{};
  bool feedforward = false;   // the tick runs the tracking law (control_law_ff) with the reference of set_reference
  float cps_to_cpw = 0.0F;    // counts/s -> counts per velocity window (per tick with the observer)
  float cps2_to_cpt2 = 0.0F;  // counts/s^2 -> counts per tick^2
};

// The friction table's estimate in force is within this of the table's value at the position (the window of
// refresh_table): an eighth of the default margin (2 N), so that Eqs. (5)/(6) hold with the margin less this. A
// smaller tolerance reads the table more often: 0.05 N cost the fixed-point tick 26 instructions on average, 0.25 N
// 9.6 (docs/performance.md).
inline constexpr float kTableTolerance_N = 0.25F;

// N: the number policy of the control path (control/numeric.hpp). `Axis` is the build's default.
//
// Contexts: every member that changes the axis (configure/apply, enable, disable, clear_fault, raise_fault, the
// targets, the identification, tick) belongs to the tick's context and calls the drive; prepare() is the one that
// the main loop calls. A single-context runner (axis-sim, the tests) may call them all in turn; on the MCU the node
// (AxisNode) hands the main loop's requests to the tick.
template <typename N>
class BasicAxis {
 public:
  using V = typename N::Value;
  using Prepared = PreparedConfig<N>;
  explicit BasicAxis(hal::Drive& drive) noexcept;

  // Main-loop side: validates a parameter set and computes everything the tick needs from it (the stability
  // certificate too), into `out`; reads nothing the tick writes. On error `out` is unspecified. The certificate is
  // computed for at least the drive's transport delay (a constant of the backend): out.params.stability.delay_ticks
  // is max(p.stability.delay_ticks, drive.transport_delay_ticks()).
  ParamError prepare(const AxisParams& p, Prepared& out) const noexcept;
  // Tick side: takes over a prepared configuration (a copy, no validation left to do). It aborts a running
  // identification and resets the compensator's state, as a new law must.
  void apply(const Prepared& c) noexcept;
  // prepare() then apply(), in one context; on error nothing changes.
  ParamError configure(const AxisParams& p) noexcept;
  [[nodiscard]] const AxisParams& params() const noexcept { return params_; }

  // Starts the drive's enable sequence; the closed loop begins at the first tick that sees the drive enabled (state
  // enabling until then; at once when the drive is already enabled), holding the position the drive reports there.
  // Refused (false) while faulted. enable() and disable() abort a running identification.
  bool enable() noexcept;
  void disable() noexcept;
  // Fault -> disabled; asks the drive to reset its fault (a drive that stays faulted faults the axis again).
  void clear_fault() noexcept;
  // A fault found outside the axis (the node's setpoint timeout): commands 0 at once, latched like any fault.
  void raise_fault(Fault f) noexcept;

  // The position setpoint, rounded to the nearest count (the encoder cannot resolve finer). A target given after
  // enable() replaces the hold of the current position.
  ParamError set_target_m(float target_m) noexcept;
  void set_target_counts(std::int32_t counts) noexcept {
    target_counts_ = counts;
    hold_on_next_tick_ = false;
    ref_ = {};  // a point target has no reference velocity
  }
  // A moving reference for the next tick (a setpoint stream, setpoint_stream.hpp): the position and, with
  // params().feedforward.enabled, its velocity and acceleration for the feed-forward and the D term (counts/s,
  // counts/s^2; ignored when feed-forward is off). Converted here, outside the tick, to the law's units.
  void set_reference(std::int32_t position_counts, float velocity_cps, float accel_cps2) noexcept {
    target_counts_ = position_counts;
    hold_on_next_tick_ = false;
    ref_ = {N::value(velocity_cps * cps_to_cpw_), N::value(accel_cps2 * cps2_to_cpt2_)};
  }

  // Friction identification from the next tick (identification.hpp). Refused (false) while faulted (reason
  // axis_fault) or when the configuration cannot run (see identification().reason). Done or aborted, the axis is
  // disabled and commands 0.
  bool start_identification(const IdentificationConfig& cfg) noexcept;
  void abort_identification() noexcept;
  [[nodiscard]] const IdentificationResult& identification() const noexcept { return identifier_.result(); }

  // The friction table's calibration pass (friction_map.hpp) from the next tick, in AxisState::identifying like the
  // identification and refused alike; done or aborted, the axis is disabled. The table it measured is in
  // friction_map().table: the caller stores it (AxisParams::friction_table) and configures with it.
  bool start_friction_map(const FrictionMapConfig& cfg) noexcept;
  [[nodiscard]] const FrictionMapResult& friction_map() const noexcept { return mapper_.result(); }

  void tick() noexcept;

  [[nodiscard]] AxisState state() const noexcept { return state_; }
  [[nodiscard]] Fault fault() const noexcept { return fault_; }
  [[nodiscard]] const Telemetry& telemetry() const noexcept { return telemetry_; }
  // The law's adapted state: learned break-aways, the on-line Coulomb bound (tools, tests, telemetry of 9/10).
  [[nodiscard]] const control::Compensator<N>& compensator() const noexcept { return compensator_; }

 private:
  void enter_fault(Fault f) noexcept;
  // The tracking law (feedforward.hpp) at delay 0 or d >= 1, in axis_feedforward.cpp: out of line, so that the tick
  // without it compiles as before.
  LawOutput<V> feedforward_law(std::int32_t e, V velocity, int v_sign) noexcept;
  void stop_identification(IdentAbort reason) noexcept;
  void abort_running(IdentAbort reason) noexcept;  // the identifier or the mapper, whichever runs
  [[gnu::noinline]] void refresh_table(std::int32_t position_counts) noexcept;

  hal::Drive& drive_;
  AxisParams params_{};
  LawConfig<N> law_{};
  float cpw_to_mps_ = 0.0F;           // one count per velocity window (per tick with the observer), in m/s
  float velocity_to_mps_raw_ = 0.0F;  // the same for N's raw velocity (N::raw_scale)
  control::VelocityEstimator estimator_{};
  control::VelocityObserver<N> observer_{};
  bool use_observer_ = false;         // VelocitySource::observer
  bool observer_sign_ = false;        // ... with sign_from_observer
  bool observer_delta_sign_ = false;  // ... without it, at window 1: the sign of the observer's own count change
  V observer_zero_band_{};            // counts per tick
  V observer_neg_zero_band_{};
  control::Compensator<N> compensator_{};
  control::CoulombEstimator coulomb_{};
  bool coulomb_online_ = false;  // reset on enable and on a fault: a slide measured across an open loop is not one
  // The friction table: read at the position when it leaves [table_lo_, table_hi_], the window in which the table's
  // values change by at most kTableTolerance_N.
  bool table_on_ = false;
  std::int32_t table_lo_ = 0;
  std::int32_t table_hi_ = 0;
  Identifier identifier_{};
  FrictionMapper mapper_{};
  bool mapping_ = false;  // AxisState::identifying runs the mapper, not the identifier
  AxisState state_ = AxisState::disabled;
  Fault fault_ = Fault::none;
  bool hold_on_next_tick_ = false;
  bool awaiting_sample_ = false;  // the drive was not ready and has sent no valid sample since
  bool delayed_ = false;          // the tick runs control_law_delayed (proposed-sampled at d >= 1, set by apply)
  bool feedforward_ = false;      // the tick runs control_law_ff (params_.feedforward.enabled, set by apply)
  bool delayed_point_ = false;    // delayed_ without feed-forward: control_law_delayed
  float cps_to_cpw_ = 0.0F;
  float cps2_to_cpt2_ = 0.0F;
  LawReference<V> ref_{};  // the reference's velocity and acceleration in the law's units (set_reference)
  std::int32_t target_counts_ = 0;
  FaultTicks fault_ticks_{};
  Persistence following_error_{};
  Persistence stall_{};
  bool have_last_position_ = false;  // last_position_counts_ is a valid sample of the previous tick
  std::int32_t last_position_counts_ = 0;
  Telemetry telemetry_{};
};

extern template class BasicAxis<control::FloatNumeric>;
extern template class BasicAxis<control::FixedNumeric>;
using Axis = BasicAxis<control::DefaultNumeric>;

}  // namespace firmware::axis
