// CANopen (CiA 301) frame codecs: every encoder and decoder, with malformed frames (hal/canopen/canopen.hpp).
#include <catch2/catch.hpp>
#include <cstdint>
#include <initializer_list>
#include <string>

#include "hal/canopen/canopen.hpp"

namespace co = hal::canopen;
using hal::CanFrame;

namespace {

CanFrame make(std::uint32_t id, std::initializer_list<std::uint8_t> bytes, std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (const std::uint8_t b : bytes) f.data[i++] = b;
  return f;
}

bool same_bytes(const CanFrame& f, std::initializer_list<std::uint8_t> bytes) {
  if (f.len != bytes.size()) return false;
  std::size_t i = 0;
  for (const std::uint8_t b : bytes) {
    if (f.data[i++] != b) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("canopen: identifiers of the predefined connection set", "[canopen]") {
  CHECK(co::emcy_id(5) == 0x085);
  CHECK(co::tpdo_id(1, 5) == 0x185);
  CHECK(co::tpdo_id(2, 5) == 0x285);
  CHECK(co::tpdo_id(4, 127) == 0x4FF);
  CHECK(co::rpdo_id(1, 5) == 0x205);
  CHECK(co::rpdo_id(4, 1) == 0x501);
  CHECK(co::sdo_response_id(5) == 0x585);
  CHECK(co::sdo_request_id(5) == 0x605);
  CHECK(co::heartbeat_id(5) == 0x705);
  CHECK_FALSE(co::valid_node(0));
  CHECK(co::valid_node(1));
  CHECK(co::valid_node(127));
  CHECK_FALSE(co::valid_node(128));
}

TEST_CASE("canopen: NMT encode and decode", "[canopen]") {
  const CanFrame f = co::encode_nmt(co::NmtCommand::reset_communication, 3);
  CHECK(f.id == 0x000);
  CHECK(f.flags == 0);
  CHECK(same_bytes(f, {0x82, 0x03}));
  co::NmtCommand c{};
  std::uint8_t node = 99;
  REQUIRE(co::decode_nmt(f, c, node));
  CHECK(c == co::NmtCommand::reset_communication);
  CHECK(node == 3);
  for (const auto cmd : {co::NmtCommand::start, co::NmtCommand::stop, co::NmtCommand::enter_pre_operational,
                         co::NmtCommand::reset_node}) {
    REQUIRE(co::decode_nmt(co::encode_nmt(cmd, 0), c, node));
    CHECK(c == cmd);
    CHECK(node == 0);
  }
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x01}), c, node));                             // short
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x01, 0x01, 0x00}), c, node));                 // long
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x03, 0x01}), c, node));                       // unknown specifier
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x01, 0x80}), c, node));                       // node 128
  CHECK_FALSE(co::decode_nmt(make(0x001, {0x01, 0x01}), c, node));                       // not id 0
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x01, 0x01}, CanFrame::kExtended), c, node));  // extended id
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x01, 0x01}, CanFrame::kRemote), c, node));
  CHECK_FALSE(co::decode_nmt(make(0x000, {0x01, 0x01}, CanFrame::kFd), c, node));
}

