// A fake of hal::CanBus for the firmware's tests (tests/firmware/): N ports on one in-memory bus. A frame sent on one
// port is queued, in order, at every other port whose filters accept it (hal::accepts), stamped with a fake time that
// advances 1 us per frame. Test hooks: a transmit limit (then would_block), a forced bus state (bus_off: sends
// refused, nothing received) and the queue length.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "hal/can.hpp"

namespace fakes {

class FakeBus;

class FakePort final : public hal::CanBus {
 public:
  static constexpr std::size_t kUnlimited = static_cast<std::size_t>(-1);

  inline hal::CanStatus send(const hal::CanFrame& frame) noexcept override;
  hal::CanStatus receive(hal::CanFrame& frame) noexcept override {
    if (queue_.empty()) return hal::CanStatus::would_block;
    frame = queue_.front();
    queue_.pop_front();
    counters_.rx_frames++;
    return hal::CanStatus::ok;
  }
  hal::CanStatus set_filters(const hal::CanFilter* filters, std::size_t count) noexcept override {
    if (count > kMaxFilters) return hal::CanStatus::invalid_frame;
    filters_.assign(filters, filters + count);
    return hal::CanStatus::ok;
  }
  [[nodiscard]] hal::BusState bus_state() const noexcept override { return state_; }
  [[nodiscard]] hal::CanCounters counters() const noexcept override { return counters_; }

  // Accept this many more sends, then answer would_block (a full transmit queue) until raised again.
  void set_tx_limit(std::size_t frames) noexcept { tx_budget_ = frames; }
  // As if the controller had reported this state.
  void force_bus_state(hal::BusState state) noexcept { state_ = state; }
  [[nodiscard]] std::size_t pending() const noexcept { return queue_.size(); }

 private:
  friend class FakeBus;
  FakePort() = default;  // made by FakeBus only
  void deliver(const hal::CanFrame& frame) {
    if (state_ == hal::BusState::bus_off || !hal::accepts(filters_.data(), filters_.size(), frame)) return;
    if (queue_.size() >= capacity_) {  // as a kernel socket queue: the new frame is dropped
      counters_.rx_dropped++;
      return;
    }
    queue_.push_back(frame);
  }

  FakeBus* bus_ = nullptr;
  std::size_t capacity_ = 0;
  std::deque<hal::CanFrame> queue_;
  std::vector<hal::CanFilter> filters_;
  std::size_t tx_budget_ = kUnlimited;
  hal::BusState state_ = hal::BusState::error_active;
  hal::CanCounters counters_;
};

class FakeBus {
 public:
  FakeBus(std::size_t ports, std::size_t queue_capacity) : count_(ports), ports_(new FakePort[ports]) {
    for (std::size_t i = 0; i < ports; ++i) {
      ports_[i].bus_ = this;
      ports_[i].capacity_ = queue_capacity;
    }
  }
  FakeBus(const FakeBus&) = delete;
  FakeBus& operator=(const FakeBus&) = delete;

  FakePort& port(std::size_t i) noexcept { return ports_[i]; }

 private:
  friend class FakePort;
  void transmit(const FakePort& from, hal::CanFrame frame) {
    now_ns_ += 1000;
    frame.timestamp_ns = now_ns_;
    for (std::size_t i = 0; i < count_; ++i) {
      if (&ports_[i] != &from) ports_[i].deliver(frame);
    }
  }

  std::size_t count_;
  std::unique_ptr<FakePort[]> ports_;
  std::uint64_t now_ns_ = 0;
};

hal::CanStatus FakePort::send(const hal::CanFrame& frame) noexcept {
  if (!hal::is_valid(frame) || (frame.flags & hal::CanFrame::kFd) != 0) return hal::CanStatus::invalid_frame;
  if (state_ == hal::BusState::bus_off) return hal::CanStatus::bus_off;
  if (tx_budget_ == 0) {
    counters_.tx_would_block++;
    return hal::CanStatus::would_block;
  }
  if (tx_budget_ != kUnlimited) tx_budget_--;
  counters_.tx_frames++;
  bus_->transmit(*this, frame);
  return hal::CanStatus::ok;
}

}  // namespace fakes
