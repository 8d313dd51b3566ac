// The wire contract, frozen: every enumeration whose values travel in a frame (the protocol's commands, error codes,
// parameter ids, the timeout action, the axis's state, fault and ParamError (ERROR rejected's detail), the drive's
// state and fault (DRIVE_STATUS), the STATUS flags and the compensator kind) as a literal table of name -> value.
// Each table is checked both ways: every entry has its value (and its to_string() name where the DBC or axisctl
// print it), and no value outside the table is known to the firmware, so that adding, renumbering or reordering a
// member without updating this file (and docs/protocol.md, docs/axis.dbc, the protocol version) fails here.
#include <catch2/catch.hpp>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "firmware/axis/axis.hpp"
#include "firmware/axis/params.hpp"
#include "firmware/axis/setpoint_stream.hpp"
#include "firmware/protocol/protocol.hpp"
#include "hal/drive.hpp"

#ifndef AXIS_SOURCE_DIR
#define AXIS_SOURCE_DIR "."
#endif

using namespace firmware;
using protocol::Command;
using protocol::ErrorCode;
using protocol::ParamId;

namespace {

template <typename E>
struct Entry {
  E value;
  int raw;
  const char* name;
};

// The table's values are the literals, and exactly the raw values in 0..255 that `known` accepts.
template <typename E, typename Known>
void check_table(const std::vector<Entry<E>>& table, Known known) {
  std::vector<bool> listed(256, false);
  for (const auto& e : table) {
    INFO(e.name);
    CHECK(static_cast<int>(e.value) == e.raw);
    REQUIRE(e.raw >= 0);
    REQUIRE(e.raw < 256);
    CHECK_FALSE(listed[static_cast<std::size_t>(e.raw)]);  // no two names on one value
    listed[static_cast<std::size_t>(e.raw)] = true;
  }
  for (int raw = 0; raw < 256; ++raw) {
    INFO("raw value " << raw);
    CHECK(known(raw) == listed[static_cast<std::size_t>(raw)]);
  }
}

template <typename E>
bool named(int raw) {
  return std::string(to_string(static_cast<E>(raw))) != "unknown";
}

}  // namespace

TEST_CASE("wire contract: protocol commands", "[wire]") {
  const std::vector<Entry<Command>> table = {
      {Command::enable, 0x01, "enable"},
      {Command::disable, 0x02, "disable"},
      {Command::clear_fault, 0x03, "clear_fault"},
      {Command::move, 0x04, "move"},
      {Command::set_param, 0x05, "set_param"},
      {Command::get_param, 0x06, "get_param"},
      {Command::host_heartbeat, 0x07, "host_heartbeat"},
      {Command::stream_begin, 0x08, "stream_begin"},
      {Command::stream_point, 0x09, "stream_point"},
      {Command::stream_last, 0x0A, "stream_last"},
      {Command::stream_abort, 0x0B, "stream_abort"},
      {Command::status, 0x10, "status"},
      {Command::motion, 0x11, "motion"},
      {Command::param_value, 0x12, "param_value"},
      {Command::error, 0x13, "error"},
      {Command::heartbeat, 0x14, "heartbeat"},
      {Command::ack, 0x15, "ack"},
      {Command::drive_status, 0x16, "drive_status"},
      {Command::stream_status, 0x17, "stream_status"},
  };
  // Known: the decoder takes it as a host command (maybe of the wrong length) or as one of the node's own ids.
  check_table(table, [](int raw) {
    if (raw > 0x1F) return false;
    hal::CanFrame f;
    f.id = protocol::can_id(1, static_cast<std::uint8_t>(raw));
    const protocol::Request r = protocol::decode(f, 1);
    return r.kind == protocol::Request::Kind::conflict ||
           (r.kind == protocol::Request::Kind::command ||
            (r.kind == protocol::Request::Kind::invalid && r.error != ErrorCode::unknown_command));
  });
  CHECK(protocol::kSyncCommand == 0x01);
  CHECK(protocol::kBroadcastNode == 0);
  CHECK(protocol::can_id(1, Command::status) == 0x030);
}

