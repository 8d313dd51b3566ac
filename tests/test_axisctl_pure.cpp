// axisctl's pure parts: the command line, unit conversion, parameter values, the XY plan and the CSV output.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "cli.hpp"
#include "format.hpp"
#include "values.hpp"
#include "xy.hpp"

using namespace axisctl;
namespace protocol = firmware::protocol;

namespace {
Invocation parse(std::vector<std::string> args) { return parse_command_line(args); }
}  // namespace

TEST_CASE("axisctl parses global options before and after the command", "[axisctl]") {
  const auto a = parse({"--iface", "vcan1", "--node=7", "move", "0.01", "--velocity", "0.05", "--lockstep", "--wait"});
  CHECK(a.global.iface == "vcan1");
  CHECK(a.global.node == 7);
  CHECK(a.global.lockstep);
  REQUIRE(a.command != nullptr);
  CHECK(std::string(a.command->name) == "move");
  CHECK(a.positional == std::vector<std::string>{"0.01"});
  CHECK(a.has("wait"));
  CHECK(a.number("velocity", 0.0) == Approx(0.05));
  CHECK(a.number("accel", 3.0) == 3.0);

  const auto d = parse({"status"});
  CHECK(d.global.iface == "vcan0");
  CHECK(d.global.node == 1);
  CHECK(d.global.timeout_s == 1.0);
  CHECK_FALSE(d.global.lockstep);
  CHECK_FALSE(d.global.json);
}

TEST_CASE("axisctl takes negative targets and --help anywhere", "[axisctl]") {
  CHECK(parse({"move", "-0.002"}).positional == std::vector<std::string>{"-0.002"});
  const auto n = parse({"move", "--counts", "--", "-5"});
  CHECK(n.positional == std::vector<std::string>{"-5"});
  CHECK(n.has("counts"));
  CHECK(parse({"--help"}).help);
  const auto h = parse({"xy-move", "--help"});
  CHECK(h.help);
  REQUIRE(h.command != nullptr);
  CHECK(command_help(*h.command).find("--x-node") != std::string::npos);
  CHECK(tool_help().find("5  the axis faulted") != std::string::npos);
  for (const auto& c : commands()) CHECK(command_help(c).find("exit status") != std::string::npos);
}

TEST_CASE("axisctl refuses bad command lines", "[axisctl]") {
  CHECK_THROWS_AS(parse({}), UsageError);
  CHECK_THROWS_AS(parse({"fly"}), UsageError);
  CHECK_THROWS_AS(parse({"move"}), UsageError);
  CHECK_THROWS_AS(parse({"move", "1", "2"}), UsageError);
  CHECK_THROWS_AS(parse({"status", "--count", "3"}), UsageError);  // stream's option, not status's
  CHECK_THROWS_AS(parse({"--node", "0", "status"}), UsageError);
  CHECK_THROWS_AS(parse({"--node", "64", "status"}), UsageError);
  CHECK_THROWS_AS(parse({"--node", "1x", "status"}), UsageError);
  CHECK_THROWS_AS(parse({"--timeout", "0", "status"}), UsageError);
  CHECK_THROWS_AS(parse({"status", "--timeout"}), UsageError);
  CHECK_THROWS_AS(parse({"move", "1", "--wait=yes"}), UsageError);
  CHECK_THROWS_AS(parse({"move", "1", "--velocity", "fast"}).number("velocity", 0.0), UsageError);
  CHECK_THROWS_AS(parse_number("nan", "x"), UsageError);
  CHECK_THROWS_AS(parse_number("1e999", "x"), UsageError);
  CHECK(parse_integer("010", "x") == 10);
  CHECK(parse_integer("0x1f", "x") == 31);
  CHECK(parse_integer("-12", "x") == -12);
}

