// The invariants every tick of a node must keep (docs/testing.md "Soak"), checked by the soaks: axis-soak in process
// and axisd's own check after each tick (its stats JSON: invariant_violations, largest_command_N), which the soak over
// vcan0 reads. One definition, so both soaks check the same thing.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "firmware/node/axis_node.hpp"

namespace tools {

struct TickInvariants {
  std::uint64_t violations = 0;
  double largest_command_N = 0.0;
  std::string first_violation;  // "tick N: what" of the first one

  void violate(std::uint64_t tick, const char* what) {
    if (violations++ == 0) first_violation = "tick " + std::to_string(tick) + ": " + what;
  }

  // After a tick: the command finite and within the torque limit, a valid state, no torque while faulted, and the
  // profile's target inside the soft limits while enabled (the node clamps a move and narrows a running one to them).
  void check(const firmware::node::AxisNode& node, std::uint64_t tick) {
    using firmware::axis::AxisState;
    const auto& ax = node.axis();
    const auto& cfg = node.config();
    const float u = ax.telemetry().law.u_c;
    if (!std::isfinite(u) || std::fabs(u) > cfg.axis.torque_limit) violate(tick, "command beyond the torque limit");
    if (std::isfinite(u) && std::fabs(u) > largest_command_N) largest_command_N = std::fabs(u);
    if (static_cast<std::uint8_t>(ax.state()) > static_cast<std::uint8_t>(AxisState::enabling)) {
      violate(tick, "invalid state");
    }
    const std::int32_t target = node.profile().target_counts();
    if (ax.state() == AxisState::enabled &&
        (target < cfg.node.soft_limit_min_counts || target > cfg.node.soft_limit_max_counts)) {
      violate(tick, "profile target outside the soft limits");
    }
    if (ax.state() == AxisState::fault && u != 0.0F) violate(tick, "torque while faulted");
  }
};

}  // namespace tools
