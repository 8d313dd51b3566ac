// axisd: the axis firmware's Linux build. One AxisNode (the firmware's tick and the CAN setpoint protocol) on a
// SocketCAN interface, in real time or in lock-step, against a drive backend: the simulated plant in process, or a
// CiA 402 drive on its own CAN interface (hal/cia402). See `axisd --help` and docs/cia402.md.
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"
#include "hal/cia402/master.hpp"
#include "hal/linux/monotonic_clock.hpp"
#include "hal/socketcan/socketcan_bus.hpp"
#include "options.hpp"
#include "sim_hal/loopback_can.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/sim_axis.hpp"
#include "sim_hal/sim_drive.hpp"
#include "stats.hpp"
#include "track_run.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
volatile std::sig_atomic_t g_report = 0;  // SIGUSR1: write the statistics now (after this period's work)
void on_signal(int) { g_stop = 1; }
void on_report(int) { g_report = 1; }

// The loop's arithmetic is signed (deadlines minus now); both clocks stay far below 2^63 ns.
std::int64_t now_ns() { return static_cast<std::int64_t>(hal::posix::MonotonicClock::monotonic_ns()); }
std::int64_t realtime_now_ns() { return static_cast<std::int64_t>(hal::posix::MonotonicClock::realtime_ns()); }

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

// The drive backend behind the node: the simulated plant in process, or a CiA 402 drive on its own CAN bus.
struct Backend {
  sim_hal::SimDrive* sim = nullptr;
  hal::cia402::Cia402Drive* master = nullptr;
  hal::socketcan::SocketCanBus* drive_bus = nullptr;
  std::int64_t tpdo_window_ns = 500'000;
};

struct Runner {
  firmware::node::AxisNode& node;
  Backend& backend;
  axisd::Stats& stats;
  double period_s;
  hal::CanBus& host_bus;
  bool lockstep;
  std::string stats_path;  // --stats-json (empty: stderr for a SIGUSR1 report, nothing at exit)
};

tools_common::Json drive_json(const Backend& b);

// The statistics as JSON: to --stats-json's file, or to stderr when there is none and `or_stderr`.
void write_stats(const Runner& r, bool or_stderr) {
  const std::string json = r.stats.json(r.node, r.host_bus.counters(), r.lockstep, r.period_s, drive_json(r.backend));
  if (!r.stats_path.empty()) {
    std::ofstream(r.stats_path) << json;
  } else if (or_stderr) {
    std::fputs(json.c_str(), stderr);
  }
}

// A SIGUSR1 report, between periods (its file write may cost the next period's start: on request only).
void report_if_asked(const Runner& r) {
  if (g_report == 0) return;
  g_report = 0;
  write_stats(r, true);
}

constexpr int kDrivePollFrames = 32;

// cia402: waits (up to window_ns) until this cycle's TPDO(s) arrived.
void wait_feedback(Backend& b, std::int64_t window_ns) {
  const std::int64_t until = now_ns() + window_ns;
  b.master->poll(kDrivePollFrames);
  while (!b.master->feedback_ready() && g_stop == 0) {
    const std::int64_t left = until - now_ns();
    if (left <= 0) break;
    (void)b.drive_bus->wait_readable(left);
    b.master->poll(kDrivePollFrames);
  }
}

// One control period. sim: the node's tick (profile, law, command), then the plant over the period with that command.
// cia402: SYNC -> the drive's TPDO(s) -> the node's tick -> RPDO (sent by the tick's command_torque); the drive
// applies it at the next SYNC (docs/cia402.md: one tick of transport delay, in the certificate).
void run_tick(Runner& r, std::int64_t window_ns) {
  Backend& b = r.backend;
  if (b.master != nullptr) {
    b.master->poll(kDrivePollFrames);
    b.master->begin_cycle();
    if (b.master->boot_phase() == hal::cia402::BootPhase::operational) wait_feedback(b, window_ns);
    r.node.tick();
    r.stats.check(r.node);
    return;
  }
  r.node.tick();
  r.stats.check(r.node);
  b.sim->advance(r.period_s);
}

