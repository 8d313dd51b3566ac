// axis-soak: the XY stage in process for hours of simulated time. Two axes (X node 1, Y node 2), each the whole CAN
// path as the MCU runs it (firmware::node::ControllerRunner: its CiA 402 master polls the drive bus, the node ticks,
// SYNC) with its own simulated CiA 402 drive (sim_hal::Cia402DriveNode, the paper's plant) on its own drive bus; one
// protocol bus shared by both nodes and the host. The host streams random moves, parameter writes (valid and
// refused), heartbeats and a background of garbage frames, and injects faults (the drive's own, lost TPDOs, a lost
// heartbeat) that it then clears. Every tick checks the invariants of docs/testing.md "Soak"; the figures are printed
// at the end (and as JSON with --json). Exit 0 when no invariant was violated, 1 otherwise, 2 on bad usage.
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"
#include "firmware/node/runner.hpp"
#include "hal/cia402/master.hpp"
#include "json_out.hpp"
#include "sim_hal/cia402_drive_node.hpp"
#include "sim_hal/loopback_can.hpp"
#include "tick_invariants.hpp"

namespace {

using namespace firmware;
using protocol::Command;

constexpr int kAxes = 2;
constexpr std::int32_t kSoftLimit = 50'000;  // counts: +-50 mm

struct Options {
  double hours = 0.0;
  double minutes = 0.0;
  std::uint64_t seed = 1;
  bool json = false;
};

void usage(std::FILE* f) {
  std::fputs(
      "usage: axis-soak [--hours H | --minutes M] [--seed N] [--json]\n"
      "  The XY stage (two axes, each node + CiA 402 master + simulated CiA 402 drive) in process, lock-step,\n"
      "  for H hours or M minutes of simulated time (default 10 minutes), with random moves, parameter writes,\n"
      "  heartbeats, garbage frames and injected faults and recoveries; every tick checks the invariants.\n"
      "  Prints the figures (--json: one JSON object). Exit 0: no violation; 1: a violation; 2: bad usage.\n",
      f);
}

struct Rng {
  std::uint64_t s;
  std::uint32_t next() {
    s ^= s << 13;
    s ^= s >> 7;
    s ^= s << 17;
    return static_cast<std::uint32_t>(s >> 11);
  }
  std::uint32_t below(std::uint32_t n) { return next() % n; }
};

struct Axis {
  sim_hal::LoopbackBus drive_bus{2, 512};
  sim_hal::Cia402DriveNode drive;
  hal::cia402::Cia402Drive master;
  axis::Axis ax{master};
  node::AxisNode node;
  node::ControllerRunner<hal::cia402::Cia402Drive> runner{node, master};
  std::uint8_t id;
  // The host's view.
  int fault_kind = -1;            // the fault injected now (-1: none)
  std::uint32_t fault_until = 0;  // tick at which its cause is removed
  std::uint32_t faults_injected = 0, faults_latched = 0, recoveries = 0;
  std::uint32_t moves = 0, writes = 0, writes_refused = 0;

  static sim_hal::Cia402DriveConfig drive_config() {
    sim_hal::Cia402DriveConfig c;
    c.time_base = sim_hal::TimeBase::sync_count;
    c.heartbeat_ms = 10;
    return c;
  }
  static hal::cia402::MasterConfig master_config() {
    hal::cia402::MasterConfig m;
    m.drive_heartbeat_ms = 10;
    m.consumer_heartbeat_ms = 50;
    return m;
  }
  Axis(hal::CanBus& proto_port, std::uint8_t node_id)
      : drive(drive_bus.port(1), drive_config()),
        master(drive_bus.port(0), master_config()),
        node(ax, proto_port, node_id),
        id(node_id) {
    drive.power_on();
  }
  void period() {
    runner.tick();
    const std::uint64_t syncs = drive.counters().syncs;
    drive.poll(256);
    if (drive.counters().syncs == syncs) drive.elapse_us(1000);
  }
};

struct Figures {
  std::uint64_t ticks = 0;
  std::uint64_t frames_sent = 0, garbage_sent = 0, commands_sent = 0, replies = 0, acks = 0, errors = 0;
  std::uint64_t unanswered = 0;  // commands without an ACK/ERROR/PARAM_VALUE by the next period
  std::uint64_t rx_dropped = 0;  // frames lost in a receive queue (the nodes', the host's, the drives')
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "axis-soak: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    char* end = nullptr;
    if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else if (a == "--hours") {
      o.hours = std::strtod(value("--hours"), &end);
    } else if (a == "--minutes") {
      o.minutes = std::strtod(value("--minutes"), &end);
    } else if (a == "--seed") {
      o.seed = std::strtoull(value("--seed"), &end, 10);
    } else if (a == "--json") {
      o.json = true;
      continue;
    } else {
      std::fprintf(stderr, "axis-soak: unknown option %s\n", a.c_str());
      usage(stderr);
      return 2;
    }
    if (end == nullptr || *end != '\0' || !(o.hours >= 0.0 && o.minutes >= 0.0 && o.hours <= 1000.0)) {
      std::fprintf(stderr, "axis-soak: bad value for %s\n", a.c_str());
      return 2;
    }
  }
  const double seconds = o.hours > 0.0 ? o.hours * 3600.0 : (o.minutes > 0.0 ? o.minutes * 60.0 : 600.0);
  const auto total_ticks = static_cast<std::uint64_t>(seconds * 1000.0);

