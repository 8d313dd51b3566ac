// The two contexts of the axis controller and what passes between them (docs/architecture.md "Contexts"):
//   the tick      a 1 kHz timer interrupt on the MCU (the runner's loop on a host): it never waits and is never
//                 preempted by the main loop;
//   the main loop frame handling and parameter writes (the stability certificate), preempted by the tick anywhere.
// Nothing the tick reads is written in place by the main loop: a configuration is prepared in a buffer the tick does
// not read and taken over at the start of a tick (LatestValue, one index exchange), and commands pass through a
// single-producer single-consumer queue (SpscQueue). Both are lock-free, never mask interrupts and are bounded:
// std::atomic of 8 and 32 bits, LDREX/STREX on the Cortex-M4.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

namespace firmware::handoff {

// Where the main loop's side of a hand-off may be preempted, for the test that runs a tick at every such point
// (tests/firmware/test_handoff.cpp). Production code never sets the hook: it costs one load and a branch, in the
// main loop only.
enum class Point : std::uint8_t {
  before_prepare = 0,  // a parameter write: the frame decoded, nothing written yet
  prepared,            // the new configuration written into the spare buffer, not yet published
  published,           // the configuration published, its marker not yet queued
  command_written,     // a command written into its queue slot, not yet visible to the tick
  command_queued,      // the command visible to the tick, the reply not yet sent
  replied,             // the reply sent
};
inline constexpr int kPoints = 6;
using PreemptionHook = void (*)(Point p, void* context);
void set_preemption_hook(PreemptionHook hook, void* context) noexcept;
void preemption_point(Point p) noexcept;

// The latest of a series of values, written by one context and read by the other: a triple buffer. The writer
// fills write_buffer() and publish()es it; the reader's take() returns the newest value published since its last
// take() (nullptr when none), which stays valid and unchanged until its next take(). Neither side ever waits, and
// the reader never sees a half-written value: the buffers change hands by one atomic exchange of an index.
template <typename T>
class LatestValue {
 public:
  // Writer side.
  T& write_buffer() noexcept { return buffers_[write_]; }
  void publish() noexcept {
    const std::uint8_t old = ready_.exchange(static_cast<std::uint8_t>(write_ | kFresh), std::memory_order_acq_rel);
    write_ = old & kIndex;
  }
  // Reader side.
  const T* take() noexcept {
    if ((ready_.load(std::memory_order_acquire) & kFresh) == 0) return nullptr;
    const std::uint8_t old = ready_.exchange(read_, std::memory_order_acq_rel);  // ours back, not fresh
    read_ = old & kIndex;
    return &buffers_[read_];
  }
  [[nodiscard]] bool fresh() const noexcept { return (ready_.load(std::memory_order_acquire) & kFresh) != 0; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;
  std::array<T, 3> buffers_{};
  std::uint8_t write_ = 0;              // the writer's buffer
  std::atomic<std::uint8_t> ready_{1};  // the buffer between them, and whether it holds an untaken value
  std::uint8_t read_ = 2;               // the reader's buffer
  static_assert(std::atomic<std::uint8_t>::is_always_lock_free);
};

// A bounded FIFO from one producer context to one consumer context. push() refuses (false) when full, pop() when
// empty; neither waits. Capacity N - 1 is not lost: the indices run freely and N must be a power of two.
template <typename T, std::size_t N>
class SpscQueue {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "N must be a power of two");
  static_assert(std::atomic<std::uint32_t>::is_always_lock_free);

 public:
  static constexpr std::size_t kCapacity = N;
  // Producer side: the slot is written first, then made visible by the release store of the head.
  bool push(const T& v) noexcept {
    const std::uint32_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= N) return false;
    slots_[h & (N - 1)] = v;
    preemption_point(Point::command_written);
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  [[nodiscard]] std::size_t free_slots() const noexcept {
    return N - (head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_acquire));
  }
  // Consumer side.
  bool pop(T& out) noexcept {
    const std::uint32_t t = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == t) return false;
    out = slots_[t & (N - 1)];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  [[nodiscard]] bool empty() const noexcept {
    return head_.load(std::memory_order_acquire) == tail_.load(std::memory_order_acquire);
  }

 private:
  std::array<T, N> slots_{};
  std::atomic<std::uint32_t> head_{0};  // written by the producer only
  std::atomic<std::uint32_t> tail_{0};  // written by the consumer only
};

}  // namespace firmware::handoff
