// CANopen (CiA 301) frames as pure encode/decode functions: the predefined connection set's identifiers, NMT,
// heartbeat, SYNC, EMCY, expedited SDO and PDO mapping entries. Shared by the master (hal/cia402/) and the simulated
// drive (sim_hal/), the way firmware/protocol serves both the node and axisctl. Portable: no OS, heap or exceptions.
// Only what a cyclic-synchronous master needs; docs/cia402.md lists it and what is left out (segmented SDO, LSS, ...).
#pragma once

#include <array>
#include <cstdint>

#include "hal/can.hpp"

namespace hal::canopen {

// ---- Identifiers of the predefined connection set (11-bit; node id 1..127) -------------------------------------
inline constexpr std::uint32_t kNmtId = 0x000;
inline constexpr std::uint32_t kSyncId = 0x080;
inline constexpr std::uint8_t kMaxNodeId = 127;
constexpr bool valid_node(std::uint8_t node) noexcept { return node >= 1 && node <= kMaxNodeId; }
constexpr std::uint32_t emcy_id(std::uint8_t node) noexcept { return 0x080U + node; }
// PDO k in 1..4.
constexpr std::uint32_t tpdo_id(int k, std::uint8_t node) noexcept {
  return 0x180U + 0x100U * static_cast<std::uint32_t>(k - 1) + node;
}
constexpr std::uint32_t rpdo_id(int k, std::uint8_t node) noexcept {
  return 0x200U + 0x100U * static_cast<std::uint32_t>(k - 1) + node;
}
constexpr std::uint32_t sdo_response_id(std::uint8_t node) noexcept { return 0x580U + node; }  // server -> client
constexpr std::uint32_t sdo_request_id(std::uint8_t node) noexcept { return 0x600U + node; }   // client -> server
constexpr std::uint32_t heartbeat_id(std::uint8_t node) noexcept { return 0x700U + node; }

// ---- NMT --------------------------------------------------------------------------------------------------------
enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};
// The state a node reports in its heartbeat (boot_up: the one boot-up message after a reset).
enum class NmtState : std::uint8_t { boot_up = 0x00, stopped = 0x04, operational = 0x05, pre_operational = 0x7F };

const char* to_string(NmtState s) noexcept;

// node 0 addresses every node.
CanFrame encode_nmt(NmtCommand c, std::uint8_t node) noexcept;
// True for a well-formed NMT frame (id 0, 2 bytes, a known command specifier).
bool decode_nmt(const CanFrame& f, NmtCommand& command, std::uint8_t& node) noexcept;

CanFrame encode_heartbeat(std::uint8_t node, NmtState s) noexcept;
// True for a heartbeat or boot-up frame of some node (0x701..0x77F, 1 byte, a known state); gives its node and state.
bool decode_heartbeat(const CanFrame& f, std::uint8_t& node, NmtState& state) noexcept;

// SYNC without a counter (0x1019 = 0): 0 data bytes.
CanFrame encode_sync() noexcept;
bool is_sync(const CanFrame& f) noexcept;

// ---- EMCY -------------------------------------------------------------------------------------------------------
struct Emcy {
  std::uint16_t error_code = 0;     // CiA 301 / CiA 402 error code; 0x0000 "error reset or no error"
  std::uint8_t error_register = 0;  // 0x1001
  std::array<std::uint8_t, 5> manufacturer{};
};
CanFrame encode_emcy(std::uint8_t node, const Emcy& e) noexcept;
// True when f is node's EMCY (8 bytes; shorter frames are refused: CiA 301 fixes the length).
bool decode_emcy(const CanFrame& f, std::uint8_t node, Emcy& e) noexcept;

// ---- Expedited SDO (at most 4 data bytes) ----------------------------------------------------------------------
enum class SdoKind : std::uint8_t {
  invalid = 0,        // not a frame of this SDO channel, or a command specifier this subset does not speak
  download_request,   // client -> server: write `value` (size bytes) to index/subindex
  download_response,  // server -> client: written
  upload_request,     // client -> server: read index/subindex
  upload_response,    // server -> client: `value` (size bytes; 0 = size not indicated, 4 bytes taken)
  abort,              // either direction: `value` is the abort code
  segmented,          // a non-expedited transfer (segmented or block): this subset answers it with an abort
};

struct SdoMessage {
  SdoKind kind = SdoKind::invalid;
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t size = 0;    // data bytes, 1..4 (0: not indicated)
  std::uint32_t value = 0;  // data, little-endian in the frame; or the abort code
};