// cia402: the boot (NMT, SDO configuration, NMT start) before the first tick, in real time in both modes: it has no
// plant time, and a lock-step drive advances only on SYNCs, which the master sends only once operational.
void boot_drive(Backend& b, double period_s, bool quiet) {
  if (b.master == nullptr) return;
  const auto period_ns = static_cast<std::int64_t>(period_s * 1e9);
  b.master->start();
  std::int64_t next = now_ns() + period_ns;
  while (g_stop == 0) {
    b.master->poll(kDrivePollFrames);
    const auto phase = b.master->boot_phase();
    if (phase == hal::cia402::BootPhase::operational || phase == hal::cia402::BootPhase::failed) break;
    const std::int64_t now = now_ns();
    if (now >= next) {
      b.master->begin_cycle();  // time for the master's timeouts; no SYNC before it is operational
      next += period_ns;
      continue;
    }
    (void)b.drive_bus->wait_readable(next - now);
  }
  if (quiet) return;
  const hal::DriveStatus st = b.master->status();
  if (b.master->boot_phase() == hal::cia402::BootPhase::operational) {
    std::fprintf(stderr, "axisd: drive node %u operational (rated torque %u mN or mN*m, polarity 0x%02X)\n",
                 b.master->config().drive_node, b.master->rated_torque_milli(), b.master->polarity());
  } else {
    std::fprintf(stderr, "axisd: drive boot failed: %s, object 0x%04X:%02X, abort code 0x%08X (%s)\n",
                 hal::to_string(st.fault), st.object >> 8, st.object & 0xFFU, st.abort_code,
                 hal::canopen::abort_text(st.abort_code));
  }
}

// Lock-step: a cia402 drive's TPDO is waited for up to this long (a slow VM), then counted as missed.
constexpr std::int64_t kLockstepFeedbackWaitNs = 2'000'000'000;

void run_lockstep(Runner& r, hal::socketcan::SocketCanBus& bus, int budget) {
  const auto period_ns = static_cast<std::int64_t>(r.period_s * 1e9);
  while (g_stop == 0) {
    const auto p = r.node.poll(budget);
    if (p.sync_ticks > 0) {
      // Frames that arrive during the burst wait in the queue: the order on the bus alone decides the outcome.
      for (std::uint16_t i = 0; i < p.sync_ticks; ++i) {
        run_tick(r, kLockstepFeedbackWaitNs);
        const auto m = r.node.take_move_applied();
        if (m.valid) r.stats.move(static_cast<std::int64_t>(m.tick - m.frame_tick) * period_ns);
        r.stats.tick(0, period_ns);
      }
      r.node.send_status();
      report_if_asked(r);
      continue;
    }
    if (r.backend.master != nullptr) r.backend.master->poll(kDrivePollFrames);  // heartbeats, EMCY between SYNCs
    if (p.frames == 0) (void)bus.wait_readable(r.backend.master != nullptr ? 1'000'000 : 100'000'000);
  }
}

