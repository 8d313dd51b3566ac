// docs/axis.dbc against the protocol's encoder and decoder: every frame and signal of the DBC is produced and read
// by the firmware exactly as the DBC says, and every command and parameter of the firmware is in the DBC. A small
// DBC reader (the subset the file uses: BO_, SG_ with multiplexing, VAL_, SIG_VALTYPE_) is enough.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "firmware/protocol/protocol.hpp"

#ifndef AXIS_SOURCE_DIR
#define AXIS_SOURCE_DIR "."
#endif

using namespace firmware::protocol;

namespace {

struct Signal {
  std::string name;
  bool multiplexor = false;
  int mux_value = -1;  // -1: not multiplexed
  int start = 0, length = 0;
  bool little_endian = true, is_signed = false, is_float = false;
  double factor = 1.0, offset = 0.0, min = 0.0, max = 0.0;
  std::string unit;
  std::map<long, std::string> values;
};

struct Message {
  std::uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::string transmitter;
  std::vector<Signal> signals;
  Signal* find(const std::string& n, int mux = -1) {
    for (auto& s : signals) {
      if (s.name == n && (mux < 0 || s.mux_value == mux)) return &s;
    }
    return nullptr;
  }
};

std::map<std::uint32_t, Message> read_dbc(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::map<std::uint32_t, Message> out;
  Message* current = nullptr;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "BO_") {
      Message m;
      std::string name, colon_dlc;
      ls >> m.id >> name >> m.dlc >> m.transmitter;
      m.name = name.substr(0, name.size() - 1);  // "NAME:"
      current = &(out[m.id] = m);
    } else if (kw == "SG_") {
      REQUIRE(current != nullptr);
      Signal s;
      std::string tok;
      ls >> s.name >> tok;
      if (tok == "M") {
        s.multiplexor = true;
        ls >> tok;
      } else if (tok[0] == 'm') {
        s.mux_value = std::stoi(tok.substr(1));
        ls >> tok;
      }
      REQUIRE(tok == ":");
      std::string layout, scale, range, unit;
      ls >> layout >> scale >> range >> unit;
      char bar, at, order, sign;
      std::istringstream lay(layout);
      lay >> s.start >> bar >> s.length >> at >> order >> sign;
      s.little_endian = order == '1';
      s.is_signed = sign == '-';
      std::sscanf(scale.c_str(), "(%lf,%lf)", &s.factor, &s.offset);
      std::sscanf(range.c_str(), "[%lf|%lf]", &s.min, &s.max);
      s.unit = unit.substr(1, unit.size() - 2);
      current->signals.push_back(s);
    } else if (kw == "SIG_VALTYPE_") {
      std::uint32_t id;
      std::string name, colon;
      int type;
      if (!(ls >> id >> name >> colon >> type)) continue;  // the NS_ list names the keyword alone
      for (auto& s : out.at(id).signals) {
        if (s.name == name) s.is_float = type == 1;
      }
    } else if (kw == "VAL_") {
      std::uint32_t id;
      std::string name;
      if (!(ls >> id >> name)) continue;
      long v;
      std::string label;
      while (ls >> v) {
        ls >> std::ws;
        std::getline(ls, label, '"');
        std::getline(ls, label, '"');
        for (auto& s : out.at(id).signals) {
          if (s.name == name) s.values[v] = label;
        }
      }
    }
  }
  return out;
}

std::uint64_t payload(const hal::CanFrame& f) {
  std::uint64_t p = 0;
  for (int i = 7; i >= 0; --i) p = (p << 8) | f.data[static_cast<std::size_t>(i)];
  return p;
}

double get(const Signal& s, const hal::CanFrame& f) {
  REQUIRE(s.little_endian);
  const std::uint64_t mask = s.length == 64 ? ~0ULL : ((1ULL << s.length) - 1);
  const std::uint64_t raw = (payload(f) >> s.start) & mask;
  if (s.is_float) {
    const auto bits = static_cast<std::uint32_t>(raw);
    float fl;
    std::memcpy(&fl, &bits, 4);
    return fl;
  }
  double v = static_cast<double>(raw);
  if (s.is_signed && (raw >> (s.length - 1)) != 0) v -= std::ldexp(1.0, s.length);
  return v * s.factor + s.offset;
}

