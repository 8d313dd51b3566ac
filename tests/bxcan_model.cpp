// The bxCAN register model: behaviour as RM0090 documents it (see bxcan_model.hpp for what is and is not modelled).
#include "bxcan_model.hpp"

namespace bxcan_model {

namespace {

// Bits, written out from RM0090 (independent of the driver's constants).
constexpr std::uint32_t kInrq = 1U << 0, kSleep = 1U << 1, kTxfp = 1U << 2, kRflm = 1U << 3, kNart = 1U << 4,
                        kAbom = 1U << 6, kReset = 1U << 15;
constexpr std::uint32_t kInak = 1U << 0, kSlak = 1U << 1, kErri = 1U << 2, kWkui = 1U << 3, kSlaki = 1U << 4;
constexpr std::uint32_t kSampRx = (1U << 10) | (1U << 11);  // SAMP, RX: recessive
constexpr std::uint32_t kTmeie = 1U << 0, kEwgie = 1U << 8, kEpvie = 1U << 9, kBofie = 1U << 10, kLecie = 1U << 11,
                        kErrie = 1U << 15;
constexpr std::uint32_t kFinit = 1U << 0;
constexpr std::uint32_t kTxrq = 1U << 0, kRtr = 1U << 1, kIde = 1U << 2;

constexpr std::uint32_t fmpie(unsigned f) { return 1U << (1U + 3U * f); }
constexpr std::uint32_t ffie(unsigned f) { return 1U << (2U + 3U * f); }
constexpr std::uint32_t fovie(unsigned f) { return 1U << (3U + 3U * f); }

}  // namespace

void BxCanModel::reset() {
  mcr_ = 0x00010002U;
  msr_ = 0x00000C02U;
  ier_ = 0;
  btr_ = 0x01230000U;
  fmr_ = 0x2A1C0E01U;
  fm1r_ = fs1r_ = ffa1r_ = fa1r_ = 0;
  mailboxes_ = {};
  fifos_ = {};
  wait_ = 0;
  tec_ = rec_ = 0;
  lec_ = 0;
  boff_ = false;
  boff_init_cycle_ = false;
  recessive_ = 0;
}

std::uint32_t BxCanModel::esr_value() const {
  std::uint32_t v = 0;
  if (tec_ >= 96 || rec_ >= 96) v |= 1U << 0;  // EWGF
  if (tec_ > 127 || rec_ > 127) v |= 1U << 1;  // EPVF
  if (boff_) v |= 1U << 2;                     // BOFF
  v |= (lec_ & 7U) << 4;
  v |= static_cast<std::uint32_t>(tec_ > 255 ? 255 : tec_) << 16;
  v |= static_cast<std::uint32_t>(rec_ > 255 ? 255 : rec_) << 24;
  return v;
}

std::uint32_t BxCanModel::peek(Reg r) const {
  const auto off = static_cast<unsigned>(r);
  switch (off) {
    case 0x000: return mcr_;
    case 0x004: return msr_;
    case 0x008: {
      std::uint32_t v = 0;
      int lowest_empty = -1;
      for (unsigned m = 0; m < 3; ++m) {
        const Mailbox& mb = mailboxes_[m];
        v |= (mb.rqcp ? 1U : 0U) << (8 * m);
        v |= (mb.txok ? 1U : 0U) << (8 * m + 1);
        v |= (mb.alst ? 1U : 0U) << (8 * m + 2);
        v |= (mb.terr ? 1U : 0U) << (8 * m + 3);
        if (!mb.pending) {
          v |= 1U << (26 + m);  // TMEm
          if (lowest_empty < 0) lowest_empty = static_cast<int>(m);
        }
      }
      if (lowest_empty > 0) v |= static_cast<std::uint32_t>(lowest_empty) << 24;  // CODE
      return v;
    }
    case 0x00C:
    case 0x010: {
      const Fifo& f = fifos_[off == 0x00C ? 0 : 1];
      return static_cast<std::uint32_t>(f.size()) | (f.full ? 1U << 3 : 0U) | (f.fovr ? 1U << 4 : 0U);
    }
    case 0x014: return ier_;
    case 0x018: return esr_value();
    case 0x01C: return btr_;
    case 0x200: return fmr_;
    case 0x204: return fm1r_;
    case 0x20C: return fs1r_;
    case 0x214: return ffa1r_;
    case 0x21C: return fa1r_;
    default: break;
  }
  if (off >= 0x180 && off < 0x1B0) {
    const Mailbox& mb = mailboxes_[(off - 0x180) / 0x10];
    switch (off & 0xFU) {
      case 0x0: return mb.tir;
      case 0x4: return mb.tdtr;
      case 0x8: return mb.tdlr;
      default: return mb.tdhr;
    }
  }
  if (off >= 0x1B0 && off < 0x1D0) {
    const Fifo& f = fifos_[(off - 0x1B0) / 0x10];
    if (f.entries.empty()) return 0;
    const RxEntry& e = f.entries.front();
    switch (off & 0xFU) {
      case 0x0: return e.rir;
      case 0x4: return e.rdtr;
      case 0x8: return e.rdlr;
      default: return e.rdhr;
    }
  }
  if (off >= 0x240 && off < 0x240 + 8 * 28) {
    const unsigned bank = (off - 0x240) / 8;
    return (off & 4U) == 0 ? fr1_[bank] : fr2_[bank];
  }
  return 0;
}

void BxCanModel::advance_handshake() {
  const bool inrq = (mcr_ & kInrq) != 0;
  const bool sleep = (mcr_ & kSleep) != 0;
  const auto due = [this](std::uint32_t reads) { return reads != kNever && ++wait_ >= reads; };
  if (asleep()) {
    // Sleep -> initialisation needs no bus; sleep -> normal needs 11 recessive bits.
    if (!sleep && (inrq || bus_idle) && due(sleep_exit_reads)) {
      msr_ &= ~kSlak;
      wait_ = 0;
    }
    if (asleep()) return;
  }
  if (inrq && !in_init_mode()) {
    if (due(init_enter_reads)) {
      msr_ |= kInak;
      wait_ = 0;
    }
  } else if (!inrq && in_init_mode() && !sleep) {
    if (bus_idle && due(init_leave_reads)) {
      msr_ &= ~kInak;
      wait_ = 0;
    }
  } else if (sleep && !inrq) {
    msr_ = (msr_ | kSlak) & ~kInak;
  }
}

std::uint32_t BxCanModel::read(Reg r) {
  if (r == Reg::MSR) {
    ++msr_reads;
    advance_handshake();
  }
  const std::uint32_t v = peek(r);
  if (after_read && !in_hook_) {
    in_hook_ = true;
    after_read(r);
    in_hook_ = false;
  }
  return v;
}

void BxCanModel::write(Reg r, std::uint32_t value) {
  const auto off = static_cast<unsigned>(r);
  const bool finit = filter_init();
  switch (off) {
    case 0x000: {
      if ((value & kReset) != 0) {
        reset();
        return;
      }
      const bool was_inrq = (mcr_ & kInrq) != 0;
      mcr_ = value & 0x000100FFU;
      wait_ = 0;
      if (boff_ && was_inrq && (value & kInrq) == 0) boff_init_cycle_ = true;
      return;
    }
    case 0x004: {  // ERRI, WKUI, SLAKI: rc_w1
      msr_ &= ~(value & (kErri | kWkui | kSlaki));
      return;
    }
    case 0x008: {
      for (unsigned m = 0; m < 3; ++m) {
        Mailbox& mb = mailboxes_[m];
        if ((value & (1U << (8 * m))) != 0) mb.rqcp = mb.txok = mb.alst = mb.terr = false;  // RQCP: rc_w1
        if ((value & (1U << (8 * m + 7))) != 0 && mb.pending) {                             // ABRQ
          mb.pending = false;
          mb.tir &= ~kTxrq;
          mb.rqcp = true;
          mb.txok = false;
        }
      }
      return;
    }
    case 0x00C:
    case 0x010: {
      Fifo& f = fifos_[off == 0x00C ? 0 : 1];
      if ((value & (1U << 3)) != 0) f.full = false;
      if ((value & (1U << 4)) != 0) f.fovr = false;
      if ((value & (1U << 5)) != 0 && !f.entries.empty()) f.entries.pop_front();  // RFOM
      return;
    }
    case 0x014: ier_ = value & 0x00038F7FU; return;
    case 0x018: lec_ = (value >> 4) & 7U; return;  // only LEC is writable
    case 0x01C:
      if (in_init_mode()) {
        btr_ = value & 0xC37F03FFU;
      } else {
        ++btr_writes_ignored;
      }
      return;
    case 0x200: fmr_ = (fmr_ & ~0x3F01U) | (value & 0x3F01U); return;
    case 0x204:
    case 0x20C:
    case 0x214: {
      if (!finit) {
        ++filter_writes_ignored;
        return;
      }
      std::uint32_t& reg = off == 0x204 ? fm1r_ : off == 0x20C ? fs1r_ : ffa1r_;
      reg = value & 0x0FFFFFFFU;
      return;
    }
    case 0x21C: fa1r_ = value & 0x0FFFFFFFU; return;
    default: break;
  }
  if (off >= 0x180 && off < 0x1B0) {
    Mailbox& mb = mailboxes_[(off - 0x180) / 0x10];
    if (mb.pending) {
      ++mailbox_writes_ignored;
      return;
    }
    switch (off & 0xFU) {
      case 0x0:
        mb.tir = value;
        if ((value & kTxrq) != 0) {
          mb.pending = true;
          mb.rqcp = mb.txok = mb.alst = mb.terr = false;  // a new request clears the last one's status
          mb.request = ++requests_;
        }
        return;
      case 0x4: mb.tdtr = value & 0xFFFF010FU; return;
      case 0x8: mb.tdlr = value; return;
      default: mb.tdhr = value; return;
    }
  }
  if (off >= 0x240 && off < 0x240 + 8 * 28) {
    const unsigned bank = (off - 0x240) / 8;
    const bool active = (fa1r_ & (1U << bank)) != 0;
    if (!finit && active) {
      ++filter_writes_ignored;
      return;
    }
    if (!finit) ++bank_writes_outside_finit;
    ((off & 4U) == 0 ? fr1_ : fr2_)[bank] = value;
  }
}

void BxCanModel::pend_tx_interrupt() {
  tx_pended = true;
  ++pend_count;
  if (on_pend && !in_hook_) {
    in_hook_ = true;
    on_pend();
    in_hook_ = false;
  }
}

unsigned BxCanModel::pending_mailboxes() const {
  unsigned n = 0;
  for (const Mailbox& mb : mailboxes_) n += mb.pending ? 1U : 0U;
  return n;
}

void BxCanModel::finish(Mailbox& mb, bool ok) {
  mb.pending = false;
  mb.tir &= ~kTxrq;
  mb.rqcp = true;
  mb.txok = ok;
}

bool BxCanModel::complete_transmit(unsigned mailbox, TxOutcome outcome) {
  Mailbox& mb = mailboxes_[mailbox];
  if (!mb.pending || !on_bus() || boff_) return false;
  const std::uint32_t before = esr_value();
  switch (outcome) {
    case TxOutcome::ok: {
      WireFrame w;
      w.extended = (mb.tir & kIde) != 0;
      w.id = w.extended ? mb.tir >> 3 : mb.tir >> 21;
      w.remote = (mb.tir & kRtr) != 0;
      w.dlc = static_cast<std::uint8_t>(mb.tdtr & 0xFU);
      for (unsigned i = 0; i < 4; ++i) {
        w.data[i] = static_cast<std::uint8_t>(mb.tdlr >> (8 * i));
        w.data[4 + i] = static_cast<std::uint8_t>(mb.tdhr >> (8 * i));
      }
      w.mailbox = mailbox;
      wire.push_back(w);
      finish(mb, true);
      mb.alst = mb.terr = false;
      if (tec_ > 0) --tec_;
      break;
    }
    case TxOutcome::arbitration_lost:
      mb.alst = true;
      if ((mcr_ & kNart) != 0) finish(mb, false);
      break;
    case TxOutcome::error:
      mb.terr = true;
      lec_ = 3;  // acknowledgment error: nobody acknowledged
      if ((ier_ & kLecie) != 0) msr_ |= kErri;
      tec_ += 8;
      if (tec_ > 255) boff_ = true;
      if ((mcr_ & kNart) != 0) finish(mb, false);
      break;
  }
  update_error_flags(before);
  return true;
}

int BxCanModel::transmit_next(TxOutcome outcome) {
  if (!on_bus() || boff_) return -1;
  int best = -1;
  std::uint64_t best_key = 0;
  for (unsigned m = 0; m < 3; ++m) {
    const Mailbox& mb = mailboxes_[m];
    if (!mb.pending) continue;
    std::uint64_t key = 0;
    if ((mcr_ & kTxfp) != 0) {
      key = mb.request;
    } else {
      // Arbitration: base id first, then a standard frame beats an extended one of the same base id.
      const bool ext = (mb.tir & kIde) != 0;
      key = (static_cast<std::uint64_t>(mb.tir >> 21) << 20) | (ext ? (1U << 19) | ((mb.tir >> 3) & 0x3FFFFU) : 0U);
    }
    if (best < 0 || key < best_key) {
      best = static_cast<int>(m);
      best_key = key;
    }
  }
  if (best >= 0) complete_transmit(static_cast<unsigned>(best), outcome);
  return best;
}

BxCanModel::RxEntry BxCanModel::to_entry(const hal::CanFrame& frame) {
  RxEntry e;
  const bool ext = (frame.flags & hal::CanFrame::kExtended) != 0;
  const bool remote = (frame.flags & hal::CanFrame::kRemote) != 0;
  e.rir = (ext ? (frame.id << 3) | kIde : frame.id << 21) | (remote ? kRtr : 0U);
  e.rdtr = frame.len & 0xFU;
  if (!remote) {
    for (unsigned i = 0; i < 4; ++i) {
      if (i < frame.len) e.rdlr |= static_cast<std::uint32_t>(frame.data[i]) << (8 * i);
      if (4 + i < frame.len) e.rdhr |= static_cast<std::uint32_t>(frame.data[4 + i]) << (8 * i);
    }
  }
  return e;
}

bool BxCanModel::store(unsigned fifo, const RxEntry& e) {
  Fifo& f = fifos_[fifo];
  if (f.size() >= 3) {
    f.fovr = true;
    if ((mcr_ & kRflm) == 0) f.entries.back() = e;  // not locked: the newest overwrites the last
    return false;
  }
  f.entries.push_back(e);
  if (f.size() == 3) f.full = true;
  return true;
}

std::optional<unsigned> BxCanModel::deliver(const hal::CanFrame& frame) {
  last_matched_bank = -1;
  if (!on_bus() || filter_init() || boff_) return std::nullopt;
  const RxEntry e = to_entry(frame);
  const unsigned first = controller_ == Controller::can1 ? 0U : can2sb();
  const unsigned last = controller_ == Controller::can1 ? can2sb() : 28U;
  for (unsigned b = first; b < last && b < 28; ++b) {
    const std::uint32_t bit = 1U << b;
    if ((fa1r_ & bit) == 0 || (fs1r_ & bit) == 0) continue;  // inactive, or 16-bit scale (not modelled)
    const std::uint32_t w = e.rir & ~1U;
    bool match = false;
    if ((fm1r_ & bit) != 0) {
      match = w == (fr1_[b] & ~1U) || w == (fr2_[b] & ~1U);  // identifier list
    } else {
      match = ((w ^ fr1_[b]) & fr2_[b] & ~1U) == 0;  // identifier mask
    }
    if (!match) continue;
    last_matched_bank = static_cast<int>(b);
    const unsigned fifo = (ffa1r_ & bit) != 0 ? 1U : 0U;
    store(fifo, e);
    return fifo;
  }
  return std::nullopt;
}

bool BxCanModel::inject(unsigned fifo, const hal::CanFrame& frame) {
  if (!on_bus()) return false;
  return store(fifo, to_entry(frame));
}

void BxCanModel::update_error_flags(std::uint32_t before) {
  const std::uint32_t now = esr_value();
  const std::uint32_t rose = now & ~before;
  if (((rose & 1U) != 0 && (ier_ & kEwgie) != 0) || ((rose & 2U) != 0 && (ier_ & kEpvie) != 0) ||
      ((rose & 4U) != 0 && (ier_ & kBofie) != 0)) {
    msr_ |= kErri;
  }
}

void BxCanModel::set_error_counters(int tec, int rec) {
  const std::uint32_t before = esr_value();
  tec_ = tec;
  rec_ = rec;
  if (tec_ > 255 && !boff_) {
    boff_ = true;
    boff_init_cycle_ = false;
    recessive_ = 0;
  }
  update_error_flags(before);
}

void BxCanModel::bus_error(unsigned lec) {
  lec_ = lec & 7U;
  if ((ier_ & kLecie) != 0) msr_ |= kErri;
}

void BxCanModel::recessive_sequences(unsigned count) {
  if (!boff_) return;
  // Without ABOM the count starts only once software has requested and left initialisation.
  if ((mcr_ & kAbom) == 0 && !boff_init_cycle_) return;
  recessive_ += count;
  if (recessive_ >= 128) {
    boff_ = false;
    tec_ = rec_ = 0;
    recessive_ = 0;
  }
}

bool BxCanModel::tx_line() const {
  if (tx_pended) return true;
  if ((ier_ & kTmeie) == 0) return false;
  for (const Mailbox& mb : mailboxes_) {
    if (mb.rqcp) return true;
  }
  return false;
}

bool BxCanModel::rx_line(unsigned fifo) const {
  const Fifo& f = fifos_[fifo];
  return ((ier_ & fmpie(fifo)) != 0 && f.size() > 0) || ((ier_ & ffie(fifo)) != 0 && f.full) ||
         ((ier_ & fovie(fifo)) != 0 && f.fovr);
}

bool BxCanModel::sce_line() const { return (ier_ & kErrie) != 0 && (msr_ & kErri) != 0; }

}  // namespace bxcan_model
