// The CAN image (STM32F405 flash image): boot report, clock tree, the runner (both CAN controllers, the CiA 402
// master, the axis, the node), watchdog, the 1 kHz tick into the runner, and the runner's service loop. No
// semihosting: on a board without a debugger its BKPT would fault.
#include "can_runner.hpp"
#include "firmware/protocol/protocol.hpp"
#include "hal/stm32/board.hpp"
#include "hal/stm32/clock_tree.hpp"
#include "hal/stm32/iwdg.hpp"
#include "hal/stm32/regs.hpp"
#include "hal/stm32/systick.hpp"

#ifndef AXIS_NODE_ID
#error "AXIS_NODE_ID: the node id on the protocol bus (the CMake cache variable of the same name)"
#endif

namespace {

constexpr std::uint8_t kNodeId = AXIS_NODE_ID;
static_assert(kNodeId >= firmware::protocol::kMinNode && kNodeId <= firmware::protocol::kMaxNode,
              "AXIS_NODE_ID outside the protocol's node ids");
constexpr std::uint32_t kTickHz = 1000;
// A parameter write runs the stability certificate in the main loop (double precision, emulated): 3.8 million
// instructions under QEMU -icount for the shipped set, over 23 ms at 168 MHz, and the watchdog is not fed meanwhile.
// 100 ms nominal is 68-188 ms over the LSI's range (hal/stm32/iwdg.hpp): twice the certificate at the fast end.
constexpr std::uint32_t kWatchdogMs = 100;
// The tick above every other interrupt of the image (the CAN lines are at 2): the main loop and the CAN handlers
// never delay it, and it may call send() on both controllers (docs/bxcan.md).
constexpr std::uint8_t kTickPriority = 0;

axis_image::CanRunner* g_runner = nullptr;

void on_tick() { g_runner->tick(); }

}  // namespace

// Strong definitions of the startup's weak IRQ aliases. Enabled in the NVIC by CanRunner::start(), after g_runner
// is set. CAN2's RX0/RX1 stay off (polled by the tick) and keep the default handler.
extern "C" void CAN1_TX_IRQHandler() { g_runner->can1().on_tx_interrupt(); }
extern "C" void CAN1_RX0_IRQHandler() { g_runner->can1().on_rx_interrupt(); }
extern "C" void CAN1_RX1_IRQHandler() { g_runner->can1().on_rx_interrupt(); }
extern "C" void CAN1_SCE_IRQHandler() { g_runner->can1().on_status_interrupt(); }
extern "C" void CAN2_TX_IRQHandler() { g_runner->can2().on_tx_interrupt(); }
extern "C" void CAN2_SCE_IRQHandler() { g_runner->can2().on_status_interrupt(); }

int main() {
  const hal::stm32::BootReport boot = hal::stm32::take_boot_report();
  const hal::stm32::ClockInfo clk = hal::stm32::clock_init();
  // static: constructed here, after the clock, not at boot (its LED pin touches RCC and GPIO).
  static axis_image::CanRunner runner(hal::stm32::board::kStatusLed, boot, kNodeId);
  g_runner = &runner;
  runner.start(clk.apb1_hz);  // bounded even without transceivers: a failed controller is recorded, not waited on
  hal::stm32::iwdg_start(kWatchdogMs);
  if (!hal::stm32::systick_start(clk.core_hz, kTickHz, on_tick, kTickPriority))
    hal::stm32::fault_trap(hal::stm32::FaultKind::software);
  for (;;) {
    runner.service();
    hal::stm32::wfi();  // every interrupt (the tick, CAN1's receive and transmit) wakes the loop
  }
}