void put(const Signal& s, hal::CanFrame& f, double value) {
  std::uint64_t raw;
  if (s.is_float) {
    const auto fl = static_cast<float>(value);
    std::uint32_t bits;
    std::memcpy(&bits, &fl, 4);
    raw = bits;
  } else {
    raw = static_cast<std::uint64_t>(static_cast<std::int64_t>(std::llround((value - s.offset) / s.factor)));
  }
  const std::uint64_t mask = s.length == 64 ? ~0ULL : ((1ULL << s.length) - 1);
  std::uint64_t p = payload(f);
  p = (p & ~(mask << s.start)) | ((raw & mask) << s.start);
  for (std::size_t i = 0; i < 8; ++i) f.data[i] = static_cast<std::uint8_t>(p >> (8 * i));
}

// The DBC's protocol version, stated twice: VERSION "friction-axis protocol N" and BA_ "ProtocolVersion" N.
std::pair<int, int> dbc_protocol_versions(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  int version = -1, attribute = -1;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string kw;
    ls >> kw;
    if (kw == "VERSION") {
      const std::string prefix = "VERSION \"friction-axis protocol ";
      if (line.rfind(prefix, 0) == 0) version = std::atoi(line.c_str() + prefix.size());
    } else if (kw == "BA_") {
      std::string name;
      ls >> name;
      if (name == "\"ProtocolVersion\"") ls >> attribute;
    }
  }
  return {version, attribute};
}

std::map<std::uint32_t, Message>& dbc() {
  static auto m = read_dbc(std::string(AXIS_SOURCE_DIR) + "/docs/axis.dbc");
  return m;
}

Message& msg(Command c) { return dbc().at(can_id(1, c)); }

}  // namespace

TEST_CASE("dbc: one message per command of node 1 and the SYNC, with the encoder's lengths", "[dbc]") {
  const std::map<Command, std::uint8_t> lengths = {
      {Command::enable, encode_simple(1, Command::enable).len},
      {Command::disable, encode_simple(1, Command::disable).len},
      {Command::clear_fault, encode_simple(1, Command::clear_fault).len},
      {Command::move, encode_move(1, 1, 0.1F, 1.0F).len},
      {Command::set_param, encode_set_param(1, ParamId::kp, {}).len},
      {Command::get_param, encode_get_param(1, ParamId::kp).len},
      {Command::host_heartbeat, encode_simple(1, Command::host_heartbeat).len},
      {Command::stream_begin, encode_stream_begin(1, {}).len},
      {Command::stream_point, encode_stream_point(1, {0, 0, true, 0, false}).len},
      {Command::stream_last, encode_stream_point(1, {0, 0, true, 0, true}).len},
      {Command::stream_abort, encode_simple(1, Command::stream_abort).len},
      {Command::status, encode_status(1, {}).len},
      {Command::motion, encode_motion(1, {}).len},
      {Command::param_value, encode_param_value(1, ParamId::kp, {}).len},
      {Command::error, encode_error(1, ErrorCode::none, 0, 0, 0).len},
      {Command::heartbeat, encode_heartbeat(1, 0, 0).len},
      {Command::ack, encode_ack(1, 0).len},
      {Command::drive_status, encode_drive_status(1, {}).len},
      {Command::stream_status, encode_stream_status(1, {}).len},
  };
  REQUIRE(dbc().size() == lengths.size() + 1);
  for (const auto& [c, len] : lengths) {
    INFO("command " << static_cast<int>(c));
    REQUIRE(dbc().count(can_id(1, c)) == 1);
    CHECK(msg(c).dlc == len);
    const bool from_host = static_cast<int>(c) < 0x10;
    CHECK(msg(c).transmitter == (from_host ? "HOST" : "AXIS1"));
    // A host frame the DBC describes is one the firmware accepts.
    if (from_host) {
      hal::CanFrame f;
      f.id = can_id(1, c);
      f.len = static_cast<std::uint8_t>(msg(c).dlc);
      if (c == Command::stream_begin) f.data[4] = 1;  // period_ticks: 0 is out of range
      const Request r = decode(f, 1);
      CHECK((r.kind == Request::Kind::command ||
             (r.kind == Request::Kind::invalid && r.error == ErrorCode::unknown_parameter)));  // param 0 is kp: ok
    }
  }
  REQUIRE(dbc().count(encode_sync(1).id) == 1);
  hal::CanFrame sync;
  sync.id = encode_sync(1).id;
  sync.len = static_cast<std::uint8_t>(dbc().at(sync.id).dlc);
  put(*dbc().at(sync.id).find("ticks"), sync, 321);
  const Request r = decode(sync, 1);
  CHECK(r.kind == Request::Kind::sync);
  CHECK(r.sync_ticks == 321);
}

