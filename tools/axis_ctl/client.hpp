// axisctl's side of the bus: requests and the replies that answer them, STATUS+MOTION pairs, and the lock-step
// clock (SYNC frames that axisctl sends itself). Failures are thrown as Failure with the exit code they mean.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.hpp"
#include "firmware/protocol/protocol.hpp"
#include "format.hpp"
#include "hal/socketcan/socketcan_bus.hpp"

namespace axisctl {

struct Failure : std::runtime_error {
  Failure(int exit, const std::string& message) : std::runtime_error(message), exit_code(exit) {}
  int exit_code;
};

class Client {
 public:
  Client(hal::socketcan::SocketCanBus& bus, const GlobalOptions& options) : bus_(bus), options_(options) {}

  void send(const hal::CanFrame& f);
  // Reads the node's protocol_version once, before the first request to it; another version (or none) throws
  // Failure(kExitVersion). Every request below calls it; a command that only sends (heartbeat) calls it itself.
  void ensure_protocol_version(std::uint8_t node);

  // enable, disable, clear_fault, move: sends the frame and waits for its ACK; an ERROR reply throws (exit 2).
  struct Request {
    std::uint8_t node;
    hal::CanFrame frame;
    std::string what;  // for messages: "enable", "move"...
  };
  void command(std::uint8_t node, const hal::CanFrame& request, const std::string& what) {
    command_all({{node, request, what}});
  }
  // Sends every request first, then waits for all the replies (so that the axes of an XY move start together).
  void command_all(const std::vector<Request>& requests);
  // GET_PARAM / SET_PARAM and the PARAM_VALUE that answers them.
  firmware::protocol::ParamValue get_param(std::uint8_t node, std::uint8_t raw_id);
  firmware::protocol::ParamValue set_param(std::uint8_t node, firmware::protocol::ParamId id,
                                           firmware::protocol::ParamValue v);
  double get_float(std::uint8_t node, firmware::protocol::ParamId id);

  // The next STATUS+MOTION pair of every node in `nodes` (in that order). Lock-step: sends SYNC(ticks) and returns
  // the pairs that answer it (their MOTION tick is the one the SYNC leads to); real time: the next pairs sent.
  std::vector<StatusPair> next_pairs(const std::vector<std::uint8_t>& nodes, std::uint16_t lockstep_ticks = 1);
  // Every decoded reply the client reads, before it is matched (or skipped): for replies nobody waits for (a
  // stream's ERROR stream_refused and STREAM_STATUS, axisctl track).
  std::function<void(const firmware::protocol::Reply&)> observer;

  // Lock-step: how many ticks next_pairs has advanced the bus clock so far.
  [[nodiscard]] std::uint64_t ticks_advanced() const noexcept { return ticks_advanced_; }

 private:
  // Reads frames until `match` accepts a decoded reply or the deadline (steady clock, ns) passes.
  template <typename Match>
  std::optional<firmware::protocol::Reply> wait_for(Match match, std::int64_t deadline_ns);
  std::vector<StatusPair> collect(const std::vector<std::uint8_t>& nodes,
                                  const std::map<std::uint8_t, std::uint16_t>& ticks);
  std::int64_t deadline() const;

  hal::socketcan::SocketCanBus& bus_;
  GlobalOptions options_;
  std::map<std::uint8_t, std::uint16_t> node_tick_;  // lock-step: each node's last MOTION tick
  std::uint64_t ticks_advanced_ = 0;
  std::set<std::uint8_t> version_checked_;
};

std::int64_t now_ns();

}  // namespace axisctl
