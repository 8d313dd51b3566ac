// The faults the axis finds itself (AxisParams::faults, docs/architecture.md "Faults the axis finds"): following
// error, stall (and frozen feedback, the same observable on hal::Feedback) and encoder glitch. Each trips after
// exactly its time, not just below its limit or time, commands 0 at once and latches until clear_fault(); a refused
// limit changes nothing. In float and in fixed point: the checks compare counts and ticks only.
//
// Timing convention: a time of T ms at 1 kHz is n = T ticks. The fault trips at the tick at which the condition has
// been seen for n ticks after the first tick that saw it (the (n+1)-th consecutive tick): exactly T after it was
// first seen, with no tick of slack either way.
#include <catch2/catch.hpp>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "fake_bus.hpp"
#include "fake_drive.hpp"
#include "firmware/axis/axis.hpp"
#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"
#include "firmware/protocol/protocol.hpp"

using namespace firmware::axis;
using firmware::control::FixedNumeric;
using firmware::control::FloatNumeric;

namespace {

// A drive whose position the test scripts, tick by tick.
struct ScriptedDrive final : hal::Drive {
  hal::Feedback fb{};
  float last = -999.0F;
  hal::Feedback read_feedback() noexcept override { return fb; }
  void command_torque(float c) noexcept override { last = c; }
};

// Shipped limits, with the other faults of this file out of the way where a test looks at one.
AxisParams only(bool following, bool stall, bool glitch) {
  AxisParams p;
  if (!following) p.faults.following_error_limit_counts = 0;
  if (!stall) p.faults.stall_time_ms = 0;
  if (!glitch) p.faults.max_counts_per_tick = 0;
  return p;
}

// Runs `n` ticks; returns how many of them left the axis enabled.
template <typename A>
int ticks_enabled(A& a, int n) {
  int enabled = 0;
  for (int i = 0; i < n; ++i) {
    a.tick();
    enabled += a.state() == AxisState::enabled;
  }
  return enabled;
}

// Fault latched: commands 0, refuses enable, stays faulted whatever the feedback; clear_fault is the way out.
template <typename A>
void check_latched(A& a, ScriptedDrive& d, Fault f) {
  CHECK(a.state() == AxisState::fault);
  CHECK(a.fault() == f);
  CHECK(d.last == 0.0F);
  CHECK_FALSE(a.enable());
  d.fb.position_counts = a.telemetry().target_counts;  // back at the target: still latched
  for (int i = 0; i < 50; ++i) {
    a.tick();
    CHECK(d.last == 0.0F);
    CHECK(a.state() == AxisState::fault);
  }
  a.clear_fault();
  CHECK(a.state() == AxisState::disabled);
  CHECK(a.fault() == Fault::none);
  CHECK(a.enable());
  a.tick();
  CHECK(a.state() == AxisState::enabled);
}

}  // namespace

TEMPLATE_TEST_CASE("faults: the shipped limits", "[axis][fault]", FloatNumeric, FixedNumeric) {
  const AxisParams p = shipped_params();
  CHECK(p.faults.following_error_limit_counts == 5000);
  CHECK(p.faults.following_error_time_ms == 100);
  CHECK(p.faults.stall_time_ms == 500);
  CHECK(p.faults.max_counts_per_tick == 2000);
  ScriptedDrive d;
  BasicAxis<TestType> a(d);
  PreparedConfig<TestType> c;
  REQUIRE(a.prepare(p, c) == ParamError::ok);
  CHECK(c.faults.following_error_limit_counts == 5000);
  CHECK(c.faults.following_error_ticks == 100);
  CHECK(c.faults.stall_ticks == 500);
  CHECK(c.faults.max_counts_per_tick == 2000);
  AxisParams slow = p;
  slow.control_rate_hz = 250.0F;  // 4 ms ticks; the times round up to whole ticks
  slow.faults.following_error_time_ms = 10;
  slow.stability.check = false;
  REQUIRE(a.prepare(slow, c) == ParamError::ok);
  CHECK(c.faults.following_error_ticks == 3);
}

