// hal::CanBus on the STM32F405's bxCAN (RM0090), at register level. The driver is a template over a register access
// policy so that the same code runs on silicon (Mmio, bxcan_mmio.hpp) and against a model of the registers on the
// host (tests/bxcan_model.hpp). No heap, no exceptions, no OS; every call is bounded. docs/bxcan.md has the contexts,
// the interrupt priorities, the ring sizes and the bit timing table.
//
// A Regs policy provides:
//   std::uint32_t read(Reg);  void write(Reg, std::uint32_t);   the controller's registers (filters: see Mmio)
//   void pend_tx_interrupt();   make the TX interrupt run (on_tx_interrupt) soon
//   bool in_interrupt() const;  true in an interrupt handler (IPSR != 0)
//   unsigned first_filter_bank() const;  0 for CAN1, kCan2StartBank for CAN2
//
// Contexts ("thread" is the main loop, "tick" is the control tick's timer interrupt, above the CAN interrupts):
//   init(), set_filters()       thread, before the CAN interrupts are enabled / while no other set_filters runs (the
//                               filter registers are shared by CAN1 and CAN2)
//   send()                      thread and ONE interrupt priority (the tick), both at once: one ring per context,
//                               interrupts are never masked
//   receive()                   ONE context only (the main loop for CAN1, or the tick for CAN2), never both
//   bus_state(), counters()     any context
//   on_tx_interrupt()           CAN TX interrupt
//   on_rx_interrupt()           CAN RX0 and RX1 interrupts, at one priority (they must not nest)
//   on_status_interrupt()       CAN SCE interrupt
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "hal/can.hpp"
#include "hal/stm32/bxcan_regs.hpp"
#include "hal/stm32/bxcan_timing.hpp"

namespace hal::stm32::bxcan {

enum class InitResult : std::uint8_t {
  ok = 0,
  sleep_exit_timeout = 1,  // SLAK stayed set: the controller did not leave sleep mode
  init_enter_timeout = 2,  // INAK stayed clear: initialisation mode was not entered
  init_leave_timeout = 3,  // INAK stayed set: no 11 recessive bits seen (bus stuck dominant, no transceiver); the
                           // controller joins by itself once the bus is idle, so send() already queues
  bad_bit_timing = 4,      // no exact bit timing for the bitrate from the clock: nothing was touched
};

const char* to_string(InitResult r) noexcept;

struct Config {
  std::uint32_t apb1_hz = kApb1Hz;
  std::uint32_t bitrate = 1'000'000;
  // true: on_rx_interrupt() (RX0/RX1 interrupts) fills the receive ring. false (polled): no receive interrupts,
  // receive() drains the hardware FIFOs itself (3 frames each: poll often enough).
  bool rx_interrupts = true;
  // Register reads each wait of init() may take before it gives up (a read is a few cycles: 100000 is a few ms).
  std::uint32_t timeout_loops = 100'000;
};

namespace detail {

// One frame in the controller's own layout (TIxR/RIxR, TDTxR/RDTxR, TDLxR/RDLxR, TDHxR/RDHxR): 16 bytes instead of
// a CanFrame's 80, and no conversion inside the interrupt handlers.
struct MailboxWords {
  std::uint32_t ir = 0;
  std::uint32_t dtr = 0;
  std::uint32_t dlr = 0;
  std::uint32_t dhr = 0;
};

// Single producer, single consumer, lock free: free-running indices, the slot written before the index that
// publishes it (release) and read after the index that shows it (acquire).
template <std::size_t N>
class SpscRing {
  static_assert(N > 0 && (N & (N - 1)) == 0, "a power of two, so that the free-running indices wrap cleanly");