// Handles received frames one at a time until `budget` frames are used up, none is pending, or the monotonic clock
// reaches `until_ns`. Returns the frames handled; `left` tells whether frames may remain queued.
int poll_until(firmware::node::AxisNode& node, int budget, std::int64_t until_ns, bool& left) {
  int n = 0;
  left = false;
  while (n < budget) {
    if (now_ns() >= until_ns) {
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
void run_realtime(Runner& r, int budget, double duration_s) {
  const auto period_ns = static_cast<std::int64_t>(r.period_s * 1e9);
  const std::int64_t start = now_ns();
  const std::int64_t end = duration_s > 0.0 ? start + static_cast<std::int64_t>(duration_s * 1e9) : 0;
  std::int64_t deadline = start + period_ns;
  while (g_stop == 0 && (end == 0 || deadline <= end)) {
    const timespec ts = to_timespec(deadline);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && g_stop == 0) {
    }
    const std::int64_t woke = now_ns();
    const std::int64_t woke_rt = realtime_now_ns();
    bool left = false;
    const int before = poll_until(r.node, budget, woke + period_ns / 5, left);
    run_tick(r, r.backend.tpdo_window_ns);
    const auto m = r.node.take_move_applied();
    if (m.valid && m.frame_timestamp_ns > 0) r.stats.move(woke_rt - static_cast<std::int64_t>(m.frame_timestamp_ns));
    if (left) (void)poll_until(r.node, budget - before, deadline + period_ns * 7 / 10, left);
    if (left) r.stats.budget_used_up();
    if (r.backend.master != nullptr) r.backend.master->poll(kDrivePollFrames);
    r.stats.tick(woke - deadline, period_ns);
    if (now_ns() > deadline + period_ns) r.stats.overrun();  // this period's work ran into the next
    report_if_asked(r);
    deadline += period_ns;
    if (now_ns() > deadline + period_ns) {  // fell behind by more than a period: restart the schedule
      deadline = now_ns() + period_ns;
      r.stats.resynced();
    }
  }
}

tools_common::Json drive_json(const Backend& b) {
  tools_common::Json j;
  if (b.master == nullptr) {
    j["kind"] = "sim";
    j["delay_ticks"] = b.sim->transport_delay_ticks();
    return j;
  }
  const auto& c = b.master->counters();
  const hal::DriveStatus st = b.master->status();
  const hal::CanCounters bc = b.drive_bus->counters();
  j["kind"] = "cia402";
  j["node"] = b.master->config().drive_node;
  j["boot"] = hal::cia402::to_string(b.master->boot_phase());
  j["state"] = hal::to_string(st.state);
  j["fault"] = hal::to_string(st.fault);
  j["error_code"] = st.error_code;
  j["object"] = st.object;
  j["abort_code"] = st.abort_code;
  j["cia402_state"] = hal::cia402::to_string(b.master->drive_state());
  j["syncs"] = c.syncs;
  j["tpdos"] = c.tpdos;
  j["rpdos"] = c.rpdos;
  j["feedback_missed"] = c.feedback_missed;
  j["emcys"] = c.emcys;
  j["heartbeats"] = c.heartbeats;
  j["sdo_requests"] = c.sdo_requests;
  j["tx_failed"] = c.tx_failed;
  j["bus_rx_frames"] = bc.rx_frames;
  j["bus_tx_frames"] = bc.tx_frames;
  j["bus_rx_dropped"] = bc.rx_dropped;
  return j;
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

  // The setpoint bus: a CAN interface, or none (benchmarks of the loop's timing: an in-process bus, no host).
  std::unique_ptr<hal::socketcan::SocketCanBus> socket_bus;
  std::optional<sim_hal::LoopbackBus> no_bus;
  hal::CanBus* host_bus = nullptr;
  if (o.iface == "none") {
    no_bus.emplace(1, 16);
    host_bus = &no_bus->port(0);
  } else {
    hal::socketcan::SocketCanOptions can_options;
    can_options.receive_buffer_bytes = o.rx_buffer_bytes;
    auto opened = hal::socketcan::SocketCanBus::open(o.iface, can_options);
    if (!opened) {
      std::fprintf(stderr, "axisd: %s\n", opened.error.c_str());
      return 4;
    }
    socket_bus = std::move(opened.bus);
    host_bus = socket_bus.get();
  }
  hal::CanBus& bus = *host_bus;

  // The shipped parameters (firmware/axis/shipped.hpp: the paper's gains, the proposed-sampled tuning), which
  // axis-sim's defaults reproduce. The certificate takes the drive's transport delay (Axis::configure).
  firmware::control::CompensatorKind kind{};
  (void)firmware::axis::compensator_from_name(o.compensator.c_str(), kind);  // checked by the option parser
  firmware::axis::AxisParams ap = firmware::axis::shipped_params(kind);
  // --stage-axis: one axis of the XY stage exactly as axis-sim track sets it up (its plant, drive and parameters).
  std::optional<axis_sim::StageAxisSetup> stage;
  if (!o.stage_axis.empty()) {
    axis_sim::TrackConfig tc;
    tc.base.compensator = o.compensator;
    try {
      stage = axis_sim::stage_axis_setup(tc, o.stage_axis[0]);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "axisd: --stage-axis: %s\n", e.what());
      return 1;
    }
    ap = stage->axis;
  }
  const double period_s = 1.0 / ap.control_rate_hz;

  Backend backend;
  std::optional<sim_hal::Plant> plant;
  std::optional<sim_hal::SimDrive> sim;
  std::unique_ptr<sim_hal::SimAxis> stage_sim;
  std::unique_ptr<hal::socketcan::SocketCanBus> drive_bus;
  std::optional<hal::cia402::Cia402Drive> master;
  hal::Drive* drive = nullptr;
  if (stage && o.drive == "sim") {
    sim_hal::SimDriveParams dp = stage->drive;
    dp.delay_ticks = o.drive_delay_ticks;  // both 0 unless asked
    dp.rated_torque_milli = static_cast<std::uint32_t>(o.drive_rated_torque_mN);
    stage_sim = std::make_unique<sim_hal::SimAxis>(stage->plant, stage->model, dp);
    backend.sim = &stage_sim->drive();
    drive = &stage_sim->drive();
  } else if (o.drive == "sim") {
    plant.emplace(sim_hal::PlantParams{});  // the paper's plant (sim_hal/plant.hpp), as axis-sim's default
    plant->reset(o.initial_position_m);
    sim_hal::SimDriveParams dp;
    dp.metres_per_count = ap.metres_per_count;
    dp.torque_limit = ap.torque_limit;
    dp.delay_ticks = o.drive_delay_ticks;
    dp.rated_torque_milli = static_cast<std::uint32_t>(o.drive_rated_torque_mN);
    sim.emplace(*plant, dp);
    backend.sim = &*sim;
    drive = &*sim;
  } else {
    hal::socketcan::SocketCanOptions drive_options;
    auto dopen = hal::socketcan::SocketCanBus::open(o.drive_iface, drive_options);
    if (!dopen) {
      std::fprintf(stderr, "axisd: drive interface: %s\n", dopen.error.c_str());
      return 4;
    }
    drive_bus = std::move(dopen.bus);
    hal::cia402::MasterConfig mc;
    mc.drive_node = static_cast<std::uint8_t>(o.drive_node);
    mc.velocity_tpdo = o.drive_velocity_tpdo;
    mc.drive_heartbeat_ms = static_cast<std::uint16_t>(o.drive_heartbeat_ms);
    mc.consumer_heartbeat_ms = static_cast<std::uint16_t>(o.drive_consumer_ms);
    mc.period_us = static_cast<std::uint32_t>(std::lround(period_s * 1e6));
    mc.reaction = o.drive_reaction == "quick-stop" ? hal::cia402::FaultReaction::quick_stop
                                                   : hal::cia402::FaultReaction::zero_torque;
    mc.metres_per_increment = ap.metres_per_count;
    mc.kt = ap.plant.Kt;
    master.emplace(*drive_bus, mc);
    backend.master = &*master;
    backend.drive_bus = &*drive_bus;
    backend.tpdo_window_ns = static_cast<std::int64_t>(o.tpdo_window_us) * 1000;
    drive = &*master;
  }

  firmware::axis::Axis axis(*drive);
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
  if (backend.sim != nullptr) {
    axis.tick();  // a first feedback sample, so that the first status reports the real position
    backend.sim->advance(period_s);
  }

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGUSR1, on_report);
  if (!o.lockstep && o.realtime_priority) try_realtime(o.quiet);
  if (!o.quiet) {
    std::fprintf(stderr, "axisd: node %d on %s, %s, %g Hz, compensator %s, drive %s%s%s%s%s\n", o.node, o.iface.c_str(),
                 o.lockstep ? "lock-step (SYNC frames advance time)" : "real time", ap.control_rate_hz,
                 o.compensator.c_str(), o.drive.c_str(), o.drive == "cia402" ? " on " : "",
                 o.drive == "cia402" ? o.drive_iface.c_str() : "", stage ? ", XY stage axis " : "",
                 stage ? o.stage_axis.c_str() : "");
  }
  boot_drive(backend, period_s, o.quiet);

  axisd::Stats stats;
  Runner runner{node, backend, stats, period_s, bus, o.lockstep, o.stats_json};
  if (o.lockstep) {
    run_lockstep(runner, *socket_bus, o.poll_budget);
  } else {
    run_realtime(runner, o.poll_budget, o.duration_s);
  }

  write_stats(runner, false);
  return 0;
}
