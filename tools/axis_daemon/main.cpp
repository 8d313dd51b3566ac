// axisd: the axis firmware's Linux build. One AxisNode (the firmware's tick and the CAN setpoint protocol) against
// the simulated plant in process, on a SocketCAN interface, in real time or in lock-step. See `axisd --help`.
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>

#include "firmware/axis/axis.hpp"
#include "firmware/node/axis_node.hpp"
#include "hal/socketcan/socketcan_bus.hpp"
#include "options.hpp"
#include "sim_config.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_drive.hpp"
#include "stats.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::int64_t now_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

timespec to_timespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1'000'000'000LL);
  ts.tv_nsec = static_cast<long>(ns % 1'000'000'000LL);
  return ts;
}

// Real-time priority and locked memory where permitted; a warning where not (the loop still runs).
void try_realtime(bool quiet) {
  sched_param sp{};
  sp.sched_priority = 80;
  if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0 && !quiet) {
    std::fprintf(stderr, "axisd: warning: SCHED_FIFO not permitted (%s); running at normal priority\n",
                 std::strerror(errno));
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0 && !quiet) {
    std::fprintf(stderr, "axisd: warning: mlockall not permitted (%s); pages may fault in the loop\n",
                 std::strerror(errno));
  }
}

struct Sim {
  sim_hal::Plant& plant;
  sim_hal::SimDrive& drive;
  firmware::node::AxisNode& node;
  axisd::Stats& stats;
  double period_s;
};

// One control period: the node's tick (profile, law, command), then the plant over the period with that command.
void run_tick(Sim& s) {
  s.node.tick();
  s.drive.advance(s.period_s);
}

void run_lockstep(Sim& s, hal::socketcan::SocketCanBus& bus, int budget) {
  const auto period_ns = static_cast<std::int64_t>(s.period_s * 1e9);
  while (g_stop == 0) {
    const auto r = s.node.poll(budget);
    if (r.sync_ticks > 0) {
      // Frames that arrive during the burst wait in the queue: the order on the bus alone decides the outcome.
      for (std::uint16_t i = 0; i < r.sync_ticks; ++i) {
        run_tick(s);
        const auto m = s.node.take_move_applied();
        if (m.valid) s.stats.move(static_cast<std::int64_t>(m.tick - m.frame_tick) * period_ns);
        s.stats.tick(0, period_ns);
      }
      s.node.send_status();
      continue;
    }
    if (r.frames == 0) (void)bus.wait_readable(100'000'000);  // wake now and then to see signals
  }
}

// Handles received frames one at a time until `budget` frames are used up, none is pending, or the monotonic clock
// reaches `until_ns`. Returns the frames handled; `left` tells whether frames may remain queued.
int poll_until(firmware::node::AxisNode& node, int budget, std::int64_t until_ns, bool& left) {
  int n = 0;
  left = false;
  while (n < budget) {
    if (now_ns(CLOCK_MONOTONIC) >= until_ns) {
      left = true;
      break;
    }
    if (node.poll(1).frames == 0) return n;
    n++;
  }
  if (n >= budget) left = true;
  return n;
}

