// hal::CanBus over a Linux raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to one interface (vcan0, can0, ...).
// Non-blocking throughout: send and receive return would_block instead of waiting, so a runner may call them between
// ticks or in bounded steps; fd() and wait_readable() are for the runner's own poll()/epoll loop, never the tick.
// Error frames are consumed inside receive() and turned into bus_state(). Opening allocates (the error text); the
// calls after it do not.
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "hal/can.hpp"

namespace hal::socketcan {

struct SocketCanOptions {
  bool receive_own = false;      // CAN_RAW_RECV_OWN_MSGS: also receive the frames this socket sent
  bool loopback = true;          // CAN_RAW_LOOPBACK: other sockets on this host see the frames this socket sends
  bool fd_frames = false;        // CAN_RAW_FD_FRAMES: send and receive CAN FD frames (the interface needs MTU 72)
  int receive_buffer_bytes = 0;  // SO_RCVBUF (the kernel doubles it, capped by net.core.rmem_max); 0: default
  // CAN_RAW_ERR_FILTER: the error classes turned into bus_state() (restarts, controller state, bus off).
  can_err_mask_t error_mask = CAN_ERR_CRTL | CAN_ERR_BUSOFF | CAN_ERR_RESTARTED;
};

class SocketCanBus;

struct OpenResult {
  std::unique_ptr<SocketCanBus> bus;  // null when opening failed
  std::string error;                  // what failed and what to do about it (empty on success)
  int error_number = 0;               // the errno behind `error`, 0 on success or for a check of ours
  explicit operator bool() const noexcept { return bus != nullptr; }
};

class SocketCanBus final : public hal::CanBus {
 public:
  // At most this many error frames are consumed by one receive() before it gives up with would_block, so that a
  // storm of error frames cannot make a call unbounded.
  static constexpr int kMaxErrorFramesPerReceive = 8;

  // Opens a raw CAN socket on `iface` and checks that the interface exists, is a CAN interface and is up. Never
  // throws; on failure OpenResult::error says why and how to fix it (no CAN in the kernel, no such interface, down,
  // permissions).
  static OpenResult open(std::string_view iface, const SocketCanOptions& options = {}) noexcept;

  ~SocketCanBus();
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;

  CanStatus send(const CanFrame& frame) noexcept override;
  CanStatus receive(CanFrame& frame) noexcept override;
  CanStatus set_filters(const CanFilter* filters, std::size_t count) noexcept override;
  [[nodiscard]] BusState bus_state() const noexcept override { return state_; }
  [[nodiscard]] CanCounters counters() const noexcept override { return counters_; }

  // The socket, for a poll()/epoll loop outside the tick (readable: a frame or an error frame is pending).
  [[nodiscard]] int fd() const noexcept { return fd_; }
  // Waits until the socket is readable or timeout_ns passes (negative: no limit). For runners, never in the tick.
  // True when readable; false on timeout, signal or error.
  [[nodiscard]] bool wait_readable(std::int64_t timeout_ns) const noexcept;
  [[nodiscard]] const char* iface() const noexcept { return iface_.data(); }
  [[nodiscard]] int ifindex() const noexcept { return ifindex_; }
  // The errno of the last call that returned io_error (ENETDOWN when the interface went down, ...), 0 before.
  [[nodiscard]] int last_error() const noexcept { return last_errno_; }

 private:
  SocketCanBus(int fd, int ifindex, std::string_view iface, const SocketCanOptions& options) noexcept;
  // One recvmsg; ok with a data frame in `frame`, would_block, io_error, or ok with *was_error set.
  CanStatus receive_one(CanFrame& frame, bool& was_error) noexcept;

  int fd_ = -1;
  int ifindex_ = 0;
  std::array<char, 16> iface_{};  // IFNAMSIZ
  SocketCanOptions options_;
  BusState state_ = BusState::error_active;
  CanCounters counters_;
  int last_errno_ = 0;
};

}  // namespace hal::socketcan
