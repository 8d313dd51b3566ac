// The driver's non-template parts: frame <-> mailbox words, filter -> bank mapping, names.
#include "hal/stm32/bxcan.hpp"

namespace hal::stm32::bxcan {

const char* to_string(InitResult r) noexcept {
  switch (r) {
    case InitResult::ok: return "ok";
    case InitResult::sleep_exit_timeout: return "sleep_exit_timeout";
    case InitResult::init_enter_timeout: return "init_enter_timeout";
    case InitResult::init_leave_timeout: return "init_leave_timeout";
    case InitResult::bad_bit_timing: return "bad_bit_timing";
  }
  return "unknown";
}

namespace detail {

namespace {

std::uint32_t identifier_word(std::uint32_t id, bool extended) noexcept {
  return extended ? ((id & CanFrame::kExtendedIdMask) << ir::EXID_SHIFT) | ir::IDE
                  : (id & CanFrame::kStandardIdMask) << ir::STID_SHIFT;
}

std::uint32_t pack(const std::uint8_t* bytes) noexcept {
  return static_cast<std::uint32_t>(bytes[0]) | (static_cast<std::uint32_t>(bytes[1]) << 8U) |
         (static_cast<std::uint32_t>(bytes[2]) << 16U) | (static_cast<std::uint32_t>(bytes[3]) << 24U);
}

void unpack(std::uint32_t word, std::uint8_t* bytes) noexcept {
  for (unsigned i = 0; i < 4; ++i) bytes[i] = static_cast<std::uint8_t>(word >> (8U * i));
}

}  // namespace

MailboxWords encode(const CanFrame& frame) noexcept {
  MailboxWords w;
  const bool remote = (frame.flags & CanFrame::kRemote) != 0;
  w.ir = identifier_word(frame.id, (frame.flags & CanFrame::kExtended) != 0) | (remote ? ir::RTR : 0U);
  w.dtr = frame.len & dtr::DLC_MASK;  // a remote frame's DLC is the requested length
  if (!remote) {
    // Bytes beyond len go out as 0, not as whatever the caller left in the array.
    std::array<std::uint8_t, CanFrame::kMaxClassicData> data{};
    for (std::size_t i = 0; i < frame.len && i < data.size(); ++i) data[i] = frame.data[i];
    w.dlr = pack(&data[0]);
    w.dhr = pack(&data[4]);
  }
  return w;
}

void decode(const MailboxWords& w, CanFrame& frame) noexcept {
  frame = CanFrame{};
  const bool extended = (w.ir & ir::IDE) != 0;
  frame.id = extended ? (w.ir >> ir::EXID_SHIFT) & CanFrame::kExtendedIdMask
                      : (w.ir >> ir::STID_SHIFT) & CanFrame::kStandardIdMask;
  frame.flags = static_cast<std::uint8_t>((extended ? CanFrame::kExtended : 0U) |
                                          ((w.ir & ir::RTR) != 0 ? CanFrame::kRemote : 0U));
  const std::uint32_t dlc = w.dtr & dtr::DLC_MASK;
  // Classic CAN: DLC 9..15 still means 8 bytes.
  frame.len = static_cast<std::uint8_t>(dlc > CanFrame::kMaxClassicData ? CanFrame::kMaxClassicData : dlc);
  if ((frame.flags & CanFrame::kRemote) == 0) {
    std::array<std::uint8_t, CanFrame::kMaxClassicData> data{};
    unpack(w.dlr, &data[0]);
    unpack(w.dhr, &data[4]);
    for (std::size_t i = 0; i < frame.len; ++i) frame.data[i] = data[i];
  }
  // bxCAN stamps frames only in time-triggered mode (TTCM, not used): the time is unknown.
  frame.timestamp_ns = 0;
}

bool filter_bank(const CanFilter& filter, std::uint32_t& fr1_value, std::uint32_t& fr2_value) noexcept {
  const std::uint32_t width = filter.extended ? CanFrame::kExtendedIdMask : CanFrame::kStandardIdMask;
  if ((filter.id & filter.mask & ~width) != 0) return false;  // hal::accepts would match nothing
  fr1_value = identifier_word(filter.id & filter.mask, filter.extended);
  // IDE always compared, so standard and extended frames never match each other's filters; RTR never compared.
  fr2_value = identifier_word(filter.mask, filter.extended) | ir::IDE;
  return true;
}

}  // namespace detail

}  // namespace hal::stm32::bxcan
