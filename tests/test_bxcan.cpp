// The STM32F405 bxCAN driver (hal/stm32/bxcan) against the register model of tests/bxcan_model.hpp: the
// initialisation handshake and its timeouts, bit timing, filters end to end, transmit order and the two rings,
// receive with overruns, bus errors and automatic bus-off recovery.
#include <catch2/catch.hpp>
#include <cstdint>
#include <vector>

#include "bxcan_model.hpp"
#include "hal/can.hpp"
#include "hal/stm32/bxcan.hpp"
#include "hal/stm32/bxcan_mmio.hpp"

using bxcan_model::BxCanModel;
using hal::BusState;
using hal::CanFilter;
using hal::CanFrame;
using hal::CanStatus;
using hal::stm32::bxcan::BxCan;
using hal::stm32::bxcan::compute_bit_timing;
using hal::stm32::bxcan::Config;
using hal::stm32::bxcan::InitResult;
using hal::stm32::bxcan::Reg;

namespace bx = hal::stm32::bxcan;

namespace {

using Driver = BxCan<BxCanModel::Port>;

CanFrame frame(std::uint32_t id, std::uint8_t len = 0, std::uint8_t flags = 0, std::uint8_t seed = 1) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.flags = flags;
  for (std::size_t i = 0; i < len && (flags & CanFrame::kRemote) == 0; ++i)
    f.data[i] = static_cast<std::uint8_t>(seed + i);
  return f;
}

// A controller, its driver and a stand-in for the NVIC that runs the pending handlers.
struct Rig {
  explicit Rig(BxCanModel::Controller c = BxCanModel::Controller::can1, Config config = {}) : model(c) {
    REQUIRE(can.init(config) == InitResult::ok);
  }
  // Runs the handlers whose lines are asserted until none is (bounded), in interrupt context.
  void service() {
    const bool was = model.in_interrupt;
    model.in_interrupt = true;
    for (int round = 0; round < 64; ++round) {
      bool any = false;
      if (model.tx_line()) {
        model.tx_pended = false;  // the NVIC clears the pending bit on entry
        can.on_tx_interrupt();
        any = true;
      }
      if (model.rx_line(0) || model.rx_line(1)) {
        can.on_rx_interrupt();
        any = true;
      }
      if (model.sce_line()) {
        can.on_status_interrupt();
        any = true;
      }
      if (!any) break;
    }
    model.in_interrupt = was;
  }
  // Puts everything queued on the wire: the hardware sends, the TX interrupt refills.
  void transmit_all() {
    service();
    for (int i = 0; i < 200 && model.transmit_next() >= 0; ++i) service();
  }

  BxCanModel model;
  Driver can{model.port()};
};

std::vector<std::uint32_t> wire_ids(const BxCanModel& m) {
  std::vector<std::uint32_t> ids;
  for (const auto& w : m.wire) ids.push_back(w.id);
  return ids;
}

}  // namespace

// ---- register map and model -----------------------------------------------------------------------------------

TEST_CASE("bxcan register offsets follow RM0090", "[bxcan]") {
  STATIC_REQUIRE(static_cast<unsigned>(bx::tir(2)) == 0x1A0);
  STATIC_REQUIRE(static_cast<unsigned>(bx::tdhr(2)) == 0x1AC);
  STATIC_REQUIRE(static_cast<unsigned>(bx::rir(1)) == 0x1C0);
  STATIC_REQUIRE(static_cast<unsigned>(bx::rdhr(1)) == 0x1CC);
  STATIC_REQUIRE(static_cast<unsigned>(bx::fr1(0)) == 0x240);
  STATIC_REQUIRE(static_cast<unsigned>(bx::fr2(27)) == 0x31C);
  STATIC_REQUIRE(bx::tsr::TME(0) == (1U << 26));
  STATIC_REQUIRE(bx::tsr::RQCP(2) == (1U << 16));
}

TEST_CASE("bxcan model starts in the reset state of RM0090 and ignores protected writes", "[bxcan]") {
  BxCanModel m;
  CHECK(m.peek(Reg::MCR) == 0x00010002U);
  CHECK(m.peek(Reg::MSR) == 0x00000C02U);
  CHECK(m.peek(Reg::TSR) == 0x1C000000U);
  CHECK(m.peek(Reg::FMR) == 0x2A1C0E01U);
  CHECK(m.asleep());
  // BTR only in initialisation mode.
  m.write(Reg::BTR, 0x12345U);
  CHECK(m.btr_writes_ignored == 1);
  CHECK(m.peek(Reg::BTR) != 0x12345U);
  // FS1R only with FINIT; an active bank only with FINIT.
  m.write(Reg::FMR, 0x2A1C0E00U);
  m.write(Reg::FS1R, 1U);
  m.write(Reg::FA1R, 1U);
  m.write(bx::fr1(0), 0xABCU);
  CHECK(m.filter_writes_ignored == 2);
  CHECK(m.peek(Reg::FS1R) == 0);
  // A pending mailbox is write-protected.
  m.write(bx::tir(0), 0x123U << 21 | 1U);
  m.write(bx::tdlr(0), 0xFFU);
  CHECK(m.mailbox_writes_ignored == 1);
  CHECK(m.peek(Reg::TSR) == 0x18000000U + (1U << 24));  // TME1, TME2; CODE = 1
}

