// The fault-injection matrix (docs/safety.md): every fault x the axis states x the compensators, in lock-step, on
// the whole CAN path as the MCU runs it (firmware::node::ControllerRunner: the CiA 402 master's poll, the node's
// tick, SYNC; the host's frames after), with the simulated CiA 402 drive on the paper's plant. For each cell: the
// ticks from the fault becoming observable to the safe state (the axis latched in fault and the drive applying no
// torque), the largest command after it became observable, and whether recovery went only through CLEAR_FAULT.
// The test fails on any cell beyond its fault's bound, and when docs/safety.md's table is not the one measured here
// (AXIS_WRITE_SAFETY_TABLE=path writes the measured table to that file, to paste into docs/safety.md).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"
#include "firmware/node/runner.hpp"
#include "hal/cia402/master.hpp"
#include "sim_hal/cia402_drive_node.hpp"
#include "sim_hal/loopback_can.hpp"

using namespace firmware;
using control::CompensatorKind;
using protocol::Command;

namespace {

constexpr std::uint8_t kNode = 1;
constexpr std::uint8_t kDriveNode = 1;
constexpr int kConsumerMs = 25;     // the master's heartbeat consumer time (the drive produces every 10 ms)
constexpr int kTimeoutTicks = 100;  // the node's setpoint timeout, action fault
constexpr int kHostHeartbeatTicks = 10;

enum class FaultCase : std::uint8_t {
  drive_reported,    // the drive's own fault: EMCY and the statusword's fault bit
  heartbeat_lost,    // the drive's heartbeat stops
  feedback_missing,  // the drive's TPDOs stop
  drive_bus_off,     // the controller's drive bus goes bus-off
  host_timeout,      // the host's heartbeats stop (setpoint timeout, action fault)
  host_bus_off,      // the controller's protocol bus goes bus-off (so the host's heartbeats stop arriving)
  flood,             // 64 garbage frames per tick on the protocol bus for 200 ticks: no fault
  encoder_glitch,    // the drive's position actual jumps by 3000 counts (max_counts_per_tick 2000) and stays so
  feedback_frozen,   // the drive's position actual freezes (velocity actual 0) while the plant moves on
};
constexpr FaultCase kFaults[] = {FaultCase::drive_reported, FaultCase::heartbeat_lost, FaultCase::feedback_missing,
                                 FaultCase::drive_bus_off,  FaultCase::host_timeout,   FaultCase::host_bus_off,
                                 FaultCase::flood,          FaultCase::encoder_glitch, FaultCase::feedback_frozen};
constexpr std::int32_t kGlitchCounts = 3000;
const char* name(FaultCase f) {
  switch (f) {
    case FaultCase::drive_reported: return "drive fault (EMCY, statusword)";
    case FaultCase::heartbeat_lost: return "drive heartbeat lost";
    case FaultCase::feedback_missing: return "drive TPDO missing";
    case FaultCase::drive_bus_off: return "drive bus bus-off";
    case FaultCase::host_timeout: return "host heartbeat lost (setpoint timeout, fault)";
    case FaultCase::host_bus_off: return "protocol bus bus-off";
    case FaultCase::flood: return "garbage flood on the protocol bus";
    case FaultCase::encoder_glitch: return "encoder glitch (position jumps 3000 counts)";
    case FaultCase::feedback_frozen: return "frozen feedback (position held)";
  }
  return "?";
}
// The bound on the ticks from observable to safe, and what "observable" means (docs/safety.md).
int bound(FaultCase f) {
  switch (f) {
    case FaultCase::drive_reported: return 2;    // the EMCY/TPDO arrives, the next tick latches
    case FaultCase::heartbeat_lost: return 2;    // the consumer time expires
    case FaultCase::feedback_missing: return 3;  // after the first missing TPDO's window closed (max_missed 2)
    case FaultCase::drive_bus_off: return 3;     // the master latches at once; the drive's SYNC watch: > 2 periods
    case FaultCase::host_timeout: return 1;      // the setpoint timeout expires
    case FaultCase::host_bus_off: return 1;
    case FaultCase::flood: return 0;
    case FaultCase::encoder_glitch:
      return 1;  // the TPDO with the jump arrives: that tick latches
    // From the first tick with |e| above following_error_limit_counts: following_error_time_ms (100) later.
    case FaultCase::feedback_frozen: return 101;
  }
  return 0;
}

enum class StateCase : std::uint8_t { disabled, at_rest, moving, identifying };
constexpr StateCase kStates[] = {StateCase::disabled, StateCase::at_rest, StateCase::moving, StateCase::identifying};
const char* name(StateCase s) {
  switch (s) {
    case StateCase::disabled: return "disabled";
    case StateCase::at_rest: return "enabled at rest";
    case StateCase::moving: return "moving";
    case StateCase::identifying: return "identifying";
  }
  return "?";
}

// What a fault must lead to in a state: its safe state within its bound, no fault at all, or nothing to watch.
enum class Expect : std::uint8_t { safe_state, no_fault, not_watched };
Expect expect(FaultCase f, StateCase s) {
  // The setpoint timeout watches the host only while the axis follows setpoints (enabled): not while disabled or
  // identifying (the identification is bounded by its own travel window and time).
  if ((f == FaultCase::host_timeout || f == FaultCase::host_bus_off) &&
      (s == StateCase::disabled || s == StateCase::identifying)) {
    return Expect::not_watched;
  }
  if (f == FaultCase::flood) return Expect::no_fault;
  // While disabled a jump only re-bases the estimate (a drive that re-homes after boot), docs/safety.md.
  if (f == FaultCase::encoder_glitch && s == StateCase::disabled) return Expect::no_fault;
  // A frozen reading is observable only through the error it leaves: disabled or at rest there is none, and the
  // axis keeps commanding what it would; identifying, the identification's own bounds stop it.
  if (f == FaultCase::feedback_frozen && s != StateCase::moving) return Expect::no_fault;
  return Expect::safe_state;
}
const char* why_no_fault(FaultCase f) {
  switch (f) {
    case FaultCase::encoder_glitch: return "re-based while disabled";
    case FaultCase::feedback_frozen: return "not observable (docs/safety.md)";
    default: return "no fault";
  }
}

constexpr CompensatorKind kKinds[] = {CompensatorKind::none, CompensatorKind::conventional, CompensatorKind::kubo,
                                      CompensatorKind::proposed, CompensatorKind::proposed_sampled};

struct Rig {
  sim_hal::LoopbackBus drive_bus{2, 512};   // 0: the controller's drive bus (master), 1: the drive
  sim_hal::LoopbackBus proto_bus{2, 8192};  // 0: the controller's protocol bus (node), 1: the host
  sim_hal::Cia402DriveNode drive;
  hal::cia402::Cia402Drive master;
  axis::Axis ax{master};
  node::AxisNode node{ax, proto_bus.port(0), kNode};
  node::ControllerRunner<hal::cia402::Cia402Drive> runner{node, master};
  std::uint32_t tick_count = 0;
  bool host_alive = true;
  int flood_per_tick = 0;
  std::uint32_t replies_last_tick = 0;
  std::uint32_t max_error_replies = 0;
  std::uint64_t rng = 0x9E3779B97F4A7C15ULL;