 public:
  bool push(const MailboxWords& w) noexcept {
    const std::uint32_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= N) return false;
    slots_[h % N] = w;
    head_.store(h + 1U, std::memory_order_release);
    return true;
  }
  bool pop(MailboxWords& w) noexcept {
    const std::uint32_t t = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == t) return false;
    w = slots_[t % N];
    tail_.store(t + 1U, std::memory_order_release);
    return true;
  }
  [[nodiscard]] bool empty() const noexcept {
    return head_.load(std::memory_order_acquire) == tail_.load(std::memory_order_acquire);
  }
  [[nodiscard]] std::size_t size() const noexcept {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  // Only while neither side runs (init).
  void clear() noexcept {
    head_.store(0, std::memory_order_relaxed);
    tail_.store(0, std::memory_order_relaxed);
  }

 private:
  std::array<MailboxWords, N> slots_{};
  std::atomic<std::uint32_t> head_{0};
  std::atomic<std::uint32_t> tail_{0};
};

static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "counters and ring indices must not take a lock");

MailboxWords encode(const CanFrame& frame) noexcept;
void decode(const MailboxWords& w, CanFrame& frame) noexcept;
// The filter bank pair (FiR1 identifier, FiR2 mask) in 32-bit mask mode for one CanFilter; false when the filter
// can match no frame of its format (id & mask outside the 11/29 bits), so it needs no bank.
bool filter_bank(const CanFilter& filter, std::uint32_t& fr1_value, std::uint32_t& fr2_value) noexcept;

}  // namespace detail

template <typename Regs>
class BxCan final : public hal::CanBus {
 public:
  static constexpr std::size_t kTxRingFrames = 16;  // per context: thread and interrupt
  static constexpr std::size_t kRxRingFrames = 32;
  // This backend accepts at most 14 filters (one 32-bit mask bank each, 14 banks per controller), fewer than
  // hal::CanBus::kMaxFilters: more is refused with invalid_frame and changes nothing.
  static constexpr std::size_t kMaxBankFilters = kBanksPerController;

  explicit BxCan(Regs regs) noexcept : regs_(regs) {}

  // Leaves sleep, enters initialisation, sets MCR (ABOM, AWUM, TXFP; NART clear) and BTR, enables the interrupts
  // this driver serves (the NVIC is the board's), installs accept-all filters and leaves initialisation. Every wait
  // is bounded by config.timeout_loops. Call before the CAN interrupts are enabled in the NVIC.
  InitResult init(const Config& config) noexcept;

  // Interrupt-safe without masking interrupts: the caller's context (Regs::in_interrupt) picks its own ring.
  CanStatus send(const CanFrame& frame) noexcept override;
  CanStatus receive(CanFrame& frame) noexcept override;
  CanStatus set_filters(const CanFilter* filters, std::size_t count) noexcept override;
  [[nodiscard]] BusState bus_state() const noexcept override;
  [[nodiscard]] CanCounters counters() const noexcept override;

  void on_tx_interrupt() noexcept;
  void on_rx_interrupt() noexcept;
  void on_status_interrupt() noexcept;

