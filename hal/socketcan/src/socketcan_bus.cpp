// SocketCanBus's I/O: one send or recvmsg per frame, MSG_DONTWAIT, no allocation.
#include "hal/socketcan/socketcan_bus.hpp"

#include <linux/can/raw.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "hal/socketcan/error_frame.hpp"

namespace hal::socketcan {
namespace {

bool is_transient(int err) { return err == EAGAIN || err == EWOULDBLOCK || err == EINTR; }

// A filter whose id has bits that its mask keeps but the id range cannot hold matches no frame (hal::accepts); the
// kernel, which sees only the masked range, gets an entry that matches nothing: inverted, with an empty mask.
struct can_filter to_kernel(const CanFilter& f) noexcept {
  const std::uint32_t range = f.extended ? CAN_EFF_MASK : CAN_SFF_MASK;
  if ((f.id & f.mask & ~range) != 0) return {CAN_INV_FILTER, 0};
  // CAN_EFF_FLAG in the mask makes the frame format part of the match; CAN_RTR_FLAG stays out of it, so data and
  // remote frames pass alike, as hal::CanFilter documents.
  struct can_filter k {};
  k.can_id = (f.id & range) | (f.extended ? CAN_EFF_FLAG : 0U);
  k.can_mask = (f.mask & range) | CAN_EFF_FLAG;
  return k;
}

}  // namespace

SocketCanBus::SocketCanBus(int fd, int ifindex, std::string_view iface, const SocketCanOptions& options) noexcept
    : fd_(fd), ifindex_(ifindex), options_(options) {
  const std::size_t n = iface.size() < iface_.size() ? iface.size() : iface_.size() - 1;
  std::memcpy(iface_.data(), iface.data(), n);
}

SocketCanBus::~SocketCanBus() {
  if (fd_ >= 0) ::close(fd_);
}

CanStatus SocketCanBus::send(const CanFrame& frame) noexcept {
  const bool fd_frame = (frame.flags & CanFrame::kFd) != 0;
  if (!is_valid(frame) || (fd_frame && !options_.fd_frames)) return CanStatus::invalid_frame;
  if (state_ == BusState::bus_off) return CanStatus::bus_off;

  struct canfd_frame raw {};  // a can_frame is its first CAN_MTU bytes
  raw.can_id = frame.id;
  if ((frame.flags & CanFrame::kExtended) != 0) raw.can_id |= CAN_EFF_FLAG;
  raw.len = frame.len;
  if ((frame.flags & CanFrame::kRemote) != 0) {
    raw.can_id |= CAN_RTR_FLAG;
  } else {
    std::memcpy(raw.data, frame.data.data(), frame.len);
  }
  const std::size_t size = fd_frame ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::send(fd_, &raw, size, MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(size)) {
    ++counters_.tx_frames;
    return CanStatus::ok;
  }
  const int err = n < 0 ? errno : EIO;
  // ENOBUFS: the interface's transmit queue (qdisc) is full; like EAGAIN, the frame was not sent and may be retried.
  if (is_transient(err) || err == ENOBUFS) {
    ++counters_.tx_would_block;
    return CanStatus::would_block;
  }
  last_errno_ = err;
  return CanStatus::io_error;
}

CanStatus SocketCanBus::receive_one(CanFrame& frame, bool& was_error) noexcept {
  was_error = false;
  struct canfd_frame raw {};
  struct iovec iov {
    &raw, sizeof raw
  };
  alignas(struct cmsghdr) char control[CMSG_SPACE(sizeof(struct timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
  struct msghdr msg {};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  if (n < 0) {
    const int err = errno;
    if (is_transient(err)) return CanStatus::would_block;
    last_errno_ = err;  // e.g. ENETDOWN once when the interface goes down
    return CanStatus::io_error;
  }
  if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) {
    last_errno_ = EPROTO;
    return CanStatus::io_error;
  }

  std::uint64_t timestamp_ns = 0;
  for (struct cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SCM_TIMESTAMPNS) {
      struct timespec ts {};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      timestamp_ns = static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ULL + static_cast<std::uint64_t>(ts.tv_nsec);
    } else if (c->cmsg_type == SO_RXQ_OVFL) {
      // The kernel's count of frames this socket dropped for a full receive queue, since it was opened.
      std::memcpy(&counters_.rx_dropped, CMSG_DATA(c), sizeof counters_.rx_dropped);
    }
  }

  if ((raw.can_id & CAN_ERR_FLAG) != 0) {
    struct can_frame err {};
    std::memcpy(&err, &raw, sizeof err);
    was_error = true;
    ++counters_.error_frames;
    state_ = next_bus_state(state_, err);
    error_counts(err, counters_.tx_error_count, counters_.rx_error_count);
    return CanStatus::ok;
  }

  frame = CanFrame{};
  const bool extended = (raw.can_id & CAN_EFF_FLAG) != 0;
  frame.id = raw.can_id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  if (extended) frame.flags |= CanFrame::kExtended;
  const bool fd_frame = n == static_cast<ssize_t>(CANFD_MTU);
  const std::uint8_t max_len = fd_frame ? CanFrame::kMaxFdData : CanFrame::kMaxClassicData;
  frame.len = raw.len <= max_len ? raw.len : max_len;
  if (fd_frame) {
    frame.flags |= CanFrame::kFd;
  } else if ((raw.can_id & CAN_RTR_FLAG) != 0) {
    frame.flags |= CanFrame::kRemote;
  }
  if ((frame.flags & CanFrame::kRemote) == 0) std::memcpy(frame.data.data(), raw.data, frame.len);
  frame.timestamp_ns = timestamp_ns;
  ++counters_.rx_frames;
  return CanStatus::ok;
}

CanStatus SocketCanBus::receive(CanFrame& frame) noexcept {
  for (int i = 0; i < kMaxErrorFramesPerReceive; ++i) {
    bool was_error = false;
    const CanStatus s = receive_one(frame, was_error);
    if (s != CanStatus::ok || !was_error) return s;
  }
  return CanStatus::would_block;  // more error frames may be pending; the next call goes on with them
}

CanStatus SocketCanBus::set_filters(const CanFilter* filters, std::size_t count) noexcept {
  if (count > kMaxFilters || (count > 0 && filters == nullptr)) return CanStatus::invalid_frame;
  std::array<struct can_filter, kMaxFilters> k{};
  std::size_t n = count;
  if (count == 0) {
    k[0] = {0, 0};  // no filters = accept everything (for the kernel, zero filters would mean receive nothing)
    n = 1;
  }
  for (std::size_t i = 0; i < count; ++i) k[i] = to_kernel(filters[i]);
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, k.data(), static_cast<socklen_t>(n * sizeof k[0])) < 0) {
    last_errno_ = errno;
    return CanStatus::io_error;
  }
  return CanStatus::ok;
}

bool SocketCanBus::wait_readable(std::int64_t timeout_ns) const noexcept {
  struct pollfd p {
    fd_, POLLIN, 0
  };
  struct timespec ts {};
  ts.tv_sec = static_cast<time_t>(timeout_ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(timeout_ns % 1000000000LL);
  const int r = ::ppoll(&p, 1, timeout_ns < 0 ? nullptr : &ts, nullptr);
  return r > 0 && (p.revents & POLLIN) != 0;
}

}  // namespace hal::socketcan