TEST_CASE("dbc: the MOVE the DBC writes is the MOVE the firmware reads", "[dbc]") {
  Message& m = msg(Command::move);
  hal::CanFrame f;
  f.id = m.id;
  f.len = static_cast<std::uint8_t>(m.dlc);
  put(*m.find("target_counts"), f, -7654321);
  put(*m.find("max_velocity"), f, 0.0321);
  put(*m.find("max_acceleration"), f, 12.345);
  const Request r = decode(f, 1);
  REQUIRE(r.kind == Request::Kind::command);
  CHECK(r.target_counts == -7654321);
  CHECK(r.max_velocity_mps == Approx(0.0321).margin(1e-7));
  CHECK(r.max_acceleration_mps2 == Approx(12.345).margin(1e-6));
  // And the encoder writes what the DBC reads.
  const hal::CanFrame e = encode_move(1, 42, 0.5F, 3.0F);
  CHECK(get(*m.find("target_counts"), e) == 42);
  CHECK(get(*m.find("max_velocity"), e) == Approx(0.5));
  CHECK(get(*m.find("max_acceleration"), e) == Approx(3.0));
}

TEST_CASE("dbc: STATUS, MOTION, ERROR, HEARTBEAT and ACK read as the encoder wrote them", "[dbc]") {
  Message& st = msg(Command::status);
  const Status s{2, 3, kFlagProfileActive | kFlagHostTimeout | kFlagErrorsSuppressed, ErrorCode::outside_soft_limits,
                 -2000000000};
  const hal::CanFrame fs = encode_status(1, s);
  CHECK(get(*st.find("state"), fs) == 2);
  CHECK(get(*st.find("fault"), fs) == 3);
  CHECK(get(*st.find("profile_active"), fs) == 1);
  CHECK(get(*st.find("at_target"), fs) == 0);
  CHECK(get(*st.find("host_timeout"), fs) == 1);
  CHECK(get(*st.find("bus_warning"), fs) == 0);
  CHECK(get(*st.find("node_conflict"), fs) == 0);
  CHECK(get(*st.find("errors_suppressed"), fs) == 1);
  CHECK(get(*st.find("last_error"), fs) == static_cast<int>(ErrorCode::outside_soft_limits));
  CHECK(get(*st.find("position_counts"), fs) == -2000000000);
  // Every flag bit the firmware defines has its DBC signal at that bit.
  const std::pair<const char*, std::uint8_t> flags[] = {
      {"profile_active", kFlagProfileActive}, {"at_target", kFlagAtTarget},
      {"host_timeout", kFlagHostTimeout},     {"bus_warning", kFlagBusWarning},
      {"node_conflict", kFlagNodeConflict},   {"errors_suppressed", kFlagErrorsSuppressed},
      {"stream_active", kFlagStreamActive},   {"stream_held", kFlagStreamHeld}};
  for (const auto& [name, bit] : flags) {
    INFO(name);
    const Signal* sig = st.find(name);
    REQUIRE(sig != nullptr);
    CHECK(sig->length == 1);
    CHECK((1 << (sig->start - 16)) == bit);
  }

  Message& mo = msg(Command::motion);
  const hal::CanFrame fm = encode_motion(1, {-0.25F, 12.34F, -56.78F, 4321});
  CHECK(get(*mo.find("velocity"), fm) == Approx(-0.25).margin(1e-4));
  CHECK(get(*mo.find("u"), fm) == Approx(12.34).margin(0.01));
  CHECK(get(*mo.find("u_c"), fm) == Approx(-56.78).margin(0.01));
  CHECK(get(*mo.find("tick"), fm) == 4321);
  CHECK(mo.find("velocity")->factor == Approx(kMotionVelocityUnit_mps));
  CHECK(mo.find("u")->factor == Approx(kMotionForceUnit_N));

  Message& er = msg(Command::error);
  const hal::CanFrame fe = encode_error(1, ErrorCode::rejected, 0x05, 11, 9);
  CHECK(get(*er.find("error_code"), fe) == static_cast<int>(ErrorCode::rejected));
  CHECK(get(*er.find("command"), fe) == 5);
  CHECK(get(*er.find("param_id"), fe) == 11);
  CHECK(get(*er.find("detail"), fe) == 9);

  const hal::CanFrame fh = encode_heartbeat(1, 1, 200);
  CHECK(get(*msg(Command::heartbeat).find("state"), fh) == 1);
  CHECK(get(*msg(Command::heartbeat).find("counter"), fh) == 200);
  CHECK(get(*msg(Command::ack).find("command"), encode_ack(1, 4)) == 4);
  // DRIVE_STATUS: the EMCY code of a drive fault, and the object and abort code of a failed boot.
  Message& ds = msg(Command::drive_status);
  const hal::CanFrame fd = encode_drive_status(1, {hal::DriveState::fault, hal::DriveFault::drive_reported, 0x2310});
  CHECK(get(*ds.find("drive_state"), fd) == static_cast<int>(hal::DriveState::fault));
  CHECK(get(*ds.find("drive_fault"), fd) == static_cast<int>(hal::DriveFault::drive_reported));
  CHECK(get(*ds.find("code"), fd) == 0x2310);
  CHECK(get(*ds.find("abort_code"), fd) == 0);
  const hal::CanFrame fb =
      encode_drive_status(1, {hal::DriveState::fault, hal::DriveFault::boot_failed, 0, 0x606100U, 0x06090030U});
  CHECK(get(*ds.find("code"), fb) == 0x6061);
  CHECK(get(*ds.find("subindex"), fb) == 0);
  CHECK(get(*ds.find("abort_code"), fb) == 0x06090030);
  const Reply rb = decode_reply(fb);
  REQUIRE(rb.kind == Reply::Kind::drive_status);
  CHECK(rb.drive.object == 0x606100U);
  CHECK(rb.drive.abort_code == 0x06090030U);
  CHECK(decode_reply(fd).drive.error_code == 0x2310);
}