TEST_CASE("wire contract: ERROR codes", "[wire]") {
  const std::vector<Entry<ErrorCode>> table = {
      {ErrorCode::none, 0, "none"},
      {ErrorCode::wrong_length, 1, "wrong_length"},
      {ErrorCode::unknown_command, 2, "unknown_command"},
      {ErrorCode::unknown_parameter, 3, "unknown_parameter"},
      {ErrorCode::out_of_range, 4, "out_of_range"},
      {ErrorCode::not_finite, 5, "not_finite"},
      {ErrorCode::not_enabled, 6, "not_enabled"},
      {ErrorCode::outside_soft_limits, 7, "outside_soft_limits"},
      {ErrorCode::rejected, 8, "rejected"},
      {ErrorCode::read_only, 9, "read_only"},
      {ErrorCode::in_fault, 10, "in_fault"},
      {ErrorCode::remote_frame, 11, "remote_frame"},
      {ErrorCode::busy, 12, "busy"},
      {ErrorCode::stream_refused, 13, "stream_refused"},
  };
  check_table(table, named<ErrorCode>);
  for (const auto& e : table) CHECK(std::string(protocol::to_string(e.value)) == e.name);
}

TEST_CASE("wire contract: parameter ids, names and types", "[wire]") {
  struct P {
    ParamId id;
    int raw;
    const char* name;
    protocol::ParamType type;
    bool read_only;
  };
  using T = protocol::ParamType;
  const std::vector<P> table = {
      {ParamId::kp, 0, "kp", T::f32, false},
      {ParamId::kd, 1, "kd", T::f32, false},
      {ParamId::compensator, 2, "compensator", T::i32, false},
      {ParamId::fo_pos, 3, "fo_pos", T::f32, false},
      {ParamId::fo_neg, 4, "fo_neg", T::f32, false},
      {ParamId::fu_pos, 5, "fu_pos", T::f32, false},
      {ParamId::fu_neg, 6, "fu_neg", T::f32, false},
      {ParamId::f_hat_pos, 7, "f_hat_pos", T::f32, false},
      {ParamId::f_hat_neg, 8, "f_hat_neg", T::f32, false},
      {ParamId::soft_limit_min_counts, 9, "soft_limit_min_counts", T::i32, false},
      {ParamId::soft_limit_max_counts, 10, "soft_limit_max_counts", T::i32, false},
      {ParamId::torque_limit_N, 11, "torque_limit_N", T::f32, false},
      {ParamId::status_rate_hz, 12, "status_rate_hz", T::i32, false},
      {ParamId::setpoint_timeout_ms, 13, "setpoint_timeout_ms", T::i32, false},
      {ParamId::timeout_action, 14, "timeout_action", T::i32, false},
      {ParamId::profile_velocity_mps, 15, "profile_velocity_mps", T::f32, false},
      {ParamId::profile_acceleration_mps2, 16, "profile_acceleration_mps2", T::f32, false},
      {ParamId::metres_per_count, 17, "metres_per_count", T::f32, true},
      {ParamId::control_rate_hz, 18, "control_rate_hz", T::f32, true},
      {ParamId::following_error_limit_counts, 19, "following_error_limit_counts", T::i32, false},
      {ParamId::following_error_time_ms, 20, "following_error_time_ms", T::i32, false},
      {ParamId::stall_time_ms, 21, "stall_time_ms", T::i32, false},
      {ParamId::max_counts_per_tick, 22, "max_counts_per_tick", T::i32, false},
      {ParamId::friction_table_enabled, 23, "friction_table_enabled", T::i32, false},
      {ParamId::friction_table_start_counts, 24, "friction_table_start_counts", T::i32, false},
      {ParamId::friction_table_cell_counts, 25, "friction_table_cell_counts", T::i32, false},
      {ParamId::friction_table_cells, 26, "friction_table_cells", T::i32, false},
      {ParamId::friction_table_margin_N, 27, "friction_table_margin_N", T::f32, false},
      {ParamId::friction_table_fu_fraction, 28, "friction_table_fu_fraction", T::f32, false},
      {ParamId::friction_table_index, 29, "friction_table_index", T::i32, false},
      {ParamId::friction_table_value, 30, "friction_table_value", T::f32, false},
      {ParamId::protocol_version, 31, "protocol_version", T::i32, true},
  };
  std::vector<Entry<ParamId>> ids;
  for (const auto& p : table) ids.push_back({p.id, p.raw, p.name});
  check_table(ids, [](int raw) { return protocol::find_param(static_cast<std::uint8_t>(raw)) != nullptr; });
  std::size_t n = 0;
  const protocol::ParamInfo* info = protocol::param_table(n);
  REQUIRE(n == table.size());
  for (std::size_t i = 0; i < n; ++i) {  // the table is in id order, with these names and types
    INFO(table[i].name);
    CHECK(info[i].id == table[i].id);
    CHECK(std::string(info[i].name) == table[i].name);
    CHECK(info[i].type == table[i].type);
    CHECK(info[i].read_only == table[i].read_only);
    CHECK(protocol::find_param(table[i].name) == &info[i]);
  }
  CHECK(protocol::kProtocolVersion == 4);
}