  static sim_hal::Cia402DriveConfig drive_config() {
    sim_hal::Cia402DriveConfig c;
    c.node_id = kDriveNode;
    c.time_base = sim_hal::TimeBase::sync_count;
    c.heartbeat_ms = 10;
    return c;
  }
  static hal::cia402::MasterConfig master_config() {
    hal::cia402::MasterConfig m;
    m.drive_node = kDriveNode;
    m.drive_heartbeat_ms = 10;
    m.consumer_heartbeat_ms = kConsumerMs;
    return m;
  }
  explicit Rig(CompensatorKind kind)
      : drive(drive_bus.port(1), drive_config()), master(drive_bus.port(0), master_config()) {
    drive.power_on();
    protocol::NodeConfig c;
    c.axis = axis::shipped_params(kind);
    c.node.setpoint_timeout_ms = kTimeoutTicks;  // 1 kHz: ms = ticks
    c.node.timeout_action = protocol::TimeoutAction::fault;
    REQUIRE(node.configure(c) == protocol::ErrorCode::none);
  }
  void host_send(const hal::CanFrame& f) { (void)proto_bus.port(1).send(f); }
  std::uint32_t next() {
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return static_cast<std::uint32_t>(rng);
  }
  // One period: the tick (master poll, node tick, SYNC), the drive's answer, then the host and the main loop.
  void period() {
    runner.tick();
    const std::uint64_t syncs = drive.counters().syncs;
    drive.poll(256);
    if (drive.counters().syncs == syncs) drive.elapse_us(1000);
    ++tick_count;
    if (host_alive && tick_count % kHostHeartbeatTicks == 0)
      host_send(protocol::encode_simple(kNode, Command::host_heartbeat));
    for (int i = 0; i < flood_per_tick; ++i) {
      hal::CanFrame f;
      f.id = next() & 0x7FFU;
      if ((next() & 3U) != 0) f.id = (f.id & 0x1FU) | (std::uint32_t{kNode} << 5);  // mostly the node's own ids
      f.len = static_cast<std::uint8_t>(next() % 9U);
      for (auto& b : f.data) b = static_cast<std::uint8_t>(next());
      host_send(f);
    }
    while (runner.service() > 0) {
    }
    // What the host receives this period: ERROR replies stay within the per-tick budget.
    hal::CanFrame f;
    std::uint32_t errors = 0;
    while (proto_bus.port(1).receive(f) == hal::CanStatus::ok) {
      if (protocol::decode_reply(f).kind == protocol::Reply::Kind::error) ++errors;
    }
    if (errors > max_error_replies) max_error_replies = errors;
  }
  void periods(int n) {
    for (int i = 0; i < n; ++i) period();
  }
  [[nodiscard]] bool drive_applies_no_torque() const {
    return drive.state() != hal::cia402::State::operation_enabled || drive.target_torque() == 0;
  }
};

struct Cell {
  bool applicable = true;
  int ticks = 0;           // observable -> safe
  double max_command = 0;  // |u_c| from observable on (before the safe state; after it the command is 0)
  bool latched = true;     // stayed in fault with the cause gone, until CLEAR_FAULT
  bool recovered = true;   // CLEAR_FAULT, then ENABLE, brought the axis back
  bool faulted = true;     // the axis latched a fault at all (flood: must not)
};

Cell run_cell(FaultCase f, StateCase s, CompensatorKind kind) {
  Rig r(kind);
  Cell cell;
  // Boot, then bring the axis into the state.
  for (int i = 0; i < 400 && r.master.boot_phase() != hal::cia402::BootPhase::operational; ++i) r.period();
  REQUIRE(r.master.boot_phase() == hal::cia402::BootPhase::operational);
  r.periods(20);
  if (s != StateCase::disabled) {
    r.host_send(protocol::encode_simple(kNode, Command::enable));
    r.periods(50);
    REQUIRE(r.ax.state() == axis::AxisState::enabled);
  }
  if (s == StateCase::moving) {
    r.host_send(protocol::encode_move(kNode, r.ax.telemetry().position_counts + 20000));
    r.periods(50);
    REQUIRE(r.node.profile().active());
  }
  if (s == StateCase::identifying) {
    REQUIRE(r.ax.start_identification(axis::IdentificationConfig{}));  // the tick's context: this thread
    r.periods(50);
    REQUIRE(r.ax.state() == axis::AxisState::identifying);
  }
  const Expect want = expect(f, s);
  if (want == Expect::not_watched) {
    cell.applicable = false;
    return cell;
  }
  // Inject, right after a host heartbeat and a drive heartbeat (so that the observable tick is exact).
  while (r.tick_count % kHostHeartbeatTicks != 0) r.period();
  const std::uint32_t hb_before = r.master.counters().heartbeats;
  const std::uint32_t missed_before = r.master.counters().feedback_missed;
  std::uint32_t observable = 0;
  const std::uint32_t t0 = r.tick_count;
  switch (f) {
    case FaultCase::drive_reported:
      r.drive.raise_fault(0x2310);  // CiA 301: current, continuous over current
      observable = t0 + 1;          // its frames are on the bus for the next tick's poll
      break;
    case FaultCase::heartbeat_lost: {
      // Stop right after a heartbeat reached the master: observable when the consumer time has passed since.
      std::uint32_t last = 0;
      for (int i = 0; i < 20; ++i) {
        const std::uint32_t hb = r.master.counters().heartbeats;
        r.period();
        if (r.master.counters().heartbeats != hb) {
          last = r.tick_count;
          break;
        }
      }
      REQUIRE(last != 0);
      r.drive.set_heartbeat_enabled(false);
      observable = last + kConsumerMs;
      break;
    }
    case FaultCase::feedback_missing: r.drive.set_drop_all_tpdos(true); break;  // observable: the first miss
    case FaultCase::drive_bus_off:
      r.drive_bus.port(0).force_bus_state(hal::BusState::bus_off);
      observable = t0 + 1;
      break;
    case FaultCase::host_timeout:
      r.host_alive = false;
      observable = t0 + kTimeoutTicks;  // t0's heartbeat was the last one the node saw
      break;
    case FaultCase::host_bus_off:
      r.proto_bus.port(0).force_bus_state(hal::BusState::bus_off);
      r.host_alive = false;  // nothing the host sends arrives
      observable = t0 + kTimeoutTicks;
      break;
    case FaultCase::flood:
      r.flood_per_tick = 64;
      observable = t0 + 1;
      break;
    case FaultCase::encoder_glitch:
      r.drive.add_encoder_jump_counts(kGlitchCounts);
      observable = t0 + 1;  // sampled at the next SYNC, read by that tick
      break;
    case FaultCase::feedback_frozen: r.drive.set_encoder_frozen(true); break;  // observable: |e| over the limit
  }
  (void)hb_before;
  int safe_at = -1;
  for (int i = 0; i < 400; ++i) {
    r.period();
    if (f == FaultCase::feedback_missing && observable == 0 && r.master.counters().feedback_missed != missed_before) {
      observable = r.tick_count;  // the first period whose TPDO's window closed empty
    }
    if (f == FaultCase::feedback_frozen && observable == 0 && r.ax.state() == axis::AxisState::enabled) {
      const auto& t = r.ax.telemetry();
      const std::int64_t e = static_cast<std::int64_t>(t.target_counts) - t.position_counts;
      if (std::llabs(e) > r.node.config().axis.faults.following_error_limit_counts) observable = r.tick_count;
    }
    const bool after_observable = observable != 0 && r.tick_count >= observable;
    if (after_observable && safe_at < 0) {
      const double u = std::fabs(static_cast<double>(r.ax.telemetry().law.u_c));
      if (u > cell.max_command) cell.max_command = u;
      if (r.ax.state() == axis::AxisState::fault && r.drive_applies_no_torque()) {
        safe_at = static_cast<int>(r.tick_count - observable);
      }
    }
    if (want == Expect::no_fault && r.tick_count >= t0 + 200) break;
  }
  if (want == Expect::no_fault) {
    r.flood_per_tick = 0;
    r.drive.set_encoder_frozen(false);
    cell.faulted = r.ax.state() == axis::AxisState::fault;
    cell.ticks = 0;
    cell.latched = true;
    cell.recovered = !cell.faulted;
    CHECK(r.max_error_replies <= static_cast<std::uint32_t>(node::AxisNode::kErrorRepliesPerTick));
    return cell;
  }
  cell.ticks = safe_at;
  // The cause goes away; the axis must stay latched until CLEAR_FAULT.
  r.drive.set_heartbeat_enabled(true);
  r.drive.set_drop_all_tpdos(false);
  r.drive.set_encoder_frozen(false);
  r.drive_bus.port(0).force_bus_state(hal::BusState::error_active);
  r.proto_bus.port(0).force_bus_state(hal::BusState::error_active);
  r.host_alive = true;
  for (int i = 0; i < 200; ++i) {
    r.period();
    if (r.ax.state() != axis::AxisState::fault) cell.latched = false;
    if (std::fabs(r.ax.telemetry().law.u_c) > 0.0F) cell.latched = false;
  }
  r.host_send(protocol::encode_simple(kNode, Command::clear_fault));
  // A drive that lost its link boots again after the reset (NMT and the SDOs): up to a few hundred ticks.
  for (int i = 0; i < 600 && r.ax.state() == axis::AxisState::fault; ++i) r.period();
  r.periods(300);
  r.host_send(protocol::encode_simple(kNode, Command::enable));
  for (int i = 0; i < 600 && r.ax.state() != axis::AxisState::enabled; ++i) r.period();
  cell.recovered = r.ax.state() == axis::AxisState::enabled;
  return cell;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

}  // namespace

TEST_CASE("fault matrix: every fault in every state with every compensator reaches its safe state in bound",
          "[fault_matrix]") {
  std::ostringstream table;
  table << "| fault | axis state | bound [ticks] | ticks to safe (none / conventional / kubo / proposed / "
           "proposed-sampled) | largest command after observable [N] | latched until CLEAR_FAULT | recovered |\n";
  table << "|---|---|---|---|---|---|---|\n";
  for (FaultCase f : kFaults) {
    for (StateCase s : kStates) {
      std::string ticks, latched = "yes", recovered = "yes";
      double worst_u = 0.0;
      bool applicable = true;
      for (CompensatorKind k : kKinds) {
        INFO(name(f) << " / " << name(s) << " / compensator " << static_cast<int>(k));
        const Cell c = run_cell(f, s, k);
        if (!c.applicable) {
          applicable = false;
          break;
        }
        if (expect(f, s) == Expect::no_fault) {
          CHECK_FALSE(c.faulted);
          ticks += std::string(ticks.empty() ? "" : " / ") + (c.faulted ? "FAULT" : "no fault");
        } else {
          CHECK(c.ticks >= 0);
          CHECK(c.ticks <= bound(f));
          CHECK(c.latched);
          CHECK(c.recovered);
          ticks += std::string(ticks.empty() ? "" : " / ") + std::to_string(c.ticks);
          if (!c.latched) latched = "NO";
          if (!c.recovered) recovered = "NO";
        }
        if (c.max_command > worst_u) worst_u = c.max_command;
      }
      if (!applicable) {
        table << "| " << name(f) << " | " << name(s)
              << " | - | not watched: the setpoint timeout counts only while enabled | - | - | - |\n";
        continue;
      }
      if (expect(f, s) == Expect::no_fault) {
        table << "| " << name(f) << " | " << name(s) << " | " << why_no_fault(f) << " | " << ticks << " | "
              << fmt(worst_u) << " (the law's own) | - | - |\n";
      } else {
        table << "| " << name(f) << " | " << name(s) << " | " << bound(f) << " | " << ticks << " | " << fmt(worst_u)
              << " | " << latched << " | " << recovered << " |\n";
      }
    }
  }
  const std::string measured = table.str();
  if (const char* out = std::getenv("AXIS_WRITE_SAFETY_TABLE")) std::ofstream(out) << measured;
  // docs/safety.md carries this table between its markers: it must be the one measured.
  std::ifstream doc(std::string(AXIS_SOURCE_DIR) + "/docs/safety.md");
  REQUIRE(doc.good());
  std::stringstream ss;
  ss << doc.rdbuf();
  const std::string text = ss.str();
  const std::string begin = "<!-- fault matrix: begin (tests/test_fault_matrix.cpp) -->\n";
  const std::string end = "<!-- fault matrix: end -->";
  const auto b = text.find(begin);
  const auto e = text.find(end);
  REQUIRE(b != std::string::npos);
  REQUIRE(e != std::string::npos);
  CHECK(text.substr(b + begin.size(), e - b - begin.size()) == measured);
}

// The one cell the matrix cannot bound: a frozen reading during the identification's break-away ramp looks like a
// mass that has not broken away yet. What bounds it is the ramp itself (docs/safety.md): the command never exceeds
// max_command, and the identification aborts (no_breakaway) when the ramp reaches it, at max_command / ramp_rate
// after its wait for rest.
TEST_CASE("fault matrix: a frozen encoder during identification ends with the ramp, at max_command", "[fault_matrix]") {
  Rig r(CompensatorKind::proposed_sampled);
  for (int i = 0; i < 400 && r.master.boot_phase() != hal::cia402::BootPhase::operational; ++i) r.period();
  r.host_send(protocol::encode_simple(kNode, Command::enable));
  r.periods(50);
  const axis::IdentificationConfig cfg{};
  REQUIRE(r.ax.start_identification(cfg));
  r.period();
  r.drive.set_encoder_frozen(true);
  const double x0_m = r.drive.sensed_state().x_m;
  double travel_m = 0.0, largest_N = 0.0;
  int ticks = 0;
  for (; ticks < 20000 && r.ax.state() == axis::AxisState::identifying; ++ticks) {
    r.period();
    travel_m = std::max(travel_m, std::fabs(r.drive.sensed_state().x_m - x0_m));
    largest_N = std::max(largest_N, std::fabs(static_cast<double>(r.ax.telemetry().law.u_c)));
  }
  // The identification first waits for rest (rest_time_s), then ramps from 0.
  const double ramp_s = static_cast<double>(cfg.rest_time_s + cfg.max_command / cfg.ramp_rate_Nps);
  WARN("frozen encoder while identifying: ended after "
       << ticks << " ticks (" << axis::to_string(r.ax.identification().reason) << "), largest command " << largest_N
       << " N, the unobserved plant travelled " << travel_m << " m");
  CHECK(r.ax.state() == axis::AxisState::disabled);
  CHECK(r.ax.identification().reason == axis::IdentAbort::no_breakaway);
  CHECK(largest_N <= static_cast<double>(cfg.max_command));
  CHECK(ticks <= static_cast<int>(ramp_s * 1000.0) + 10);
}
