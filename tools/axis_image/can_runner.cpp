#include "can_runner.hpp"

#include "firmware/axis/shipped.hpp"
#include "firmware/protocol/protocol.hpp"
#include "hal/stm32/board.hpp"
#include "hal/stm32/iwdg.hpp"
#include "hal/stm32/regs.hpp"
#include "hal/stm32/systick.hpp"

namespace axis_image {

namespace bx = hal::stm32::bxcan;
namespace protocol = firmware::protocol;

namespace {

// Below the tick (priority 0, SysTick), all four CAN lines at one priority: RX0 and RX1 must not nest (one producer
// of the receive ring), and TX/SCE touch state of their own (docs/bxcan.md).
constexpr unsigned kCanIrqPriority = 2;
constexpr std::uint32_t kLedSlotTicks = 100;  // 100 ms at the 1 kHz tick
constexpr std::uint8_t kLedSlots = 20;        // one 2 s frame

hal::cia402::MasterConfig master_config() noexcept {
  // MasterConfig's defaults (1 kHz, heartbeats, timeouts, zero-torque reaction) with the shipped encoder scale and
  // Kt, as axisd sets them, so that the two cannot disagree.
  const firmware::axis::AxisParams p = firmware::axis::shipped_params();
  hal::cia402::MasterConfig m;
  m.drive_node = CanRunner::kDriveNode;
  m.metres_per_increment = p.metres_per_count;
  m.kt = p.plant.Kt;
  return m;
}

bool usable(bx::InitResult r) noexcept { return r == bx::InitResult::ok || r == bx::InitResult::init_leave_timeout; }

void enable_irq(unsigned irq) noexcept {
  hal::stm32::nvic::set_priority(irq, kCanIrqPriority);
  hal::stm32::nvic::enable(irq);
}

}  // namespace

CanRunner::CanRunner(hal::stm32::Pin led, const hal::stm32::BootReport& boot, std::uint8_t node_id) noexcept
    : boot_(boot),
      can1_(bx::Mmio::can1()),
      can2_(bx::Mmio::can2()),
      master_(can2_, master_config()),
      axis_(master_),
      node_(axis_, can1_, node_id),
      runner_(node_, master_),
      led_(led) {}

void CanRunner::start(std::uint32_t apb1_hz) noexcept {
  hal::stm32::board::init_can();
  bx::Config c1;
  c1.apb1_hz = apb1_hz;
  c1.rx_interrupts = true;  // the main loop may be busy for milliseconds (a certificate): the ring holds 32 frames
  can_report_.can1 = can1_.init(c1);
  bx::Config c2 = c1;
  c2.rx_interrupts = false;  // the master's poll() takes the drive's frames in the tick, from the FIFOs
  can_report_.can2 = can2_.init(c2);
  // CAN1: this node's ids (node << 5, both directions: frames of a second node with our id count as conflicts) and
  // the broadcast SYNC, as axisd sets its socket's filters. CAN2 keeps init()'s accept-all: it is the drive's bus.
  const hal::CanFilter filters[] = {
      {static_cast<std::uint32_t>(node_.node_id()) << 5, 0x7E0U, false},
      {protocol::can_id(protocol::kBroadcastNode, protocol::kSyncCommand), 0x7FFU, false},
  };
  (void)can1_.set_filters(filters, sizeof filters / sizeof filters[0]);

  // The shipped set passes its own validation (certificate included); a refusal leaves the axis disabled with the
  // defaults, not unsafe, and shows on the LED.
  protocol::NodeConfig nc;
  nc.axis = firmware::axis::shipped_params();
  can_report_.configured = node_.configure(nc) == protocol::ErrorCode::none;

  // A controller that did not come up raises no interrupt worth taking: its lines stay off (the weak default
  // handler would record an unexpected IRQ). CAN2's RX0/RX1 stay off in any case: it is polled.
  namespace irq = hal::stm32::irq;
  if (usable(can_report_.can1)) {
    enable_irq(irq::CAN1_TX);
    enable_irq(irq::CAN1_RX0);
    enable_irq(irq::CAN1_RX1);
    enable_irq(irq::CAN1_SCE);
  }
  if (usable(can_report_.can2)) {
    enable_irq(irq::CAN2_TX);
    enable_irq(irq::CAN2_SCE);
  }
}

void CanRunner::service() noexcept {
  (void)runner_.service();
  // Fed only when a tick has run since the last feed: a stopped tick (SysTick, a stuck higher priority interrupt)
  // and a stuck main loop both end in a reset, with IWDGRSTF telling which kind it was.
  if (runner_.tick_ran_since_last_check()) hal::stm32::iwdg_feed();
  update_led();
}

bool CanRunner::can_down(Can& can, bx::InitResult r) noexcept {
  if (r == bx::InitResult::ok) return false;
  // No 11 recessive bits at init (no transceiver, bus held dominant): down until the controller joins by itself.
  if (r == bx::InitResult::init_leave_timeout) return (can.regs().read(bx::Reg::MSR) & bx::msr::INAK) != 0;
  return true;
}

LedPattern CanRunner::led_pattern() noexcept {
  if (can_down(can1_, can_report_.can1) || can_down(can2_, can_report_.can2)) return LedPattern::can_failed;
  const bool alarm = node_.axis().state() == firmware::axis::AxisState::fault || !can_report_.configured ||
                     boot_.had_fault() || boot_.watchdog_reset();
  return alarm ? LedPattern::alarm : LedPattern::healthy;
}

void CanRunner::update_led() noexcept {
  const std::uint32_t now = hal::stm32::systick_ticks();
  if (static_cast<std::int32_t>(now - led_next_tick_) < 0) return;
  led_next_tick_ = now + kLedSlotTicks;
  led_slot_ = static_cast<std::uint8_t>(led_slot_ + 1U < kLedSlots ? led_slot_ + 1U : 0U);
  bool on = false;
  switch (led_pattern()) {
    case LedPattern::can_failed: {
      // Flash count = which bus: 2 CAN1 (protocol), 3 CAN2 (drive), 4 both; 100 ms on, 100 ms off, then dark.
      const bool down1 = can_down(can1_, can_report_.can1);
      const bool down2 = can_down(can2_, can_report_.can2);
      const unsigned flashes = down1 && down2 ? 4U : (down1 ? 2U : 3U);
      on = led_slot_ < 2U * flashes && led_slot_ % 2U == 0U;
      break;
    }
    case LedPattern::alarm: on = led_slot_ % 2U == 0U; break;    // 100 ms on, 100 ms off
    case LedPattern::healthy: on = led_slot_ % 10U < 5U; break;  // 500 ms on, 500 ms off
  }
  led_.set(on);
}

}  // namespace axis_image