TEST_CASE("dbc: the stream's frames the DBC writes are the ones the firmware reads and writes", "[dbc][stream]") {
  Message& b = msg(Command::stream_begin);
  hal::CanFrame f;
  f.id = b.id;
  f.len = static_cast<std::uint8_t>(b.dlc);
  put(*b.find("start"), f, 4000000000.0);
  put(*b.find("period_ticks"), f, 5);
  put(*b.find("timeout"), f, 250);
  put(*b.find("start_on_sync"), f, 1);
  put(*b.find("velocity_shift"), f, 3);
  Request r = decode(f, 1);
  REQUIRE(r.kind == Request::Kind::command);
  CHECK(r.command == Command::stream_begin);
  CHECK(r.stream_begin.start == 4000000000U);
  CHECK(r.stream_begin.period_ticks == 5);
  CHECK(r.stream_begin.timeout_ticks() == 250);
  CHECK(r.stream_begin.start_on_sync);
  CHECK(r.stream_begin.velocity_shift == 3);
  const hal::CanFrame eb = encode_stream_begin(1, {123456, 10, 7, false, 2});
  CHECK(get(*b.find("start"), eb) == 123456);
  CHECK(get(*b.find("period_ticks"), eb) == 10);
  CHECK(get(*b.find("timeout"), eb) == 70);
  CHECK(get(*b.find("start_on_sync"), eb) == 0);
  CHECK(get(*b.find("velocity_shift"), eb) == 2);
  for (Command c : {Command::stream_point, Command::stream_last}) {
    Message& m = msg(c);
    hal::CanFrame p;
    p.id = m.id;
    p.len = static_cast<std::uint8_t>(m.dlc);
    put(*m.find("sequence"), p, 65535);
    put(*m.find("position_counts"), p, -123456789);
    put(*m.find("velocity"), p, -32768);
    r = decode(p, 1);
    REQUIRE(r.kind == Request::Kind::command);
    CHECK(r.point.sequence == 65535);
    CHECK(r.point.position_counts == -123456789);
    CHECK(r.point.has_velocity);
    CHECK(r.point.velocity == -32768);
    CHECK(r.point.last == (c == Command::stream_last));
    const hal::CanFrame e = encode_stream_point(1, {7, 2000000000, true, 1234, c == Command::stream_last});
    CHECK(e.id == m.id);
    CHECK(get(*m.find("sequence"), e) == 7);
    CHECK(get(*m.find("position_counts"), e) == 2000000000);
    CHECK(get(*m.find("velocity"), e) == 1234);
  }
  Message& ss = msg(Command::stream_status);
  const hal::CanFrame fs = encode_stream_status(1, {4, 65000, 1, 2, 3, 4, 255});
  CHECK(get(*ss.find("stream_state"), fs) == 4);
  CHECK(get(*ss.find("accepted"), fs) == 65000);
  CHECK(get(*ss.find("underruns"), fs) == 1);
  CHECK(get(*ss.find("gaps"), fs) == 2);
  CHECK(get(*ss.find("late"), fs) == 3);
  CHECK(get(*ss.find("overruns"), fs) == 4);
  CHECK(get(*ss.find("invalid"), fs) == 255);
  const Reply rs = decode_reply(fs);
  REQUIRE(rs.kind == Reply::Kind::stream_status);
  CHECK(rs.stream.accepted == 65000);
  CHECK(rs.stream.invalid == 255);
}

