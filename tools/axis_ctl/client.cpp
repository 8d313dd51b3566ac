#include "client.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>

#include "values.hpp"

namespace axisctl {
namespace {

namespace protocol = firmware::protocol;
using protocol::Reply;

std::string node_text(std::uint8_t node) { return "node " + std::to_string(node); }

}  // namespace

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::int64_t Client::deadline() const {
  return now_ns() + static_cast<std::int64_t>(std::llround(options_.timeout_s * 1e9));
}

void Client::send(const hal::CanFrame& f) {
  const std::int64_t until = deadline();
  for (;;) {
    const hal::CanStatus s = bus_.send(f);
    if (s == hal::CanStatus::ok) return;
    if (s == hal::CanStatus::would_block && now_ns() < until) {
      // The socket's transmit queue is full: the interface drains it at the bus's rate.
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    if (s == hal::CanStatus::would_block) throw Failure(kExitTimeout, "the transmit queue stayed full");
    throw Failure(kExitBus, std::string("sending on ") + bus_.iface() + " failed: " +
                                (s == hal::CanStatus::bus_off ? "bus off" : std::strerror(bus_.last_error())));
  }
}

template <typename Match>
std::optional<Reply> Client::wait_for(Match match, std::int64_t deadline_ns) {
  hal::CanFrame f;
  for (;;) {
    const hal::CanStatus s = bus_.receive(f);
    if (s == hal::CanStatus::ok) {
      const Reply r = protocol::decode_reply(f);
      if (r.kind != Reply::Kind::none && observer) observer(r);
      if (r.kind != Reply::Kind::none && match(r)) return r;
      continue;
    }
    if (s != hal::CanStatus::would_block) {
      throw Failure(kExitBus,
                    std::string("receiving on ") + bus_.iface() + " failed: " + std::strerror(bus_.last_error()));
    }
    const std::int64_t left = deadline_ns - now_ns();
    if (left <= 0) return std::nullopt;
    (void)bus_.wait_readable(left);
  }
}

void Client::ensure_protocol_version(std::uint8_t node) {
  if (!version_checked_.insert(node).second) return;  // inserted first: the GET_PARAM below does not check again
  const auto id = static_cast<std::uint8_t>(protocol::ParamId::protocol_version);
  std::int32_t reported = 0;
  try {
    reported = get_param(node, id).as_int();
  } catch (const Failure& f) {
    if (f.exit_code != kExitRefused) throw;  // no answer: a timeout like any other
    throw Failure(kExitVersion, node_text(node) + " does not report a protocol version (" + f.what() +
                                    "): not a node of this protocol, or a firmware older than axisctl");
  }
  const std::string mismatch = protocol_version_mismatch(node, reported);
  if (!mismatch.empty()) throw Failure(kExitVersion, mismatch);
}

void Client::command_all(const std::vector<Request>& requests) {
  for (const auto& q : requests) ensure_protocol_version(q.node);
  for (const auto& q : requests) send(q.frame);
  std::vector<bool> answered(requests.size(), false);
  std::size_t left = requests.size();
  const std::int64_t until = deadline();
  while (left > 0) {
    std::size_t which = 0;
    const auto r = wait_for(
        [&](const Reply& x) {
          if (x.kind != Reply::Kind::ack && x.kind != Reply::Kind::error) return false;
          const std::uint8_t cmd = x.kind == Reply::Kind::ack ? x.ack_command : x.error_command;
          for (std::size_t i = 0; i < requests.size(); ++i) {
            if (!answered[i] && requests[i].node == x.node && (requests[i].frame.id & 0x1FU) == cmd) {
              which = i;
              return true;
            }
          }
          return false;
        },
        until);
    if (!r) {
      for (std::size_t i = 0; i < requests.size(); ++i) {
        if (!answered[i]) {
          throw Failure(kExitTimeout,
                        node_text(requests[i].node) + ": no reply to " + requests[i].what + " within the timeout");
        }
      }
    }
    if (r->kind == Reply::Kind::error) {
      throw Failure(kExitRefused, node_text(r->node) + " refused " + requests[which].what + ": " + error_text(*r));
    }
    answered[which] = true;
    left--;
  }
}

protocol::ParamValue Client::get_param(std::uint8_t node, std::uint8_t raw_id) {
  ensure_protocol_version(node);
  const auto cmd = static_cast<std::uint8_t>(protocol::Command::get_param);
  send(protocol::encode_get_param(node, static_cast<protocol::ParamId>(raw_id)));
  const auto r = wait_for(
      [&](const Reply& x) {
        return x.node == node && ((x.kind == Reply::Kind::param_value && x.raw_param == raw_id) ||
                                  (x.kind == Reply::Kind::error && x.error_command == cmd));
      },
      deadline());
  if (!r) throw Failure(kExitTimeout, node_text(node) + ": no reply to get_param within the timeout");
  if (r->kind == Reply::Kind::error)
    throw Failure(kExitRefused, node_text(node) + " refused get_param: " + error_text(*r));
  return r->value;
}

protocol::ParamValue Client::set_param(std::uint8_t node, protocol::ParamId id, protocol::ParamValue v) {
  const auto cmd = static_cast<std::uint8_t>(protocol::Command::set_param);
  const auto raw_id = static_cast<std::uint8_t>(id);
  ensure_protocol_version(node);
  send(protocol::encode_set_param(node, id, v));
  const auto r = wait_for(
      [&](const Reply& x) {
        return x.node == node && ((x.kind == Reply::Kind::param_value && x.raw_param == raw_id) ||
                                  (x.kind == Reply::Kind::error && x.error_command == cmd));
      },
      deadline());
  if (!r) throw Failure(kExitTimeout, node_text(node) + ": no reply to set_param within the timeout");
  if (r->kind == Reply::Kind::error)
    throw Failure(kExitRefused, node_text(node) + " refused set_param: " + error_text(*r));
  return r->value;
}

double Client::get_float(std::uint8_t node, protocol::ParamId id) {
  return static_cast<double>(get_param(node, static_cast<std::uint8_t>(id)).as_float());
}

std::vector<StatusPair> Client::collect(const std::vector<std::uint8_t>& nodes,
                                        const std::map<std::uint8_t, std::uint16_t>& ticks) {
  std::map<std::uint8_t, protocol::Status> pending;  // a STATUS waiting for its MOTION
  std::map<std::uint8_t, StatusPair> got;
  const auto wanted = [&](std::uint8_t n) {
    for (auto x : nodes) {
      if (x == n) return got.count(n) == 0;
    }
    return false;
  };
  const std::int64_t until = deadline();
  while (got.size() < nodes.size()) {
    const auto r = wait_for(
        [&](const Reply& x) {
          return wanted(x.node) && (x.kind == Reply::Kind::status || x.kind == Reply::Kind::motion);
        },
        until);
    if (!r) break;
    if (r->kind == Reply::Kind::status) {
      pending[r->node] = r->status;
      continue;
    }
    auto it = pending.find(r->node);
    if (it == pending.end()) continue;  // a MOTION whose STATUS came before we listened
    const auto expected = ticks.find(r->node);
    if (expected == ticks.end() || expected->second == r->motion.tick) {
      got[r->node] = StatusPair{r->node, it->second, r->motion};
    }
    pending.erase(it);
  }
  if (got.size() < nodes.size()) {
    std::string missing;
    for (auto n : nodes) {
      if (got.count(n) == 0) missing += (missing.empty() ? "" : ", ") + std::to_string(n);
    }
    throw Failure(kExitTimeout, "no STATUS+MOTION from node " + missing + " within the timeout" +
                                    (options_.lockstep ? " (is axisd running with --lockstep?)"
                                                       : " (status_rate_hz 0? a lock-step axisd needs --lockstep)"));
  }
  std::vector<StatusPair> out;
  for (auto n : nodes) out.push_back(got[n]);
  return out;
}

std::vector<StatusPair> Client::next_pairs(const std::vector<std::uint8_t>& nodes, std::uint16_t lockstep_ticks) {
  for (auto n : nodes) ensure_protocol_version(n);
  if (!options_.lockstep) return collect(nodes, {});
  if (lockstep_ticks == 0) lockstep_ticks = 1;
  bool all_known = true;
  for (auto n : nodes) all_known = all_known && node_tick_.count(n) != 0;
  if (!all_known) {
    // A node's tick is not known yet: SYNC(1) first. Every pair that answers it (periodic or the SYNC's own) carries
    // the same tick, so the first one per node is the node's clock.
    std::map<std::uint8_t, std::uint16_t> expected;
    for (auto n : nodes) {
      if (node_tick_.count(n) != 0) expected[n] = static_cast<std::uint16_t>(node_tick_[n] + 1U);
    }
    send(protocol::encode_sync(1));
    ticks_advanced_ += 1;
    auto pairs = collect(nodes, expected);
    for (const auto& p : pairs) node_tick_[p.node] = p.motion.tick;
    if (lockstep_ticks == 1) return pairs;
    lockstep_ticks = static_cast<std::uint16_t>(lockstep_ticks - 1);
  }
  std::map<std::uint8_t, std::uint16_t> expected;
  for (auto n : nodes) expected[n] = static_cast<std::uint16_t>(node_tick_[n] + lockstep_ticks);
  send(protocol::encode_sync(lockstep_ticks));
  ticks_advanced_ += lockstep_ticks;
  auto pairs = collect(nodes, expected);
  for (const auto& p : pairs) node_tick_[p.node] = p.motion.tick;
  return pairs;
}

}  // namespace axisctl
