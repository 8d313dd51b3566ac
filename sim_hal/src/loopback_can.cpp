#include "sim_hal/loopback_can.hpp"

namespace sim_hal {

void LoopbackPort::attach(LoopbackBus& bus, hal::CanFrame* queue, std::size_t capacity) noexcept {
  bus_ = &bus;
  queue_ = queue;
  capacity_ = capacity;
}

hal::CanStatus LoopbackPort::send(const hal::CanFrame& frame) noexcept {
  if (!hal::is_valid(frame) || ((frame.flags & hal::CanFrame::kFd) != 0 && !fd_frames_)) {
    return hal::CanStatus::invalid_frame;
  }
  if (state_ == hal::BusState::bus_off) return hal::CanStatus::bus_off;
  if (tx_budget_ == 0) {
    ++counters_.tx_would_block;
    return hal::CanStatus::would_block;
  }
  if (tx_budget_ != kUnlimited) --tx_budget_;
  ++counters_.tx_frames;
  bus_->transmit(*this, frame);
  return hal::CanStatus::ok;
}

hal::CanStatus LoopbackPort::receive(hal::CanFrame& frame) noexcept {
  if (count_ == 0) return hal::CanStatus::would_block;
  frame = queue_[head_];
  head_ = (head_ + 1) % capacity_;
  --count_;
  ++counters_.rx_frames;
  return hal::CanStatus::ok;
}

hal::CanStatus LoopbackPort::set_filters(const hal::CanFilter* filters, std::size_t count) noexcept {
  if (count > kMaxFilters || (count > 0 && filters == nullptr)) return hal::CanStatus::invalid_frame;
  for (std::size_t i = 0; i < count; ++i) filters_[i] = filters[i];
  filter_count_ = count;
  return hal::CanStatus::ok;
}

void LoopbackPort::inject_errors(std::uint32_t frames, std::uint8_t tx_errors, std::uint8_t rx_errors) noexcept {
  counters_.error_frames += frames;
  counters_.tx_error_count = tx_errors;
  counters_.rx_error_count = rx_errors;
}

void LoopbackPort::deliver(const hal::CanFrame& frame) noexcept {
  if (state_ == hal::BusState::bus_off) return;
  // As SocketCAN: a socket without FD frames never sees one.
  if ((frame.flags & hal::CanFrame::kFd) != 0 && !fd_frames_) return;
  if (!hal::accepts(filters_.data(), filter_count_, frame)) return;
  if (count_ == capacity_) {
    ++counters_.rx_dropped;
    return;
  }
  queue_[(head_ + count_) % capacity_] = frame;
  ++count_;
}

LoopbackBus::LoopbackBus(std::size_t ports, std::size_t queue_capacity)
    : port_count_(ports < 1 ? 1 : ports),
      ports_(new LoopbackPort[port_count_]),
      queues_(new hal::CanFrame[port_count_ * (queue_capacity < 1 ? 1 : queue_capacity)]) {
  const std::size_t capacity = queue_capacity < 1 ? 1 : queue_capacity;
  for (std::size_t i = 0; i < port_count_; ++i) ports_[i].attach(*this, &queues_[i * capacity], capacity);
}

void LoopbackBus::transmit(const LoopbackPort& from, const hal::CanFrame& frame) noexcept {
  now_ns_ += step_ns_;
  hal::CanFrame stamped = frame;
  stamped.timestamp_ns = now_ns_;
  for (std::size_t i = 0; i < port_count_; ++i) {
    LoopbackPort& p = ports_[i];
    if (&p == &from && !p.receive_own_) continue;
    p.deliver(stamped);
  }
}

}  // namespace sim_hal
