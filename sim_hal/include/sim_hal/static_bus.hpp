// A two-port in-memory CAN bus with fixed-size queues and no heap, for simulations that run on the target too
// (the CAN path in the emulator image: the node, the CiA 402 master and the simulated drive in one image). A frame
// sent on one port is queued for the other if its filters accept it; a full queue drops it (rx_dropped). Bus state
// always error-active. Single context per port's receive; send may come from either context only where the
// simulation itself is single-threaded (the emulator's main loop and tick never send on the same port at once).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can.hpp"

namespace sim_hal {

template <std::size_t Capacity>
class StaticBus {
 public:
  class Port final : public hal::CanBus {
   public:
    hal::CanStatus send(const hal::CanFrame& f) noexcept override {
      if (!hal::is_valid(f)) return hal::CanStatus::invalid_frame;
      if (peer_->discard_) return hal::CanStatus::ok;  // nothing touched: senders in two contexts stay apart
      counters_.tx_frames++;
      peer_->deliver(f);
      return hal::CanStatus::ok;
    }
    // A port that nobody reads: frames sent to it are dropped without touching any state, so that two contexts may
    // send to it at once (the emulator's busy-main-loop measurement).
    void set_discard(bool on) noexcept { discard_ = on; }
    hal::CanStatus receive(hal::CanFrame& f) noexcept override {
      if (count_ == 0) return hal::CanStatus::would_block;
      f = queue_[head_];
      head_ = (head_ + 1) % Capacity;
      count_--;
      counters_.rx_frames++;
      return hal::CanStatus::ok;
    }
    hal::CanStatus set_filters(const hal::CanFilter* filters, std::size_t count) noexcept override {
      if (count > kMaxFilters) return hal::CanStatus::invalid_frame;
      for (std::size_t i = 0; i < count; ++i) filters_[i] = filters[i];
      filter_count_ = count;
      return hal::CanStatus::ok;
    }
    [[nodiscard]] hal::BusState bus_state() const noexcept override { return hal::BusState::error_active; }
    [[nodiscard]] hal::CanCounters counters() const noexcept override { return counters_; }
    [[nodiscard]] std::size_t pending() const noexcept { return count_; }

   private:
    friend class StaticBus;
    void deliver(const hal::CanFrame& f) noexcept {
      if (!hal::accepts(filters_.data(), filter_count_, f)) return;
      if (count_ == Capacity) {
        counters_.rx_dropped++;
        return;
      }
      queue_[(head_ + count_) % Capacity] = f;
      count_++;
    }
    Port* peer_ = nullptr;
    bool discard_ = false;
    std::array<hal::CanFrame, Capacity> queue_{};
    std::size_t head_ = 0;
    std::size_t count_ = 0;
    std::array<hal::CanFilter, kMaxFilters> filters_{};
    std::size_t filter_count_ = 0;
    hal::CanCounters counters_{};
  };

  StaticBus() noexcept {
    a_.peer_ = &b_;
    b_.peer_ = &a_;
  }
  StaticBus(const StaticBus&) = delete;
  StaticBus& operator=(const StaticBus&) = delete;
  Port& a() noexcept { return a_; }
  Port& b() noexcept { return b_; }

 private:
  Port a_;
  Port b_;
};

}  // namespace sim_hal