TEST_CASE("wire contract: timeout action and compensator kind", "[wire]") {
  const std::vector<Entry<protocol::TimeoutAction>> actions = {
      {protocol::TimeoutAction::hold, 0, "hold"},
      {protocol::TimeoutAction::disable, 1, "disable"},
      {protocol::TimeoutAction::fault, 2, "fault"},
  };
  check_table(actions, [](int raw) {
    protocol::NodeSettings s;
    s.timeout_action = static_cast<protocol::TimeoutAction>(raw);
    return protocol::node_settings_valid(s);
  });
  using K = control::CompensatorKind;
  const std::vector<Entry<K>> kinds = {
      {K::none, 0, "none"},         {K::conventional, 1, "conventional"},         {K::kubo, 2, "kubo"},
      {K::proposed, 3, "proposed"}, {K::proposed_sampled, 4, "proposed_sampled"},
  };
  check_table(kinds, [](int raw) {
    axis::AxisParams p;
    p.compensator.kind = static_cast<K>(raw);
    p.stability.check = false;
    return axis::validate(p) != axis::ParamError::compensator_kind;
  });
  // The wire ranges of the two enumerated parameters are exactly these values.
  CHECK(protocol::find_param(static_cast<std::uint8_t>(ParamId::timeout_action))->max_i == 2);
  CHECK(protocol::find_param(static_cast<std::uint8_t>(ParamId::compensator))->max_i == 4);
}

TEST_CASE("wire contract: axis state, fault and ParamError", "[wire]") {
  using axis::AxisState;
  using axis::Fault;
  using axis::ParamError;
  const std::vector<Entry<AxisState>> states = {
      {AxisState::disabled, 0, "disabled"},       {AxisState::enabled, 1, "enabled"},   {AxisState::fault, 2, "fault"},
      {AxisState::identifying, 3, "identifying"}, {AxisState::enabling, 4, "enabling"},
  };
  check_table(states, named<AxisState>);
  for (const auto& e : states) CHECK(std::string(axis::to_string(e.value)) == e.name);

  const std::vector<Entry<Fault>> faults = {
      {Fault::none, 0, "none"},
      {Fault::feedback_invalid, 1, "feedback_invalid"},
      {Fault::non_finite_output, 2, "non_finite_output"},
      {Fault::host_timeout, 3, "host_timeout"},
      {Fault::drive_reported, 4, "drive_reported"},
      {Fault::drive_heartbeat_lost, 5, "drive_heartbeat_lost"},
      {Fault::drive_feedback_timeout, 6, "drive_feedback_timeout"},
      {Fault::drive_boot_failed, 7, "drive_boot_failed"},
      {Fault::drive_bus_off, 8, "drive_bus_off"},
      {Fault::drive_enable_timeout, 9, "drive_enable_timeout"},
      {Fault::drive_state_lost, 10, "drive_state_lost"},
      {Fault::following_error, 11, "following_error"},
      {Fault::stall, 12, "stall"},
      {Fault::encoder_glitch, 13, "encoder_glitch"},
      {Fault::stream_timeout, 14, "stream_timeout"},
  };
  check_table(faults, named<Fault>);
  for (const auto& e : faults) CHECK(std::string(axis::to_string(e.value)) == e.name);

  // ERROR rejected's detail byte. The names are the enumerators'; to_string() gives the rule in words (axisctl
  // prints it), so "known" is "has its own text".
  const std::vector<Entry<ParamError>> errors = {
      {ParamError::ok, 0, "ok"},
      {ParamError::control_rate, 1, "control_rate"},
      {ParamError::metres_per_count, 2, "metres_per_count"},
      {ParamError::gains, 3, "gains"},
      {ParamError::compensator_kind, 4, "compensator_kind"},
      {ParamError::compensator_value, 5, "compensator_value"},
      {ParamError::velocity_window, 6, "velocity_window"},
      {ParamError::velocity_zero_band, 7, "velocity_zero_band"},
      {ParamError::u_zero_band, 8, "u_zero_band"},
      {ParamError::torque_limit, 9, "torque_limit"},
      {ParamError::target, 10, "target"},
      {ParamError::target_band, 11, "target_band"},
      {ParamError::breakaway_ramp, 12, "breakaway_ramp"},
      {ParamError::fixed_range, 13, "fixed_range"},
      {ParamError::plant_model, 14, "plant_model"},
      {ParamError::stability_settings, 15, "stability_settings"},
      {ParamError::eq7_violated, 16, "eq7_violated"},
      {ParamError::sampled_unstable, 17, "sampled_unstable"},
      {ParamError::sector_too_small, 18, "sector_too_small"},
      {ParamError::following_error_limits, 19, "following_error_limits"},
      {ParamError::stall_time, 20, "stall_time"},
      {ParamError::encoder_glitch_limit, 21, "encoder_glitch_limit"},
      {ParamError::velocity_observer, 22, "velocity_observer"},
      {ParamError::coulomb_estimate, 23, "coulomb_estimate"},
      {ParamError::friction_table, 24, "friction_table"},
      {ParamError::feedforward, 25, "feedforward"},
  };
  check_table(errors,
              [](int raw) { return std::string(axis::to_string(static_cast<ParamError>(raw))) != "unknown error"; });
  CHECK(std::string(axis::to_string(ParamError::ok)) == "ok");
}

