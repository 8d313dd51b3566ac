// The axis controller's two entry points for a platform with the drive on its own CAN bus (docs/architecture.md
// "Contexts"): tick() for the 1 kHz timer interrupt, service() for the main loop. The MCU image calls them from its
// SysTick handler and its main loop; the emulator image and its host twin call them in the same order.
//
// DriveLink is the drive's bus side, run wholly in the tick's context: start() (the boot, non-blocking),
// poll(max_frames) (frames from the drive's bus) and begin_cycle() (timeouts, then SYNC). hal::cia402::Cia402Drive
// is one; a template so that the firmware does not depend on a backend.
#pragma once

#include <atomic>
#include <cstdint>

#include "firmware/node/axis_node.hpp"

namespace firmware::node {

template <typename DriveLink>
class ControllerRunner {
 public:
  // Frames taken from the drive's bus per tick: its TPDO(s) of the last SYNC, a heartbeat, an EMCY, an SDO response
  // (the boot); bxCAN's two FIFOs hold 6. More would wait for the next tick.
  static constexpr int kDriveFramesPerTick = 8;
  // Frames handled per main-loop pass on the protocol bus (then the main loop does its other work).
  static constexpr int kFramesPerService = 16;

  ControllerRunner(AxisNode& node, DriveLink& link) noexcept : node_(node), link_(link) {}

  // The tick's context: the drive's frames of the last SYNC, the node's tick (feedback -> law -> RPDO), then this
  // period's SYNC. The RPDO goes out before the SYNC, so the drive applies it from this SYNC on: the command made
  // from the sample of SYNC n acts from SYNC n+1, one period of transport delay as the certificate assumes.
  void tick() noexcept {
    drive_frames_in();
    node_tick();
    sync_out();
  }
  // tick()'s three steps, public so that a benchmark can time each (docs/performance.md); call them in this order.
  void drive_frames_in() noexcept {
    if (!started_) {
      link_.start();
      started_ = true;
    }
    link_.poll(kDriveFramesPerTick);
  }
  void node_tick() noexcept { node_.tick(); }
  void sync_out() noexcept {
    link_.begin_cycle();
    ticks_.store(ticks_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  }

  // The main loop's context: frames of the protocol bus (replies, prepared parameter writes); returns how many.
  int service() noexcept { return node_.poll(kFramesPerService).frames; }

  // The main loop's context, for the watchdog: true when at least one tick completed since the last call. Feeding
  // the watchdog only then means that a stopped tick and a stuck main loop both let it bite.
  bool tick_ran_since_last_check() noexcept {
    const std::uint32_t t = ticks_.load(std::memory_order_acquire);
    const bool ran = t != checked_;
    checked_ = t;
    return ran;
  }
  [[nodiscard]] std::uint32_t ticks() const noexcept { return ticks_.load(std::memory_order_acquire); }

 private:
  AxisNode& node_;
  DriveLink& link_;
  bool started_ = false;                 // tick context
  std::atomic<std::uint32_t> ticks_{0};  // written by the tick only
  std::uint32_t checked_ = 0;            // main loop
};

}  // namespace firmware::node
