// The whole CAN path in one program, heap-free, for the emulator image and its host twin: the host's setpoint
// frames -> the AxisNode (the main loop) -> the tick (ControllerRunner: the CiA 402 master's poll, the node's tick,
// SYNC) -> the simulated CiA 402 drive (sim_hal::Cia402DriveNode with the paper's plant) -> its TPDO -> the next
// tick. Both buses are in memory (sim_hal::StaticBus). The caller runs tick() in the tick's context and world() in
// the main loop's, one after the other each period: in the image from the SysTick interrupt and the main loop, on
// the host in a plain loop, so that both produce the same result bit for bit.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/node/axis_node.hpp"
#include "firmware/node/runner.hpp"
#include "hal/cia402/master.hpp"
#include "sim_hal/cia402_drive_node.hpp"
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
  void tick() noexcept;
  // The main loop's context after each tick: the drive (another device on the drive's bus) takes its frames and
  // answers, the host sends what the script says for the next tick, and the controller's main loop handles it.
  // False once the case is done.
  bool world() noexcept;
  [[nodiscard]] const CanLoopResult& result() const noexcept { return result_; }

  // For the image's measurements.
  firmware::node::AxisNode& node() noexcept { return node_; }
  hal::cia402::Cia402Drive& master() noexcept { return master_; }
  firmware::node::ControllerRunner<hal::cia402::Cia402Drive>& runner() noexcept { return runner_; }
  sim_hal::StaticBus<64>::Port& host() noexcept { return protocol_bus_.a(); }

 private:
  void host_step() noexcept;
  void drain_host() noexcept;

  sim_hal::StaticBus<64> protocol_bus_;  // a: the host, b: the controller's CAN1
  sim_hal::StaticBus<64> drive_bus_;     // a: the controller's CAN2 (the master), b: the drive
  sim_hal::Cia402DriveNode drive_;
  hal::cia402::Cia402Drive master_;
  firmware::axis::Axis axis_;
  firmware::node::AxisNode node_;
  firmware::node::ControllerRunner<hal::cia402::Cia402Drive> runner_;
  const CanLoopCase* case_ = nullptr;
  std::size_t next_step_ = 0;
  std::uint32_t k_ = 0;
  CanLoopResult result_{};
};

}  // namespace axis_image