TEST_CASE("wire contract: the drive's state and fault (DRIVE_STATUS)", "[wire]") {
  const std::vector<Entry<hal::DriveState>> states = {
      {hal::DriveState::not_ready, 0, "not_ready"}, {hal::DriveState::disabled, 1, "disabled"},
      {hal::DriveState::enabling, 2, "enabling"},   {hal::DriveState::enabled, 3, "enabled"},
      {hal::DriveState::fault, 4, "fault"},
  };
  check_table(states, named<hal::DriveState>);
  for (const auto& e : states) CHECK(std::string(hal::to_string(e.value)) == e.name);
  const std::vector<Entry<hal::DriveFault>> faults = {
      {hal::DriveFault::none, 0, "none"},
      {hal::DriveFault::drive_reported, 1, "drive_reported"},
      {hal::DriveFault::heartbeat_lost, 2, "heartbeat_lost"},
      {hal::DriveFault::feedback_timeout, 3, "feedback_timeout"},
      {hal::DriveFault::boot_failed, 4, "boot_failed"},
      {hal::DriveFault::bus_off, 5, "bus_off"},
      {hal::DriveFault::enable_timeout, 6, "enable_timeout"},
      {hal::DriveFault::state_lost, 7, "state_lost"},
  };
  check_table(faults, named<hal::DriveFault>);
  for (const auto& e : faults) CHECK(std::string(hal::to_string(e.value)) == e.name);
  // Both fit their nibble of DRIVE_STATUS byte 0.
  CHECK(static_cast<int>(hal::DriveState::fault) < 16);
  CHECK(static_cast<int>(hal::DriveFault::state_lost) < 16);
}

// ERROR stream_refused's detail and STREAM_STATUS's state.
TEST_CASE("wire contract: the setpoint stream's refusals and states", "[wire]") {
  using axis::StreamPush;
  using axis::StreamState;
  const std::vector<Entry<StreamPush>> pushes = {
      {StreamPush::ok, 0, "ok"},
      {StreamPush::not_started, 1, "not_started"},
      {StreamPush::invalid, 2, "invalid"},
      {StreamPush::overrun, 3, "overrun"},
      {StreamPush::gap, 4, "gap"},
      {StreamPush::late, 5, "late"},
      {StreamPush::after_end, 6, "after_end"},
  };
  check_table(pushes, named<StreamPush>);
  for (const auto& e : pushes) CHECK(std::string(axis::to_string(e.value)) == e.name);
  const std::vector<Entry<StreamState>> states = {
      {StreamState::idle, 0, "idle"},         {StreamState::armed, 1, "armed"}, {StreamState::running, 2, "running"},
      {StreamState::finished, 3, "finished"}, {StreamState::held, 4, "held"},
  };
  check_table(states, named<StreamState>);
  for (const auto& e : states) CHECK(std::string(axis::to_string(e.value)) == e.name);
}

TEST_CASE("wire contract: STATUS flags", "[wire]") {
  const std::vector<std::pair<std::uint8_t, int>> flags = {
      {protocol::kFlagProfileActive, 0x01}, {protocol::kFlagAtTarget, 0x02},
      {protocol::kFlagHostTimeout, 0x04},   {protocol::kFlagBusWarning, 0x08},
      {protocol::kFlagNodeConflict, 0x10},  {protocol::kFlagErrorsSuppressed, 0x20},
      {protocol::kFlagStreamActive, 0x40},  {protocol::kFlagStreamHeld, 0x80},
  };
  int all = 0;
  for (const auto& [flag, raw] : flags) {
    CHECK(flag == raw);
    all |= raw;
  }
  CHECK(protocol::kFlagsDefined == all);
  CHECK(protocol::kFlagsDefined == 0xFF);
}