TEST_CASE("axisctl converts metres and counts with the node's scale", "[axisctl]") {
  const double mpc = static_cast<double>(1e-6F);  // as the node sends it: a float
  CHECK(metres_to_counts(0.01, mpc) == 10000);
  CHECK(metres_to_counts(-0.0025, mpc) == -2500);
  CHECK(metres_to_counts(0.0000014, mpc) == 1);
  CHECK(counts_to_metres(10000, mpc) == Approx(0.01).epsilon(1e-7));
  CHECK_THROWS_AS(metres_to_counts(1.0, 0.0), UsageError);
  CHECK_THROWS_AS(metres_to_counts(3000.0, mpc), UsageError);  // 3e9 counts: beyond int32

  CHECK_NOTHROW(check_move_limit(0.1, 1e-4, "--velocity"));
  CHECK_NOTHROW(check_move_limit(6.5535, 1e-4, "--velocity"));
  CHECK_THROWS_AS(check_move_limit(0.0, 1e-4, "--velocity"), UsageError);
  CHECK_THROWS_AS(check_move_limit(-1.0, 1e-4, "--velocity"), UsageError);
  CHECK_THROWS_AS(check_move_limit(0.00004, 1e-4, "--velocity"), UsageError);  // would travel as 0 = default
  CHECK_THROWS_AS(check_move_limit(7.0, 1e-4, "--velocity"), UsageError);
}

TEST_CASE("axisctl parses and prints parameter values", "[axisctl]") {
  const auto* comp = protocol::find_param("compensator");
  const auto* action = protocol::find_param("timeout_action");
  const auto* kp = protocol::find_param("kp");
  const auto* rate = protocol::find_param("status_rate_hz");
  REQUIRE(comp != nullptr);
  REQUIRE(action != nullptr);
  REQUIRE(kp != nullptr);
  REQUIRE(rate != nullptr);
  CHECK(parse_param_value(*comp, "proposed-sampled").as_int() == 4);
  CHECK(parse_param_value(*comp, "kubo").as_int() == 2);
  CHECK(parse_param_value(*comp, "1").as_int() == 1);
  CHECK(parse_param_value(*action, "fault").as_int() == 2);
  CHECK(parse_param_value(*kp, "2.5e5").as_float() == 2.5e5F);
  CHECK(parse_param_value(*rate, "250").as_int() == 250);
  CHECK_THROWS_AS(parse_param_value(*rate, "2.5"), UsageError);  // an i32 parameter takes integers only
  CHECK_THROWS_AS(parse_param_value(*comp, "magic"), UsageError);
  CHECK_THROWS_AS(parse_param_value(*kp, "x"), UsageError);
  CHECK_THROWS_AS(parse_param_value(*rate, "3000000000"), UsageError);

  CHECK(format_param_value(*comp, protocol::ParamValue::of_int(4)) == "4 (proposed-sampled)");
  CHECK(format_param_value(*action, protocol::ParamValue::of_int(0)) == "0 (hold)");
  CHECK(format_param_value(*kp, protocol::ParamValue::of_float(0.1F)) == "0.100000001");

  CHECK(parse_param_ref("kp").raw_id == 0);
  CHECK(parse_param_ref("17").info == protocol::find_param("metres_per_count"));
  CHECK(parse_param_ref("200").info == nullptr);  // passed on: the node answers unknown_parameter
  CHECK_THROWS_AS(parse_param_ref("kq"), UsageError);
  CHECK_THROWS_AS(parse_param_ref("256"), UsageError);
}

TEST_CASE("axisctl's XY plan scales both trapezoids to arrive together", "[axisctl]") {
  const XyPlan p = plan_xy(0.003, -0.004, 0.1, 2.0);
  CHECK(p.path_m == Approx(0.005));
  CHECK(p.x.moves);
  CHECK(p.y.moves);
  CHECK(p.x.max_velocity_mps == Approx(0.06));
  CHECK(p.y.max_velocity_mps == Approx(0.08));
  CHECK(p.x.max_acceleration_mps2 == Approx(1.2));
  CHECK(p.y.max_acceleration_mps2 == Approx(1.6));

  // The same phase durations on both axes: the time to cruise speed v/a and the whole trapezoid d/v + v/a.
  const auto duration = [](const AxisMove& m) {
    const double d = std::fabs(m.distance_m);
    return d / m.max_velocity_mps + m.max_velocity_mps / m.max_acceleration_mps2;
  };
  CHECK(duration(p.x) == Approx(duration(p.y)));
  CHECK(p.x.max_velocity_mps / p.x.max_acceleration_mps2 == Approx(p.y.max_velocity_mps / p.y.max_acceleration_mps2));

  const XyPlan only_x = plan_xy(0.01, 0.0, 0.1, 2.0);
  CHECK(only_x.x.max_velocity_mps == Approx(0.1));
  CHECK_FALSE(only_x.y.moves);
  CHECK_FALSE(plan_xy(0.0, 0.0, 0.1, 2.0).x.moves);

  const XyPlan unlimited = plan_xy(0.003, 0.004, 0.0, 2.0);
  CHECK(unlimited.x.max_velocity_mps == 0.0);
  CHECK(unlimited.x.max_acceleration_mps2 == Approx(1.2));

  CHECK(combined_limit(0.1, 0.2) == 0.1);
  CHECK(combined_limit(0.0, 0.2) == 0.2);
  CHECK(combined_limit(0.3, 0.0) == 0.3);
  CHECK(combined_limit(0.0, 0.0) == 0.0);

  CHECK(move_field(0.06, 1e-4) == 600);
  CHECK(move_field(0.00001, 1e-4) == 1);  // a small share never becomes 0 (the node's default)
  CHECK(move_field(0.0, 1e-4) == 0);
  CHECK(move_field(100.0, 1e-4) == 65535);
}

