// An in-process CAN bus for unit tests: a fixed number of ports, each a hal::CanBus. A frame sent on one port is
// delivered to every other port whose filters accept it (and to the sender only if that port receives its own
// frames), like SocketCAN's local loopback. Every port has a fixed-capacity receive queue (a full queue drops the
// frame and counts rx_dropped); all memory is taken at construction, nothing allocates afterwards.
// Test hooks: a transmit limit (would_block), a forced bus state (bus_off refuses sends), error counts, fake time.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "hal/can.hpp"

namespace sim_hal {

class LoopbackBus;

class LoopbackPort final : public hal::CanBus {
 public:
  static constexpr std::size_t kUnlimited = static_cast<std::size_t>(-1);

  hal::CanStatus send(const hal::CanFrame& frame) noexcept override;
  hal::CanStatus receive(hal::CanFrame& frame) noexcept override;
  hal::CanStatus set_filters(const hal::CanFilter* filters, std::size_t count) noexcept override;
  [[nodiscard]] hal::BusState bus_state() const noexcept override { return state_; }
  [[nodiscard]] hal::CanCounters counters() const noexcept override { return counters_; }

  // Options, as SocketCanOptions names them.
  void set_receive_own(bool on) noexcept { receive_own_ = on; }
  void set_fd_frames(bool on) noexcept { fd_frames_ = on; }

  // Test hooks.
  // Accept this many more sends, then answer would_block (as a full transmit queue would) until raised again.
  void set_tx_limit(std::size_t frames) noexcept { tx_budget_ = frames; }
  // As if the controller had reported this state (bus_off: send refuses with CanStatus::bus_off).
  void force_bus_state(hal::BusState state) noexcept { state_ = state; }
  // As if `frames` error frames had arrived, the last one carrying these error counters.
  void inject_errors(std::uint32_t frames, std::uint8_t tx_errors, std::uint8_t rx_errors) noexcept;
  [[nodiscard]] std::size_t pending() const noexcept { return count_; }

 private:
  friend class LoopbackBus;
  LoopbackPort() = default;  // made by LoopbackBus only
  void attach(LoopbackBus& bus, hal::CanFrame* queue, std::size_t capacity) noexcept;
  // Queue a delivered frame if this port's filters accept it; a full queue drops it. A bus-off port takes no part in
  // the bus: it receives nothing.
  void deliver(const hal::CanFrame& frame) noexcept;

  LoopbackBus* bus_ = nullptr;
  hal::CanFrame* queue_ = nullptr;  // ring of capacity_, owned by the bus
  std::size_t capacity_ = 0;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  std::array<hal::CanFilter, kMaxFilters> filters_{};
  std::size_t filter_count_ = 0;
  bool receive_own_ = false;
  bool fd_frames_ = false;
  std::size_t tx_budget_ = kUnlimited;
  hal::BusState state_ = hal::BusState::error_active;
  hal::CanCounters counters_;
};

class LoopbackBus {
 public:
  // `ports` ports (at least 1), each with a receive queue of `queue_capacity` frames (at least 1).
  LoopbackBus(std::size_t ports, std::size_t queue_capacity);
  LoopbackBus(const LoopbackBus&) = delete;
  LoopbackBus& operator=(const LoopbackBus&) = delete;

  [[nodiscard]] std::size_t size() const noexcept { return port_count_; }
  LoopbackPort& port(std::size_t i) noexcept { return ports_[i]; }

  // Receive timestamps: every sent frame advances the fake time by the step (default 1 us, 0: only set_time_ns
  // moves it) and is stamped with the advanced time.
  void set_time_ns(std::uint64_t t_ns) noexcept { now_ns_ = t_ns; }
  void set_time_step_ns(std::uint64_t step_ns) noexcept { step_ns_ = step_ns; }
  [[nodiscard]] std::uint64_t time_ns() const noexcept { return now_ns_; }

 private:
  friend class LoopbackPort;
  void transmit(const LoopbackPort& from, const hal::CanFrame& frame) noexcept;

  std::size_t port_count_;
  std::unique_ptr<LoopbackPort[]> ports_;
  std::unique_ptr<hal::CanFrame[]> queues_;
  std::uint64_t now_ns_ = 0;
  std::uint64_t step_ns_ = 1000;
};

}  // namespace sim_hal
