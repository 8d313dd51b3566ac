// The setpoint protocol (docs/protocol.md, docs/axis.dbc): pure encode and decode of node-addressed classic CAN
// frames, no I/O. 11-bit identifier = node_id << 5 | command; node 0 is the broadcast address (SYNC only).
// All multi-byte fields are little-endian (as CANopen and the DBC's @1).
#pragma once

#include <cstdint>

#include "firmware/protocol/parameters.hpp"
#include "firmware/protocol/stream_frames.hpp"
#include "hal/can.hpp"
#include "hal/drive.hpp"

namespace firmware::protocol {

inline constexpr std::uint8_t kMinNode = 1;
inline constexpr std::uint8_t kMaxNode = 63;
inline constexpr std::uint8_t kBroadcastNode = 0;

// The command field (low 5 bits of the identifier). 0x01-0x0B: host -> axis; 0x10-0x17: axis -> host.
enum class Command : std::uint8_t {
  enable = 0x01,          // DLC 0
  disable = 0x02,         // DLC 0
  clear_fault = 0x03,     // DLC 0
  move = 0x04,            // DLC 4 (target) or 8 (target, max velocity, max acceleration)
  set_param = 0x05,       // DLC 8: param id, 3 reserved bytes (0), value (float32 or int32 per parameter)
  get_param = 0x06,       // DLC 1: param id
  host_heartbeat = 0x07,  // DLC 0: feeds the setpoint timeout
  stream_begin = 0x08,    // DLC 8: a setpoint stream (stream_frames.hpp): start, period, timeout, flags
  stream_point = 0x09,    // DLC 6 or 8: sequence, position, optional velocity
  stream_last = 0x0A,     // DLC 6 or 8: the stream's last setpoint
  stream_abort = 0x0B,    // DLC 0: the stream stops; the reference holds
  status = 0x10,          // axis -> host, DLC 8, at status_rate_hz
  motion = 0x11,          // axis -> host, DLC 8, with every status frame
  param_value = 0x12,     // axis -> host, DLC 8: reply to get_param and to an accepted set_param
  error = 0x13,           // axis -> host, DLC 4: reply to a refused or malformed frame
  heartbeat = 0x14,       // axis -> host, DLC 2, every 100 ticks
  ack = 0x15,             // axis -> host, DLC 1: reply to an accepted enable, disable, clear_fault or move
  drive_status = 0x16,    // axis -> host, DLC 8: the drive's state and fault, on change and with status while faulted
  stream_status = 0x17,   // axis -> host, DLC 8: the stream's state and counters, with status while it runs
};
// Broadcast (node 0) command: advance a lock-step axisd by n ticks (DLC 0: 1 tick; DLC 2: uint16 n >= 1).
inline constexpr std::uint8_t kSyncCommand = 0x01;

constexpr std::uint32_t can_id(std::uint8_t node, std::uint8_t command) noexcept {
  return (static_cast<std::uint32_t>(node) << 5) | (command & 0x1FU);
}
constexpr std::uint32_t can_id(std::uint8_t node, Command c) noexcept {
  return can_id(node, static_cast<std::uint8_t>(c));
}

// Why a frame was refused (the ERROR frame's code). Nothing changes on the axis when a frame is refused.
enum class ErrorCode : std::uint8_t {
  none = 0,
  wrong_length = 1,         // DLC not the command's length
  unknown_command = 2,      // command field not a host -> axis command
  unknown_parameter = 3,    // param id not in the table
  out_of_range = 4,         // value outside the parameter's or field's documented range (or not an integer)
  not_finite = 5,           // a float value is NaN or infinite
  not_enabled = 6,          // move while the axis is not enabled
  outside_soft_limits = 7,  // move target outside [soft_limit_min_counts, soft_limit_max_counts]
  rejected = 8,             // the axis refused the resulting parameter set; detail = firmware::axis::ParamError
  read_only = 9,            // set_param on a read-only parameter
  in_fault = 10,            // enable while faulted (clear_fault first)
  remote_frame = 11,        // an RTR frame addressed to the node
  busy = 12,                // the node's command queue is full (more commands between two ticks than it holds)
  stream_refused = 13,      // the stream refused a STREAM_POINT or STREAM_BEGIN; detail = firmware::axis::StreamPush
};
const char* to_string(ErrorCode e) noexcept;

// STATUS flags (byte 2).
inline constexpr std::uint8_t kFlagProfileActive = 1U << 0;     // the trapezoidal profile is still moving
inline constexpr std::uint8_t kFlagAtTarget = 1U << 1;          // enabled, profile done, |e| <= 1 count, at rest
inline constexpr std::uint8_t kFlagHostTimeout = 1U << 2;       // the setpoint timeout fired (cleared by a heartbeat)
inline constexpr std::uint8_t kFlagBusWarning = 1U << 3;        // CAN controller error warning or passive
inline constexpr std::uint8_t kFlagNodeConflict = 1U << 4;      // frames with this node's axis -> host ids were seen
inline constexpr std::uint8_t kFlagErrorsSuppressed = 1U << 5;  // some error replies were dropped (reply budget)
inline constexpr std::uint8_t kFlagStreamActive = 1U << 6;      // a setpoint stream drives the axis
inline constexpr std::uint8_t kFlagStreamHeld = 1U << 7;        // the stream underran: the reference holds
// Every flag above (a new flag joins it; tests/firmware/test_wire_contract.cpp pins it). Other bits are 0 on the wire.
inline constexpr std::uint8_t kFlagsDefined = kFlagProfileActive | kFlagAtTarget | kFlagHostTimeout | kFlagBusWarning |
                                              kFlagNodeConflict | kFlagErrorsSuppressed | kFlagStreamActive |
                                              kFlagStreamHeld;

// Scales of the packed fields (the DBC's factors).
inline constexpr float kMoveVelocityUnit_mps = 1e-4F;    // MOVE max velocity: uint16, 0 = parameter default
inline constexpr float kMoveAccelUnit_mps2 = 1e-3F;      // MOVE max acceleration: uint16, 0 = parameter default
inline constexpr float kMotionVelocityUnit_mps = 1e-4F;  // MOTION velocity: int16, saturated
inline constexpr float kMotionForceUnit_N = 0.01F;       // MOTION u and u_c: int16, saturated

// A decoded host -> axis frame.
struct Request {
  enum class Kind : std::uint8_t {
    ignore,    // not for this node (other node, extended id, axis -> host frame of another node...)
    invalid,   // for this node but malformed or unknown: reply ERROR with `error`
    conflict,  // one of this node's own axis -> host ids: another device uses the node id; never answered
    sync,      // broadcast SYNC: sync_ticks
    command,   // a valid command
  };
  Kind kind = Kind::ignore;
  Command command = Command::enable;
  std::uint8_t raw_command = 0;  // the identifier's command field, for the ERROR reply
  ErrorCode error = ErrorCode::none;
  // move
  std::int32_t target_counts = 0;
  float max_velocity_mps = 0.0F;       // 0: the profile_velocity_mps parameter
  float max_acceleration_mps2 = 0.0F;  // 0: the profile_acceleration_mps2 parameter
  // set_param / get_param
  ParamId param = ParamId::kp;
  std::uint8_t raw_param = 0;
  ParamValue value{};
  // sync
  std::uint16_t sync_ticks = 1;
  // stream_begin; stream_point and stream_last (point.last tells which)
  StreamBegin stream_begin{};
  StreamPoint point{};
};

// Checks length, command and (for set_param) the value's type, finiteness and the parameter's own range. Whether the
// axis accepts the whole resulting parameter set (stability certificate...) is for the node to find out.
Request decode(const hal::CanFrame& frame, std::uint8_t node) noexcept;

struct Status {
  std::uint8_t state = 0;  // firmware::axis::AxisState
  std::uint8_t fault = 0;  // firmware::axis::Fault
  std::uint8_t flags = 0;
  ErrorCode last_error = ErrorCode::none;
  std::int32_t position_counts = 0;
};
struct Motion {
  float velocity_mps = 0.0F;
  float u = 0.0F;          // PD output, N (Kt = 1)
  float u_c = 0.0F;        // the command after compensation and limits, N
  std::uint16_t tick = 0;  // the low 16 bits of the axis's tick counter
};

hal::CanFrame encode_status(std::uint8_t node, const Status& s) noexcept;
hal::CanFrame encode_motion(std::uint8_t node, const Motion& m) noexcept;
hal::CanFrame encode_param_value(std::uint8_t node, ParamId id, ParamValue v) noexcept;
hal::CanFrame encode_error(std::uint8_t node, ErrorCode code, std::uint8_t command, std::uint8_t param,
                           std::uint8_t detail) noexcept;
hal::CanFrame encode_heartbeat(std::uint8_t node, std::uint8_t state, std::uint8_t counter) noexcept;
hal::CanFrame encode_ack(std::uint8_t node, std::uint8_t command) noexcept;
// DRIVE_STATUS: byte 0 hal::DriveState (low nibble) and hal::DriveFault (high nibble); bytes 1-2 `code`: the drive's
// error code (drive_reported) or the failing object's index (boot_failed); byte 3 the object's subindex; bytes 4-7 the
// SDO abort code (boot_failed). Fields that do not apply are 0.
hal::CanFrame encode_drive_status(std::uint8_t node, const hal::DriveStatus& d) noexcept;
hal::CanFrame encode_stream_status(std::uint8_t node, const StreamStatus& s) noexcept;

// The host side (axisctl, tests): requests and the decoding of replies.
hal::CanFrame encode_simple(std::uint8_t node, Command c) noexcept;  // enable, disable, clear_fault, heartbeat
hal::CanFrame encode_move(std::uint8_t node, std::int32_t target_counts, float max_velocity_mps = 0.0F,
                          float max_acceleration_mps2 = 0.0F) noexcept;
hal::CanFrame encode_set_param(std::uint8_t node, ParamId id, ParamValue v) noexcept;
hal::CanFrame encode_get_param(std::uint8_t node, ParamId id) noexcept;
hal::CanFrame encode_sync(std::uint16_t ticks) noexcept;
hal::CanFrame encode_stream_begin(std::uint8_t node, const StreamBegin& b) noexcept;
hal::CanFrame encode_stream_point(std::uint8_t node, const StreamPoint& p) noexcept;  // STREAM_LAST when p.last

// An axis -> host frame, decoded (kind says which member is meaningful).
struct Reply {
  enum class Kind : std::uint8_t {
    none,
    status,
    motion,
    param_value,
    error,
    heartbeat,
    ack,
    drive_status,
    stream_status
  };
  Kind kind = Kind::none;
  std::uint8_t node = 0;
  Status status{};
  Motion motion{};
  ParamId param = ParamId::kp;
  std::uint8_t raw_param = 0;
  ParamValue value{};
  ErrorCode error = ErrorCode::none;
  std::uint8_t error_command = 0;
  std::uint8_t error_param = 0;
  std::uint8_t error_detail = 0;
  std::uint8_t heartbeat_state = 0;
  std::uint8_t heartbeat_counter = 0;
  std::uint8_t ack_command = 0;
  hal::DriveStatus drive{};
  StreamStatus stream{};
};
// Kind::none for a frame that is not a well-formed axis -> host frame.
Reply decode_reply(const hal::CanFrame& frame) noexcept;

}  // namespace firmware::protocol