// ---- bit timing -----------------------------------------------------------------------------------------------

TEST_CASE("bxcan bit timing for 1 Mbit/s from 42 MHz", "[bxcan]") {
  constexpr auto t = compute_bit_timing(42'000'000, 1'000'000);
  STATIC_REQUIRE(t.has_value());
  CHECK((t->tq_per_bit() == 14 || t->tq_per_bit() == 21));
  CHECK(t->sample_point_permille() >= 800);
  CHECK(t->sample_point_permille() <= 900);
  CHECK(42'000'000U % (t->prescaler * t->tq_per_bit()) == 0);
  CHECK(42'000'000U / (t->prescaler * t->tq_per_bit()) == 1'000'000U);
  // By hand from RM0090: BRP = 2 (prescaler 3: tq = 3 / 42 MHz = 71.4 ns), TS1 = 10 (BS1 = 11), TS2 = 1 (BS2 = 2),
  // SJW = 1 (2 tq): bit = tq * (1 + 11 + 2) = 14 tq = 1.000 us, sample point 12/14 = 85.7 %.
  // BTR = SJW << 24 | TS2 << 20 | TS1 << 16 | BRP = 0x01000000 | 0x00100000 | 0x000A0000 | 0x2.
  CHECK(t->btr() == 0x011A0002U);
  CHECK(t->prescaler == 3);
  CHECK(t->bs1 == 11);
  CHECK(t->bs2 == 2);
  CHECK(t->sjw == 2);
  CHECK(t->sample_point_permille() == 857);
}