  sim_hal::LoopbackBus proto_bus{3, 16384};  // 0: X's node, 1: Y's node, 2: the host
  hal::CanBus& host = proto_bus.port(2);
  std::unique_ptr<Axis> xy[kAxes] = {std::make_unique<Axis>(proto_bus.port(0), 1),
                                     std::make_unique<Axis>(proto_bus.port(1), 2)};
  // Each node takes only its own ids and the broadcast SYNC (as axisd and the MCU image filter).
  for (int k = 0; k < kAxes; ++k) {
    const hal::CanFilter f[] = {{static_cast<std::uint32_t>(xy[k]->id) << 5, 0x7E0U, false},
                                {protocol::can_id(protocol::kBroadcastNode, protocol::kSyncCommand), 0x7FFU, false}};
    (void)proto_bus.port(static_cast<std::size_t>(k)).set_filters(f, 2);
    protocol::NodeConfig c;
    c.axis = axis::shipped_params();
    c.node.soft_limit_min_counts = -kSoftLimit;
    c.node.soft_limit_max_counts = kSoftLimit;
    c.node.setpoint_timeout_ms = 200;
    c.node.timeout_action = protocol::TimeoutAction::fault;
    if (xy[k]->node.configure(c) != protocol::ErrorCode::none) {
      std::fprintf(stderr, "axis-soak: the shipped parameters were refused\n");
      return 1;
    }
  }
  Rng rng{o.seed * 0x9E3779B97F4A7C15ULL + 1};
  Figures fig;
  tools::TickInvariants invariants;
  auto violate = [&](const char* what) { invariants.violate(fig.ticks, what); };
  std::uint64_t pending_replies[kAxes] = {0, 0};  // commands sent to each node, not yet answered
  const float torque_limit = axis::shipped_params().torque_limit;

