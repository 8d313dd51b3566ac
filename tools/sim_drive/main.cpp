// sim-drive: a simulated CiA 402 servo drive (sim_hal::Cia402DriveNode, the plant inside) on a SocketCAN interface,
// in real time or in lock-step, with fault injection from the command line and from stdin. See `sim-drive --help`.
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>

#include "hal/linux/monotonic_clock.hpp"
#include "hal/socketcan/socketcan_bus.hpp"
#include "json_out.hpp"
#include "sim_drive_options.hpp"
#include "sim_hal/cia402_drive_node.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// Signed: the loop subtracts times; CLOCK_MONOTONIC stays far below 2^63 ns.
std::int64_t now_ns() { return static_cast<std::int64_t>(hal::posix::MonotonicClock::monotonic_ns()); }

// Lock-step: without a SYNC for this long, the heartbeat runs on the wall clock (boot, or the master stopped).
constexpr std::int64_t kNoSyncWallNs = 100'000'000;

// Feeds the node wall time in whole microseconds, keeping the remainder.
struct WallClock {
  std::int64_t last_ns = 0;
  void start(std::int64_t t) { last_ns = t; }
  void elapse_to(sim_hal::Cia402DriveNode& node, std::int64_t t) {
    std::int64_t us = (t - last_ns) / 1000;
    if (us <= 0) return;
    last_ns += us * 1000;
    while (us > 0) {
      const auto step = static_cast<std::uint32_t>(us > 1'000'000'000 ? 1'000'000'000 : us);
      node.elapse_us(step);
      us -= step;
    }
  }
};

// stdin, read without blocking the loop (poll says when), split into lines.
struct StdinLines {
  bool open = true;
  std::string buffer;
  // Reads what is there; returns false at end of file (then no longer polled).
  void read_available() {
    char b[512];
    const ssize_t n = ::read(STDIN_FILENO, b, sizeof b);
    if (n <= 0) {
      if (n == 0 || (errno != EINTR && errno != EAGAIN)) open = false;
      return;
    }
    buffer.append(b, static_cast<std::size_t>(n));
  }
  bool next(std::string& line) {
    const auto nl = buffer.find('\n');
    if (nl == std::string::npos) return false;
    line = buffer.substr(0, nl);
    buffer.erase(0, nl + 1);
    return true;
  }
};

std::string stats_json(const sim_drive::Options& o, const sim_hal::Cia402DriveNode& node, const hal::CanCounters& bus) {
  using tools_common::Json;
  const auto& c = node.counters();
  const Json j{
      {"node", o.node},
      {"iface", o.iface},
      {"lockstep", o.lockstep},
      {"period_us", o.period_us},
      {"syncs", c.syncs},
      {"frames_in",
       {{"nmt", c.rx_nmt}, {"sync", c.rx_sync}, {"sdo", c.rx_sdo}, {"rpdo", c.rx_rpdo}, {"ignored", c.rx_ignored}}},
      {"frames_out",
       {{"bootup", c.tx_bootup},
        {"heartbeat", c.tx_heartbeat},
        {"emcy", c.tx_emcy},
        {"sdo", c.tx_sdo},
        {"sdo_abort", c.tx_sdo_abort},
        {"tpdo", c.tx_tpdo}}},
      {"tpdo_dropped", c.tpdo_dropped},
      {"tpdo_delayed", c.tpdo_delayed},
      {"sdo_ignored", c.sdo_ignored},
      {"rpdo_length_errors", c.rpdo_length_errors},
      {"tx_failed", c.tx_failed},
      {"bus",
       {{"rx_frames", bus.rx_frames},
        {"tx_frames", bus.tx_frames},
        {"rx_dropped", bus.rx_dropped},
        {"tx_would_block", bus.tx_would_block},
        {"error_frames", bus.error_frames}}},
      {"final",
       {{"nmt", hal::canopen::to_string(node.nmt_state())},
        {"state", hal::cia402::to_string(node.state())},
        {"statusword", node.statusword()},
        {"error_code", node.error_code()},
        {"position_counts", node.position_counts()}}}};
  return tools_common::json_text(j, 1) + "\n";
}

}  // namespace