TEST_CASE("bxcan bit timing table for 500k 250k and 125k", "[bxcan]") {
  struct Row {
    std::uint32_t bitrate;
    unsigned prescaler, tq, permille;
    std::uint32_t btr;
  };
  const Row rows[] = {
      {500'000, 6, 14, 857, 0x011A0005U}, {250'000, 12, 14, 857, 0x011A000BU}, {125'000, 21, 16, 875, 0x011C0014U}};
  for (const Row& r : rows) {
    INFO(r.bitrate);
    const auto t = compute_bit_timing(bx::kApb1Hz, r.bitrate);
    REQUIRE(t.has_value());
    CHECK(t->prescaler == r.prescaler);
    CHECK(t->tq_per_bit() == r.tq);
    CHECK(t->sample_point_permille() == r.permille);
    CHECK(t->btr() == r.btr);
    CHECK(bx::kApb1Hz / (t->prescaler * t->tq_per_bit()) == r.bitrate);
    CHECK(bx::kApb1Hz % (t->prescaler * t->tq_per_bit()) == 0);
    CHECK((t->bs1 >= 1 && t->bs1 <= 16 && t->bs2 >= 2 && t->bs2 <= 8 && t->sjw >= 1 && t->sjw <= 4));
  }
}

TEST_CASE("bxcan bit timing refuses rates without an exact divisor", "[bxcan]") {
  STATIC_REQUIRE(!compute_bit_timing(42'000'000, 800'000).has_value());  // 52.5 tq per bit
  CHECK(!compute_bit_timing(42'000'000, 33'333).has_value());
  CHECK(!compute_bit_timing(42'000'000, 1'000).has_value());  // would need a prescaler above 1024
  CHECK(!compute_bit_timing(42'000'000, 0).has_value());
  CHECK(!compute_bit_timing(42'000'000, 2'000'000).has_value());  // above classic CAN's 1 Mbit/s
  CHECK(!compute_bit_timing(0, 500'000).has_value());
  CHECK(compute_bit_timing(36'000'000, 1'000'000).has_value());  // another clock: 36 = 2 x 18 tq
}

// ---- initialisation -------------------------------------------------------------------------------------------

TEST_CASE("bxcan init handshake reaches normal mode with the documented MCR and BTR", "[bxcan]") {
  BxCanModel m;
  m.sleep_exit_reads = 40;
  m.init_enter_reads = 70;
  m.init_leave_reads = 90;
  Driver can(m.port());
  REQUIRE(can.init(Config{}) == InitResult::ok);
  CHECK(m.on_bus());
  const std::uint32_t mcr = m.peek(Reg::MCR);
  CHECK((mcr & bx::mcr::ABOM) != 0);
  CHECK((mcr & bx::mcr::AWUM) != 0);
  CHECK((mcr & bx::mcr::TXFP) != 0);
  CHECK((mcr & bx::mcr::DBF) != 0);  // reset value kept
  CHECK((mcr & (bx::mcr::NART | bx::mcr::INRQ | bx::mcr::SLEEP | bx::mcr::TTCM | bx::mcr::RFLM)) == 0);
  CHECK(m.peek(Reg::BTR) == 0x011A0002U);
  CHECK(m.btr_writes_ignored == 0);
  const std::uint32_t ier = m.peek(Reg::IER);
  CHECK((ier & (bx::ier::TMEIE | bx::ier::FMPIE0 | bx::ier::FMPIE1 | bx::ier::FOVIE0 | bx::ier::FOVIE1)) != 0);
  CHECK((ier & bx::ier::ERRIE) != 0);
  CHECK(m.peek(Reg::FA1R) == 1U);  // accept-all in bank 0
  CHECK(!m.filter_init());
  CHECK(to_string(InitResult::ok) == std::string("ok"));
}

TEST_CASE("bxcan init gives up when sleep is never left", "[bxcan]") {
  BxCanModel m;
  m.sleep_exit_reads = BxCanModel::kNever;
  Driver can(m.port());
  Config c;
  c.timeout_loops = 1000;
  CHECK(can.init(c) == InitResult::sleep_exit_timeout);
  CHECK(m.msr_reads == 1000);
  CHECK(can.send(frame(0x10)) == CanStatus::io_error);
}

TEST_CASE("bxcan init gives up when initialisation mode is never entered", "[bxcan]") {
  BxCanModel m;
  m.init_enter_reads = BxCanModel::kNever;
  Driver can(m.port());
  Config c;
  c.timeout_loops = 500;
  CHECK(can.init(c) == InitResult::init_enter_timeout);
  CHECK(m.msr_reads <= 1000);
  CHECK(m.btr_writes_ignored == 0);  // never tried outside initialisation
  CHECK(to_string(InitResult::init_enter_timeout) == std::string("init_enter_timeout"));
}

TEST_CASE("bxcan init reports a bus that is never idle and joins later", "[bxcan]") {
  BxCanModel m;
  m.bus_idle = false;
  Driver can(m.port());
  Config c;
  c.timeout_loops = 300;
  REQUIRE(can.init(c) == InitResult::init_leave_timeout);
  CHECK(m.in_init_mode());
  CHECK(m.peek(Reg::BTR) == 0x011A0002U);
  // The request to leave stands: a frame queues, and goes out once the bus is idle.
  REQUIRE(can.send(frame(0x42, 1)) == CanStatus::ok);
  can.on_tx_interrupt();
  CHECK(m.transmit_next() == -1);
  m.bus_idle = true;
  for (int i = 0; i < 5; ++i) (void)m.read(Reg::MSR);
  CHECK(m.on_bus());
  CHECK(m.transmit_next() == 0);
  CHECK(wire_ids(m) == std::vector<std::uint32_t>{0x42});
}

TEST_CASE("bxcan init refuses an impossible bitrate without touching the controller", "[bxcan]") {
  BxCanModel m;
  Driver can(m.port());
  Config c;
  c.bitrate = 800'000;
  CHECK(can.init(c) == InitResult::bad_bit_timing);
  CHECK(m.peek(Reg::MCR) == 0x00010002U);
  CHECK(m.asleep());
  CHECK(m.msr_reads == 0);
}

// ---- filters --------------------------------------------------------------------------------------------------

TEST_CASE("bxcan filter for a standard id uses STID with IDE in the mask", "[bxcan]") {
  Rig r;
  const CanFilter f{0x123, 0x7FF, false};
  REQUIRE(r.can.set_filters(&f, 1) == CanStatus::ok);
  CHECK(r.model.peek(bx::fr1(0)) == (0x123U << 21));
  CHECK(r.model.peek(bx::fr2(0)) == ((0x7FFU << 21) | 0x4U));
  CHECK(r.model.peek(Reg::FA1R) == 1U);
  CHECK((r.model.peek(Reg::FS1R) & 1U) == 1U);  // 32-bit scale
  CHECK((r.model.peek(Reg::FM1R) & 1U) == 0);   // mask mode
  CHECK((r.model.peek(Reg::FFA1R) & 1U) == 0);  // FIFO0
  CHECK(r.model.deliver(frame(0x123, 2)) == 0U);
  CHECK(r.model.deliver(frame(0x123, 2, CanFrame::kRemote)) == 0U);  // remote frames alike
  CHECK(!r.model.deliver(frame(0x124, 2)));
  CHECK(!r.model.deliver(frame(0x123, 2, CanFrame::kExtended)));  // the other format never matches
}

TEST_CASE("bxcan filter for an extended id uses EXID and IDE", "[bxcan]") {
  Rig r;
  const CanFilter f{0x18FF1234, 0x1FFFFF00, true};
  REQUIRE(r.can.set_filters(&f, 1) == CanStatus::ok);
  CHECK(r.model.peek(bx::fr1(0)) == ((0x18FF1200U << 3) | 0x4U));
  CHECK(r.model.peek(bx::fr2(0)) == ((0x1FFFFF00U << 3) | 0x4U));
  CHECK(r.model.deliver(frame(0x18FF12AB, 8, CanFrame::kExtended)) == 0U);
  CHECK(!r.model.deliver(frame(0x18FF1334, 8, CanFrame::kExtended)));
  CHECK(!r.model.deliver(frame(0x234, 8)));  // standard 0x234: its STID bits are not 0x18FF12xx's
}

TEST_CASE("bxcan no filters accept everything", "[bxcan]") {
  Rig r;
  const CanFilter f{0x1, 0x7FF, false};
  REQUIRE(r.can.set_filters(&f, 1) == CanStatus::ok);
  REQUIRE(r.can.set_filters(nullptr, 0) == CanStatus::ok);
  CHECK(r.model.peek(Reg::FA1R) == 1U);
  CHECK(r.model.peek(bx::fr2(0)) == 0);
  CHECK(r.model.deliver(frame(0x7FF)) == 0U);
  CHECK(r.model.deliver(frame(0x1FFFFFFF, 0, CanFrame::kExtended)) == 0U);
  CHECK(r.model.deliver(frame(0x0, 4, CanFrame::kRemote)) == 0U);
}

TEST_CASE("bxcan more filters than banks are refused and change nothing", "[bxcan]") {
  Rig r;
  std::vector<CanFilter> filters;
  for (std::uint32_t i = 0; i < hal::CanBus::kMaxFilters; ++i) filters.push_back({0x100 + i, 0x7FF, false});
  REQUIRE(r.can.set_filters(filters.data(), 2) == CanStatus::ok);
  const std::uint32_t fa1r = r.model.peek(Reg::FA1R);
  const std::uint32_t fr1 = r.model.peek(bx::fr1(1));
  const std::uint32_t fmr = r.model.peek(Reg::FMR);
  CHECK(r.can.set_filters(filters.data(), 15) == CanStatus::invalid_frame);
  CHECK(r.can.set_filters(filters.data(), hal::CanBus::kMaxFilters) == CanStatus::invalid_frame);
  CHECK(r.model.peek(Reg::FA1R) == fa1r);
  CHECK(r.model.peek(bx::fr1(1)) == fr1);
  CHECK(r.model.peek(Reg::FMR) == fmr);
  CHECK(r.can.set_filters(nullptr, 3) == CanStatus::invalid_frame);
  // 14, the controller's banks, is accepted.
  REQUIRE(r.can.set_filters(filters.data(), Driver::kMaxBankFilters) == CanStatus::ok);
  CHECK(r.model.peek(Reg::FA1R) == 0x3FFFU);
  CHECK(r.model.deliver(frame(0x10D)) == 0U);
  CHECK(r.model.last_matched_bank == 13);
}

TEST_CASE("bxcan filter updates happen in filter init mode", "[bxcan]") {
  Rig r;
  unsigned config_reads = 0, config_reads_in_finit = 0;
  r.model.after_read = [&](Reg reg) {
    if (reg == Reg::FM1R || reg == Reg::FS1R || reg == Reg::FFA1R) {
      ++config_reads;
      if (r.model.filter_init()) ++config_reads_in_finit;
    }
  };
  const CanFilter f[] = {{0x10, 0x7F0, false}, {0x1234, 0xFFFF, true}};
  REQUIRE(r.can.set_filters(f, 2) == CanStatus::ok);
  CHECK(config_reads == 3);
  CHECK(config_reads_in_finit == 3);
  CHECK(r.model.filter_writes_ignored == 0);
  CHECK(r.model.bank_writes_outside_finit == 0);
  CHECK(!r.model.filter_init());
  CHECK((r.model.peek(Reg::FMR) >> 8 & 0x3FU) == 14U);  // CAN2SB
  CHECK(r.model.peek(Reg::FS1R) == 3U);
}

TEST_CASE("bxcan filters through the model agree with hal::accepts", "[bxcan]") {
  Rig r;
  const CanFilter filters[] = {
      {0x100, 0x700, false},           // standard 0x100..0x1FF
      {0x7E5, 0x7FF, false},           // one standard id
      {0x18DA00F1, 0x1FFF00FF, true},  // extended, any byte 1
      {0x800, 0x800, false},           // a standard filter on bit 11: matches nothing
      {0x05, 0x0F, true},              // extended, low nibble 5
  };
  const std::size_t n = sizeof(filters) / sizeof(filters[0]);
  REQUIRE(r.can.set_filters(filters, n) == CanStatus::ok);
  CHECK(r.model.peek(Reg::FA1R) == 0xFU);  // the impossible filter takes no bank
  std::vector<CanFrame> frames;
  for (std::uint32_t id : {0x000U, 0x0FFU, 0x100U, 0x1FFU, 0x200U, 0x7E5U, 0x7E4U, 0x105U, 0x7FFU}) {
    frames.push_back(frame(id, 1));
    frames.push_back(frame(id, 1, CanFrame::kExtended));
    frames.push_back(frame(id, 1, CanFrame::kRemote));
  }
  for (std::uint32_t id : {0x18DA00F1U, 0x18DA55F1U, 0x18DB00F1U, 0x18DA00F2U, 0x1FFFFFF5U, 0x1FFFFFF6U}) {
    frames.push_back(frame(id, 8, CanFrame::kExtended));
  }
  unsigned accepted = 0;
  for (const CanFrame& f : frames) {
    INFO("id " << f.id << " flags " << int{f.flags});
    const bool expect = hal::accepts(filters, n, f);
    CHECK(r.model.deliver(f).has_value() == expect);
    accepted += expect ? 1U : 0U;
    r.service();  // keep the FIFO from overrunning
  }
  CanFrame got;
  unsigned received = 0;
  while (r.can.receive(got) == CanStatus::ok) ++received;
  CHECK(received == accepted);
  CHECK(accepted > 5);
  CHECK(r.can.counters().rx_dropped == 0);
}

TEST_CASE("bxcan CAN2 uses filter banks from 14", "[bxcan]") {
  Rig r(BxCanModel::Controller::can2);
  CHECK(r.model.peek(Reg::FA1R) == (1U << 14));
  const CanFilter f[] = {{0x20, 0x7FF, false}, {0x21, 0x7FF, false}};
  REQUIRE(r.can.set_filters(f, 2) == CanStatus::ok);
  CHECK(r.model.peek(Reg::FA1R) == (3U << 14));
  CHECK(r.model.peek(bx::fr1(14)) == (0x20U << 21));
  CHECK(r.model.deliver(frame(0x21)) == 0U);
  CHECK(r.model.last_matched_bank == 15);
  CHECK(!r.model.deliver(frame(0x22)));
}

TEST_CASE("bxcan CAN1 and CAN2 filters leave each other's banks alone", "[bxcan]") {
  // One filter block, two controllers: the second model shares nothing here, so drive both drivers on one model's
  // shared registers by giving CAN2's driver the same model with CAN2's bank range.
  BxCanModel m;
  Driver can1(m.port());
  REQUIRE(can1.init(Config{}) == InitResult::ok);
  const CanFilter f1[] = {{0x1, 0x7FF, false}, {0x2, 0x7FF, false}};
  REQUIRE(can1.set_filters(f1, 2) == CanStatus::ok);
  struct Can2Port : BxCanModel::Port {
    unsigned first_filter_bank() const { return 14; }
  };
  BxCan<Can2Port> can2(Can2Port{m.port()});
  const CanFilter f2[] = {{0x3, 0x7FF, false}};
  REQUIRE(can2.set_filters(f2, 1) == CanStatus::ok);
  CHECK(m.peek(Reg::FA1R) == (0x3U | (1U << 14)));
  CHECK(m.peek(Reg::FS1R) == (0x3U | (1U << 14)));
  CHECK(m.peek(bx::fr1(1)) == (0x2U << 21));
}

// ---- transmit -------------------------------------------------------------------------------------------------

TEST_CASE("bxcan transmit keeps one sender's order across mailboxes", "[bxcan]") {
  Rig r;
  // Descending ids: priority by identifier (TXFP = 0) would send them in reverse.
  const std::vector<std::uint32_t> ids{0x300, 0x280, 0x200, 0x180, 0x100, 0x080, 0x010};
  for (std::uint32_t id : ids) REQUIRE(r.can.send(frame(id, 2)) == CanStatus::ok);
  r.transmit_all();
  CHECK(wire_ids(r.model) == ids);
  CHECK(r.can.counters().tx_frames == ids.size());
  CHECK(r.can.tx_queued() == 0);
}

TEST_CASE("bxcan transmit fills three mailboxes then queues", "[bxcan]") {
  Rig r;
  for (std::uint32_t i = 0; i < 5; ++i) REQUIRE(r.can.send(frame(0x100 + i, 1)) == CanStatus::ok);
  CHECK(r.model.pending_mailboxes() == 0);  // only the TX interrupt writes mailboxes
  r.service();
  CHECK(r.model.pending_mailboxes() == 3);
  CHECK(r.can.tx_queued() == 2);
  CHECK(r.model.mailbox_writes_ignored == 0);
  REQUIRE(r.model.transmit_next() >= 0);
  CHECK(r.model.pending_mailboxes() == 2);
  r.service();  // RQCP -> refill
  CHECK(r.model.pending_mailboxes() == 3);
  CHECK(r.can.tx_queued() == 1);
  CHECK(r.can.counters().tx_frames == 1);
  r.transmit_all();
  CHECK(r.model.wire.size() == 5);
  CHECK((r.model.peek(Reg::TSR) & 0x1C000000U) == 0x1C000000U);
  CHECK((r.model.peek(Reg::TSR) & 0x00010101U) == 0);  // every RQCP acknowledged
}

TEST_CASE("bxcan transmit rings full give would_block and are counted", "[bxcan]") {
  Rig r;
  for (std::size_t i = 0; i < Driver::kTxRingFrames; ++i) {
    REQUIRE(r.can.send(frame(static_cast<std::uint32_t>(0x100 + i))) == CanStatus::ok);
  }
  CHECK(r.can.send(frame(0x1FF)) == CanStatus::would_block);
  CHECK(r.can.counters().tx_would_block == 1);
  r.model.in_interrupt = true;  // the tick's ring is separate and still empty
  for (std::size_t i = 0; i < Driver::kTxRingFrames; ++i) {
    REQUIRE(r.can.send(frame(static_cast<std::uint32_t>(0x400 + i))) == CanStatus::ok);
  }
  CHECK(r.can.send(frame(0x4FF)) == CanStatus::would_block);
  r.model.in_interrupt = false;
  CHECK(r.can.counters().tx_would_block == 2);
  r.transmit_all();
  REQUIRE(r.model.wire.size() == 2 * Driver::kTxRingFrames);
  // Both rings drain, alternating, the tick's first; each in its own order.
  CHECK(r.model.wire[0].id == 0x400);
  CHECK(r.model.wire[1].id == 0x100);
  CHECK(r.model.wire[2].id == 0x401);
  std::uint32_t next_thread = 0x100, next_irq = 0x400;
  for (const auto& w : r.model.wire) {
    if (w.id >= 0x400) {
      CHECK(w.id == next_irq++);
    } else {
      CHECK(w.id == next_thread++);
    }
  }
  CHECK(r.can.counters().tx_frames == 2 * Driver::kTxRingFrames);
}

TEST_CASE("bxcan a tick send in the middle of a main loop send keeps both frames", "[bxcan]") {
  Rig r;
  const CanFrame reply = frame(0x581, 8, 0, 0x10);
  const CanFrame status = frame(0x181, 8, 0, 0xA0);
  int preemptions = 0;
  // The tick interrupts the main loop's send() after it validated the frame (at its ESR read) ...
  r.model.after_read = [&](Reg reg) {
    if (reg == Reg::ESR && !r.model.in_interrupt && preemptions == 0) {
      ++preemptions;
      r.model.in_interrupt = true;
      CHECK(r.can.send(status) == CanStatus::ok);
      r.model.in_interrupt = false;
    }
  };
  REQUIRE(r.can.send(reply) == CanStatus::ok);
  // ... and again right after its push, inside pend_tx_interrupt.
  r.model.after_read = nullptr;
  r.model.on_pend = [&] {
    if (!r.model.in_interrupt && preemptions == 1) {
      ++preemptions;
      r.model.in_interrupt = true;
      CHECK(r.can.send(frame(0x182, 3, 0, 0xB0)) == CanStatus::ok);
      r.model.in_interrupt = false;
    }
  };
  REQUIRE(r.can.send(frame(0x582, 8, 0, 0x20)) == CanStatus::ok);
  r.model.on_pend = nullptr;
  CHECK(preemptions == 2);
  CHECK(r.can.tx_queued() == 4);
  // The TX interrupt itself preempted by the tick while it reads TSR.
  bool preempted_isr = false;
  r.model.after_read = [&](Reg reg) {
    if (reg == Reg::TSR && !preempted_isr) {
      preempted_isr = true;
      CHECK(r.can.send(frame(0x183, 1, 0, 0xC0)) == CanStatus::ok);  // service() runs in interrupt context
    }
  };
  r.transmit_all();
  r.model.after_read = nullptr;
  REQUIRE(r.model.wire.size() == 5);
  std::vector<std::uint32_t> ids = wire_ids(r.model);
  CHECK(ids == std::vector<std::uint32_t>{0x181, 0x581, 0x182, 0x582, 0x183});
  for (const auto& w : r.model.wire) {
    const std::uint8_t seed = w.id == 0x581 ? 0x10 : w.id == 0x582 ? 0x20 : w.id == 0x181 ? 0xA0 : 0;
    if (seed == 0) continue;
    INFO("id " << w.id);
    CHECK(w.dlc == 8);
    for (unsigned i = 0; i < 8; ++i) CHECK(w.data[i] == seed + i);
  }
}

TEST_CASE("bxcan hardware retries lost arbitration and errors with NART clear", "[bxcan]") {
  Rig r;
  REQUIRE(r.can.send(frame(0x123, 4)) == CanStatus::ok);
  r.service();
  CHECK(r.model.transmit_next(BxCanModel::TxOutcome::arbitration_lost) == 0);
  CHECK(r.model.pending_mailboxes() == 1);
  CHECK(r.model.transmit_next(BxCanModel::TxOutcome::error) == 0);
  CHECK(r.model.pending_mailboxes() == 1);
  r.service();  // the LEC interrupt
  CHECK(r.can.counters().error_frames == 1);
  CHECK(r.can.counters().tx_error_count == 8);
  CHECK(r.model.transmit_next() == 0);
  r.service();
  CHECK(r.model.wire.size() == 1);
  CHECK(r.can.counters().tx_frames == 1);
  CHECK(r.can.tx_failed() == 0);
}

TEST_CASE("bxcan frame fields survive the mailboxes both ways", "[bxcan]") {
  Rig r;
  const CanFrame ext = frame(0x1ABCDEF0, 8, CanFrame::kExtended, 0x31);
  const CanFrame rtr = frame(0x7FF, 6, CanFrame::kRemote);
  CanFrame short_one = frame(0x55, 3, 0, 0x90);
  short_one.data[5] = 0xEE;  // beyond len: must not go out
  REQUIRE(r.can.send(ext) == CanStatus::ok);
  REQUIRE(r.can.send(rtr) == CanStatus::ok);
  REQUIRE(r.can.send(short_one) == CanStatus::ok);
  r.transmit_all();
  REQUIRE(r.model.wire.size() == 3);
  CHECK(r.model.wire[0].extended);
  CHECK(r.model.wire[0].id == 0x1ABCDEF0);
  CHECK(r.model.wire[0].data[7] == 0x38);
  CHECK(r.model.wire[1].remote);
  CHECK(r.model.wire[1].dlc == 6);
  CHECK(r.model.wire[1].data[0] == 0);
  CHECK(r.model.wire[2].data[2] == 0x92);
  CHECK(r.model.wire[2].data[5] == 0);
  for (const CanFrame& f : {ext, rtr, short_one}) REQUIRE(r.model.inject(0, f));
  r.service();
  for (const CanFrame& sent : {ext, rtr, short_one}) {
    CanFrame got;
    REQUIRE(r.can.receive(got) == CanStatus::ok);
    CHECK(got.id == sent.id);
    CHECK(got.flags == sent.flags);
    CHECK(got.len == sent.len);
    const bool remote = (sent.flags & CanFrame::kRemote) != 0;
    for (unsigned i = 0; i < 8; ++i) CHECK(got.data[i] == (i < sent.len && !remote ? sent.data[i] : 0));
  }
}

TEST_CASE("bxcan invalid frames are refused", "[bxcan]") {
  Rig r;
  CHECK(r.can.send(frame(0x123, 8, CanFrame::kFd)) == CanStatus::invalid_frame);
  CHECK(r.can.send(frame(0x123, 12, CanFrame::kFd)) == CanStatus::invalid_frame);
  CHECK(r.can.send(frame(0x800, 1)) == CanStatus::invalid_frame);
  CHECK(r.can.send(frame(0x20000000, 1, CanFrame::kExtended)) == CanStatus::invalid_frame);
  CanFrame nine = frame(0x1, 8);
  nine.len = 9;
  CHECK(r.can.send(nine) == CanStatus::invalid_frame);
  CHECK(r.can.send(frame(0x1, 0, 0x80)) == CanStatus::invalid_frame);
  CHECK(r.model.pend_count == 0);
  CHECK(r.can.tx_queued() == 0);
}

// ---- receive --------------------------------------------------------------------------------------------------

TEST_CASE("bxcan receive drains both FIFOs and releases them", "[bxcan]") {
  Rig r;
  REQUIRE(r.model.inject(0, frame(0x10, 1)));
  REQUIRE(r.model.inject(0, frame(0x11, 1)));
  REQUIRE(r.model.inject(1, frame(0x20, 2)));
  REQUIRE(r.model.inject(1, frame(0x21, 2)));
  CHECK((r.model.peek(Reg::RF0R) & 3U) == 2);
  CHECK(r.model.rx_line(0));
  CHECK(r.model.rx_line(1));
  r.service();
  CHECK(r.model.fifo_level(0) == 0);
  CHECK(r.model.fifo_level(1) == 0);
  CHECK(!r.model.rx_line(0));
  std::vector<std::uint32_t> ids;
  CanFrame got;
  while (r.can.receive(got) == CanStatus::ok) ids.push_back(got.id);
  CHECK(ids == std::vector<std::uint32_t>{0x10, 0x11, 0x20, 0x21});
  CHECK(r.can.receive(got) == CanStatus::would_block);
  CHECK(r.can.counters().rx_frames == 4);
  CHECK(r.can.counters().rx_dropped == 0);
}

TEST_CASE("bxcan receive counts a hardware FIFO overrun", "[bxcan]") {
  Rig r;
  for (std::uint32_t i = 0; i < 4; ++i) r.model.inject(0, frame(0x30 + i));
  CHECK(r.model.fifo_level(0) == 3);
  CHECK((r.model.peek(Reg::RF0R) & bx::rfr::FOVR) != 0);
  r.service();
  CHECK((r.model.peek(Reg::RF0R) & (bx::rfr::FOVR | 3U)) == 0);
  const auto c = r.can.counters();
  CHECK(c.rx_dropped == 1);
  CHECK(c.rx_frames == 3);
  // RFLM clear: the newest frame overwrote the last one.
  std::vector<std::uint32_t> ids;
  CanFrame got;
  while (r.can.receive(got) == CanStatus::ok) ids.push_back(got.id);
  CHECK(ids == std::vector<std::uint32_t>{0x30, 0x31, 0x33});
}

TEST_CASE("bxcan receive counts software ring overflow while the main loop is busy", "[bxcan]") {
  Rig r;
  const std::size_t total = Driver::kRxRingFrames + 5;
  for (std::size_t i = 0; i < total; ++i) {
    REQUIRE(r.model.inject(i % 2, frame(static_cast<std::uint32_t>(i))));
    r.service();  // the RX interrupt keeps the hardware FIFOs empty
  }
  CHECK(r.can.counters().rx_dropped == 5);
  CHECK(r.can.counters().rx_frames == Driver::kRxRingFrames);
  CanFrame got;
  for (std::size_t i = 0; i < Driver::kRxRingFrames; ++i) {
    REQUIRE(r.can.receive(got) == CanStatus::ok);
    CHECK(got.id == i);  // the oldest kept, in order
  }
  CHECK(r.can.receive(got) == CanStatus::would_block);
}

TEST_CASE("bxcan receive in polled mode drains the FIFOs itself", "[bxcan]") {
  Config c;
  c.rx_interrupts = false;
  Rig r(BxCanModel::Controller::can1, c);
  CHECK((r.model.peek(Reg::IER) & (bx::ier::FMPIE0 | bx::ier::FMPIE1)) == 0);
  r.model.inject(0, frame(0x1));
  r.model.inject(1, frame(0x2));
  CHECK(!r.model.rx_line(0));
  CanFrame got;
  REQUIRE(r.can.receive(got) == CanStatus::ok);
  CHECK(got.id == 0x1);
  CHECK(r.model.fifo_level(0) == 0);
  CHECK(r.model.fifo_level(1) == 0);
  REQUIRE(r.can.receive(got) == CanStatus::ok);
  CHECK(got.id == 0x2);
  CHECK(r.can.receive(got) == CanStatus::would_block);
}

// ---- errors ---------------------------------------------------------------------------------------------------

TEST_CASE("bxcan error warning passive and bus-off from ESR", "[bxcan]") {
  Rig r;
  CHECK(r.can.bus_state() == BusState::error_active);
  r.model.set_error_counters(95, 0);
  CHECK(r.can.bus_state() == BusState::error_active);
  r.model.set_error_counters(96, 0);
  CHECK(r.can.bus_state() == BusState::error_warning);
  CHECK(r.model.sce_line());
  r.service();
  CHECK(!r.model.sce_line());
  r.model.set_error_counters(10, 128);
  CHECK(r.can.bus_state() == BusState::error_passive);
  CHECK(r.can.counters().rx_error_count == 128);
  CHECK(r.can.counters().tx_error_count == 10);
  r.model.set_error_counters(256, 0);
  CHECK(r.can.bus_state() == BusState::bus_off);
  r.model.bus_error(1);  // stuff error
  r.service();
  r.model.bus_error(6);  // CRC error
  r.service();
  CHECK(r.can.counters().error_frames == 2);
  CHECK(((r.model.peek(Reg::ESR) >> 4) & 7U) == 7U);  // marked seen
}

TEST_CASE("bxcan bus-off refuses sends and automatic recovery resumes them", "[bxcan]") {
  Rig r;
  for (std::uint32_t i = 0; i < 5; ++i) REQUIRE(r.can.send(frame(0x100 + i)) == CanStatus::ok);
  r.service();
  CHECK(r.model.pending_mailboxes() == 3);
  r.model.set_error_counters(256, 0);
  r.service();
  CHECK(r.can.bus_state() == BusState::bus_off);
  CHECK(r.can.send(frame(0x200)) == CanStatus::bus_off);
  CHECK(r.model.transmit_next() == -1);
  r.model.recessive_sequences(127);
  CHECK(r.can.bus_state() == BusState::bus_off);
  r.model.recessive_sequences(1);  // ABOM: the 128th sequence ends bus-off, counters reset
  CHECK(r.can.bus_state() == BusState::error_active);
  CHECK(r.can.counters().tx_error_count == 0);
  REQUIRE(r.can.send(frame(0x200)) == CanStatus::ok);
  r.transmit_all();
  // The queue was kept over bus-off: everything goes out, in order.
  CHECK(wire_ids(r.model) == std::vector<std::uint32_t>{0x100, 0x101, 0x102, 0x103, 0x104, 0x200});
}

TEST_CASE("bxcan counters are read as one snapshot", "[bxcan]") {
  Rig r;
  REQUIRE(r.can.send(frame(0x1)) == CanStatus::ok);
  r.transmit_all();
  r.model.inject(0, frame(0x2));
  r.service();
  r.model.set_error_counters(3, 4);
  const auto c = r.can.counters();
  CHECK(c.tx_frames == 1);
  CHECK(c.rx_frames == 1);
  CHECK(c.tx_error_count == 3);
  CHECK(c.rx_error_count == 4);
  CHECK(c.rx_dropped == 0);
  CHECK(c.tx_would_block == 0);
}