TEST_CASE("axisctl formats a STATUS+MOTION pair", "[axisctl]") {
  StatusPair p;
  p.node = 2;
  p.status = {1, 0, protocol::kFlagAtTarget | protocol::kFlagHostTimeout, protocol::ErrorCode::not_enabled, -1500};
  p.motion = {0.0123F, 1.5F, -2.25F, 65535};
  const double mpc = 1e-6;
  CHECK(flag_names(0) == "none");
  CHECK(flag_names(p.status.flags) == "at_target,host_timeout");
  CHECK(std::string(state_name(1)) == "enabled");
  CHECK(std::string(fault_name(3)) == "host_timeout");

  const std::string header = csv_header();
  const std::string row = csv_row(p, mpc, 0.5);
  CHECK(header ==
        "host_time_s,node,tick,state,fault,flags,last_error,position_counts,position_m,velocity_mps,u_N,u_c_N");
  CHECK(row == "0.500000,2,65535,enabled,none,6,not_enabled,-1500,-0.0015,0.0123,1.50,-2.25");
  CHECK(std::count(header.begin(), header.end(), ',') == std::count(row.begin(), row.end(), ','));

  const std::string json = status_json(p, mpc);
  CHECK(json.find("\"state\":\"enabled\"") != std::string::npos);
  CHECK(json.find("\"flag_names\":[\"at_target\",\"host_timeout\"]") != std::string::npos);
  CHECK(json.find("\"position_counts\":-1500") != std::string::npos);
  CHECK(status_text(p, mpc).find("-1500 counts = -0.0015 m") != std::string::npos);
}

TEST_CASE("axisctl explains ERROR replies", "[axisctl]") {
  protocol::Reply r;
  r.kind = protocol::Reply::Kind::error;
  r.error = protocol::ErrorCode::rejected;
  r.error_command = static_cast<std::uint8_t>(protocol::Command::set_param);
  r.error_param = static_cast<std::uint8_t>(protocol::ParamId::kp);
  r.error_detail = static_cast<std::uint8_t>(firmware::axis::ParamError::sector_too_small);
  const std::string t = error_text(r);
  CHECK(t.find("rejected: ") == 0);
  CHECK(t.find(firmware::axis::to_string(firmware::axis::ParamError::sector_too_small)) != std::string::npos);
  CHECK(t.find("(parameter kp)") != std::string::npos);
  r.error = protocol::ErrorCode::in_fault;
  r.error_command = static_cast<std::uint8_t>(protocol::Command::enable);
  CHECK(error_text(r) == "in_fault");
}

TEST_CASE("axisctl refuses a node of another protocol version with exit 6", "[axisctl][version]") {
  CHECK(kExitVersion == 6);
  CHECK(protocol_version_mismatch(1, protocol::kProtocolVersion).empty());
  const std::string older = protocol_version_mismatch(3, protocol::kProtocolVersion - 1);
  CHECK(older == "node 3 speaks protocol version " + std::to_string(protocol::kProtocolVersion - 1) +
                     ", axisctl speaks " + std::to_string(protocol::kProtocolVersion) +
                     ": use the axisctl built with that node's firmware");
  CHECK_FALSE(protocol_version_mismatch(1, protocol::kProtocolVersion + 1).empty());
  CHECK_FALSE(protocol_version_mismatch(1, 0).empty());
  CHECK(tool_help().find("6  the node speaks another protocol version") != std::string::npos);
}

