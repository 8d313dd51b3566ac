// A host model of one STM32F405 bxCAN controller and the shared filter block, as RM0090 documents them, for testing
// the register-level driver (hal/stm32/bxcan) without silicon. It implements the driver's Regs policy through
// Port. Its bit positions are written out here from the manual, not taken from the driver's constants, so that a
// wrong constant in the driver shows up as a failing test.
//
// Modelled: reset values; the sleep / initialisation / normal handshake (SLAK, INAK) with transitions after a
// configurable number of MSR reads, or never; leaving initialisation only on an idle bus; BTR writable only in
// initialisation mode, FM1R/FS1R/FFA1R only with FINIT, a bank's FiR1/FiR2 only with FINIT or the bank inactive,
// mailbox registers only while the mailbox is empty (ignored writes are counted); TXRQ, transmit priority by
// request order (TXFP) or by identifier, completion (RQCP/TXOK/TME), lost arbitration and errors (ALST/TERR,
// retried unless NART) and abort (ABRQ); the wire (what went out, in order); acceptance filtering in 32-bit mask
// and list mode over the controller's banks (CAN2SB split) into the bank's FIFO; 3-deep FIFOs with FMP, FULL,
// FOVR on a 4th frame (RFLM: keep or overwrite the newest), release by RFOM; TEC/REC with EWGF (>= 96), EPVF (> 127),
// BOFF (TEC > 255), LEC, ERRI and the interrupt lines; bus-off recovery after 128 x 11 recessive bits (with ABOM
// by itself, without it only after software's INRQ cycle).
// Not modelled: 16-bit filter scale (such a bank never matches), FMI (reads 0), time-triggered mode and time stamps,
// loopback and silent modes, wake-up, LOW flags, the error counters' own rules (tests set TEC/REC), bit timing
// on the wire (BTR is stored, not used).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "hal/can.hpp"
#include "hal/stm32/bxcan_regs.hpp"

namespace bxcan_model {

using hal::stm32::bxcan::Reg;

class BxCanModel {
 public:
  static constexpr std::uint32_t kNever = 0xFFFFFFFFU;
  enum class Controller { can1, can2 };
  enum class TxOutcome { ok, arbitration_lost, error };

  struct WireFrame {
    std::uint32_t id = 0;
    bool extended = false;
    bool remote = false;
    std::uint8_t dlc = 0;
    std::array<std::uint8_t, 8> data{};
    unsigned mailbox = 0;
  };

  // The driver's Regs policy: a handle on the model (the driver keeps it by value).
  struct Port {
    BxCanModel* model;
    std::uint32_t read(Reg r) const { return model->read(r); }
    void write(Reg r, std::uint32_t v) const { model->write(r, v); }
    void pend_tx_interrupt() const { model->pend_tx_interrupt(); }
    bool in_interrupt() const { return model->in_interrupt; }
    unsigned first_filter_bank() const { return model->first_filter_bank(); }
  };

  explicit BxCanModel(Controller controller = Controller::can1) : controller_(controller) { reset(); }
  Port port() { return Port{this}; }

  // Register access (what the driver sees).
  std::uint32_t read(Reg r);
  void write(Reg r, std::uint32_t value);
  void pend_tx_interrupt();
  unsigned first_filter_bank() const { return controller_ == Controller::can1 ? 0U : can2sb(); }
  // The value a read would return, without side effects (no handshake progress, no hook).
  std::uint32_t peek(Reg r) const;

  void reset();  // RM0090 reset values (MCR 0x00010002, MSR 0x00000C02, TSR 0x1C000000, FMR 0x2A1C0E01)

  // Handshake timing, in MSR reads after the request; kNever: the transition never happens.
  std::uint32_t sleep_exit_reads = 2;
  std::uint32_t init_enter_reads = 2;
  std::uint32_t init_leave_reads = 2;
  bool bus_idle = true;  // 11 recessive bits seen: needed to leave initialisation (or sleep into normal mode)

  // The context the driver's in_interrupt() reports, and hooks that let a test "preempt" the driver.
  bool in_interrupt = false;
  std::function<void(Reg)> after_read;  // after every read() (not while the hook itself runs)
  std::function<void()> on_pend;        // inside pend_tx_interrupt()
  bool tx_pended = false;               // set by pend_tx_interrupt, cleared by the test's "NVIC" on entry
  unsigned pend_count = 0;