TEMPLATE_TEST_CASE("faults: following error trips after exactly its time, commands 0 and latches", "[axis][fault]",
                   FloatNumeric, FixedNumeric) {
  ScriptedDrive d;
  BasicAxis<TestType> a(d);
  REQUIRE(a.configure(only(true, false, false)) == ParamError::ok);
  REQUIRE(a.enable());
  a.tick();  // holds 0

  SECTION("at the limit it never trips") {
    a.set_target_counts(5000);
    CHECK(ticks_enabled(a, 2000) == 2000);
    a.set_target_counts(-5000);
    CHECK(ticks_enabled(a, 2000) == 2000);
  }
  SECTION("one count over: 100 ticks after the first over the limit") {
    a.set_target_counts(-5001);
    CHECK(ticks_enabled(a, 100) == 100);  // seen at ticks 0..99: 99 ticks after the first
    CHECK(d.last != 0.0F);
    a.tick();  // 100 ticks (100 ms) after the first: trips, and this tick commands 0
    CHECK(a.state() == AxisState::fault);
    CHECK(a.fault() == Fault::following_error);
    check_latched(a, d, Fault::following_error);
  }
  SECTION("an excursion that ends just before the time starts the count afresh") {
    a.set_target_counts(6000);
    CHECK(ticks_enabled(a, 100) == 100);
    d.fb.position_counts = 1000;  // |e| back to the limit for one tick
    CHECK(ticks_enabled(a, 1) == 1);
    d.fb.position_counts = 0;
    CHECK(ticks_enabled(a, 100) == 100);
    a.tick();
    CHECK(a.fault() == Fault::following_error);
  }
  SECTION("0 switches it off; time 0 trips at the first tick over") {
    AxisParams p = only(true, false, false);
    p.faults.following_error_limit_counts = 0;
    REQUIRE(a.configure(p) == ParamError::ok);
    a.set_target_counts(1000000);
    CHECK(ticks_enabled(a, 1000) == 1000);
    p.faults.following_error_limit_counts = 10;
    p.faults.following_error_time_ms = 0;
    REQUIRE(a.configure(p) == ParamError::ok);
    a.tick();
    CHECK(a.fault() == Fault::following_error);
  }
  SECTION("not while disabled") {
    a.disable();
    a.set_target_counts(1000000);
    for (int i = 0; i < 1000; ++i) a.tick();
    CHECK(a.state() == AxisState::disabled);
  }
}

TEMPLATE_TEST_CASE("faults: stall (saturated, no motion) trips after exactly its time", "[axis][fault]", FloatNumeric,
                   FixedNumeric) {
  ScriptedDrive d;
  BasicAxis<TestType> a(d);
  REQUIRE(a.configure(only(false, true, false)) == ParamError::ok);
  REQUIRE(a.enable());
  a.tick();

  SECTION("saturated and not moving: 500 ticks after the first") {
    a.set_target_counts(4000);  // Kp' * 4000 = 113 N > 100 N: saturated; the drive reports the same position
    CHECK(ticks_enabled(a, 500) == 500);
    CHECK(a.telemetry().law.saturated);
    CHECK(d.last == 100.0F);
    a.tick();
    CHECK(a.fault() == Fault::stall);
    CHECK(a.telemetry().law.u_c == 0.0F);
    check_latched(a, d, Fault::stall);
  }
  SECTION("moving, however slowly, is no stall") {
    a.set_target_counts(1000000);
    for (int i = 0; i < 2000; ++i) {
      if (i % 2 == 0) d.fb.position_counts++;  // 0.5 mm/s: v = 0 every other tick
      a.tick();
      REQUIRE(a.state() == AxisState::enabled);
    }
  }
  SECTION("not saturated is no stall (a stuck axis below the limit is friction, not a fault)") {
    a.set_target_counts(3000);  // 84.75 N
    CHECK(ticks_enabled(a, 2000) == 2000);
    CHECK_FALSE(a.telemetry().law.saturated);
  }
}

TEMPLATE_TEST_CASE("faults: an encoder glitch faults at the jump itself", "[axis][fault]", FloatNumeric, FixedNumeric) {
  ScriptedDrive d;
  BasicAxis<TestType> a(d);
  REQUIRE(a.configure(only(false, false, true)) == ParamError::ok);
  REQUIRE(a.enable());
  a.tick();
  d.fb.position_counts = 2000;  // the limit: a real (fast) motion
  a.tick();
  d.fb.position_counts = 0;
  a.tick();
  CHECK(a.state() == AxisState::enabled);
  d.fb.position_counts = 2001;
  a.tick();
  CHECK(a.fault() == Fault::encoder_glitch);
  check_latched(a, d, Fault::encoder_glitch);

  SECTION("at the ends of the count range the difference does not wrap") {
    d.fb.position_counts = std::numeric_limits<std::int32_t>::max();
    a.tick();
    CHECK(a.fault() == Fault::encoder_glitch);
  }
  SECTION("while disabled a jump only re-bases the estimate") {
    a.disable();
    d.fb.position_counts = 1000000;
    a.tick();
    CHECK(a.state() == AxisState::disabled);
    REQUIRE(a.enable());
    a.tick();
    CHECK(a.state() == AxisState::enabled);
    CHECK(a.telemetry().target_counts == 1000000);
  }
}

