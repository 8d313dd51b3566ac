// One axis on the CAN bus: the setpoint protocol's server. It owns the move profile, the setpoint timeout and the
// status schedule, and drives an Axis. Two entry points in two contexts, both bounded, non-blocking and
// allocation-free (docs/architecture.md "Contexts"):
//   main loop: configure(), handle()/poll(): frames in, replies out. A parameter write is validated and prepared
//              here (the stability certificate), commands are checked and queued; nothing the tick reads is
//              written in place.
//   tick:      tick(): takes over the newest prepared configuration and the queued commands, in their order, then
//              profile -> Axis::tick() -> setpoint timeout -> status frames, once per control period. Every drive
//              call happens here.
// The tick may preempt the main loop anywhere (a timer interrupt on the MCU); the main loop never preempts the tick.
// An ACK means the command was accepted for the next tick; a fault found by a tick in between wins (the STATUS
// shows it). Both contexts send with CanBus::send, which must be interrupt-safe and never waits: a full transmit
// queue drops the frame (counted), it never delays the tick. See docs/protocol.md.
#pragma once

#include <atomic>
#include <cstdint>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "firmware/control/trajectory.hpp"
#include "firmware/node/handoff.hpp"
#include "firmware/protocol/protocol.hpp"
#include "hal/can.hpp"

namespace firmware::node {

struct NodeCounters {
  std::uint32_t frames_handled = 0;     // frames addressed to this node or broadcast
  std::uint32_t errors_sent = 0;        // ERROR replies sent
  std::uint32_t errors_suppressed = 0;  // ERROR replies not sent: over the per-tick reply budget
  std::uint32_t tx_dropped = 0;         // frames the bus refused (full queue, bus-off)
  std::uint32_t conflicts = 0;          // frames seen with this node's own axis -> host ids
  std::uint32_t timeouts = 0;           // setpoint timeouts fired
  std::uint32_t syncs = 0;              // SYNC frames seen
  std::uint32_t configs_taken = 0;      // prepared configurations the tick took over
  std::uint32_t commands_applied = 0;   // queued commands the tick carried out
};

// The MOVE whose target the last tick started to follow, for latency measurements (axisd's statistics).
struct MoveApplied {
  bool valid = false;
  std::uint64_t frame_timestamp_ns = 0;  // the MOVE frame's receive timestamp (CanFrame::timestamp_ns)
  std::uint32_t tick = 0;                // the axis tick that first used it
  std::uint32_t frame_tick = 0;          // the tick count when the frame was handled
};

// What the main loop hands to the tick, in order (one queue entry each).
struct TickCommand {
  enum class Kind : std::uint8_t { enable, disable, clear_fault, move, take_config, node_settings };
  Kind kind = Kind::enable;
  std::int32_t target_counts = 0;  // move
  float max_velocity_mps = 0.0F;   // move: resolved from the profile defaults when the MOVE gave none
  float max_acceleration_mps2 = 0.0F;
  std::uint64_t frame_timestamp_ns = 0;  // move: for MoveApplied
  std::uint32_t frame_tick = 0;
  protocol::NodeSettings settings{};  // node_settings
};

// A whole configuration prepared in the main loop for the tick to take over.
struct PreparedNodeConfig {
  axis::Axis::Prepared axis{};
  protocol::NodeSettings node{};
};

class AxisNode {
 public:
  static constexpr int kErrorRepliesPerTick = 4;  // a flood of bad frames cannot flood the bus with replies
  static constexpr std::uint32_t kHeartbeatPeriodTicks = 100;
  // Commands accepted between two ticks (ENABLE, DISABLE, CLEAR_FAULT, MOVE, parameter writes); one more
  // is refused with ERROR busy. Every tick carries out all that are queued.
  static constexpr std::size_t kCommandQueueDepth = 16;
  // The setpoint stream's buffer, in segments (docs/protocol.md "The setpoint stream"): at 1 kHz, 32 ms of path.
  static constexpr std::size_t kStreamDepth = 32;
  using Stream = axis::SetpointStream<kStreamDepth>;

  AxisNode(axis::Axis& axis, hal::CanBus& bus, std::uint8_t node_id) noexcept;

  // Main loop. Validates and prepares a whole configuration: the axis parameters (stability certificate included)
  // and the node settings; the tick takes it over at its start. Refused: nothing changes, and the result says why:
  // out_of_range (node settings, e.g. soft limits min > max), rejected (the axis refused its parameters; *detail
  // names the rule) or busy (the command queue is full).
  protocol::ErrorCode configure(const protocol::NodeConfig& c, axis::ParamError* detail = nullptr) noexcept;
  // Main loop: the configuration as accepted last (what GET_PARAM reads; the tick runs it from its next start).
  [[nodiscard]] const protocol::NodeConfig& config() const noexcept { return config_; }

  // Main loop. One received frame; returns the ticks a broadcast SYNC asks for (0 for every other frame).
  std::uint16_t handle(const hal::CanFrame& f) noexcept;
  struct PollResult {
    int frames = 0;                // frames taken from the bus
    std::uint16_t sync_ticks = 0;  // > 0: stopped at a SYNC asking for this many ticks
  };
  // Main loop. Takes and handles up to max_frames pending frames; stops after a SYNC so that a lock-step runner can
  // tick.
  PollResult poll(int max_frames) noexcept;

  // The tick's context.
  void tick() noexcept;
  // Sends one STATUS and MOTION pair now (the lock-step runner's answer to a SYNC, after its ticks; tick context).
  void send_status() noexcept;