TEST_CASE("canopen: heartbeat and boot-up", "[canopen]") {
  const CanFrame boot = co::encode_heartbeat(9, co::NmtState::boot_up);
  CHECK(boot.id == 0x709);
  CHECK(same_bytes(boot, {0x00}));
  CHECK(same_bytes(co::encode_heartbeat(9, co::NmtState::operational), {0x05}));
  CHECK(same_bytes(co::encode_heartbeat(9, co::NmtState::pre_operational), {0x7F}));
  CHECK(same_bytes(co::encode_heartbeat(9, co::NmtState::stopped), {0x04}));
  std::uint8_t node = 0;
  co::NmtState s{};
  for (const auto st :
       {co::NmtState::boot_up, co::NmtState::stopped, co::NmtState::operational, co::NmtState::pre_operational}) {
    REQUIRE(co::decode_heartbeat(co::encode_heartbeat(127, st), node, s));
    CHECK(node == 127);
    CHECK(s == st);
  }
  CHECK_FALSE(co::decode_heartbeat(make(0x705, {}), node, s));                         // no data
  CHECK_FALSE(co::decode_heartbeat(make(0x705, {0x05, 0x00}), node, s));               // 2 bytes
  CHECK_FALSE(co::decode_heartbeat(make(0x705, {0x06}), node, s));                     // unknown state
  CHECK_FALSE(co::decode_heartbeat(make(0x700, {0x05}), node, s));                     // node 0
  CHECK_FALSE(co::decode_heartbeat(make(0x780, {0x05}), node, s));                     // beyond 0x77F
  CHECK_FALSE(co::decode_heartbeat(make(0x605, {0x05}), node, s));                     // not a heartbeat id
  CHECK_FALSE(co::decode_heartbeat(make(0x705, {0x05}, CanFrame::kRemote), node, s));  // node guarding request
  CHECK_FALSE(co::decode_heartbeat(make(0x705, {0x05}, CanFrame::kExtended), node, s));
  // Bit 7 is node guarding's toggle bit: masked.
  REQUIRE(co::decode_heartbeat(make(0x705, {0x85}), node, s));
  CHECK(s == co::NmtState::operational);
  CHECK(std::string(co::to_string(co::NmtState::pre_operational)) == "pre_operational");
}

TEST_CASE("canopen: SYNC", "[canopen]") {
  const CanFrame f = co::encode_sync();
  CHECK(f.id == 0x080);
  CHECK(f.len == 0);
  CHECK(co::is_sync(f));
  CHECK(co::is_sync(make(0x080, {0x07})));  // with the counter of 0x1019
  CHECK_FALSE(co::is_sync(make(0x080, {0x01, 0x02})));
  CHECK_FALSE(co::is_sync(make(0x081, {})));  // EMCY of node 1
  CHECK_FALSE(co::is_sync(make(0x080, {}, CanFrame::kExtended)));
  CHECK_FALSE(co::is_sync(make(0x080, {}, CanFrame::kRemote)));
}

TEST_CASE("canopen: EMCY", "[canopen]") {
  co::Emcy e;
  e.error_code = 0x2310;  // continuous over-current
  e.error_register = 0x03;
  e.manufacturer = {1, 2, 3, 4, 5};
  const CanFrame f = co::encode_emcy(4, e);
  CHECK(f.id == 0x084);
  CHECK(same_bytes(f, {0x10, 0x23, 0x03, 1, 2, 3, 4, 5}));
  co::Emcy d;
  REQUIRE(co::decode_emcy(f, 4, d));
  CHECK(d.error_code == 0x2310);
  CHECK(d.error_register == 0x03);
  CHECK(d.manufacturer[4] == 5);
  CHECK_FALSE(co::decode_emcy(f, 5, d));                                            // another node's
  CHECK_FALSE(co::decode_emcy(make(0x084, {0x10, 0x23, 0x03}), 4, d));              // short
  CHECK_FALSE(co::decode_emcy(make(0x084, {0x10, 0x23, 0x03, 0, 0, 0, 0}), 4, d));  // 7 bytes
  CanFrame x = f;
  x.flags = CanFrame::kExtended;
  CHECK_FALSE(co::decode_emcy(x, 4, d));
  x.flags = CanFrame::kRemote;
  CHECK_FALSE(co::decode_emcy(x, 4, d));
}

