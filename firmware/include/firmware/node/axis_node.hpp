// One axis on the CAN bus: the setpoint protocol's server. It owns the move profile, the setpoint timeout and the
// status schedule, and drives an Axis. Two entry points, both bounded, non-blocking and allocation-free:
//   handle()/poll(): frames in (between ticks, at most a budget per call), replies out;
//   tick():          profile -> Axis::tick() -> setpoint timeout -> status frames, once per control period.
// Replies and status frames are sent with CanBus::send, which never waits: a full transmit queue drops the frame
// (counted), it never delays the tick. See docs/protocol.md.
#pragma once

#include <cstdint>

#include "firmware/axis/axis.hpp"
#include "firmware/control/trajectory.hpp"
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
};

// The MOVE whose target the last tick started to follow, for latency measurements (axisd's statistics).
struct MoveApplied {
  bool valid = false;
  std::uint64_t frame_timestamp_ns = 0;  // the MOVE frame's receive timestamp (CanFrame::timestamp_ns)
  std::uint32_t tick = 0;                // the axis tick that first used it
  std::uint32_t frame_tick = 0;          // the tick count when the frame was handled
};

class AxisNode {
 public:
  static constexpr int kErrorRepliesPerTick = 4;  // a flood of bad frames cannot flood the bus with replies
  static constexpr std::uint32_t kHeartbeatPeriodTicks = 100;

  AxisNode(axis::Axis& axis, hal::CanBus& bus, std::uint8_t node_id) noexcept;

  // Applies a whole configuration: the axis parameters (validated, stability certificate included) and the node
  // settings. Refused: nothing changes, and the result says why: out_of_range (node settings, e.g. soft limits
  // min > max) or rejected (the axis refused its parameters; *detail names the rule).
  protocol::ErrorCode configure(const protocol::NodeConfig& c, axis::ParamError* detail = nullptr) noexcept;
  [[nodiscard]] const protocol::NodeConfig& config() const noexcept { return config_; }

  // One received frame; returns the ticks a broadcast SYNC asks for (0 for every other frame).
  std::uint16_t handle(const hal::CanFrame& f) noexcept;
  struct PollResult {
    int frames = 0;                // frames taken from the bus
    std::uint16_t sync_ticks = 0;  // > 0: stopped at a SYNC asking for this many ticks
  };
  // Takes and handles up to max_frames pending frames; stops after a SYNC so that a lock-step runner can tick.
  PollResult poll(int max_frames) noexcept;

  void tick() noexcept;
  // Sends one STATUS and MOTION pair now (the lock-step runner's answer to a SYNC, after its ticks).
  void send_status() noexcept;

  [[nodiscard]] std::uint8_t node_id() const noexcept { return node_; }
  [[nodiscard]] const axis::Axis& axis() const noexcept { return axis_; }
  [[nodiscard]] const control::TrapezoidalProfile& profile() const noexcept { return profile_; }
  [[nodiscard]] const NodeCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] protocol::Status status() const noexcept;
  [[nodiscard]] protocol::Motion motion() const noexcept;
  // The last MOVE that a tick started to follow (valid once per MOVE: cleared by this call).
  MoveApplied take_move_applied() noexcept;

 private:
  void command(const protocol::Request& r, const hal::CanFrame& f) noexcept;
  void set_param(const protocol::Request& r) noexcept;
  void reply_error(protocol::ErrorCode e, std::uint8_t command, std::uint8_t param = 0,
                   std::uint8_t detail = 0) noexcept;
  void send(const hal::CanFrame& f) noexcept;
  void apply_node_settings() noexcept;
  void fire_timeout() noexcept;
  void send_drive_status_if_changed() noexcept;

  axis::Axis& axis_;
  hal::CanBus& bus_;
  std::uint8_t node_;
  protocol::NodeConfig config_{};
  control::TrapezoidalProfile profile_{};
  NodeCounters counters_{};
  protocol::ErrorCode last_error_ = protocol::ErrorCode::none;
  std::uint32_t status_period_ticks_ = 10;
  std::uint32_t timeout_ticks_ = 1000;
  std::uint32_t ticks_ = 0;
  std::uint32_t ticks_since_heartbeat_ = 0;
  bool heartbeat_seen_ = false;  // the timeout is armed by the first HOST_HEARTBEAT (CANopen consumer convention)
  bool timed_out_ = false;
  bool conflict_seen_ = false;
  bool suppressed_since_status_ = false;
  int error_budget_ = kErrorRepliesPerTick;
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
  MoveApplied move_applied_{};
};

}  // namespace firmware::node