// ---- The parameter table as the one source: docs/protocol.md's table must list exactly it. ----

namespace {

struct DocRow {
  std::string type, unit, range, fallback;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  const auto e = s.find_last_not_of(' ');
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(s);
  while (std::getline(in, cell, sep)) out.push_back(trim(cell));
  return out;
}

// The rows of the table under "## Parameters": id -> (name, row). "3, 4 | fo_pos, fo_neg" is two parameters.
std::map<int, std::pair<std::string, DocRow>> doc_parameters() {
  std::ifstream in(std::string(AXIS_SOURCE_DIR) + "/docs/protocol.md");
  REQUIRE(in.good());
  std::map<int, std::pair<std::string, DocRow>> out;
  std::string line;
  bool section = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) section = line == "## Parameters";
    if (!section || line.rfind("| ", 0) != 0) continue;
    auto cells = split(line.substr(1), '|');
    if (cells.size() < 6 || cells[0] == "id" || cells[0].rfind("---", 0) == 0) continue;
    const auto ids = split(cells[0], ',');
    const auto names = split(cells[1], ',');
    REQUIRE(ids.size() == names.size());
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const int id = std::stoi(ids[i]);
      INFO("docs/protocol.md parameter " << id);
      CHECK(out.count(id) == 0);
      out[id] = {names[i], DocRow{cells[2], cells[3], cells[4], cells[5]}};
    }
  }
  return out;
}

}  // namespace

TEST_CASE("wire contract: docs/protocol.md's parameter table is the firmware's table", "[wire][docs]") {
  const auto docs = doc_parameters();
  std::size_t n = 0;
  const protocol::ParamInfo* table = protocol::param_table(n);
  CHECK(docs.size() == n);
  const protocol::NodeConfig defaults{};
  for (std::size_t i = 0; i < n; ++i) {
    const protocol::ParamInfo& p = table[i];
    INFO(p.name);
    const auto it = docs.find(static_cast<int>(p.id));
    REQUIRE(it != docs.end());
    const auto& [name, row] = it->second;
    CHECK(name == p.name);
    CHECK(row.type == (p.type == protocol::ParamType::f32 ? "f32" : "i32"));
    const std::string unit = p.unit;
    if (unit == "kind" || unit == "action") {  // an enumeration: its values by name, "0 none, 1 conventional..."
      CHECK(split(row.unit, ',').size() == static_cast<std::size_t>(p.max_i) + 1);
      CHECK(row.unit.rfind("0 ", 0) == 0);
    } else {
      CHECK(row.unit == unit);
    }
    if (p.read_only) {
      CHECK(row.range == "read-only");
    } else if (p.type == protocol::ParamType::i32 && p.min_i == std::numeric_limits<std::int32_t>::min() &&
               p.max_i == std::numeric_limits<std::int32_t>::max()) {
      CHECK(row.range.rfind("int32", 0) == 0);
    } else {
      // "[lo, hi]" or "(lo, hi]", then maybe ", 0 = off": the bounds are the table's (the bracket is the axis's).
      REQUIRE((row.range[0] == '[' || row.range[0] == '('));
      const auto close = row.range.find(']');
      REQUIRE(close != std::string::npos);
      const auto bounds = split(row.range.substr(1, close - 1), ',');
      REQUIRE(bounds.size() == 2);
      const double lo = std::stod(bounds[0]), hi = std::stod(bounds[1]);
      if (p.type == protocol::ParamType::f32) {
        CHECK(lo == Approx(static_cast<double>(p.min_f)));
        CHECK(hi == Approx(static_cast<double>(p.max_f)));
      } else {
        CHECK(lo == p.min_i);
        CHECK(hi == p.max_i);
      }
    }
    // The default, where the docs give the firmware's own (not axisd's choice).
    if (row.fallback.find("axisd") == std::string::npos) {
      const double documented = std::stod(row.fallback);
      const protocol::ParamValue v = protocol::get(defaults, p.id);
      if (p.type == protocol::ParamType::f32) {
        CHECK(documented == Approx(static_cast<double>(v.as_float())));
      } else {
        CHECK(documented == v.as_int());
      }
    }
  }
}
