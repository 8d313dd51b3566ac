// Portable helpers of the CAN interface: names for logs, frame validity and the acceptance-filter rule that every
// backend without hardware filters (the loopback bus, software fallbacks) applies.
#include "hal/can.hpp"

namespace hal {

const char* to_string(BusState s) noexcept {
  switch (s) {
    case BusState::error_active: return "error_active";
    case BusState::error_warning: return "error_warning";
    case BusState::error_passive: return "error_passive";
    case BusState::bus_off: return "bus_off";
  }
  return "unknown";
}

const char* to_string(CanStatus s) noexcept {
  switch (s) {
    case CanStatus::ok: return "ok";
    case CanStatus::would_block: return "would_block";
    case CanStatus::bus_off: return "bus_off";
    case CanStatus::invalid_frame: return "invalid_frame";
    case CanStatus::io_error: return "io_error";
  }
  return "unknown";
}

namespace {

constexpr std::uint8_t kKnownFlags = CanFrame::kExtended | CanFrame::kRemote | CanFrame::kFd;

// CAN FD's data length codes 9..15 stand for these lengths; nothing in between is representable on the wire.
constexpr bool is_fd_length(std::uint8_t len) noexcept {
  return len <= CanFrame::kMaxClassicData || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 ||
         len == 48 || len == 64;
}

}  // namespace

bool is_valid(const CanFrame& frame) noexcept {
  if ((frame.flags & ~kKnownFlags) != 0) return false;
  const bool extended = (frame.flags & CanFrame::kExtended) != 0;
  const std::uint32_t id_mask = extended ? CanFrame::kExtendedIdMask : CanFrame::kStandardIdMask;
  if ((frame.id & ~id_mask) != 0) return false;
  if ((frame.flags & CanFrame::kFd) != 0) {
    return (frame.flags & CanFrame::kRemote) == 0 && is_fd_length(frame.len);
  }
  return frame.len <= CanFrame::kMaxClassicData;
}

bool accepts(const CanFilter* filters, std::size_t count, const CanFrame& frame) noexcept {
  if (filters == nullptr || count == 0) return true;
  const bool extended = (frame.flags & CanFrame::kExtended) != 0;
  for (std::size_t i = 0; i < count; ++i) {
    const CanFilter& f = filters[i];
    if (f.extended == extended && (frame.id & f.mask) == (f.id & f.mask)) return true;
  }
  return false;
}

}  // namespace hal