  // Mailboxes that completed without TXOK (aborted, or with NART a failed single attempt). With NART = 0 a lost
  // arbitration or an error is retried by the hardware and shows in error_frames instead.
  [[nodiscard]] std::uint32_t tx_failed() const noexcept { return tx_failed_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::size_t tx_queued() const noexcept { return tx_irq_.size() + tx_thread_.size(); }
  [[nodiscard]] Regs& regs() noexcept { return regs_; }

 private:
  bool take_tx(detail::MailboxWords& w) noexcept;
  void drain_fifo(unsigned fifo) noexcept;
  [[nodiscard]] bool wait_msr(std::uint32_t bit, bool set, std::uint32_t loops) noexcept;

  mutable Regs regs_;  // reading ESR changes nothing, but a policy's read() need not be const
  Config config_{};
  bool ready_ = false;
  detail::SpscRing<kTxRingFrames> tx_irq_;     // producer: send() in interrupt context; consumer: on_tx_interrupt
  detail::SpscRing<kTxRingFrames> tx_thread_;  // producer: send() in thread context; consumer: on_tx_interrupt
  detail::SpscRing<kRxRingFrames> rx_;         // producer: on_rx_interrupt (or receive, polled); consumer: receive
  bool last_tx_from_irq_ = false;              // consumer side only: alternates the rings when both hold frames
  std::atomic<std::uint32_t> rx_frames_{0};
  std::atomic<std::uint32_t> tx_frames_{0};
  std::atomic<std::uint32_t> rx_dropped_{0};
  std::atomic<std::uint32_t> tx_would_block_{0};  // two producers (thread and tick): fetch_add
  std::atomic<std::uint32_t> error_frames_{0};
  std::atomic<std::uint32_t> tx_failed_{0};
};

// ---------------------------------------------------------------------------------------------------------------
// Implementation (a template: compiled for Mmio in bxcan_mmio.cpp and for the model in the tests).

template <typename Regs>
bool BxCan<Regs>::wait_msr(std::uint32_t bit, bool set, std::uint32_t loops) noexcept {
  for (std::uint32_t i = 0; i < loops; ++i) {
    if (((regs_.read(Reg::MSR) & bit) != 0) == set) return true;
  }
  return false;
}

template <typename Regs>
InitResult BxCan<Regs>::init(const Config& config) noexcept {
  const auto timing = compute_bit_timing(config.apb1_hz, config.bitrate);
  if (!timing) return InitResult::bad_bit_timing;
  config_ = config;
  ready_ = false;
  tx_irq_.clear();
  tx_thread_.clear();
  rx_.clear();
  // Sleep -> initialisation in one write (INRQ set with SLEEP cleared): that transition needs no bus activity,
  // whereas clearing SLEEP alone would wait for 11 recessive bits to join the bus in normal mode.
  const std::uint32_t keep = regs_.read(Reg::MCR) & mcr::DBF;
  regs_.write(Reg::MCR, keep | mcr::INRQ);
  if (!wait_msr(msr::SLAK, false, config.timeout_loops)) return InitResult::sleep_exit_timeout;
  if (!wait_msr(msr::INAK, true, config.timeout_loops)) return InitResult::init_enter_timeout;
  // ABOM: leave bus-off by itself; AWUM: wake on bus activity; TXFP: mailboxes go out in request order, so one
  // sender's frames keep their order; NART = 0: the hardware retries lost arbitration and errors.
  regs_.write(Reg::MCR, keep | mcr::INRQ | mcr::ABOM | mcr::AWUM | mcr::TXFP);
  regs_.write(Reg::BTR, timing->btr());
  // TMEIE stays on: its source is RQCP (a completed request), not an empty mailbox, so it never storms, and every
  // completion must be counted.
  std::uint32_t enable = ier::TMEIE | ier::EWGIE | ier::EPVIE | ier::BOFIE | ier::LECIE | ier::ERRIE;
  if (config.rx_interrupts) enable |= ier::FMPIE0 | ier::FOVIE0 | ier::FMPIE1 | ier::FOVIE1;
  regs_.write(Reg::IER, enable);
  set_filters(nullptr, 0);
  regs_.write(Reg::MCR, regs_.read(Reg::MCR) & ~mcr::INRQ);
  ready_ = true;  // also on init_leave_timeout: the request to leave stands, the controller joins when it can
  if (!wait_msr(msr::INAK, false, config.timeout_loops)) return InitResult::init_leave_timeout;
  return InitResult::ok;
}

template <typename Regs>
CanStatus BxCan<Regs>::send(const CanFrame& frame) noexcept {
  if (!hal::is_valid(frame) || (frame.flags & CanFrame::kFd) != 0) return CanStatus::invalid_frame;
  if (!ready_) return CanStatus::io_error;
  if ((regs_.read(Reg::ESR) & esr::BOFF) != 0) return CanStatus::bus_off;
  const detail::MailboxWords words = detail::encode(frame);
  const bool pushed = regs_.in_interrupt() ? tx_irq_.push(words) : tx_thread_.push(words);
  if (!pushed) {
    tx_would_block_.fetch_add(1, std::memory_order_relaxed);
    return CanStatus::would_block;
  }
  regs_.pend_tx_interrupt();
  return CanStatus::ok;
}

template <typename Regs>
bool BxCan<Regs>::take_tx(detail::MailboxWords& w) noexcept {
  // The interrupt ring (the tick's status frames) first; when both hold frames they alternate, so neither starves.
  if (!last_tx_from_irq_ || tx_thread_.empty()) {
    if (tx_irq_.pop(w)) {
      last_tx_from_irq_ = true;
      return true;
    }
  }
  if (tx_thread_.pop(w)) {
    last_tx_from_irq_ = false;
    return true;
  }
  return false;
}

template <typename Regs>
void BxCan<Regs>::on_tx_interrupt() noexcept {
  const std::uint32_t status = regs_.read(Reg::TSR);
  std::uint32_t completed = 0;
  for (unsigned m = 0; m < kMailboxes; ++m) {
    if ((status & tsr::RQCP(m)) == 0) continue;
    completed |= tsr::RQCP(m);
    if ((status & tsr::TXOK(m)) != 0) {
      tx_frames_.fetch_add(1, std::memory_order_relaxed);
    } else {
      tx_failed_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  // Write 1 to RQCP clears it with TXOK/ALST/TERR; the other bits written 0 are unaffected.
  if (completed != 0) regs_.write(Reg::TSR, completed);
  for (unsigned m = 0; m < kMailboxes; ++m) {
    if ((status & tsr::TME(m)) == 0) continue;
    detail::MailboxWords w;
    if (!take_tx(w)) break;
    regs_.write(tdtr(m), w.dtr);
    regs_.write(tdlr(m), w.dlr);
    regs_.write(tdhr(m), w.dhr);
    regs_.write(tir(m), w.ir | ir::TXRQ);  // last: TXRQ hands the mailbox to the hardware
  }
}

template <typename Regs>
void BxCan<Regs>::drain_fifo(unsigned fifo) noexcept {
  // At most the FIFO's depth per call: frames arriving meanwhile keep FMP set and the interrupt pending.
  for (unsigned i = 0; i < kFifoDepth; ++i) {
    const std::uint32_t status = regs_.read(rfxr(fifo));
    if ((status & rfr::FOVR) != 0) {
      // At least one frame lost since the flag was last cleared (the hardware cannot tell how many).
      rx_dropped_.fetch_add(1, std::memory_order_relaxed);
      regs_.write(rfxr(fifo), rfr::FOVR);
    }
    if ((status & rfr::FMP_MASK) == 0) return;
    detail::MailboxWords w;
    w.ir = regs_.read(rir(fifo));
    w.dtr = regs_.read(rdtr(fifo));
    w.dlr = regs_.read(rdlr(fifo));
    w.dhr = regs_.read(rdhr(fifo));
    regs_.write(rfxr(fifo), rfr::RFOM);
    if (rx_.push(w)) {
      rx_frames_.fetch_add(1, std::memory_order_relaxed);
    } else {
      rx_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

template <typename Regs>
void BxCan<Regs>::on_rx_interrupt() noexcept {
  drain_fifo(0);
  drain_fifo(1);
}

template <typename Regs>
CanStatus BxCan<Regs>::receive(CanFrame& frame) noexcept {
  if (!ready_) return CanStatus::io_error;
  if (!config_.rx_interrupts) on_rx_interrupt();  // polled: this context is then the ring's producer too
  detail::MailboxWords w;
  if (!rx_.pop(w)) return CanStatus::would_block;
  detail::decode(w, frame);
  return CanStatus::ok;
}

template <typename Regs>
CanStatus BxCan<Regs>::set_filters(const CanFilter* filters, std::size_t count) noexcept {
  if (count > kMaxBankFilters || (count > 0 && filters == nullptr)) return CanStatus::invalid_frame;
  std::array<std::uint32_t, kBanksPerController> id_words{};
  std::array<std::uint32_t, kBanksPerController> mask_words{};
  unsigned used = 0;
  if (count == 0) {
    used = 1;  // one bank with mask 0: everything, both formats
  } else {
    for (std::size_t i = 0; i < count; ++i) {
      if (detail::filter_bank(filters[i], id_words[used], mask_words[used])) ++used;
    }
  }
  const unsigned first = regs_.first_filter_bank();
  const std::uint32_t own = ((1U << kBanksPerController) - 1U) << first;
  const std::uint32_t active = ((1U << used) - 1U) << first;
  // Filter init mode for the update (the controllers receive nothing meanwhile). CAN2SB: the fixed 14/14 split.
  const std::uint32_t fmr_value = regs_.read(Reg::FMR);
  regs_.write(Reg::FMR, (fmr_value & ~fmr::CAN2SB_MASK) | (kCan2StartBank << fmr::CAN2SB_SHIFT) | fmr::FINIT);
  regs_.write(Reg::FA1R, regs_.read(Reg::FA1R) & ~own);
  regs_.write(Reg::FM1R, regs_.read(Reg::FM1R) & ~own);             // mask mode
  regs_.write(Reg::FS1R, (regs_.read(Reg::FS1R) & ~own) | active);  // 32-bit scale
  regs_.write(Reg::FFA1R, regs_.read(Reg::FFA1R) & ~own);           // all to FIFO0: one receive order
  for (unsigned b = 0; b < used; ++b) {
    regs_.write(fr1(first + b), id_words[b]);
    regs_.write(fr2(first + b), mask_words[b]);
  }
  regs_.write(Reg::FA1R, regs_.read(Reg::FA1R) | active);
  regs_.write(Reg::FMR, regs_.read(Reg::FMR) & ~fmr::FINIT);
  return CanStatus::ok;
}

template <typename Regs>
BusState BxCan<Regs>::bus_state() const noexcept {
  const std::uint32_t e = regs_.read(Reg::ESR);
  if ((e & esr::BOFF) != 0) return BusState::bus_off;
  if ((e & esr::EPVF) != 0) return BusState::error_passive;
  if ((e & esr::EWGF) != 0) return BusState::error_warning;
  return BusState::error_active;
}

template <typename Regs>
void BxCan<Regs>::on_status_interrupt() noexcept {
  const std::uint32_t e = regs_.read(Reg::ESR);
  const std::uint32_t lec = (e & esr::LEC_MASK) >> esr::LEC_SHIFT;
  if (lec != 0 && lec != esr::LEC_SET_BY_SOFTWARE) {
    // One error per interrupt that found a new code: errors between two handler runs coalesce (a lower bound).
    error_frames_.fetch_add(1, std::memory_order_relaxed);
    regs_.write(Reg::ESR, esr::LEC_SET_BY_SOFTWARE << esr::LEC_SHIFT);
  }
  regs_.write(Reg::MSR, msr::ERRI);  // rc_w1: clears the SCE interrupt
}

template <typename Regs>
CanCounters BxCan<Regs>::counters() const noexcept {
  // Monotonic counters read twice: when both passes agree, every value held at one moment between them.
  const auto pass = [this] {
    CanCounters c;
    c.rx_frames = rx_frames_.load(std::memory_order_acquire);
    c.tx_frames = tx_frames_.load(std::memory_order_acquire);
    c.rx_dropped = rx_dropped_.load(std::memory_order_acquire);
    c.tx_would_block = tx_would_block_.load(std::memory_order_acquire);
    c.error_frames = error_frames_.load(std::memory_order_acquire);
    return c;
  };
  CanCounters c = pass();
  for (int tries = 0; tries < 4; ++tries) {
    const CanCounters again = pass();
    const bool same = again.rx_frames == c.rx_frames && again.tx_frames == c.tx_frames &&
                      again.rx_dropped == c.rx_dropped && again.tx_would_block == c.tx_would_block &&
                      again.error_frames == c.error_frames;
    c = again;
    if (same) break;
  }
  const std::uint32_t e = regs_.read(Reg::ESR);
  c.tx_error_count = static_cast<std::uint8_t>(e >> esr::TEC_SHIFT);
  c.rx_error_count = static_cast<std::uint8_t>(e >> esr::REC_SHIFT);
  return c;
}

}  // namespace hal::stm32::bxcan
