// A CAN bus as the firmware sees it: non-blocking send and receive of classic CAN 2.0 frames (with room for CAN FD),
// receive filters, and the controller's bus state. Backends: hal::socketcan::SocketCanBus (Linux raw sockets),
// sim_hal::LoopbackBus (in process, for tests), hal::stm32::BxCan (the MCU's controllers). Every call is bounded
// and never blocks: the firmware polls the bus between ticks or in bounded steps, never inside the control law.
//
// Contexts (docs/architecture.md "Contexts"). On the MCU the tick runs in a timer interrupt that preempts the main
// loop anywhere, so each call says from where it may be made:
//   send()          interrupt-safe: the tick (status frames, the drive's SYNC and RPDO) and the main loop (replies)
//                   may both send on one bus, the tick preempting a send of the main loop. A backend must make
//                   that safe WITHOUT masking the tick's interrupt (bxCAN: a software queue per context, emptied
//                   into the mailboxes by the transmit interrupt; SocketCAN: write(2) is atomic per frame).
//   receive()       one context per bus, never two: the main loop on the protocol bus, the tick on the drive's bus.
//   set_filters()   the context that receives, before receiving starts or between two receive() calls (bxCAN
//                   takes the filters into filter-init mode; SocketCAN calls setsockopt).
//   bus_state(), counters()   any context: reads of the controller's state (a snapshot; counters may be one frame
//                   apart from each other).
// sim_hal::LoopbackBus is for single-threaded tests and simulations: every call from one thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace hal {

struct CanFrame {
  static constexpr std::size_t kMaxClassicData = 8;
  static constexpr std::size_t kMaxFdData = 64;
  static constexpr std::uint32_t kStandardIdMask = 0x7FFU;
  static constexpr std::uint32_t kExtendedIdMask = 0x1FFFFFFFU;
  // flags
  static constexpr std::uint8_t kExtended = 1U << 0;  // 29-bit identifier
  static constexpr std::uint8_t kRemote = 1U << 1;    // remote transmission request (no data)
  static constexpr std::uint8_t kFd = 1U << 2;        // CAN FD frame (len up to 64)

  std::uint32_t id = 0;  // 11-bit unless kExtended
  std::uint8_t len = 0;  // data length in bytes: 0..8 classic, up to 64 with kFd
  std::uint8_t flags = 0;
  // Receive time from the backend (SocketCAN: the kernel's timestamp, CLOCK_REALTIME), in ns; 0 when unknown.
  std::uint64_t timestamp_ns = 0;
  std::array<std::uint8_t, kMaxFdData> data{};
};

// The controller's error state (ISO 11898-1 fault confinement), as reported by the backend's error frames.
enum class BusState : std::uint8_t {
  error_active = 0,   // normal
  error_warning = 1,  // an error counter reached 96 (still error active on the wire)
  error_passive = 2,  // an error counter reached 128: may only send passive error flags
  bus_off = 3,        // transmit error counter above 255: the controller takes no part in the bus until restarted
};

enum class CanStatus : std::uint8_t {
  ok = 0,
  would_block = 1,    // receive: nothing pending; send: the transmit queue is full (frame not sent)
  bus_off = 2,        // send refused: the controller is bus-off
  invalid_frame = 3,  // send refused: id or length out of range for the frame's flags
  io_error = 4,       // the backend failed (see its own error text); the frame was not sent / nothing received
};

// An acceptance filter: a frame is accepted when (frame.id & mask) == (id & mask) and its kExtended flag matches
// `extended`; data and remote frames alike. With several filters a frame is accepted when any one accepts it. No
// filters means accept everything.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  bool extended = false;
};

struct CanCounters {
  std::uint32_t rx_frames = 0;
  std::uint32_t tx_frames = 0;
  std::uint32_t rx_dropped = 0;  // frames lost because a receive queue was full (where the backend can tell)
  std::uint32_t tx_would_block = 0;
  std::uint32_t error_frames = 0;  // error frames seen (SocketCAN CAN_ERR_FLAG)
  // The controller's last reported error counters (SocketCAN: CAN_ERR_CNT error frames); 0 until one is reported.
  std::uint8_t tx_error_count = 0;
  std::uint8_t rx_error_count = 0;
};

class CanBus {
 public:
  CanBus() = default;
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;

  // Queues one frame for transmission; never waits.
  virtual CanStatus send(const CanFrame& frame) noexcept = 0;
  // Takes one received data frame if one is pending (would_block otherwise); never waits. Error frames are consumed
  // by the backend and turned into bus_state(), not returned here.
  virtual CanStatus receive(CanFrame& frame) noexcept = 0;
  // Replaces the acceptance filters (at most kMaxFilters; more is refused with invalid_frame and changes nothing).
  static constexpr std::size_t kMaxFilters = 16;
  virtual CanStatus set_filters(const CanFilter* filters, std::size_t count) noexcept = 0;
  [[nodiscard]] virtual BusState bus_state() const noexcept = 0;
  [[nodiscard]] virtual CanCounters counters() const noexcept = 0;

 protected:
  ~CanBus() = default;
};

const char* to_string(BusState s) noexcept;
const char* to_string(CanStatus s) noexcept;

// True when the frame's id and length are valid for its flags (11/29-bit id; 0..8 bytes classic, FD lengths
// 0..8, 12, 16, 20, 24, 32, 48, 64). A kRemote frame carries no data: its len (0..8) is the requested length, as on
// the wire (cansend's "123#R8"); kRemote with kFd is invalid (CAN FD has no remote frames).
bool is_valid(const CanFrame& frame) noexcept;
// Filter match as documented on CanFilter (no filters: true).
bool accepts(const CanFilter* filters, std::size_t count, const CanFrame& frame) noexcept;

}  // namespace hal
