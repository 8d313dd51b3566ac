// The whole CAN path in one program, heap-free, for the emulator image and its host twin: the host's setpoint
// frames -> the AxisNode (the main loop) -> the tick (ControllerRunner: the CiA 402 master's poll, the node's tick,
// SYNC) -> the simulated CiA 402 drive (sim_hal::Cia402DriveNode with the paper's plant) -> its TPDO -> the next
// tick. Both buses are in memory (sim_hal::StaticBus). Each period the caller runs tick() (the controller's tick)
// and drive() (the drive, another device: it answers the SYNC) in the tick's context, then host() in the main
// loop's (the host's frames, the controller's main loop): in the image from the SysTick interrupt and the main loop,
// on the host in a plain loop, so that both produce the same result bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/node/axis_node.hpp"
#include "firmware/node/runner.hpp"
#include "hal/cia402/master.hpp"
#include "sim_hal/cia402_drive_node.hpp"
#include "sim_hal/emu_cases.hpp"
#include "sim_hal/static_bus.hpp"

namespace axis_image {

// A host frame at a tick of the script.
struct ScriptStep {
  std::uint32_t tick;
  enum class Kind : std::uint8_t { enable, disable, move, set_fo_pos, heartbeat } kind;
  std::int32_t value;  // move: target counts; set_fo_pos: f_o+ in mN
};

struct CanLoopCase {
  const char* name;
  double initial_position_m;  // where the drive's plant is at power-on
  const ScriptStep* script;
  std::size_t steps;
  std::uint32_t ticks;
};
std::size_t can_loop_case_count() noexcept;
const CanLoopCase& can_loop_case_at(std::size_t i) noexcept;

struct CanLoopResult {
  std::uint32_t ticks = 0;
  std::int32_t final_counts = 0;  // the axis's position at the end
  std::uint32_t boot_ticks = 0;   // ticks until the master was operational
  std::uint32_t replies = 0;      // frames the host received (ACKs, STATUS, MOTION, HEARTBEAT, ...)
  std::uint32_t errors = 0;       // ERROR replies among them
  std::uint8_t state = 0;         // the axis state at the end (firmware::axis::AxisState)
  std::uint8_t fault = 0;         // and its fault
  std::uint64_t hash = 0;         // FNV-1a over every tick's position count and command bits
};

class CanLoop {
 public:
  static constexpr std::uint8_t kNode = 1;
  static constexpr std::uint8_t kDriveNode = 1;
  CanLoop() noexcept;
  CanLoop(const CanLoop&) = delete;
  CanLoop& operator=(const CanLoop&) = delete;

  // Powers everything on for case c (the axis configured with the shipped parameters before the tick starts, as
  // the image does at boot). False if the firmware refused them.
  bool start(const CanLoopCase& c) noexcept;
  // The tick's context: one period of the controller.
  void tick() noexcept { tick(nullptr, nullptr); }
  // The same, timing its three steps with a down-counting probe (the image passes SysTick VAL).
  using Probe = std::uint32_t (*)();
  struct TickSplit {
    std::uint32_t drive_in = 0;  // the master's poll: the drive's frames of the last SYNC
    std::uint32_t node = 0;      // the node's tick: take-over, profile, the axis tick (RPDO), status frames
    std::uint32_t sync_out = 0;  // begin_cycle: timeouts, SYNC
  };
  void tick(Probe probe, TickSplit* split) noexcept;
  // After tick(), in the same context: the drive takes its frames (SYNC, RPDO, SDOs) and answers.
  void drive() noexcept;
  // The main loop's context after each period: the host takes the replies and sends what the script says for the
  // next tick, and the controller's main loop handles it. False once the case is done.
  bool host() noexcept;
  // The results so far (host() updates them).
  [[nodiscard]] const CanLoopResult& result() const noexcept { return result_; }
  // "case NAME ..." with every figure of result(): the line the image and its host twin must print alike.
  [[nodiscard]] sim_hal::emu::Line summary() const noexcept;
  // With a probe: the counts of the last host()'s runner.service() call and the frames it handled.
  void set_service_probe(Probe probe) noexcept { service_probe_ = probe; }
  [[nodiscard]] std::uint32_t last_service_counts() const noexcept { return service_counts_; }
  [[nodiscard]] int last_service_frames() const noexcept { return service_frames_; }

  // For the image's measurements.
  firmware::node::AxisNode& node() noexcept { return node_; }
  hal::cia402::Cia402Drive& master() noexcept { return master_; }
  firmware::node::ControllerRunner<hal::cia402::Cia402Drive>& runner() noexcept { return runner_; }
  firmware::axis::Axis& axis() noexcept { return axis_; }
  // The host stops listening: the controller's frames to it are dropped (for a main loop that calls node().handle()
  // itself while the tick sends status frames).
  void deafen_host() noexcept { protocol_bus_.a().set_discard(true); }

 private:
  void host_step() noexcept;
  void drain_host() noexcept;
  sim_hal::StaticBus<32>::Port& host_port() noexcept { return protocol_bus_.a(); }

  sim_hal::StaticBus<32> protocol_bus_;  // a: the host, b: the controller's CAN1
  sim_hal::StaticBus<16> drive_bus_;     // a: the controller's CAN2 (the master), b: the drive
  sim_hal::Cia402DriveNode drive_;
  hal::cia402::Cia402Drive master_;
  firmware::axis::Axis axis_;
  firmware::node::AxisNode node_;
  firmware::node::ControllerRunner<hal::cia402::Cia402Drive> runner_;
  const CanLoopCase* case_ = nullptr;
  std::size_t next_step_ = 0;
  std::uint32_t k_ = 0;
  CanLoopResult result_{};
  Probe service_probe_ = nullptr;
  std::uint32_t service_counts_ = 0;
  int service_frames_ = 0;
};

}  // namespace axis_image