  // Transmit. The mailbox's frame goes on the wire (ok) or fails once (lost arbitration / error: retried unless
  // NART; with NART the request completes without TXOK). False when the mailbox is not pending, or not on the bus.
  bool complete_transmit(unsigned mailbox, TxOutcome outcome = TxOutcome::ok);
  // The pending mailbox the hardware sends next (TXFP: oldest request; else lowest identifier, then lowest
  // mailbox), completed with `outcome`; -1 when none is pending or the controller is not on the bus.
  int transmit_next(TxOutcome outcome = TxOutcome::ok);
  unsigned pending_mailboxes() const;
  std::vector<WireFrame> wire;

  // Receive: a frame from the bus through the acceptance filters (the FIFO it went to; nullopt when rejected or
  // when the controller does not receive: not in normal mode, FINIT set, bus-off), or straight into a FIFO.
  std::optional<unsigned> deliver(const hal::CanFrame& frame);
  bool inject(unsigned fifo, const hal::CanFrame& frame);
  unsigned fifo_level(unsigned fifo) const { return static_cast<unsigned>(fifos_[fifo].size()); }
  int last_matched_bank = -1;

  // Errors. TEC above 255 is bus-off (ESR shows TEC saturated at 255).
  void set_error_counters(int tec, int rec);
  void bus_error(unsigned lec);  // a protocol error on the bus: LEC = lec (1..6)
  void recessive_sequences(unsigned count);
  int tec() const { return tec_; }
  int rec() const { return rec_; }

  // Interrupt lines (what the NVIC would see).
  bool tx_line() const;
  bool rx_line(unsigned fifo) const;
  bool sce_line() const;

  bool asleep() const { return (msr_ & 0x2U) != 0; }
  bool in_init_mode() const { return (msr_ & 0x1U) != 0; }
  bool on_bus() const { return !asleep() && !in_init_mode(); }
  bool filter_init() const { return (fmr_ & 0x1U) != 0; }

  // Writes the hardware ignored (and why), for tests that the driver respects the modes.
  unsigned btr_writes_ignored = 0;
  unsigned filter_writes_ignored = 0;
  unsigned mailbox_writes_ignored = 0;
  unsigned bank_writes_outside_finit = 0;  // accepted (bank inactive) but outside filter init mode
  unsigned msr_reads = 0;

 private:
  struct Mailbox {
    std::uint32_t tir = 0, tdtr = 0, tdlr = 0, tdhr = 0;
    bool pending = false;
    bool rqcp = false, txok = false, alst = false, terr = false;
    std::uint64_t request = 0;
  };
  struct RxEntry {
    std::uint32_t rir = 0, rdtr = 0, rdlr = 0, rdhr = 0;
  };
  struct Fifo {
    std::deque<RxEntry> entries;
    bool full = false, fovr = false;
    std::size_t size() const { return entries.size(); }
  };

  unsigned can2sb() const { return (fmr_ >> 8) & 0x3FU; }
  void advance_handshake();
  void update_error_flags(std::uint32_t before);
  bool store(unsigned fifo, const RxEntry& e);
  void finish(Mailbox& mb, bool ok);
  std::uint32_t esr_value() const;
  static RxEntry to_entry(const hal::CanFrame& frame);

  Controller controller_;
  std::uint32_t mcr_ = 0, msr_ = 0, ier_ = 0, btr_ = 0;
  std::uint32_t fmr_ = 0, fm1r_ = 0, fs1r_ = 0, ffa1r_ = 0, fa1r_ = 0;
  std::array<std::uint32_t, 28> fr1_{}, fr2_{};
  std::array<Mailbox, 3> mailboxes_{};
  std::array<Fifo, 2> fifos_{};
  std::uint64_t requests_ = 0;
  std::uint32_t wait_ = 0;  // MSR reads into the current transition
  int tec_ = 0, rec_ = 0;
  unsigned lec_ = 0;
  bool boff_ = false;
  bool boff_init_cycle_ = false;  // without ABOM: software set and cleared INRQ since bus-off
  unsigned recessive_ = 0;
  bool in_hook_ = false;
};

}  // namespace bxcan_model
