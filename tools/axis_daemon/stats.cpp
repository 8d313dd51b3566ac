#include "stats.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace axisd {
namespace {

double percentile(std::vector<std::int64_t> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(v.size()))) - 1;
  return static_cast<double>(v[std::min(i, v.size() - 1)]);
}

}  // namespace

std::string Stats::json(const firmware::node::AxisNode& node, const hal::CanCounters& bus, bool lockstep,
                        double period_s, const std::string& drive_json) const {
  const auto& c = node.counters();
  const double period_us = period_s * 1e6;
  const double med = percentile(latency_ns_, 50.0) / 1e3;
  const double p99 = percentile(latency_ns_, 99.0) / 1e3;
  const double mx = percentile(latency_ns_, 100.0) / 1e3;
  const double late_p99 = percentile(lateness_ns_, 99.0) / 1e3;
  char buf[2048];
  std::snprintf(buf, sizeof buf,
                "{\"mode\": \"%s\", \"node\": %u, \"ticks\": %llu, \"late_ticks\": %llu, \"resyncs\": %llu, "
                "\"budget_used_up\": %llu, \"overruns\": %llu, \"mean_lateness_us\": %.1f, "
                "\"p99_lateness_us\": %.1f, \"max_lateness_us\": %.1f, "
                "\"moves\": %zu, \"latency_median_us\": %.1f, \"latency_p99_us\": %.1f, \"latency_max_us\": %.1f, "
                "\"latency_median_ticks\": %.2f, \"latency_p99_ticks\": %.2f, "
                "\"frames_handled\": %u, \"errors_sent\": %u, \"errors_suppressed\": %u, \"tx_dropped\": %u, "
                "\"conflicts\": %u, \"timeouts\": %u, \"syncs\": %u, "
                "\"bus_rx_frames\": %u, \"bus_tx_frames\": %u, \"bus_rx_dropped\": %u, \"bus_error_frames\": %u, "
                "\"invariant_violations\": %llu, \"largest_command_N\": %.3f, \"first_violation\": \"%s\", "
                "\"state\": \"%s\", \"fault\": \"%s\", \"position_counts\": %d, \"drive\": %s}\n",
                lockstep ? "lockstep" : "realtime", node.node_id(), static_cast<unsigned long long>(ticks_),
                static_cast<unsigned long long>(late_ticks_), static_cast<unsigned long long>(resyncs_),
                static_cast<unsigned long long>(budget_used_up_), static_cast<unsigned long long>(overruns_),
                ticks_ > 0 ? sum_lateness_ns_ / static_cast<double>(ticks_) / 1e3 : 0.0, late_p99,
                static_cast<double>(max_lateness_ns_) / 1e3, latency_ns_.size(), med, p99, mx, med / period_us,
                p99 / period_us, c.frames_handled, c.errors_sent, c.errors_suppressed, c.tx_dropped, c.conflicts,
                c.timeouts, c.syncs, bus.rx_frames, bus.tx_frames, bus.rx_dropped, bus.error_frames,
                static_cast<unsigned long long>(invariants_.violations), invariants_.largest_command_N,
                invariants_.first_violation.c_str(), firmware::axis::to_string(node.axis().state()),
                firmware::axis::to_string(node.axis().fault()), node.axis().telemetry().position_counts,
                drive_json.c_str());
  return buf;
}

}  // namespace axisd
