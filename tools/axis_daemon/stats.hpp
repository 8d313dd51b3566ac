// axisd's run statistics: tick timing and the setpoint-to-first-tick latency of MOVE frames. Storage is reserved
// before the loop starts: recording never allocates.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "firmware/node/axis_node.hpp"
#include "hal/can.hpp"
#include "json_out.hpp"
#include "tick_invariants.hpp"

namespace axisd {

class Stats {
 public:
  static constexpr std::size_t kMaxSamples = 1'000'000;
  Stats() {
    latency_ns_.reserve(kMaxSamples);
    lateness_ns_.reserve(kMaxSamples);
  }

  void tick(std::int64_t lateness_ns, std::int64_t period_ns) noexcept {
    ticks_++;
    if (lateness_ns_.size() < kMaxSamples) lateness_ns_.push_back(lateness_ns);
    if (lateness_ns > max_lateness_ns_) max_lateness_ns_ = lateness_ns;
    sum_lateness_ns_ += static_cast<double>(lateness_ns);
    if (lateness_ns > period_ns) late_ticks_++;
  }
  void resynced() noexcept { resyncs_++; }
  // A period's work (frames, tick, replies) ended after the next period's deadline.
  void overrun() noexcept { overruns_++; }
  // A period's frame handling reached its bound (frames or time) with frames possibly left in the queue.
  void budget_used_up() noexcept { budget_used_up_++; }
  // After each tick: the invariants of docs/testing.md "Soak" (counted, never acted on: the node's own checks act).
  void check(const firmware::node::AxisNode& node) { invariants_.check(node, ticks_ + 1); }
  void move(std::int64_t latency_ns) noexcept {
    if (latency_ns_.size() < kMaxSamples) latency_ns_.push_back(latency_ns);
  }

  // JSON with the figures (docs/performance.md names the fields).
  // `drive` is the drive backend's own object (kind, counters, state). One line (nlohmann-json).
  std::string json(const firmware::node::AxisNode& node, const hal::CanCounters& bus, bool lockstep, double period_s,
                   const tools_common::Json& drive) const;

 private:
  std::uint64_t ticks_ = 0;
  std::uint64_t late_ticks_ = 0;  // started more than one period after their deadline
  std::uint64_t budget_used_up_ = 0;
  std::uint64_t resyncs_ = 0;
  std::uint64_t overruns_ = 0;  // the loop fell behind by more than a period and restarted its schedule
  std::int64_t max_lateness_ns_ = 0;
  double sum_lateness_ns_ = 0.0;
  tools::TickInvariants invariants_;
  std::vector<std::int64_t> latency_ns_;
  std::vector<std::int64_t> lateness_ns_;  // wake-up lateness per tick (the first kMaxSamples ticks)
};

}  // namespace axisd
