// CANopen frames: encode/decode only, no state (hal/canopen/canopen.hpp).
#include "hal/canopen/canopen.hpp"

namespace hal::canopen {
namespace {

CanFrame frame(std::uint32_t id, std::uint8_t len) noexcept {
  CanFrame f;
  f.id = id;
  f.len = len;
  return f;
}

// CANopen (CiA 301) runs on classic base-format data frames: extended, remote and FD frames are not ours.
bool classic_data(const CanFrame& f) noexcept {
  return (f.flags & (CanFrame::kExtended | CanFrame::kRemote | CanFrame::kFd)) == 0;
}

// The bytes of a value of `size` bytes (1..4; other sizes: all 4).
std::uint32_t sized(std::uint32_t value, std::uint8_t size) noexcept {
  return size >= 1 && size < 4 ? value & ((1U << (8U * size)) - 1U) : value;
}

bool known_state(std::uint8_t s) noexcept { return s == 0x00 || s == 0x04 || s == 0x05 || s == 0x7F; }

// Expedited SDO command specifiers (CiA 301 7.2.4.3).
constexpr std::uint8_t kCcsDownload = 1;    // client: initiate download
constexpr std::uint8_t kCcsUpload = 2;      // client: initiate upload
constexpr std::uint8_t kScsUpload = 2;      // server: initiate upload response
constexpr std::uint8_t kScsDownload = 3;    // server: initiate download response
constexpr std::uint8_t kCsAbort = 4;        // either: abort transfer
constexpr std::uint8_t kCsBlockClient = 6;  // block transfers: not spoken here
constexpr std::uint8_t kCsBlockServer = 5;

// Byte 0 for an expedited transfer with the size indicated (e = 1, s = 1, n = 4 - size).
std::uint8_t expedited(std::uint8_t cs, std::uint8_t size) noexcept {
  if (size < 1 || size > 4) return static_cast<std::uint8_t>(cs << 5 | 0x02);  // size not indicated
  return static_cast<std::uint8_t>(cs << 5 | (4 - size) << 2 | 0x03);
}

CanFrame encode_sdo(std::uint32_t id, const SdoMessage& m, bool from_client) noexcept {
  CanFrame f = frame(id, 8);
  std::uint8_t b0 = 0;
  std::uint32_t data = m.value;
  switch (m.kind) {
    case SdoKind::download_request:
      b0 = expedited(kCcsDownload, m.size);
      data = sized(m.value, m.size);  // the bytes beyond the size are not data: sent as 0
      break;
    case SdoKind::download_response:
      b0 = static_cast<std::uint8_t>(kScsDownload << 5);
      data = 0;
      break;
    case SdoKind::upload_request:
      b0 = static_cast<std::uint8_t>(kCcsUpload << 5);
      data = 0;
      break;
    case SdoKind::upload_response:
      b0 = expedited(kScsUpload, m.size);
      data = sized(m.value, m.size);
      break;
    case SdoKind::abort: b0 = static_cast<std::uint8_t>(kCsAbort << 5); break;
    case SdoKind::invalid:
    case SdoKind::segmented:
      b0 = static_cast<std::uint8_t>(kCsAbort << 5);
      data = abort_code::kGeneral;
      break;
  }
  (void)from_client;
  f.data[0] = b0;
  f.data[1] = static_cast<std::uint8_t>(m.index);
  f.data[2] = static_cast<std::uint8_t>(m.index >> 8);
  f.data[3] = m.subindex;
  put_le(f, 4, 4, data);
  return f;
}

SdoMessage decode_sdo(const CanFrame& f, bool as_server) noexcept {
  SdoMessage m;
  if (!classic_data(f) || f.len != 8) return m;
  const std::uint8_t b0 = f.data[0];
  const auto cs = static_cast<std::uint8_t>(b0 >> 5);
  m.index = static_cast<std::uint16_t>(f.data[1] | f.data[2] << 8);
  m.subindex = f.data[3];
  m.value = get_le(f, 4, 4);
  const bool e = (b0 & 0x02) != 0;
  const bool s = (b0 & 0x01) != 0;
  const auto size = static_cast<std::uint8_t>(s ? 4 - ((b0 >> 2) & 0x03) : 0);
  if (cs == kCsAbort) {
    m.kind = SdoKind::abort;
    return m;
  }
  if (as_server) {
    if (cs == kCcsDownload) {
      if (!e) {
        m.kind = SdoKind::segmented;
        return m;
      }
      m.kind = SdoKind::download_request;
      m.size = size;
    } else if (cs == kCcsUpload) {
      m.kind = SdoKind::upload_request;
      m.value = 0;
    } else if (cs == 0 || cs == 3 || cs == kCsBlockClient || cs == 5) {
      m.kind = SdoKind::segmented;  // segment transfers and block transfers
    }
  } else {
    if (cs == kScsDownload) {
      m.kind = SdoKind::download_response;
      m.value = 0;
    } else if (cs == kScsUpload) {
      if (!e) {
        m.kind = SdoKind::segmented;
        return m;
      }
      m.kind = SdoKind::upload_response;
      m.size = size;
    } else if (cs == 0 || cs == 1 || cs == kCsBlockServer || cs == 6) {
      m.kind = SdoKind::segmented;
    }
  }
  if (m.kind == SdoKind::upload_response || m.kind == SdoKind::download_request) {
    m.value = sized(m.value, m.size);  // unused bytes carry no data
  }
  return m;
}

}  // namespace

const char* to_string(NmtState s) noexcept {
  switch (s) {
    case NmtState::boot_up: return "boot_up";
    case NmtState::stopped: return "stopped";
    case NmtState::operational: return "operational";
    case NmtState::pre_operational: return "pre_operational";
  }
  return "unknown";
}

CanFrame encode_nmt(NmtCommand c, std::uint8_t node) noexcept {
  CanFrame f = frame(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(c);
  f.data[1] = node;
  return f;
}

bool decode_nmt(const CanFrame& f, NmtCommand& command, std::uint8_t& node) noexcept {
  if (!classic_data(f) || f.id != kNmtId || f.len != 2) return false;
  const std::uint8_t cs = f.data[0];
  if (cs != 0x01 && cs != 0x02 && cs != 0x80 && cs != 0x81 && cs != 0x82) return false;
  if (f.data[1] > kMaxNodeId) return false;
  command = static_cast<NmtCommand>(cs);
  node = f.data[1];
  return true;
}

CanFrame encode_heartbeat(std::uint8_t node, NmtState s) noexcept {
  CanFrame f = frame(heartbeat_id(node), 1);
  f.data[0] = static_cast<std::uint8_t>(s);
  return f;
}

bool decode_heartbeat(const CanFrame& f, std::uint8_t& node, NmtState& state) noexcept {
  if (!classic_data(f) || f.len != 1 || f.id <= 0x700 || f.id > 0x77F) return false;
  const std::uint8_t s = f.data[0] & 0x7F;  // bit 7 is the toggle bit of node guarding, not used by heartbeats
  if (!known_state(s)) return false;
  node = static_cast<std::uint8_t>(f.id - 0x700);
  state = static_cast<NmtState>(s);
  return true;
}

CanFrame encode_sync() noexcept { return frame(kSyncId, 0); }

bool is_sync(const CanFrame& f) noexcept { return classic_data(f) && f.id == kSyncId && f.len <= 1; }

CanFrame encode_emcy(std::uint8_t node, const Emcy& e) noexcept {
  CanFrame f = frame(emcy_id(node), 8);
  put_le(f, 0, 2, e.error_code);
  f.data[2] = e.error_register;
  for (std::size_t i = 0; i < e.manufacturer.size(); ++i) f.data[3 + i] = e.manufacturer[i];
  return f;
}

bool decode_emcy(const CanFrame& f, std::uint8_t node, Emcy& e) noexcept {
  if (!classic_data(f) || f.id != emcy_id(node) || f.len != 8) return false;
  e.error_code = static_cast<std::uint16_t>(get_le(f, 0, 2));
  e.error_register = f.data[2];
  for (std::size_t i = 0; i < e.manufacturer.size(); ++i) e.manufacturer[i] = f.data[3 + i];
  return true;
}

CanFrame encode_sdo_request(std::uint8_t node, const SdoMessage& m) noexcept {
  return encode_sdo(sdo_request_id(node), m, true);
}

CanFrame encode_sdo_response(std::uint8_t node, const SdoMessage& m) noexcept {
  return encode_sdo(sdo_response_id(node), m, false);
}

SdoMessage decode_sdo_request(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.id != sdo_request_id(node)) return {};
  return decode_sdo(f, true);
}

SdoMessage decode_sdo_response(const CanFrame& f, std::uint8_t node) noexcept {
  if (f.id != sdo_response_id(node)) return {};
  return decode_sdo(f, false);
}

std::int32_t sdo_signed(const SdoMessage& m) noexcept {
  switch (m.size) {
    case 1: return static_cast<std::int8_t>(m.value);
    case 2: return static_cast<std::int16_t>(m.value);
    case 3:
      return (m.value & 0x800000U) != 0 ? static_cast<std::int32_t>(m.value | 0xFF000000U)
                                        : static_cast<std::int32_t>(m.value);
    default: return static_cast<std::int32_t>(m.value);
  }
}

const char* abort_text(std::uint32_t code) noexcept {
  switch (code) {
    case abort_code::kTimeout: return "SDO protocol timed out";
    case abort_code::kCommandSpecifier: return "command specifier not valid";
    case abort_code::kWriteOnly: return "attempt to read a write-only object";
    case abort_code::kReadOnly: return "attempt to write a read-only object";
    case abort_code::kNoObject: return "object does not exist in the object dictionary";
    case abort_code::kNotMappable: return "object cannot be mapped to the PDO";
    case abort_code::kPdoLength: return "mapped objects exceed the PDO length";
    case abort_code::kLength: return "data type does not match, length of service parameter does not match";
    case abort_code::kNoSubindex: return "subindex does not exist";
    case abort_code::kValueRange: return "value range of parameter exceeded";
    case abort_code::kGeneral: return "general error";
    case abort_code::kDeviceState: return "data cannot be transferred because of the present device state";
    default: return "unknown abort code";
  }
}

std::uint32_t get_le(const CanFrame& f, std::size_t offset, std::size_t bytes) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < bytes && i < 4 && offset + i < f.data.size(); ++i) {
    v |= static_cast<std::uint32_t>(f.data[offset + i]) << (8U * i);
  }
  return v;
}

void put_le(CanFrame& f, std::size_t offset, std::size_t bytes, std::uint32_t value) noexcept {
  for (std::size_t i = 0; i < bytes && i < 4 && offset + i < f.data.size(); ++i) {
    f.data[offset + i] = static_cast<std::uint8_t>(value >> (8U * i));
  }
}

}  // namespace hal::canopen