TEST_CASE("dbc: every parameter is a multiplexed signal of SET_PARAM and PARAM_VALUE, with type, unit, range",
          "[dbc]") {
  std::size_t n = 0;
  const ParamInfo* table = param_table(n);
  for (Command c : {Command::set_param, Command::param_value}) {
    Message& m = msg(c);
    const Signal* mux = m.find("param_id");
    REQUIRE(mux != nullptr);
    CHECK(mux->multiplexor);
    CHECK(m.signals.size() == n + 1);
    for (std::size_t i = 0; i < n; ++i) {
      const ParamInfo& p = table[i];
      INFO(p.name);
      const Signal* s = m.find(p.name, static_cast<int>(p.id));
      REQUIRE(s != nullptr);
      CHECK(s->is_float == (p.type == ParamType::f32));
      CHECK(s->unit == std::string(p.unit == std::string("kind") || p.unit == std::string("action") ? "" : p.unit));
      if (p.type == ParamType::f32) {
        CHECK(s->min == Approx(p.min_f));
        CHECK(s->max == Approx(p.max_f));
      } else {
        CHECK(s->min == p.min_i);
        CHECK(s->max == p.max_i);
      }
      CHECK(mux->values.at(static_cast<long>(p.id)) == p.name);
      // The value written by the encoder is the one the DBC reads, and the reverse through the decoder.
      const ParamValue v = p.type == ParamType::f32 ? ParamValue::of_float(p.max_f * 0.5F)
                                                    : ParamValue::of_int(p.min_i / 2 + p.max_i / 2);
      const hal::CanFrame f = c == Command::set_param ? encode_set_param(1, p.id, v) : encode_param_value(1, p.id, v);
      CHECK(get(*mux, f) == static_cast<int>(p.id));
      const double read = get(*s, f);
      if (p.type == ParamType::f32) {
        CHECK(read == Approx(v.as_float()));
      } else {
        CHECK(read == v.as_int());
      }
      if (c == Command::set_param && !p.read_only) {
        hal::CanFrame w;
        w.id = m.id;
        w.len = 8;
        put(*mux, w, static_cast<int>(p.id));
        put(*s, w, read);
        const Request r = decode(w, 1);
        REQUIRE(r.kind == Request::Kind::command);
        CHECK(r.value.bits == v.bits);
      }
    }
  }
}

