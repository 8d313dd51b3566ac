#include "commands.hpp"

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <thread>

#include "firmware/axis/axis.hpp"
#include "track_cmd.hpp"
#include "values.hpp"
#include "xy.hpp"

namespace axisctl {
namespace {

namespace protocol = firmware::protocol;
using protocol::Command;
using protocol::ParamId;
using tools_common::Json;
using tools_common::json_number;
using tools_common::json_text;

constexpr double kVelocityUnit = static_cast<double>(protocol::kMoveVelocityUnit_mps);
constexpr double kAccelUnit = static_cast<double>(protocol::kMoveAccelUnit_mps2);

std::uint8_t node_of(const Invocation& inv) { return static_cast<std::uint8_t>(inv.global.node); }

std::uint8_t node_option(const Invocation& inv, const std::string& name, int fallback) {
  if (!inv.has(name)) return static_cast<std::uint8_t>(fallback);
  const long long n = parse_integer(inv.options.at(name), "--" + name);
  if (n < 1 || n > 63) throw UsageError("--" + name + " must be in 1..63");
  return static_cast<std::uint8_t>(n);
}

double optional_limit(const Invocation& inv, const std::string& name, double unit) {
  if (!inv.has(name)) return 0.0;
  const double v = inv.number(name, 0.0);
  check_move_limit(v, unit, "--" + name);
  return v;
}

std::int32_t target_counts(const Invocation& inv, const std::string& text, double metres_per_count) {
  if (!inv.has("counts")) return metres_to_counts(parse_number(text, "target"), metres_per_count);
  const long long c = parse_integer(text, "target (counts)");
  if (c < std::numeric_limits<std::int32_t>::min() || c > std::numeric_limits<std::int32_t>::max()) {
    throw UsageError("target is outside the 32-bit count range");
  }
  return static_cast<std::int32_t>(c);
}

bool arrived(const StatusPair& p) {
  return (p.status.flags & protocol::kFlagAtTarget) != 0 && (p.status.flags & protocol::kFlagProfileActive) == 0;
}

// Waits until every node is at target; returns their last pairs. Faulted or disabled: exit 5; too long: exit 3.
std::vector<StatusPair> wait_at_target(const Invocation& inv, Client& client, const std::vector<std::uint8_t>& nodes) {
  const double wait_timeout_s = inv.number("wait-timeout", 30.0);
  if (!(wait_timeout_s > 0.0)) throw UsageError("--wait-timeout must be positive");
  // Lock-step: the wait is bus time, counted in the ticks that axisctl's SYNCs advance.
  const double control_rate_hz = inv.global.lockstep ? client.get_float(nodes.front(), ParamId::control_rate_hz) : 0.0;
  const std::int64_t start_ns = now_ns();
  const std::uint64_t start_ticks = client.ticks_advanced();
  for (;;) {
    const auto pairs = client.next_pairs(nodes, static_cast<std::uint16_t>(inv.global.sync_ticks));
    bool all = true;
    for (const auto& p : pairs) {
      const auto state = static_cast<firmware::axis::AxisState>(p.status.state);
      if (state == firmware::axis::AxisState::fault) {
        throw Failure(kExitFaulted, "node " + std::to_string(p.node) +
                                        " faulted while moving: " + fault_name(p.status.fault) + " at " +
                                        std::to_string(p.status.position_counts) + " counts");
      }
      if (state == firmware::axis::AxisState::disabled) {
        throw Failure(kExitFaulted, "node " + std::to_string(p.node) + " was disabled while moving, at " +
                                        std::to_string(p.status.position_counts) + " counts");
      }
      all = all && arrived(p);
    }
    if (all) return pairs;
    const double waited_s = inv.global.lockstep
                                ? static_cast<double>(client.ticks_advanced() - start_ticks) / control_rate_hz
                                : static_cast<double>(now_ns() - start_ns) * 1e-9;
    if (waited_s > wait_timeout_s) {
      std::string where;
      for (const auto& p : pairs) {
        where += " node " + std::to_string(p.node) + " at " + std::to_string(p.status.position_counts) + " counts (" +
                 flag_names(p.status.flags) + ")";
      }
      throw Failure(kExitTimeout, "not at target within --wait-timeout:" + where);
    }
  }
}

int simple(const Invocation& inv, Client& client, Command c, const char* what) {
  const std::uint8_t node = node_of(inv);
  client.command(node, protocol::encode_simple(node, c), what);
  if (inv.global.json) {
    std::printf("%s\n", json_text(Json{{"node", node}, {"command", what}, {"ok", true}}).c_str());
  } else {
    std::printf("node %u: %s acknowledged\n", node, what);
  }
  return kExitOk;
}

int move(const Invocation& inv, Client& client) {
  const std::uint8_t node = node_of(inv);
  const double velocity = optional_limit(inv, "velocity", kVelocityUnit);
  const double accel = optional_limit(inv, "accel", kAccelUnit);
  const double mpc = client.get_float(node, ParamId::metres_per_count);
  const std::int32_t target = target_counts(inv, inv.positional[0], mpc);
  client.command(node, protocol::encode_move(node, target, static_cast<float>(velocity), static_cast<float>(accel)),
                 "move");
  const bool wait = inv.has("wait");
  std::vector<StatusPair> final_pairs;
  if (wait) final_pairs = wait_at_target(inv, client, {node});
  if (inv.global.json) {
    Json j{{"node", node},
           {"target_counts", target},
           {"target_m", json_number(counts_to_metres(target, mpc))},
           {"velocity_mps", velocity > 0 ? json_number(velocity) : Json(nullptr)},
           {"acceleration_mps2", accel > 0 ? json_number(accel) : Json(nullptr)}};
    if (wait) j["status"] = status_object(final_pairs.front(), mpc);
    std::printf("%s\n", json_text(j).c_str());
  } else {
    std::printf("node %u: moving to %" PRId32 " counts (%.9g m)\n", node, target, counts_to_metres(target, mpc));
    if (wait) {
      const auto& s = final_pairs.front().status;
      std::printf("node %u: at target, position %" PRId32 " counts (%.9g m)\n", node, s.position_counts,
                  counts_to_metres(s.position_counts, mpc));
    }
  }
  return kExitOk;
}

int xy_move(const Invocation& inv, Client& client) {
  const std::uint8_t xn = node_option(inv, "x-node", 1);
  const std::uint8_t yn = node_option(inv, "y-node", 2);
  if (xn == yn) throw UsageError("--x-node and --y-node must differ");
  const double user_v = optional_limit(inv, "velocity", kVelocityUnit);
  const double user_a = optional_limit(inv, "accel", kAccelUnit);
  const double mpc_x = client.get_float(xn, ParamId::metres_per_count);
  const double mpc_y = client.get_float(yn, ParamId::metres_per_count);
  const std::int32_t tx = target_counts(inv, inv.positional[0], mpc_x);
  const std::int32_t ty = target_counts(inv, inv.positional[1], mpc_y);
  double v = user_v;
  double a = user_a;
  if (v == 0.0) {
    v = combined_limit(client.get_float(xn, ParamId::profile_velocity_mps),
                       client.get_float(yn, ParamId::profile_velocity_mps));
  }
  if (a == 0.0) {
    a = combined_limit(client.get_float(xn, ParamId::profile_acceleration_mps2),
                       client.get_float(yn, ParamId::profile_acceleration_mps2));
  }
  // Within what a MOVE frame carries, so that neither axis's limit saturates alone.
  v = std::fmin(v, 65535.0 * kVelocityUnit);
  a = std::fmin(a, 65535.0 * kAccelUnit);
  const auto now = client.next_pairs({xn, yn}, 1);
  const std::int32_t px = now[0].status.position_counts;
  const std::int32_t py = now[1].status.position_counts;
  const XyPlan plan = plan_xy(counts_to_metres(static_cast<std::int64_t>(tx) - px, mpc_x),
                              counts_to_metres(static_cast<std::int64_t>(ty) - py, mpc_y), v, a);
  std::vector<Client::Request> moves;
  const auto add = [&](std::uint8_t node, std::int32_t target, const AxisMove& m) {
    if (!m.moves) return;
    const auto vf = static_cast<float>(move_field(m.max_velocity_mps, kVelocityUnit) * kVelocityUnit);
    const auto af = static_cast<float>(move_field(m.max_acceleration_mps2, kAccelUnit) * kAccelUnit);
    moves.push_back({node, protocol::encode_move(node, target, vf, af), "move"});
  };
  add(xn, tx, plan.x);
  add(yn, ty, plan.y);
  if (!moves.empty()) client.command_all(moves);
  const bool wait = inv.has("wait");
  std::vector<StatusPair> final_pairs;
  if (wait) final_pairs = wait_at_target(inv, client, {xn, yn});
  if (inv.global.json) {
    const auto axis = [&](std::uint8_t node, std::int32_t from, std::int32_t to, const AxisMove& m, double mpc,
                          int index) {
      Json j{{"node", node},
             {"from_counts", from},
             {"target_counts", to},
             {"distance_m", json_number(m.distance_m)},
             {"moves", m.moves},
             {"velocity_mps", json_number(m.max_velocity_mps)},
             {"acceleration_mps2", json_number(m.max_acceleration_mps2)}};
      if (wait) j["status"] = status_object(final_pairs[static_cast<std::size_t>(index)], mpc);
      return j;
    };
    const Json j{{"path_m", json_number(plan.path_m)},
                 {"velocity_mps", json_number(v)},
                 {"acceleration_mps2", json_number(a)},
                 {"x", axis(xn, px, tx, plan.x, mpc_x, 0)},
                 {"y", axis(yn, py, ty, plan.y, mpc_y, 1)}};
    std::printf("%s\n", json_text(j).c_str());
  } else {
    std::printf("path %.9g m, limits %g m/s, %g m/s^2 (0: unlimited)\n", plan.path_m, v, a);
    const auto line = [&](const char* name, std::uint8_t node, std::int32_t from, std::int32_t to, const AxisMove& m) {
      if (!m.moves) {
        std::printf("%s node %u: stays at %" PRId32 " counts\n", name, node, from);
      } else {
        std::printf("%s node %u: %" PRId32 " -> %" PRId32 " counts, %.9g m/s, %.9g m/s^2\n", name, node, from, to,
                    m.max_velocity_mps, m.max_acceleration_mps2);
      }
    };
    line("x", xn, px, tx, plan.x);
    line("y", yn, py, ty, plan.y);
    if (wait) {
      std::printf("at target: x %" PRId32 " counts, y %" PRId32 " counts\n", final_pairs[0].status.position_counts,
                  final_pairs[1].status.position_counts);
    }
  }
  return kExitOk;
}

Json param_json(const protocol::ParamInfo& info, protocol::ParamValue v) {
  Json j{{"id", static_cast<int>(info.id)},
         {"name", info.name},
         {"type", info.type == protocol::ParamType::f32 ? "f32" : "i32"},
         {"unit", info.unit},
         {"read_only", info.read_only},
         {"value", param_value_json(info, v)}};
  if (const std::string name = param_value_name(info, v); !name.empty()) j["value_name"] = name;
  return j;
}

void print_param(const Invocation& inv, const protocol::ParamInfo& info, protocol::ParamValue v) {
  if (inv.global.json) {
    std::printf("%s\n", json_text(param_json(info, v)).c_str());
  } else {
    // An enumerated value carries its name instead of a unit ("compensator = 4 (proposed-sampled)").
    const bool named = !param_value_name(info, v).empty();
    const bool unit = info.unit[0] != '\0' && !named;
    std::printf("%s = %s%s%s\n", info.name, format_param_value(info, v).c_str(), unit ? " " : "",
                unit ? info.unit : "");
  }
}

int get(const Invocation& inv, Client& client) {
  const ParamRef ref = parse_param_ref(inv.positional[0]);
  const protocol::ParamValue v = client.get_param(node_of(inv), ref.raw_id);
  if (ref.info != nullptr) {
    print_param(inv, *ref.info, v);
  } else if (inv.global.json) {
    std::printf("%s\n", json_text(Json{{"id", ref.raw_id}, {"bits", v.bits}}).c_str());
  } else {
    std::printf("parameter %u = 0x%08" PRIx32 " (not in axisctl's table)\n", ref.raw_id, v.bits);
  }
  return kExitOk;
}

int set(const Invocation& inv, Client& client) {
  const ParamRef ref = parse_param_ref(inv.positional[0]);
  if (ref.info == nullptr) throw UsageError("parameter id " + std::to_string(ref.raw_id) + " is not in the table");
  const protocol::ParamValue v = parse_param_value(*ref.info, inv.positional[1]);
  print_param(inv, *ref.info, client.set_param(node_of(inv), ref.info->id, v));
  return kExitOk;
}

int params(const Invocation& inv, Client& client) {
  std::size_t count = 0;
  const protocol::ParamInfo* table = protocol::param_table(count);
  Json all = Json::object();
  if (!inv.global.json) std::printf("%-3s %-26s %-3s %-22s %-7s %s\n", "id", "name", "typ", "value", "unit", "");
  for (std::size_t i = 0; i < count; ++i) {
    const auto& info = table[i];
    const protocol::ParamValue v = client.get_param(node_of(inv), static_cast<std::uint8_t>(info.id));
    if (inv.global.json) {
      all[info.name] = param_json(info, v);
    } else {
      std::printf("%-3d %-26s %-3s %-22s %-7s %s\n", static_cast<int>(info.id), info.name,
                  info.type == protocol::ParamType::f32 ? "f32" : "i32", format_param_value(info, v).c_str(), info.unit,
                  info.read_only ? "read-only" : "");
    }
  }
  if (inv.global.json) std::printf("%s\n", json_text(Json{{"node", inv.global.node}, {"params", all}}).c_str());
  return kExitOk;
}

int status(const Invocation& inv, Client& client) {
  const std::uint8_t node = node_of(inv);
  const double mpc = client.get_float(node, ParamId::metres_per_count);
  const StatusPair p = client.next_pairs({node}, 1).front();
  std::fputs(inv.global.json ? (status_json(p, mpc) + "\n").c_str() : status_text(p, mpc).c_str(), stdout);
  return kExitOk;
}

std::vector<std::uint8_t> stream_nodes(const Invocation& inv) {
  if (!inv.has("nodes")) return {node_of(inv)};
  std::vector<std::uint8_t> nodes;
  std::set<long long> seen;
  const std::string& list = inv.options.at("nodes");
  std::size_t at = 0;
  while (at <= list.size()) {
    const std::size_t comma = std::min(list.find(',', at), list.size());
    const long long n = parse_integer(list.substr(at, comma - at), "--nodes");
    if (n < 1 || n > 63) throw UsageError("--nodes: a node is in 1..63");
    if (!seen.insert(n).second) throw UsageError("--nodes: node " + std::to_string(n) + " twice");
    nodes.push_back(static_cast<std::uint8_t>(n));
    at = comma + 1;
  }
  return nodes;
}

int stream(const Invocation& inv, Client& client) {
  const auto nodes = stream_nodes(inv);
  long long count = -1;
  if (inv.has("count")) {
    count = parse_integer(inv.options.at("count"), "--count");
    if (count < 1) throw UsageError("--count must be at least 1");
  }
  const double duration_s = inv.number("duration", 0.0);
  if (duration_s < 0.0) throw UsageError("--duration must not be negative");
  std::map<std::uint8_t, double> mpc;
  for (auto n : nodes) mpc[n] = client.get_float(n, ParamId::metres_per_count);
  const double control_rate_hz = inv.global.lockstep ? client.get_float(nodes.front(), ParamId::control_rate_hz) : 0.0;
  std::printf("%s\n", csv_header().c_str());
  std::fflush(stdout);
  const std::int64_t start_ns = now_ns();
  const std::uint64_t start_ticks = client.ticks_advanced();
  long long rows = 0;
  for (;;) {
    const auto pairs = client.next_pairs(nodes, static_cast<std::uint16_t>(inv.global.sync_ticks));
    const double t = static_cast<double>(now_ns() - start_ns) * 1e-9;
    for (const auto& p : pairs) {
      std::printf("%s\n", csv_row(p, mpc[p.node], t).c_str());
      if (count > 0 && ++rows >= count) break;
    }
    std::fflush(stdout);
    if (count > 0 && rows >= count) return kExitOk;
    const double elapsed_s =
        inv.global.lockstep ? static_cast<double>(client.ticks_advanced() - start_ticks) / control_rate_hz : t;
    if (duration_s > 0.0 && elapsed_s >= duration_s) return kExitOk;
  }
}

int heartbeat(const Invocation& inv, Client& client) {
  const std::uint8_t node = node_of(inv);
  const double rate_hz = inv.number("rate", 10.0);
  if (!(rate_hz > 0.0) || rate_hz > 10000.0) throw UsageError("--rate must be in (0, 10000] Hz");
  const double duration_s = inv.number("duration", 10.0);
  if (duration_s < 0.0) throw UsageError("--duration must not be negative");
  const auto beats = static_cast<long long>(std::llround(duration_s * rate_hz));
  const hal::CanFrame hb = protocol::encode_simple(node, Command::host_heartbeat);
  client.ensure_protocol_version(node);  // heartbeats are never answered: ask before the first one
  if (inv.global.lockstep) {
    const double control_rate_hz = client.get_float(node, ParamId::control_rate_hz);
    const double ticks = std::nearbyint(control_rate_hz / rate_hz);
    const auto per_beat = static_cast<std::uint16_t>(std::clamp(ticks, 1.0, 65535.0));
    for (long long i = 0; duration_s == 0.0 || i < beats; ++i) {
      client.send(hb);
      (void)client.next_pairs({node}, per_beat);
    }
    return kExitOk;
  }
  const auto period = std::chrono::nanoseconds(static_cast<std::int64_t>(std::llround(1e9 / rate_hz)));
  auto next = std::chrono::steady_clock::now();
  for (long long i = 0; duration_s == 0.0 || i < beats; ++i) {
    client.send(hb);
    next += period;
    std::this_thread::sleep_until(next);
  }
  return kExitOk;
}

}  // namespace

int run_command(const Invocation& inv, Client& client) {
  const std::string name = inv.command->name;
  if (name == "enable") return simple(inv, client, Command::enable, "enable");
  if (name == "disable") return simple(inv, client, Command::disable, "disable");
  if (name == "clear-fault") return simple(inv, client, Command::clear_fault, "clear_fault");
  if (name == "move") return move(inv, client);
  if (name == "xy-move") return xy_move(inv, client);
  if (name == "get") return get(inv, client);
  if (name == "set") return set(inv, client);
  if (name == "params") return params(inv, client);
  if (name == "status") return status(inv, client);
  if (name == "stream") return stream(inv, client);
  if (name == "heartbeat") return heartbeat(inv, client);
  if (name == "track") return track(inv, client);
  throw UsageError("unknown command " + name);
}

}  // namespace axisctl
