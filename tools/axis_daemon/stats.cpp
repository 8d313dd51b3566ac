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
                        double period_s, const tools_common::Json& drive) const {
  const auto& c = node.counters();
  const double period_us = period_s * 1e6;
  const double med = percentile(latency_ns_, 50.0) / 1e3;
  const double p99 = percentile(latency_ns_, 99.0) / 1e3;
  const double mx = percentile(latency_ns_, 100.0) / 1e3;
  const double late_p99 = percentile(lateness_ns_, 99.0) / 1e3;
  using tools_common::json_number;
  tools_common::Json j;
  j["mode"] = lockstep ? "lockstep" : "realtime";
  j["node"] = node.node_id();
  j["ticks"] = ticks_;
  j["late_ticks"] = late_ticks_;
  j["resyncs"] = resyncs_;
  j["budget_used_up"] = budget_used_up_;
  j["overruns"] = overruns_;
  j["mean_lateness_us"] = json_number(ticks_ > 0 ? sum_lateness_ns_ / static_cast<double>(ticks_) / 1e3 : 0.0, 6);
  j["p99_lateness_us"] = json_number(late_p99, 6);
  j["max_lateness_us"] = json_number(static_cast<double>(max_lateness_ns_) / 1e3, 6);
  j["moves"] = latency_ns_.size();
  j["latency_median_us"] = json_number(med, 6);
  j["latency_p99_us"] = json_number(p99, 6);
  j["latency_max_us"] = json_number(mx, 6);
  j["latency_median_ticks"] = json_number(med / period_us, 4);
  j["latency_p99_ticks"] = json_number(p99 / period_us, 4);
  j["frames_handled"] = c.frames_handled;
  j["errors_sent"] = c.errors_sent;
  j["errors_suppressed"] = c.errors_suppressed;
  j["tx_dropped"] = c.tx_dropped;
  j["conflicts"] = c.conflicts;
  j["timeouts"] = c.timeouts;
  j["syncs"] = c.syncs;
  j["bus_rx_frames"] = bus.rx_frames;
  j["bus_tx_frames"] = bus.tx_frames;
  j["bus_rx_dropped"] = bus.rx_dropped;
  j["bus_error_frames"] = bus.error_frames;
  j["invariant_violations"] = invariants_.violations;
  j["largest_command_N"] = json_number(invariants_.largest_command_N, 6);
  j["first_violation"] = invariants_.first_violation;
  j["state"] = firmware::axis::to_string(node.axis().state());
  j["fault"] = firmware::axis::to_string(node.axis().fault());
  j["position_counts"] = node.axis().telemetry().position_counts;
  j["drive"] = drive;
  return tools_common::json_text(j) + "\n";
}

}  // namespace axisd