TEST_CASE("dbc: value tables name the firmware's states, faults, errors and kinds", "[dbc]") {
  const Signal* state = msg(Command::status).find("state");
  for (int i = 0; i <= static_cast<int>(firmware::axis::AxisState::enabling); ++i) {
    CHECK(state->values.at(i) == firmware::axis::to_string(static_cast<firmware::axis::AxisState>(i)));
    CHECK(msg(Command::heartbeat).find("state")->values.at(i) == state->values.at(i));
  }
  CHECK(state->values.size() == static_cast<std::size_t>(firmware::axis::AxisState::enabling) + 1);
  const Signal* fault = msg(Command::status).find("fault");
  constexpr auto kLastFault = firmware::axis::Fault::stream_timeout;
  for (int i = 0; i <= static_cast<int>(kLastFault); ++i) {
    CHECK(fault->values.at(i) == firmware::axis::to_string(static_cast<firmware::axis::Fault>(i)));
  }
  CHECK(fault->values.size() == static_cast<std::size_t>(kLastFault) + 1);
  CHECK(fault->max == static_cast<int>(kLastFault));
  const Signal* dstate = msg(Command::drive_status).find("drive_state");
  for (int i = 0; i <= static_cast<int>(hal::DriveState::fault); ++i) {
    CHECK(dstate->values.at(i) == hal::to_string(static_cast<hal::DriveState>(i)));
  }
  const Signal* dfault = msg(Command::drive_status).find("drive_fault");
  for (int i = 0; i <= static_cast<int>(hal::DriveFault::state_lost); ++i) {
    CHECK(dfault->values.at(i) == hal::to_string(static_cast<hal::DriveFault>(i)));
  }
  const Signal* err = msg(Command::error).find("error_code");
  for (int i = 0; i <= static_cast<int>(ErrorCode::stream_refused); ++i) {
    CHECK(err->values.at(i) == to_string(static_cast<ErrorCode>(i)));
  }
  CHECK(err->values.size() == static_cast<std::size_t>(ErrorCode::stream_refused) + 1);
  const Signal* sstate = msg(Command::stream_status).find("stream_state");
  for (int i = 0; i <= static_cast<int>(firmware::axis::StreamState::held); ++i) {
    CHECK(sstate->values.at(i) == firmware::axis::to_string(static_cast<firmware::axis::StreamState>(i)));
  }
  CHECK(sstate->values.size() == static_cast<std::size_t>(firmware::axis::StreamState::held) + 1);
  // The enumerated parameters' values (test_wire_contract.cpp pins the same names and values).
  const std::map<long, std::string> kinds = {
      {0, "none"}, {1, "conventional"}, {2, "kubo"}, {3, "proposed"}, {4, "proposed_sampled"}};
  const std::map<long, std::string> actions = {{0, "hold"}, {1, "disable"}, {2, "fault"}};
  for (Command c : {Command::set_param, Command::param_value}) {
    CHECK(msg(c).find("compensator", static_cast<int>(ParamId::compensator))->values == kinds);
    CHECK(msg(c).find("timeout_action", static_cast<int>(ParamId::timeout_action))->values == actions);
  }
  CHECK(kinds.rbegin()->first == static_cast<long>(firmware::control::CompensatorKind::proposed_sampled));
  CHECK(actions.rbegin()->first == static_cast<long>(TimeoutAction::fault));
}

TEST_CASE("dbc: the protocol version it states is the firmware's", "[dbc]") {
  const auto [version, attribute] = dbc_protocol_versions(std::string(AXIS_SOURCE_DIR) + "/docs/axis.dbc");
  CHECK(version == kProtocolVersion);
  CHECK(attribute == kProtocolVersion);
  CHECK(firmware::protocol::get(NodeConfig{}, ParamId::protocol_version).as_int() == kProtocolVersion);
}