  for (std::uint64_t t = 0; t < total_ticks; ++t) {
    fig.ticks = t + 1;
    for (auto& a : xy) a->period();
    // The invariants of the tick (tools/common/tick_invariants.hpp, also axisd's own check).
    for (auto& a : xy) invariants.check(a->node, fig.ticks);
    // The host: replies in, then this period's frames out.
    hal::CanFrame f;
    std::uint32_t errors_this_tick[kAxes] = {0, 0};
    while (host.receive(f) == hal::CanStatus::ok) {
      const protocol::Reply r = protocol::decode_reply(f);
      const int k = r.node == 1 ? 0 : (r.node == 2 ? 1 : -1);
      if (r.kind == protocol::Reply::Kind::ack || r.kind == protocol::Reply::Kind::error ||
          r.kind == protocol::Reply::Kind::param_value) {
        fig.replies++;
        if (k >= 0 && pending_replies[k] > 0) pending_replies[k]--;
        if (r.kind == protocol::Reply::Kind::ack) fig.acks++;
        if (r.kind == protocol::Reply::Kind::error) {
          fig.errors++;
          if (k >= 0) errors_this_tick[k]++;
        }
      }
    }
    for (int k = 0; k < kAxes; ++k) {
      if (errors_this_tick[k] > static_cast<std::uint32_t>(node::AxisNode::kErrorRepliesPerTick)) {
        violate("more error replies in a tick than the budget");
      }
      // Every command is answered within the period it was sent in (the main loop handles it at once).
      fig.unanswered += pending_replies[k];
      pending_replies[k] = 0;
    }
    auto send = [&](const hal::CanFrame& fr, int k, bool answered) {
      if (host.send(fr) == hal::CanStatus::ok) {
        fig.frames_sent++;
        if (answered) {
          fig.commands_sent++;
          pending_replies[k]++;
        }
      }
    };
    for (int k = 0; k < kAxes; ++k) {
      Axis& a = *xy[k];
      if (t % 10 == 0) send(protocol::encode_simple(a.id, Command::host_heartbeat), k, false);
      const axis::AxisState st = a.ax.state();
      // Boot, then enable; after a fault: clear it once its cause is gone, then enable again.
      if (a.master.boot_phase() == hal::cia402::BootPhase::operational && st == axis::AxisState::disabled &&
          t % 100 == 50) {
        send(protocol::encode_simple(a.id, Command::enable), k, true);
      }
      if (st == axis::AxisState::fault && a.fault_kind < 0 && t % 100 == 20) {
        send(protocol::encode_simple(a.id, Command::clear_fault), k, true);
        a.recoveries++;
      }
      if (st == axis::AxisState::enabled && rng.below(400) == 0) {  // a move every 0.4 s on average
        const auto target = static_cast<std::int32_t>(rng.below(2 * kSoftLimit + 1)) - kSoftLimit;
        const float v = 0.01F + 0.1F * static_cast<float>(rng.below(100)) / 100.0F;
        const float acc = 0.5F + 2.0F * static_cast<float>(rng.below(100)) / 100.0F;
        send(protocol::encode_move(a.id, target, v, acc), k, true);
        a.moves++;
      }
      if (rng.below(3000) == 0) {  // a parameter write every 3 s: f_o+ valid or a refused value
        const bool bad = rng.below(3) == 0;
        const float fo = bad ? -1.0F : 18.0F + static_cast<float>(rng.below(30)) / 10.0F;
        send(protocol::encode_set_param(a.id, protocol::ParamId::fo_pos, protocol::ParamValue::of_float(fo)), k, true);
        a.writes++;
        if (bad) a.writes_refused++;  // checked after the main loop handled it (below)
      }
      // Faults: one every 60 s on average per axis, removed after 50-300 ms.
      if (a.fault_kind < 0 && st == axis::AxisState::enabled && rng.below(60000) == 0) {
        a.fault_kind = static_cast<int>(rng.below(3));
        a.fault_until = static_cast<std::uint32_t>(t) + 50 + rng.below(250);
        a.faults_injected++;
        if (a.fault_kind == 0) a.drive.raise_fault(0x2310);
        if (a.fault_kind == 1) a.drive.set_drop_all_tpdos(true);
        if (a.fault_kind == 2) a.drive.set_heartbeat_enabled(false);
      }
      if (a.fault_kind >= 0 && t >= a.fault_until) {
        a.drive.set_drop_all_tpdos(false);
        a.drive.set_heartbeat_enabled(true);
        if (st == axis::AxisState::fault) a.faults_latched++;
        a.fault_kind = -1;
      }
    }
    // The background: a garbage frame every other tick for other nodes (ids of nodes 3..63, or extended ids), which
    // the nodes' filters and decoders must drop; and every 100 ticks a malformed frame on a node's own MOVE id (a
    // wrong length), which must be answered with ERROR like any command.
    if (t % 2 == 0) {
      hal::CanFrame g;
      if (rng.below(4) == 0) {
        g.id = rng.next() & hal::CanFrame::kExtendedIdMask;
        g.flags = hal::CanFrame::kExtended;
      } else {
        g.id = ((3U + rng.below(61)) << 5) | rng.below(32);
      }
      g.len = static_cast<std::uint8_t>(rng.below(9));
      for (std::size_t i = 0; i < g.len; ++i) g.data[i] = static_cast<std::uint8_t>(rng.next());
      if (host.send(g) == hal::CanStatus::ok) fig.garbage_sent++;
    }
    if (t % 100 == 70) {
      const int k = static_cast<int>(rng.below(kAxes));
      hal::CanFrame bad = protocol::encode_move(xy[k]->id, 0);
      bad.len = 3;  // MOVE takes 4 or 8 bytes: ERROR wrong_length
      send(bad, k, true);
    }
    // The nodes' main loops.
    for (auto& a : xy) {
      while (a->runner.service() > 0) {
      }
    }
    // A refused parameter write leaves the configuration as it was: the only refused value sent is f_o+ = -1.
    for (auto& a : xy) {
      if (a->node.config().axis.compensator.fo_pos < 0.0F) violate("a refused write changed a parameter");
    }
  }
  for (int k = 0; k < kAxes; ++k) fig.unanswered += pending_replies[k];
  fig.rx_dropped =
      proto_bus.port(0).counters().rx_dropped + proto_bus.port(1).counters().rx_dropped + host.counters().rx_dropped;
  for (auto& a : xy) {
    fig.rx_dropped += a->drive_bus.port(0).counters().rx_dropped + a->drive_bus.port(1).counters().rx_dropped;
  }
  if (fig.unanswered > 0) violate("commands left unanswered");
  if (fig.rx_dropped > 0) violate("frames lost in a receive queue");