TEST_CASE("axisctl's names of the wire's enumerations", "[axisctl][wire]") {
  // The names axisctl prints and accepts for the enumerated values (tests/firmware/test_wire_contract.cpp pins the
  // values themselves).
  const protocol::ParamInfo* comp = protocol::find_param("compensator");
  const protocol::ParamInfo* action = protocol::find_param("timeout_action");
  REQUIRE(comp != nullptr);
  REQUIRE(action != nullptr);
  const char* kinds[] = {"none", "conventional", "kubo", "proposed", "proposed-sampled"};
  for (int i = 0; i <= comp->max_i; ++i) {
    CHECK(param_value_name(*comp, protocol::ParamValue::of_int(i)) == kinds[i]);
    CHECK(parse_param_value(*comp, kinds[i]).as_int() == i);
  }
  CHECK(param_value_name(*comp, protocol::ParamValue::of_int(comp->max_i + 1)).empty());
  const char* actions[] = {"hold", "disable", "fault"};
  for (int i = 0; i <= action->max_i; ++i) {
    CHECK(param_value_name(*action, protocol::ParamValue::of_int(i)) == actions[i]);
  }
  CHECK(std::string(fault_name(11)) == "following_error");
  CHECK(std::string(fault_name(12)) == "stall");
  CHECK(std::string(fault_name(13)) == "encoder_glitch");
  CHECK(std::string(state_name(4)) == "enabling");
  CHECK(std::string(fault_name(14)) == "stream_timeout");
  CHECK(flag_names(0xC0) == "stream_active,stream_held");
  CHECK(flag_names(0x21) == "profile_active,errors_suppressed");
}

TEST_CASE("axisctl parses every float parameter value it prints bit for bit", "[axisctl]") {
  // Fuzzing found FLT_MAX printed as 3.40282347e+38 and then refused as "does not fit a float": the parser compared
  // the double with FLT_MAX before rounding it to a float. parse(print(x)) == x for every finite float.
  const auto* kp = protocol::find_param("kp");
  REQUIRE(kp != nullptr);
  using L = std::numeric_limits<float>;
  std::vector<float> values = {L::max(),
                               -L::max(),
                               L::denorm_min(),
                               -L::denorm_min(),
                               0.0F,
                               -0.0F,
                               L::min(),
                               -L::min(),
                               std::nextafter(L::min(), 0.0F),
                               std::nextafter(L::max(), 0.0F),
                               1.0F,
                               -1.0F,
                               0.1F,
                               L::epsilon(),
                               std::nextafter(0.0F, 1.0F) * 3.0F};
  std::mt19937 rng(4242U);
  while (values.size() < 5000) {
    const protocol::ParamValue v{static_cast<std::uint32_t>(rng())};
    if (std::isfinite(v.as_float())) values.push_back(v.as_float());
  }
  int failed = 0;
  for (const float x : values) {
    const protocol::ParamValue v = protocol::ParamValue::of_float(x);
    const std::string text = format_param_value(*kp, v);
    std::uint32_t back = ~v.bits;
    try {
      back = parse_param_value(*kp, text).bits;
    } catch (const UsageError&) {
    }
    if (back != v.bits) {
      failed++;
      UNSCOPED_INFO(text << " (bits 0x" << std::hex << v.bits << std::dec << ") does not parse back");
    }
    // The JSON form (nlohmann-json) reads back as the same float, the same number as the text.
    const auto j = nlohmann::json::parse(tools_common::json_text(param_value_json(*kp, v)));
    if (!j.is_number() || static_cast<float>(j.get<double>()) != x ||
        j.get<double>() != std::strtod(text.c_str(), nullptr)) {
      failed++;
    }
  }
  CHECK(failed == 0);
  // Beyond the float range still refused: the next decimal after FLT_MAX's rounding interval, and 1e39.
  CHECK_THROWS_AS(parse_param_value(*kp, "3.4028236e38"), UsageError);
  CHECK_THROWS_AS(parse_param_value(*kp, "-1e39"), UsageError);
  CHECK(parse_param_value(*kp, "3.4028235e38").as_float() == L::max());  // inside its rounding interval
}