TEST_CASE("faults: an encoder glitch aborts an identification and faults the axis", "[axis][fault][identification]") {
  fakes::FakeDrive drive{1e-6, 100.0};
  Axis axis{drive};
  REQUIRE(axis.configure(shipped_params(firmware::control::CompensatorKind::proposed)) == ParamError::ok);
  REQUIRE(axis.start_identification(IdentificationConfig{}));
  for (int i = 0; i < 50; ++i) {
    axis.tick();
    drive.advance(1e-3);
  }
  REQUIRE(axis.state() == AxisState::identifying);
  drive.offset_counts = 2500;
  axis.tick();
  CHECK(axis.state() == AxisState::fault);
  CHECK(axis.fault() == Fault::encoder_glitch);
  CHECK(axis.identification().reason == IdentAbort::axis_fault);
  CHECK(drive.command() == 0.0);
}

TEST_CASE("faults: a jammed axis and a frozen encoder both stall under full command", "[axis][fault]") {
  for (const bool jam : {true, false}) {
    INFO((jam ? "jammed" : "frozen encoder"));
    fakes::FakeDrive drive{1e-6, 100.0};
    Axis axis{drive};
    REQUIRE(axis.configure(shipped_params()) == ParamError::ok);
    REQUIRE(axis.enable());
    axis.set_target_counts(4500);  // under the following-error limit: only the stall can trip
    drive.blocked = jam;
    drive.frozen = !jam;  // the sensor stays at 0 while the mass moves on
    int ticks = 0;
    int saturated_at_rest = 0;
    while (axis.state() == AxisState::enabled && ticks < 2000) {
      axis.tick();
      drive.advance(1e-3);
      ++ticks;
      const auto& t = axis.telemetry();
      saturated_at_rest = t.law.saturated && t.v_sign == 0 ? saturated_at_rest + 1 : 0;
      INFO("tick " << ticks << " u " << t.law.u << " u_f " << t.law.u_f << " v_sign " << t.v_sign);
      if (ticks <= 3) CHECK(saturated_at_rest == ticks);
    }
    CHECK(axis.fault() == Fault::stall);
    CHECK(ticks == 501);  // 500 ms after the first saturated tick at rest
    CHECK(drive.command() == 0.0);
  }
}

TEST_CASE("faults: refused limits change nothing, on the axis and on the wire", "[axis][fault][params]") {
  ScriptedDrive d;
  Axis a(d);
  const AxisParams good = a.params();
  const auto refused = [&](void (*edit)(AxisParams&), ParamError expected) {
    AxisParams p = good;
    edit(p);
    CHECK(a.configure(p) == expected);
    CHECK(a.params().faults.following_error_limit_counts == good.faults.following_error_limit_counts);
    CHECK(a.params().faults.following_error_time_ms == good.faults.following_error_time_ms);
    CHECK(a.params().faults.stall_time_ms == good.faults.stall_time_ms);
    CHECK(a.params().faults.max_counts_per_tick == good.faults.max_counts_per_tick);
  };
  refused([](AxisParams& p) { p.faults.following_error_limit_counts = -1; }, ParamError::following_error_limits);
  refused([](AxisParams& p) { p.faults.following_error_time_ms = -1; }, ParamError::following_error_limits);
  refused([](AxisParams& p) { p.faults.following_error_time_ms = 60001; }, ParamError::following_error_limits);
  refused([](AxisParams& p) { p.faults.stall_time_ms = -5; }, ParamError::stall_time);
  refused([](AxisParams& p) { p.faults.max_counts_per_tick = -2000; }, ParamError::encoder_glitch_limit);
  refused([](AxisParams& p) { p.faults.max_counts_per_tick = 1000000001; }, ParamError::encoder_glitch_limit);
  for (auto e : {ParamError::following_error_limits, ParamError::stall_time, ParamError::encoder_glitch_limit}) {
    CHECK(std::string(to_string(e)).find("must be") != std::string::npos);
  }

  // On the wire the range check comes first: a negative value, or a float's bits (NaN) in these int32 parameters.
  namespace protocol = firmware::protocol;
  using protocol::ParamId;
  using protocol::ParamValue;
  float nan = std::numeric_limits<float>::quiet_NaN();
  for (ParamId id : {ParamId::following_error_limit_counts, ParamId::following_error_time_ms, ParamId::stall_time_ms,
                     ParamId::max_counts_per_tick}) {
    INFO(static_cast<int>(id));
    for (ParamValue v : {ParamValue::of_int(-1), ParamValue::of_float(nan), ParamValue::of_float(-nan)}) {
      const protocol::Request r = protocol::decode(protocol::encode_set_param(1, id, v), 1);
      CHECK(r.kind == protocol::Request::Kind::invalid);
      CHECK(r.error == protocol::ErrorCode::out_of_range);
    }
    protocol::NodeConfig c;
    const std::int32_t before = protocol::get(c, id).as_int();
    REQUIRE(protocol::set(c, id, ParamValue::of_int(before + 1)));
    CHECK(protocol::get(c, id).as_int() == before + 1);
  }
}