  const double hours = static_cast<double>(fig.ticks) / 3.6e6;
  if (o.json) {
    using tools_common::json_number;
    tools_common::Json j;
    j["simulated_hours"] = json_number(hours, 6);
    j["ticks"] = fig.ticks;
    j["missed_ticks"] = 0;  // lock-step in process: every period runs every tick
    j["violations"] = invariants.violations;
    j["frames_sent"] = fig.frames_sent;
    j["garbage_sent"] = fig.garbage_sent;
    j["commands"] = fig.commands_sent;
    j["replies"] = fig.replies;
    j["unanswered"] = fig.unanswered;
    j["lost_frames"] = fig.rx_dropped;
    j["largest_command_N"] = json_number(invariants.largest_command_N, 6);
    j["axes"] = tools_common::Json::array();
    for (int k = 0; k < kAxes; ++k) {
      const Axis& a = *xy[k];
      tools_common::Json x;
      x["node"] = a.id;
      x["moves"] = a.moves;
      x["writes"] = a.writes;
      x["writes_refused"] = a.writes_refused;
      x["faults_injected"] = a.faults_injected;
      x["faults_latched"] = a.faults_latched;
      x["clear_faults"] = a.recoveries;
      x["final_counts"] = a.ax.telemetry().position_counts;
      x["final_target"] = a.ax.telemetry().target_counts;
      x["state"] = axis::to_string(a.ax.state());
      j["axes"].push_back(x);
    }
    j["first_violation"] = invariants.first_violation;
    std::puts(tools_common::json_text(j).c_str());
  } else {
    std::printf("simulated time     %.3f h (%" PRIu64 " ticks per axis, lock-step: 0 missed)\n", hours, fig.ticks);
    std::printf("invariant checks   %" PRIu64 " violations%s%s\n", invariants.violations,
                invariants.violations > 0 ? ", first: " : "", invariants.first_violation.c_str());
    std::printf("host frames        %" PRIu64 " sent (%" PRIu64 " commands, %" PRIu64 " garbage), %" PRIu64
                " replies (%" PRIu64 " ACK, %" PRIu64 " ERROR), %" PRIu64 " unanswered, %" PRIu64 " lost\n",
                fig.frames_sent, fig.commands_sent, fig.garbage_sent, fig.replies, fig.acks, fig.errors, fig.unanswered,
                fig.rx_dropped);
    std::printf("largest |u_c|      %.3f N (limit %.1f N)\n", invariants.largest_command_N,
                static_cast<double>(torque_limit));
    for (int k = 0; k < kAxes; ++k) {
      const Axis& a = *xy[k];
      std::printf(
          "axis %c (node %u)    %u moves, %u parameter writes (%u refused), %u faults injected (%u latched), "
          "%u CLEAR_FAULTs, final %d counts (target %d), %s\n",
          k == 0 ? 'X' : 'Y', a.id, a.moves, a.writes, a.writes_refused, a.faults_injected, a.faults_latched,
          a.recoveries, a.ax.telemetry().position_counts, a.ax.telemetry().target_counts,
          axis::to_string(a.ax.state()));
    }
  }
  return invariants.violations == 0 ? 0 : 1;
}
