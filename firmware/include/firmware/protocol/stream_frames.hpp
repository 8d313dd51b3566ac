// The setpoint stream's frames (issue 14; docs/protocol.md "The setpoint stream", docs/axis.dbc): their payloads
// and their pure encode and decode, no I/O. The stream itself (buffer, interpolation, faults) is
// firmware/axis/setpoint_stream.hpp; the node (firmware/node/axis_node.hpp) joins the two.
//
//   STREAM_BEGIN  host -> axis, DLC 8: start u32 (a tick number, or with start_on_sync the ticks after the next
//                 SYNC, >= 1), period_ticks u16 [1, 1000], timeout u8 in 10 ticks (0: 100 ticks), flags u8 (bit 0
//                 start_on_sync; bits 4-7 velocity_shift; bits 1-3 reserved, 0).
//   STREAM_POINT  host -> axis, DLC 6: sequence u16, position i32 counts; DLC 8: and velocity i16 in
//                 2^velocity_shift counts/s. STREAM_LAST: the same layout, the stream's last setpoint (it ends at
//                 rest there).
//   STREAM_ABORT  host -> axis, DLC 0: the stream stops at once; the reference holds where it was.
//   STREAM_STATUS axis -> host, DLC 8: state u8, accepted u16 (wraps), underruns, gaps, late, overruns, invalid u8
//                 (each saturated at 255), the current stream's: with every STATUS while a stream is armed, running
//                 or held, and once when it finishes.
#pragma once

#include <cstdint>

namespace firmware::protocol {

inline constexpr std::uint16_t kStreamMaxPeriodTicks = 1000;
inline constexpr std::uint32_t kStreamDefaultTimeoutTicks = 100;  // STREAM_BEGIN's timeout byte 0
inline constexpr std::uint8_t kStreamTimeoutUnitTicks = 10;
inline constexpr std::uint8_t kStreamMaxVelocityShift = 15;
inline constexpr std::uint8_t kStreamFlagStartOnSync = 1U << 0;
inline constexpr std::uint8_t kStreamFlagsReserved = 0x0EU;

struct StreamBegin {
  std::uint32_t start = 0;         // a tick number (the node's, as MOTION's tick), or ticks after the next SYNC (>= 1)
  std::uint16_t period_ticks = 1;  // ticks per setpoint, [1, kStreamMaxPeriodTicks]
  std::uint8_t timeout_10ticks = 0;  // the hold after an underrun that trips the stream timeout; 0: the default
  bool start_on_sync = false;
  std::uint8_t velocity_shift = 0;  // STREAM_POINT's velocity unit is 2^velocity_shift counts/s, [0, 15]
  [[nodiscard]] std::uint32_t timeout_ticks() const noexcept {
    return timeout_10ticks == 0 ? kStreamDefaultTimeoutTicks
                                : static_cast<std::uint32_t>(timeout_10ticks) * kStreamTimeoutUnitTicks;
  }
};

struct StreamPoint {
  std::uint16_t sequence = 0;
  std::int32_t position_counts = 0;
  bool has_velocity = false;  // DLC 8
  std::int16_t velocity = 0;  // in 2^velocity_shift counts/s (the shift of the stream's STREAM_BEGIN)
  bool last = false;          // STREAM_LAST
};

// The stream's state and counters as the axis reports them (firmware::axis::StreamState, StreamCounters).
struct StreamStatus {
  std::uint8_t state = 0;
  std::uint16_t accepted = 0;
  std::uint8_t underruns = 0, gaps = 0, late = 0, overruns = 0, invalid = 0;
};

}  // namespace firmware::protocol