// Frame handling is bounded in frames (--poll-budget per period) and in time: before the tick at most a fifth of a
// period (so that a setpoint received during the sleep is used by this very tick, and a flood cannot delay the
// tick by more than that), after it until 70 % of the period. Frames beyond either bound wait in the socket's
// queue (or, when that overflows, are dropped by the kernel and counted): a flood costs frames, never the tick.
void run_realtime(Sim& s, int budget, double duration_s) {
  const auto period_ns = static_cast<std::int64_t>(s.period_s * 1e9);
  const std::int64_t start = now_ns(CLOCK_MONOTONIC);
  const std::int64_t end = duration_s > 0.0 ? start + static_cast<std::int64_t>(duration_s * 1e9) : 0;
  std::int64_t deadline = start + period_ns;
  while (g_stop == 0 && (end == 0 || deadline <= end)) {
    const timespec ts = to_timespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && g_stop == 0) {
    }
    const std::int64_t woke = now_ns(CLOCK_MONOTONIC);
    const std::int64_t woke_rt = now_ns(CLOCK_REALTIME);
    bool left = false;
    const int before = poll_until(s.node, budget, woke + period_ns / 5, left);
    run_tick(s);
    const auto m = s.node.take_move_applied();
    if (m.valid && m.frame_timestamp_ns > 0) s.stats.move(woke_rt - static_cast<std::int64_t>(m.frame_timestamp_ns));
    if (left) (void)poll_until(s.node, budget - before, deadline + period_ns * 7 / 10, left);
    if (left) s.stats.budget_used_up();
    s.stats.tick(woke - deadline, period_ns);
    deadline += period_ns;
    if (now_ns(CLOCK_MONOTONIC) > deadline + period_ns) {  // fell behind by more than a period: restart the schedule
      deadline = now_ns(CLOCK_MONOTONIC) + period_ns;
      s.stats.resynced();
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  axisd::Options o;
  std::string error;
  bool help = false;
  if (!axisd::parse(argc, argv, o, error, help)) {
    std::fprintf(stderr, "axisd: %s\n", error.c_str());
    return 1;
  }
  if (help) {
    axisd::print_help();
    return 0;
  }

  hal::socketcan::SocketCanOptions can_options;
  can_options.receive_buffer_bytes = o.rx_buffer_bytes;
  auto opened = hal::socketcan::SocketCanBus::open(o.iface, can_options);
  if (!opened) {
    std::fprintf(stderr, "axisd: %s\n", opened.error.c_str());
    return 4;
  }
  auto& bus = *opened.bus;

  // The simulated plant and the firmware's parameters: axis-sim's defaults (the paper's plant and gains, the
  // shipped proposed-sampled tuning), so that axisd and axis-sim agree.
  axis_sim::SimConfig sc;
  sc.compensator = o.compensator;
  const firmware::axis::AxisParams ap = axis_sim::to_axis_params(sc);
  sim_hal::Plant plant(sc.plant);
  plant.reset(o.initial_position_m);
  sim_hal::SimDrive drive(plant, {sc.encoder_resolution_m, sc.torque_limit, false});
  firmware::axis::Axis axis(drive);
  firmware::node::AxisNode node(axis, bus, static_cast<std::uint8_t>(o.node));
  firmware::protocol::NodeConfig nc;
  nc.axis = ap;
  nc.node.status_rate_hz = o.status_rate_hz;
  nc.node.setpoint_timeout_ms = o.setpoint_timeout_ms;
  firmware::axis::ParamError why{};
  if (node.configure(nc, &why) != firmware::protocol::ErrorCode::none) {
    std::fprintf(stderr, "axisd: the start-up parameters were refused: %s\n", firmware::axis::to_string(why));
    return 1;
  }
  // Only this node's frames and the broadcast SYNC reach the node (the kernel filters the rest).
  const hal::CanFilter filters[] = {
      {static_cast<std::uint32_t>(o.node) << 5, 0x7E0U, false},
      {firmware::protocol::can_id(firmware::protocol::kBroadcastNode, firmware::protocol::kSyncCommand), 0x7FFU,
       false}};
  (void)bus.set_filters(filters, 2);
  axis.tick();  // a first feedback sample, so that the first status reports the real position
  drive.advance(1.0 / ap.control_rate_hz);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  if (!o.lockstep && o.realtime_priority) try_realtime(o.quiet);
  if (!o.quiet) {
    std::fprintf(stderr, "axisd: node %d on %s, %s, %g Hz, compensator %s\n", o.node, o.iface.c_str(),
                 o.lockstep ? "lock-step (SYNC frames advance time)" : "real time", ap.control_rate_hz,
                 o.compensator.c_str());
  }

  axisd::Stats stats;
  Sim sim{plant, drive, node, stats, 1.0 / ap.control_rate_hz};
  if (o.lockstep) {
    run_lockstep(sim, bus, o.poll_budget);
  } else {
    run_realtime(sim, o.poll_budget, o.duration_s);
  }

  if (!o.stats_json.empty()) {
    std::ofstream(o.stats_json) << stats.json(node, bus.counters(), o.lockstep, sim.period_s);
  }
  return 0;
}