TEST_CASE("canopen: expedited SDO download (write)", "[canopen]") {
  co::SdoMessage m;
  m.kind = co::SdoKind::download_request;
  m.index = 0x6060;
  m.subindex = 0;
  m.size = 1;
  m.value = 0x0A;
  CanFrame f = co::encode_sdo_request(2, m);
  CHECK(f.id == 0x602);
  CHECK(same_bytes(f, {0x2F, 0x60, 0x60, 0x00, 0x0A, 0, 0, 0}));
  m.size = 2;
  m.value = 0x1234;
  CHECK(same_bytes(co::encode_sdo_request(2, m), {0x2B, 0x60, 0x60, 0x00, 0x34, 0x12, 0, 0}));
  m.size = 3;
  m.value = 0x123456;
  CHECK(same_bytes(co::encode_sdo_request(2, m), {0x27, 0x60, 0x60, 0x00, 0x56, 0x34, 0x12, 0}));
  m.index = 0x1400;
  m.subindex = 1;
  m.size = 4;
  m.value = 0x80000202;
  f = co::encode_sdo_request(2, m);
  CHECK(same_bytes(f, {0x23, 0x00, 0x14, 0x01, 0x02, 0x02, 0x00, 0x80}));
  // Bytes beyond the size are not data: sent as 0.
  m.size = 1;
  m.value = 0xFFFFFF0A;
  CHECK(same_bytes(co::encode_sdo_request(2, m), {0x2F, 0x00, 0x14, 0x01, 0x0A, 0, 0, 0}));

  // As the server reads it.
  const co::SdoMessage r = co::decode_sdo_request(make(0x602, {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0xEE, 0xEE}), 2);
  CHECK(r.kind == co::SdoKind::download_request);
  CHECK(r.index == 0x1017);
  CHECK(r.subindex == 0);
  CHECK(r.size == 2);
  CHECK(r.value == 100);  // the unused bytes are masked
  // Size not indicated (e = 1, s = 0): 4 bytes taken.
  const co::SdoMessage u = co::decode_sdo_request(make(0x602, {0x22, 0x17, 0x10, 0x00, 1, 2, 3, 4}), 2);
  CHECK(u.kind == co::SdoKind::download_request);
  CHECK(u.size == 0);
  CHECK(u.value == 0x04030201);

  // The response.
  co::SdoMessage resp;
  resp.kind = co::SdoKind::download_response;
  resp.index = 0x6060;
  resp.value = 0x12345678;  // not sent
  f = co::encode_sdo_response(2, resp);
  CHECK(f.id == 0x582);
  CHECK(same_bytes(f, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  const co::SdoMessage d = co::decode_sdo_response(f, 2);
  CHECK(d.kind == co::SdoKind::download_response);
  CHECK(d.index == 0x6060);
  CHECK(d.value == 0);
}

TEST_CASE("canopen: expedited SDO upload (read)", "[canopen]") {
  co::SdoMessage m;
  m.kind = co::SdoKind::upload_request;
  m.index = 0x6502;
  m.value = 0xDEAD;  // not sent
  const CanFrame f = co::encode_sdo_request(1, m);
  CHECK(same_bytes(f, {0x40, 0x02, 0x65, 0x00, 0, 0, 0, 0}));
  const co::SdoMessage r = co::decode_sdo_request(f, 1);
  CHECK(r.kind == co::SdoKind::upload_request);
  CHECK(r.index == 0x6502);
  CHECK(r.value == 0);

  co::SdoMessage resp;
  resp.kind = co::SdoKind::upload_response;
  resp.index = 0x6502;
  resp.size = 4;
  resp.value = 0x00000200;
  CHECK(same_bytes(co::encode_sdo_response(1, resp), {0x43, 0x02, 0x65, 0x00, 0x00, 0x02, 0x00, 0x00}));
  resp.size = 1;
  resp.value = 0x0A;
  CHECK(same_bytes(co::encode_sdo_response(1, resp), {0x4F, 0x02, 0x65, 0x00, 0x0A, 0, 0, 0}));
  resp.size = 2;
  CHECK(co::encode_sdo_response(1, resp).data[0] == 0x4B);
  resp.size = 3;
  CHECK(co::encode_sdo_response(1, resp).data[0] == 0x47);
  resp.size = 0;  // size not indicated
  CHECK(co::encode_sdo_response(1, resp).data[0] == 0x42);

  for (const int b : {0x43, 0x47, 0x4B, 0x4F}) {
    const auto b0 = static_cast<std::uint8_t>(b);
    const co::SdoMessage d = co::decode_sdo_response(make(0x581, {b0, 0x61, 0x60, 0x00, 0xF6, 0xFF, 0xFF, 0xFF}), 1);
    CHECK(d.kind == co::SdoKind::upload_response);
    CHECK(d.index == 0x6061);
    CHECK(d.size == 4 - ((b0 >> 2) & 3));
  }
  const co::SdoMessage d1 = co::decode_sdo_response(make(0x581, {0x4F, 0x61, 0x60, 0x00, 0xF6, 0xFF, 0xFF, 0xFF}), 1);
  CHECK(d1.value == 0xF6);
  CHECK(co::sdo_signed(d1) == -10);
  const co::SdoMessage d2 = co::decode_sdo_response(make(0x581, {0x4B, 0x71, 0x60, 0x00, 0x18, 0xFC, 0xFF, 0xFF}), 1);
  CHECK(d2.value == 0xFC18);
  CHECK(co::sdo_signed(d2) == -1000);
  const co::SdoMessage d3 = co::decode_sdo_response(make(0x581, {0x47, 0x00, 0x20, 0x00, 0x00, 0x00, 0x80, 0x55}), 1);
  CHECK(d3.value == 0x800000);
  CHECK(co::sdo_signed(d3) == -8388608);
  const co::SdoMessage d4 = co::decode_sdo_response(make(0x581, {0x43, 0x64, 0x60, 0x00, 0xFF, 0xFF, 0xFF, 0xFF}), 1);
  CHECK(co::sdo_signed(d4) == -1);
  const co::SdoMessage d0 = co::decode_sdo_response(make(0x581, {0x42, 0x64, 0x60, 0x00, 0x01, 0x02, 0x03, 0x04}), 1);
  CHECK(d0.kind == co::SdoKind::upload_response);
  CHECK(d0.size == 0);
  CHECK(d0.value == 0x04030201);
  // Positive values are not sign-extended.
  const co::SdoMessage p = co::decode_sdo_response(make(0x581, {0x4F, 0x61, 0x60, 0x00, 0x0A, 0, 0, 0}), 1);
  CHECK(co::sdo_signed(p) == 10);
}

TEST_CASE("canopen: SDO abort", "[canopen]") {
  co::SdoMessage m;
  m.kind = co::SdoKind::abort;
  m.index = 0x6060;
  m.subindex = 0;
  m.value = co::abort_code::kValueRange;
  const CanFrame f = co::encode_sdo_response(3, m);
  CHECK(same_bytes(f, {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}));
  const co::SdoMessage d = co::decode_sdo_response(f, 3);
  CHECK(d.kind == co::SdoKind::abort);
  CHECK(d.index == 0x6060);
  CHECK(d.value == 0x06090030);
  // From the client too.
  const co::SdoMessage c = co::decode_sdo_request(co::encode_sdo_request(3, m), 3);
  CHECK(c.kind == co::SdoKind::abort);
  CHECK(c.value == 0x06090030);
  CHECK(std::string(co::abort_text(0x05040000)) == "SDO protocol timed out");
  CHECK(std::string(co::abort_text(0x06020000)) == "object does not exist in the object dictionary");
  CHECK(std::string(co::abort_text(0x12345678)) == "unknown abort code");
}

TEST_CASE("canopen: malformed and foreign SDO frames", "[canopen]") {
  // Wrong length.
  CHECK(co::decode_sdo_response(make(0x581, {0x60, 0x60, 0x60, 0x00}), 1).kind == co::SdoKind::invalid);
  CHECK(co::decode_sdo_response(make(0x581, {0x60, 0x60, 0x60, 0x00, 0, 0, 0}), 1).kind == co::SdoKind::invalid);
  CHECK(co::decode_sdo_request(make(0x601, {0x40, 0x60, 0x60}), 1).kind == co::SdoKind::invalid);
  // Another node's channel, or the other direction.
  CHECK(co::decode_sdo_response(make(0x582, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::invalid);
  CHECK(co::decode_sdo_response(make(0x601, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::invalid);
  // Extended id, remote frame, FD frame.
  CHECK(co::decode_sdo_response(make(0x581, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}, CanFrame::kExtended), 1).kind ==
        co::SdoKind::invalid);
  CanFrame rtr = make(0x581, {});
  rtr.flags = CanFrame::kRemote;
  rtr.len = 8;
  CHECK(co::decode_sdo_response(rtr, 1).kind == co::SdoKind::invalid);
  CHECK(co::decode_sdo_response(make(0x581, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}, CanFrame::kFd), 1).kind ==
        co::SdoKind::invalid);
  // Unknown command specifier (7).
  CHECK(co::decode_sdo_response(make(0x581, {0xE0, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::invalid);
  CHECK(co::decode_sdo_request(make(0x601, {0xE0, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::invalid);
  // A server specifier on the client's channel and vice versa is not understood as the other role's.
  CHECK(co::decode_sdo_request(make(0x601, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1).kind ==
        co::SdoKind::segmented);  // cs 3 from a client: upload segment request
  CHECK(co::decode_sdo_response(make(0x581, {0x40, 0x60, 0x60, 0x00, 0, 0, 0, 0}), 1).kind ==
        co::SdoKind::segmented);  // cs 2 from a server without the expedited bit: a segmented upload
}

TEST_CASE("canopen: segmented and block SDO transfers are recognised, not spoken", "[canopen]") {
  // Server side: initiate download without the expedited bit (segmented, size indicated), segments, block.
  CHECK(co::decode_sdo_request(make(0x601, {0x21, 0x08, 0x10, 0x00, 20, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
  CHECK(co::decode_sdo_request(make(0x601, {0x00, 1, 2, 3, 4, 5, 6, 7}), 1).kind == co::SdoKind::segmented);
  CHECK(co::decode_sdo_request(make(0x601, {0xC6, 0x08, 0x10, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
  CHECK(co::decode_sdo_request(make(0x601, {0xA0, 0x08, 0x10, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
  // Client side: an upload response without the expedited bit (the device name 0x1008 is 20 bytes), segments,
  // block responses.
  CHECK(co::decode_sdo_response(make(0x581, {0x41, 0x08, 0x10, 0x00, 20, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
  CHECK(co::decode_sdo_response(make(0x581, {0x00, 'a', 'b', 'c', 'd', 'e', 'f', 'g'}), 1).kind ==
        co::SdoKind::segmented);
  CHECK(co::decode_sdo_response(make(0x581, {0x20, 0, 0, 0, 0, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
  CHECK(co::decode_sdo_response(make(0x581, {0xA4, 0x08, 0x10, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
  CHECK(co::decode_sdo_response(make(0x581, {0xC6, 0x08, 0x10, 0x00, 0, 0, 0, 0}), 1).kind == co::SdoKind::segmented);
}

TEST_CASE("canopen: PDO mapping entries and little-endian fields", "[canopen]") {
  CHECK(co::encode_mapping({0x6040, 0, 16}) == 0x60400010U);
  CHECK(co::encode_mapping({0x6064, 0, 32}) == 0x60640020U);
  CHECK(co::encode_mapping({0x1A00, 3, 8}) == 0x1A000308U);
  const co::MappingEntry e = co::decode_mapping(0x606C0220U);
  CHECK(e.index == 0x606C);
  CHECK(e.subindex == 2);
  CHECK(e.bits == 32);
  CanFrame f;
  f.len = 6;
  co::put_le(f, 0, 2, 0x1237);
  co::put_le(f, 2, 4, 0xFFFFFFFEU);
  CHECK(same_bytes(f, {0x37, 0x12, 0xFE, 0xFF, 0xFF, 0xFF}));
  CHECK(co::get_le(f, 0, 2) == 0x1237);
  CHECK(static_cast<std::int32_t>(co::get_le(f, 2, 4)) == -2);
  CHECK(co::get_le(f, 1, 1) == 0x12);
  // Bounded by the frame's storage and by 4 bytes.
  co::put_le(f, 62, 4, 0xAABBCCDD);
  CHECK(f.data[62] == 0xDD);
  CHECK(f.data[63] == 0xCC);
  CHECK(co::get_le(f, 62, 4) == 0xCCDD);
  CHECK(co::get_le(f, 64, 4) == 0);
}