TEST_CASE("faults: over the protocol, the limits are parameters and the fault is STATUS's fault byte",
          "[axis][fault][node]") {
  namespace protocol = firmware::protocol;
  using protocol::ParamId;
  using protocol::ParamValue;
  using protocol::Reply;
  fakes::FakeBus bus{2, 4096};
  hal::CanBus& host = bus.port(1);
  fakes::FakeDrive drive{1e-6, 100.0};
  Axis ax{drive};
  firmware::node::AxisNode node{ax, bus.port(0), 5};
  protocol::NodeConfig c;
  c.axis = shipped_params();
  REQUIRE(node.configure(c) == protocol::ErrorCode::none);
  const auto ticks = [&](int n) {
    for (int i = 0; i < n; ++i) {
      node.poll(64);
      node.tick();
      drive.advance(1e-3);
    }
  };
  const auto replies = [&] {
    std::vector<Reply> out;
    hal::CanFrame f;
    while (host.receive(f) == hal::CanStatus::ok) out.push_back(protocol::decode_reply(f));
    return out;
  };
  // A limit of 200 counts: a jammed axis falls behind a 0.1 m/s profile by that in 2 ms (plus the ramp).
  REQUIRE(host.send(protocol::encode_set_param(5, ParamId::following_error_limit_counts, ParamValue::of_int(200))) ==
          hal::CanStatus::ok);
  REQUIRE(host.send(protocol::encode_set_param(5, ParamId::following_error_time_ms, ParamValue::of_int(20))) ==
          hal::CanStatus::ok);
  REQUIRE(host.send(protocol::encode_set_param(5, ParamId::stall_time_ms, ParamValue::of_int(-1))) ==
          hal::CanStatus::ok);  // refused: out_of_range
  node.poll(64);
  int echoed = 0, refused = 0;
  for (const Reply& r : replies()) {
    if (r.kind == Reply::Kind::param_value) echoed++;
    if (r.kind == Reply::Kind::error) {
      refused++;
      CHECK(r.error == protocol::ErrorCode::out_of_range);
    }
  }
  CHECK(echoed == 2);
  CHECK(refused == 1);
  CHECK(ax.params().faults.stall_time_ms == 500);
  ticks(1);
  CHECK(ax.params().faults.following_error_limit_counts == 200);
  CHECK(ax.params().faults.following_error_time_ms == 20);
  drive.blocked = true;
  REQUIRE(host.send(protocol::encode_simple(5, protocol::Command::enable)) == hal::CanStatus::ok);
  ticks(2);
  REQUIRE(host.send(protocol::encode_move(5, 50000)) == hal::CanStatus::ok);
  int faulted_at = -1;
  for (int k = 0; k < 1000 && faulted_at < 0; ++k) {
    ticks(1);
    if (ax.state() == AxisState::fault) faulted_at = k;
  }
  CHECK(ax.fault() == Fault::following_error);
  CHECK(faulted_at > 20);
  CHECK(drive.command() == 0.0);
  replies();
  ticks(20);  // the next STATUS
  bool seen = false;
  for (const Reply& r : replies()) {
    if (r.kind != Reply::Kind::status) continue;
    CHECK(r.status.state == static_cast<std::uint8_t>(AxisState::fault));
    CHECK(r.status.fault == 11);
    seen = true;
  }
  CHECK(seen);
}