// Frames on node's SDO channel: requests go to 0x600 + node, responses to 0x580 + node.
CanFrame encode_sdo_request(std::uint8_t node, const SdoMessage& m) noexcept;
CanFrame encode_sdo_response(std::uint8_t node, const SdoMessage& m) noexcept;
// As the server reads a client's frame (id 0x600 + node, exactly 8 bytes).
SdoMessage decode_sdo_request(const CanFrame& f, std::uint8_t node) noexcept;
// As the client reads the server's frame (id 0x580 + node, exactly 8 bytes).
SdoMessage decode_sdo_response(const CanFrame& f, std::uint8_t node) noexcept;

// The value sign-extended from its size (for i8/i16 objects such as 0x6061 or 0x6071).
std::int32_t sdo_signed(const SdoMessage& m) noexcept;

// CiA 301 SDO abort codes used here.
namespace abort_code {
inline constexpr std::uint32_t kTimeout = 0x05040000;           // SDO protocol timed out
inline constexpr std::uint32_t kCommandSpecifier = 0x05040001;  // client/server command specifier not valid
inline constexpr std::uint32_t kWriteOnly = 0x06010001;         // attempt to read a write-only object
inline constexpr std::uint32_t kReadOnly = 0x06010002;          // attempt to write a read-only object
inline constexpr std::uint32_t kNoObject = 0x06020000;          // object does not exist in the dictionary
inline constexpr std::uint32_t kNotMappable = 0x06040041;       // object cannot be mapped to the PDO
inline constexpr std::uint32_t kPdoLength = 0x06040042;         // mapped objects would exceed the PDO length
inline constexpr std::uint32_t kLength = 0x06070010;            // data type does not match, length mismatch
inline constexpr std::uint32_t kNoSubindex = 0x06090011;        // subindex does not exist
inline constexpr std::uint32_t kValueRange = 0x06090030;        // value range of parameter exceeded
inline constexpr std::uint32_t kGeneral = 0x08000000;           // general error
inline constexpr std::uint32_t kDeviceState = 0x08000022;       // not possible in the present device state
}  // namespace abort_code
// A short English name of an abort code ("SDO protocol timed out", ...), "unknown abort code" for others.
const char* abort_text(std::uint32_t code) noexcept;

// ---- PDO communication and mapping parameters ------------------------------------------------------------------
inline constexpr std::uint16_t kRpdoCommunication = 0x1400;  // + k-1
inline constexpr std::uint16_t kRpdoMapping = 0x1600;
inline constexpr std::uint16_t kTpdoCommunication = 0x1800;
inline constexpr std::uint16_t kTpdoMapping = 0x1A00;
inline constexpr std::uint32_t kCobIdInvalid = 1U << 31;     // COB-ID bit 31: PDO does not exist / disabled
inline constexpr std::uint8_t kTransmissionSynchronous = 1;  // every SYNC
inline constexpr std::uint8_t kMaxMappedObjects = 8;

struct MappingEntry {
  std::uint16_t index = 0;
  std::uint8_t subindex = 0;
  std::uint8_t bits = 0;
};
constexpr std::uint32_t encode_mapping(const MappingEntry& e) noexcept {
  return static_cast<std::uint32_t>(e.index) << 16 | static_cast<std::uint32_t>(e.subindex) << 8 | e.bits;
}
constexpr MappingEntry decode_mapping(std::uint32_t v) noexcept {
  return {static_cast<std::uint16_t>(v >> 16), static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v)};
}

// ---- Other CiA 301 objects this subset uses ----------------------------------------------------------------------
inline constexpr std::uint16_t kErrorRegister = 0x1001;
inline constexpr std::uint16_t kCommunicationCyclePeriod = 0x1006;  // u32 us: the SYNC period (0: not watched)
inline constexpr std::uint16_t kConsumerHeartbeatTime = 0x1016;     // sub n: node << 16 | time in ms
inline constexpr std::uint16_t kProducerHeartbeatTime = 0x1017;     // u16 ms, 0 = off

// Little-endian field access in a frame's data (PDO packing).
std::uint32_t get_le(const CanFrame& f, std::size_t offset, std::size_t bytes) noexcept;
void put_le(CanFrame& f, std::size_t offset, std::size_t bytes, std::uint32_t value) noexcept;

}  // namespace hal::canopen