int main(int argc, char** argv) {
  sim_drive::Options o;
  std::string error;
  bool help = false;
  if (!sim_drive::parse(argc, argv, o, error, help)) {
    std::fprintf(stderr, "sim-drive: %s\n", error.c_str());
    return 1;
  }
  if (help) {
    sim_drive::print_help();
    return 0;
  }
  std::FILE* log = nullptr;
  if (!o.log.empty()) {
    log = std::fopen(o.log.c_str(), "w");
    if (log == nullptr) {
      std::fprintf(stderr, "sim-drive: cannot write --log %s: %s\n", o.log.c_str(), std::strerror(errno));
      return 1;
    }
    std::fprintf(log, "sync,position_counts,velocity_counts_per_s,applied_force_N,statusword\n");
  }

  auto opened = hal::socketcan::SocketCanBus::open(o.iface);
  if (!opened) {
    std::fprintf(stderr, "sim-drive: %s\n", opened.error.c_str());
    if (log != nullptr) std::fclose(log);
    return 4;
  }
  auto& bus = *opened.bus;

  sim_hal::Cia402DriveNode node(bus, sim_drive::to_config(o));
  node.set_heartbeat_enabled(!o.no_heartbeat);
  node.set_tpdo_delay_us(o.tpdo_delay_us);
  node.set_tpdo_delay_syncs(o.tpdo_delay_syncs);
  node.set_sdo_silent(o.sdo_silent);
  node.set_mode_refusal(o.refuse_mode_10);
  for (const auto& a : o.sdo_aborts) (void)node.add_sdo_abort(a.index, a.subindex, a.code);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  if (!o.quiet) {
    std::fprintf(stderr, "sim-drive: CiA 402 node %d on %s, %s, SYNC period %u us, at %g m\n", o.node, o.iface.c_str(),
                 o.lockstep ? "lock-step (one period per SYNC)" : "real time", o.period_us, o.initial_position_m);
  }

  const std::int64_t start = now_ns();
  const std::int64_t end = o.duration_s > 0.0 ? start + static_cast<std::int64_t>(o.duration_s * 1e9) : 0;
  WallClock wall;
  wall.start(start);
  std::int64_t last_sync_wall = start - kNoSyncWallNs;  // boot: the wall clock drives the heartbeat
  node.power_on();

  StdinLines in;
  bool quit = false;
  std::uint64_t syncs_seen = 0;
  while (g_stop == 0 && !quit) {
    pollfd fds[2] = {{bus.fd(), POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
    // Real time: wake at least every ms (every 200 us while a delay in us is injected: its resolution) to feed the
    // node the wall time; lock-step: every 20 ms, to see signals, stdin and the end of SYNCs.
    timespec ts{0, o.lockstep ? 20'000'000L : (o.tpdo_delay_us > 0 ? 200'000L : 1'000'000L)};
    const int r = ppoll(fds, in.open ? 2 : 1, &ts, nullptr);
    if (r < 0 && errno != EINTR) {
      std::fprintf(stderr, "sim-drive: poll: %s\n", std::strerror(errno));
      break;
    }
    const std::int64_t t = now_ns();
    if (end != 0 && t >= end) break;
    if (!o.lockstep) {
      wall.elapse_to(node, t);
    } else if (t - last_sync_wall >= kNoSyncWallNs) {
      wall.elapse_to(node, t);
    } else {
      wall.start(t);
    }

    // Frames, one at a time so that every SYNC is followed by its log line and scheduled faults.
    for (int i = 0; i < o.poll_budget; ++i) {
      if (node.poll(1) == 0) break;
      if (node.counters().syncs == syncs_seen) continue;
      syncs_seen = node.counters().syncs;
      last_sync_wall = now_ns();
      const auto n = static_cast<std::int64_t>(syncs_seen);
      if (n == o.fault_after_syncs) node.raise_fault(o.fault_code);
      if (n == o.drop_tpdo_after_syncs) {
        if (o.drop_tpdo_count == 0) {
          node.set_drop_all_tpdos(true);
        } else {
          node.drop_tpdos(o.drop_tpdo_count);
        }
      }
      if (log != nullptr) {
        const auto& s = node.last_sync();
        std::fprintf(log, "%llu,%d,%d,%.9g,%u\n", static_cast<unsigned long long>(s.index), s.position_counts,
                     s.velocity_counts_per_s, s.applied_force_N, s.statusword);
      }
    }
    if (in.open && (fds[1].revents & (POLLIN | POLLHUP)) != 0) {
      in.read_available();
      std::string line;
      while (in.next(line)) {
        const std::string reply = sim_drive::run_command(node, line, quit);
        if (!reply.empty()) {
          std::fputs(reply.c_str(), stdout);
          if (reply.back() != '\n') std::fputc('\n', stdout);
          std::fflush(stdout);
        }
        if (quit) break;
      }
    }
  }

  if (log != nullptr) std::fclose(log);
  if (!o.stats_json.empty()) std::ofstream(o.stats_json) << stats_json(o, node, bus.counters());
  return 0;
}