  [[nodiscard]] std::uint8_t node_id() const noexcept { return node_; }
  [[nodiscard]] const axis::Axis& axis() const noexcept { return axis_; }
  [[nodiscard]] const control::TrapezoidalProfile& profile() const noexcept { return profile_; }
  // Either context: a snapshot (the two contexts' counters, each exact, read at slightly different times).
  [[nodiscard]] NodeCounters counters() const noexcept;
  // Tick context (the tick's own state).
  [[nodiscard]] protocol::Status status() const noexcept;
  [[nodiscard]] protocol::Motion motion() const noexcept;
  // Main loop: the next MOVE that a tick started to follow (valid once per MOVE: taken by this call).
  MoveApplied take_move_applied() noexcept;
  // Either context: the setpoint stream's counters; tick context: its state.
  [[nodiscard]] axis::StreamCounters stream_counters() const noexcept { return stream_.counters(); }
  [[nodiscard]] axis::StreamState stream_state() const noexcept { return stream_.state(); }

 private:
  // Main loop.
  void command(const protocol::Request& r, const hal::CanFrame& f) noexcept;
  void set_param(const protocol::Request& r) noexcept;
  void stream_command(const protocol::Request& r) noexcept;
  void reply_error(protocol::ErrorCode e, std::uint8_t command, std::uint8_t param = 0,
                   std::uint8_t detail = 0) noexcept;
  void reply(const hal::CanFrame& f) noexcept;
  bool post(const TickCommand& c) noexcept;
  [[nodiscard]] axis::AxisState predicted_state() noexcept;
  // Tick.
  void take_over() noexcept;
  void carry_out(const TickCommand& c) noexcept;
  void send(const hal::CanFrame& f) noexcept;
  void apply_node_settings() noexcept;
  void fire_timeout() noexcept;
  void send_drive_status_if_changed() noexcept;
  void stream_tick(bool enabled) noexcept;
  [[nodiscard]] protocol::StreamStatus stream_status() const noexcept;

  axis::Axis& axis_;
  hal::CanBus& bus_;
  std::uint8_t node_;

  // Between the contexts.
  handoff::LatestValue<PreparedNodeConfig> prepared_;
  handoff::SpscQueue<TickCommand, kCommandQueueDepth> commands_;  // main loop -> tick
  handoff::SpscQueue<MoveApplied, 4> moves_applied_;              // tick -> main loop
  std::atomic<std::uint32_t> commands_done_{0};      // tick: queued commands carried out (compared with posted_)
  std::atomic<std::uint8_t> state_seen_{0};          // tick: the axis state at the end of the last tick
  std::atomic<std::uint32_t> ticks_seen_{0};         // tick: ticks run
  std::atomic<std::uint32_t> axis_tick_seen_{0};     // tick: the axis's tick count (MOTION's), for the stream
  std::atomic<std::uint8_t> last_error_{0};          // main loop: the last ERROR's code, for STATUS
  std::atomic<std::uint32_t> errors_suppressed_{0};  // main loop
  std::atomic<bool> conflict_seen_{false};           // main loop
  std::atomic<std::uint32_t> heartbeats_{0};         // main loop: HOST_HEARTBEATs received
  Stream stream_{};  // begin/push/abort/release: main loop; step: tick (setpoint_stream.hpp)

  // The main loop's own.
  protocol::NodeConfig config_{};
  NodeCounters main_counters_{};  // frames_handled, errors_sent, conflicts, syncs, tx_dropped (replies)
  std::uint32_t posted_ = 0;      // commands queued
  axis::AxisState predicted_ = axis::AxisState::disabled;  // the state once the queued commands are carried out
  int error_budget_ = kErrorRepliesPerTick;
  float stream_velocity_unit_cps_ = 1.0F;  // STREAM_POINT's velocity unit, from the stream's STREAM_BEGIN
  std::uint32_t stream_sync_offset_ = 0;   // start_on_sync: the start, in ticks after the SYNC
  std::uint32_t budget_tick_ = 0;

  // The tick's own.
  control::TrapezoidalProfile profile_{};
  protocol::NodeSettings settings_{};  // the node settings the tick runs
  NodeCounters tick_counters_{};       // timeouts, configs_taken, commands_applied, tx_dropped (status frames)
  std::uint32_t status_period_ticks_ = 10;
  std::uint32_t timeout_ticks_ = 1000;
  std::uint32_t ticks_ = 0;
  std::uint32_t ticks_since_heartbeat_ = 0;
  std::uint32_t heartbeats_taken_ = 0;  // heartbeats_ as the tick last saw it
  bool heartbeat_seen_ = false;  // the timeout is armed by the first HOST_HEARTBEAT (CANopen consumer convention)
  bool timed_out_ = false;
  std::uint32_t suppressed_at_status_ = 0;  // errors_suppressed_ when the last STATUS went out
  std::uint8_t heartbeat_counter_ = 0;
  // ENABLE accepted, the axis not yet enabled (the drive's enable sequence): the profile starts where the axis holds
  // at its first enabled tick, then carries out a MOVE received meanwhile.
  bool enable_pending_ = false;
  bool deferred_move_ = false;
  std::int32_t deferred_target_ = 0;
  float deferred_v_ = 0.0F;
  float deferred_a_ = 0.0F;
  hal::DriveStatus drive_sent_{};  // the last DRIVE_STATUS sent
  bool drive_sent_valid_ = false;
  bool move_pending_ = false;
  MoveApplied move_pending_info_{};
  bool stream_driving_ = false;                              // the stream gave the axis its reference at the last tick
  axis::StreamState stream_sent_ = axis::StreamState::idle;  // the state the last STREAM_STATUS reported
};

}  // namespace firmware::node
