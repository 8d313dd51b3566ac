// The setpoint stream (firmware/axis/setpoint_stream.hpp): its interpolation is exact on cubics whose velocities
// are sent, and each fault (gap, late, underrun, overrun) has its documented reaction, with a bounded reference.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>

#include "fake_drive.hpp"
#include "firmware/axis/axis.hpp"
#include "firmware/axis/setpoint_stream.hpp"

using namespace firmware::axis;

namespace {

constexpr float kRate = 1000.0F;

// A cubic in counts over time in seconds.
struct Cubic {
  double a0, a1, a2, a3;
  [[nodiscard]] double p(double t) const { return a0 + t * (a1 + t * (a2 + t * a3)); }
  [[nodiscard]] double v(double t) const { return a1 + t * (2 * a2 + t * 3 * a3); }
  [[nodiscard]] double a(double t) const { return 2 * a2 + 6 * a3 * t; }
};

StreamSetpoint point(const Cubic& c, int i, double period_s, bool velocity = true, bool last = false) {
  const double t = i * period_s;
  StreamSetpoint s;
  s.sequence = static_cast<std::uint16_t>(i);
  s.position_counts = static_cast<std::int32_t>(std::llround(c.p(t)));
  s.has_velocity = velocity;
  s.velocity_cps = static_cast<float>(c.v(t));
  s.last = last;
  return s;
}

template <std::size_t D>
StreamConfig start(SetpointStream<D>& s, std::int32_t period, std::uint32_t start_tick = 5, std::int32_t timeout = 20) {
  StreamConfig c;
  c.start_tick = start_tick;
  c.period_ticks = period;
  c.timeout_ticks = timeout;
  s.set_tick_rate_hz(kRate);
  REQUIRE(s.begin(c) == StreamPush::ok);
  return c;
}

}  // namespace

TEST_CASE("setpoint stream: cubic Hermite is exact on a cubic whose velocities are sent", "[stream]") {
  // p(k) over the tick k, with whole counts at every setpoint (a3 = 1/128 is exact in binary and k^3/128 whole at
  // multiples of 8 ticks), so that only the interpolation can err: every tick's reference is p(k) rounded. Without
  // sent accelerations the reference acceleration is each segment's mean, (v1 - v0) / T: off the cubic's by at most
  // half the jerk times T (the linear part it drops, the part the counts' rounding would swamp).
  struct Case {
    std::int32_t period;
    double a3;
  };
  for (const Case cs : {Case{1, 1.0}, Case{8, 1.0 / 128.0}, Case{16, 1.0 / 128.0}}) {
    const Cubic c{100.0, 2000.0 * kRate, -15.0 * kRate * kRate, cs.a3 * kRate * kRate * kRate};
    SetpointStream<64> s;
    start(s, cs.period);
    const double T = cs.period / static_cast<double>(kRate);
    for (int i = 0; i <= 20; ++i) {
      REQUIRE(std::fabs(c.p(i * T) - std::round(c.p(i * T))) < 1e-6);  // the premise: whole counts there
      REQUIRE(s.push(point(c, i, T, true, i == 20)) == StreamPush::ok);
    }
    double worst_p = 0.0, worst_v = 0.0, worst_a = 0.0;
    const auto end = 5 + 20 * static_cast<std::uint32_t>(cs.period);
    for (std::uint32_t tick = 1; tick < end; ++tick) {
      const StreamReference r = s.step(tick);
      if (tick < 5) {
        CHECK_FALSE(r.active);  // armed: waits for its start tick
        continue;
      }
      REQUIRE(r.active);
      const double t = (tick - 5) / static_cast<double>(kRate);
      worst_p = std::fmax(worst_p, std::fabs(r.position_counts - c.p(t)));
      worst_v = std::fmax(worst_v, std::fabs(r.velocity_cps - c.v(t)) / 2.0e6);
      const double mean = (c.v((tick - 5) / cs.period * T + T) - c.v((tick - 5) / cs.period * T)) / T;
      CHECK(r.accel_cps2 == Approx(mean).epsilon(1e-4));
      worst_a = std::fmax(worst_a, std::fabs(r.accel_cps2 - c.a(t)) / (3.0 * c.a3 * T));
    }
    INFO("period " << cs.period);
    CHECK(worst_p <= 0.5 + 1e-3);  // the output's own rounding to a count, nothing more
    CHECK(worst_v < 1e-5);         // relative to the path's 2e6 counts/s
    CHECK(worst_a <= 1.0 + 1e-3);  // half the jerk times T, and no more
    CHECK(worst_a >= 0.9);         // the bound is reached: the mean, not the cubic's own
    CHECK(s.counters().underruns == 0);
  }
}

TEST_CASE("setpoint stream: exact on an exactly representable cubic segment", "[stream]") {
  // p(s) over one period of 8 ticks: the setpoints 0 and 8000 with velocities 0 and 0 make p = 8000 (3s^2 - 2s^3),
  // whose values at s = k/8 are exact in float; a wrong coefficient shows at once.
  SetpointStream<16> s;
  start(s, 8, 1);
  StreamSetpoint a;
  a.sequence = 0;
  a.position_counts = 0;
  a.has_velocity = true;
  StreamSetpoint b = a;
  b.sequence = 1;
  b.position_counts = 8000;
  b.last = true;
  REQUIRE(s.push(a) == StreamPush::ok);
  REQUIRE(s.push(b) == StreamPush::ok);
  for (int k = 0; k < 8; ++k) {
    const double u = k / 8.0;
    const StreamReference r = s.step(static_cast<std::uint32_t>(1 + k));
    CHECK(r.position_counts == std::llround(8000.0 * (3 * u * u - 2 * u * u * u)));
    CHECK(r.velocity_cps == Approx(8000.0 * (6 * u - 6 * u * u) * kRate / 8.0).margin(1e-2));
  }
  const StreamReference end = s.step(9);
  CHECK(end.position_counts == 8000);  // at rest on the last setpoint
  CHECK(end.velocity_cps == 0.0F);
  CHECK(s.state() == StreamState::finished);
  CHECK(s.counters().underruns == 0);
}

TEST_CASE("setpoint stream: without velocities, Catmull-Rom tangents follow a quadratic", "[stream]") {
  SetpointStream<64> s;
  start(s, 2, 1);
  const Cubic q{0.0, 1000.0, 2.0e5, 0.0};  // quadratic: Catmull-Rom is exact on it away from the ends
  for (int i = 0; i <= 30; ++i) REQUIRE(s.push(point(q, i, 2e-3, false, i == 30)) == StreamPush::ok);
  double worst = 0.0;
  for (std::uint32_t tick = 1; tick <= 60; ++tick) {
    const StreamReference r = s.step(tick);
    const double t = (tick - 1) * 1e-3;
    if (tick > 4 && tick < 56) worst = std::fmax(worst, std::fabs(r.position_counts - q.p(t)));
  }
  CHECK(worst <= 1.0);
}

TEST_CASE("setpoint stream: an overrun is refused and counted, the stream runs on", "[stream][faults]") {
  SetpointStream<8> s;
  start(s, 1, 1);
  // The start marker takes a slot; each push needs room for two segments.
  int accepted = 0;
  StreamPush last = StreamPush::ok;
  for (int i = 0; i < 20 && last == StreamPush::ok; ++i) {
    StreamSetpoint p;
    p.sequence = static_cast<std::uint16_t>(i);
    p.position_counts = 10 * i;
    p.has_velocity = true;
    p.velocity_cps = 10000.0F;
    last = s.push(p);
    accepted += last == StreamPush::ok;
  }
  CHECK(last == StreamPush::overrun);
  CHECK(s.counters().overruns == 1);
  CHECK(accepted >= 5);
  // The refused setpoint may be sent again once the tick has made room: no gap.
  s.step(1);
  s.step(2);
  StreamSetpoint again;
  again.sequence = static_cast<std::uint16_t>(accepted);
  again.position_counts = 10 * accepted;
  again.has_velocity = true;
  again.velocity_cps = 10000.0F;
  CHECK(s.push(again) == StreamPush::ok);
  CHECK(s.counters().gaps == 0);
}

TEST_CASE("setpoint stream: a gap is refused, the path ends where it breaks, then hold and timeout",
          "[stream][faults]") {
  SetpointStream<32> s;
  start(s, 1, 1, 10);
  for (int i = 0; i < 4; ++i) {
    StreamSetpoint p;
    p.sequence = static_cast<std::uint16_t>(i);
    p.position_counts = 100 * i;
    p.has_velocity = true;
    p.velocity_cps = 100000.0F;
    REQUIRE(s.push(p) == StreamPush::ok);
  }
  StreamSetpoint skip;
  skip.sequence = 5;  // 4 is missing
  skip.position_counts = 500;
  CHECK(s.push(skip) == StreamPush::gap);
  skip.sequence = 4;  // and after the gap nothing is taken: the path has a hole
  CHECK(s.push(skip) == StreamPush::late);
  CHECK(s.counters().gaps == 1);
  std::int32_t held = 0;
  int timeouts = 0;
  for (std::uint32_t tick = 1; tick <= 30; ++tick) {
    const StreamReference r = s.step(tick);
    REQUIRE(r.active);
    CHECK(r.position_counts >= 0);
    CHECK(r.position_counts <= 300);  // bounded: never beyond the last setpoint it had
    if (tick == 4) held = r.position_counts;
    if (tick > 4) {
      CHECK(r.position_counts == held);  // holds the last position, still
      CHECK(r.velocity_cps == 0.0F);
      CHECK(r.accel_cps2 == 0.0F);
    }
    timeouts += r.timed_out;
    if (r.timed_out) CHECK(tick == 4 + 10 + 1);  // the (timeout+1)-th tick of holding
  }
  CHECK(timeouts == 1);  // once
  CHECK(s.counters().underruns == 1);
  CHECK(s.counters().timeouts == 1);
  CHECK(s.state() == StreamState::held);
}

TEST_CASE("setpoint stream: an underrun holds, and a setpoint that comes after it is late", "[stream][faults]") {
  SetpointStream<32> s;
  start(s, 2, 1, 5);
  for (int i = 0; i < 3; ++i) {
    StreamSetpoint p;
    p.sequence = static_cast<std::uint16_t>(i);
    p.position_counts = 50 * i;
    p.has_velocity = true;
    p.velocity_cps = 25000.0F;
    REQUIRE(s.push(p) == StreamPush::ok);
  }
  for (std::uint32_t tick = 1; tick <= 4; ++tick) CHECK(s.step(tick).active);  // two segments of two ticks
  const StreamReference u = s.step(5);                                         // the third is missing
  CHECK(s.counters().underruns == 1);
  CHECK(u.active);
  CHECK(u.velocity_cps == 0.0F);
  StreamSetpoint late;
  late.sequence = 3;
  late.position_counts = 150;
  CHECK(s.push(late) == StreamPush::late);
  CHECK(s.counters().late == 1);
  CHECK(s.step(6).position_counts == u.position_counts);
  // A new stream ends the hold.
  StreamConfig c;
  c.start_tick = 10;
  c.period_ticks = 1;
  REQUIRE(s.begin(c) == StreamPush::ok);
  StreamSetpoint first;
  first.sequence = 0;
  first.position_counts = u.position_counts;
  first.has_velocity = true;
  REQUIRE(s.push(first) == StreamPush::ok);
  s.step(7);
  CHECK(s.state() == StreamState::armed);
}

TEST_CASE("setpoint stream: invalid setpoints and configurations are refused", "[stream][faults]") {
  SetpointStream<16> s;
  StreamSetpoint p;
  CHECK(s.push(p) == StreamPush::not_started);
  StreamConfig bad;
  bad.period_ticks = 0;
  CHECK(s.begin(bad) == StreamPush::invalid);
  bad.period_ticks = 1001;
  CHECK(s.begin(bad) == StreamPush::invalid);
  start(s, 1);
  p.has_velocity = true;
  p.velocity_cps = std::nanf("");
  CHECK(s.push(p) == StreamPush::invalid);
  CHECK(s.counters().invalid == 1);
  p.velocity_cps = 0.0F;
  CHECK(s.push(p) == StreamPush::ok);
  p.sequence = 1;
  p.position_counts = (1 << 23) + 1;  // a jump the segment's float offsets could not hold to a count
  CHECK(s.push(p) == StreamPush::invalid);
  p.position_counts = 1 << 23;
  p.velocity_cps = 1e10F * 0.9F;  // 9e6 counts per 1 ms period: beyond 2^23
  CHECK(s.push(p) == StreamPush::invalid);
  CHECK(s.counters().invalid == 3);
  p.velocity_cps = 0.0F;
  p.last = true;
  CHECK(s.push(p) == StreamPush::ok);
  p.sequence = 2;
  CHECK(s.push(p) == StreamPush::after_end);
}

TEST_CASE("setpoint stream: two streams started on one tick number begin on the same tick", "[stream]") {
  SetpointStream<16> x, y;
  start(x, 1, 7);
  start(y, 1, 7);
  for (int i = 0; i < 3; ++i) {
    StreamSetpoint p;
    p.sequence = static_cast<std::uint16_t>(i);
    p.position_counts = i * 10;
    p.has_velocity = true;
    p.velocity_cps = 10000.0F;
    p.last = i == 2;
    REQUIRE(x.push(p) == StreamPush::ok);
    REQUIRE(y.push(p) == StreamPush::ok);
  }
  for (std::uint32_t tick = 1; tick <= 10; ++tick) {
    const bool ax = x.step(tick).active, ay = y.step(tick).active;
    CHECK(ax == ay);
    CHECK(ax == (tick >= 7));
  }
}

TEST_CASE("setpoint stream: on the axis, an underrun then the timeout leave a bounded command", "[stream][faults]") {
  fakes::FakeDrive d;
  BasicAxis<firmware::control::DefaultNumeric> axis(d);
  AxisParams p;
  p.feedforward.enabled = true;
  p.feedforward.inertia_kg = 2.0F;
  p.feedforward.viscous_Nspm = 1.0F;
  REQUIRE(axis.configure(p) == ParamError::ok);
  REQUIRE(axis.enable());
  SetpointStream<16> s;
  start(s, 1, 1, 3);
  for (int i = 0; i < 3; ++i) {
    StreamSetpoint sp;
    sp.sequence = static_cast<std::uint16_t>(i);
    sp.position_counts = 20 * i;
    sp.has_velocity = true;
    sp.velocity_cps = 20000.0F;
    REQUIRE(s.push(sp) == StreamPush::ok);
  }
  bool faulted = false;
  for (std::uint32_t tick = 1; tick <= 12; ++tick) {
    const StreamReference r = s.step(axis.telemetry().tick + 1);
    if (r.timed_out) axis.raise_fault(Fault::host_timeout);
    if (r.active) axis.set_reference(r.position_counts, r.velocity_cps, r.accel_cps2);
    axis.tick();
    d.advance(1e-3);
    CHECK(std::fabs(axis.telemetry().law.u_c) <= p.torque_limit);
    faulted = faulted || axis.state() == AxisState::fault;
  }
  CHECK(faulted);
  CHECK(axis.fault() == Fault::host_timeout);
  CHECK(d.command() == 0.0);
}

TEST_CASE("setpoint stream: a stream of one setpoint goes there and finishes", "[stream]") {
  SetpointStream<8> s;
  start(s, 4, 1);
  StreamSetpoint p;
  p.position_counts = 123;
  p.last = true;
  REQUIRE(s.push(p) == StreamPush::ok);
  for (std::uint32_t tick = 1; tick <= 10; ++tick) {
    const StreamReference r = s.step(tick);
    CHECK(r.active);
    CHECK(r.position_counts == 123);
  }
  CHECK(s.state() == StreamState::finished);
  CHECK(s.counters().underruns == 0);
}

TEST_CASE("setpoint stream: abort then begin before the next tick: the new stream runs", "[stream][faults]") {
  SetpointStream<16> s;
  start(s, 1, 1);
  for (int i = 0; i < 4; ++i) {
    StreamSetpoint p;
    p.sequence = static_cast<std::uint16_t>(i);
    p.position_counts = 1000 + i;
    p.has_velocity = true;
    p.velocity_cps = 1000.0F;
    REQUIRE(s.push(p) == StreamPush::ok);
  }
  CHECK(s.step(1).position_counts == 1000);
  s.abort();  // the rest of the old stream goes; what follows stays
  StreamConfig c;
  c.start_tick = 2;
  c.period_ticks = 1;
  REQUIRE(s.begin(c) == StreamPush::ok);
  StreamSetpoint q;
  q.position_counts = 50;
  q.last = true;
  REQUIRE(s.push(q) == StreamPush::ok);
  const StreamReference r = s.step(2);
  CHECK(r.position_counts == 50);
  CHECK(s.step(3).position_counts == 50);
  CHECK(s.counters().underruns == 0);
}

TEST_CASE("setpoint stream: velocities without accelerations give each segment the mean acceleration of its two",
          "[stream]") {
  // The cubic's own second derivative takes the counts' rounding times 6/T^2; the velocities' difference does not.
  SetpointStream<16> s;
  StreamConfig c;
  c.start_tick = 1;
  c.period_ticks = 4;
  REQUIRE(s.begin(c) == StreamPush::ok);
  const float v[] = {1000.0F, 3000.0F, 2000.0F};
  for (int i = 0; i < 3; ++i) {
    StreamSetpoint p;
    p.sequence = static_cast<std::uint16_t>(i);
    p.position_counts = 7 * i;  // rounded positions that do not match the velocities: the cubic's a would swing
    p.has_velocity = true;
    p.velocity_cps = v[i];
    p.last = i == 2;
    REQUIRE(s.push(p) == StreamPush::ok);
  }
  for (std::uint32_t tick = 1; tick <= 8; ++tick) {
    const StreamReference r = s.step(tick);
    REQUIRE(r.active);
    const float expected = tick <= 4 ? (3000.0F - 1000.0F) / 0.004F : (2000.0F - 3000.0F) / 0.004F;
    CHECK(r.accel_cps2 == Approx(expected).epsilon(1e-5));
  }
}

TEST_CASE("setpoint stream: the counters are the current stream's", "[stream]") {
  SetpointStream<16> s;
  StreamConfig c;
  c.start_tick = 1;
  REQUIRE(s.begin(c) == StreamPush::ok);
  StreamSetpoint p;
  REQUIRE(s.push(p) == StreamPush::ok);
  p.sequence = 5;
  CHECK(s.push(p) == StreamPush::gap);
  for (std::uint32_t t = 1; t <= 3; ++t) (void)s.step(t);  // one setpoint and no second: an underrun
  CHECK(s.counters().accepted == 1);
  CHECK(s.counters().gaps == 1);
  CHECK(s.counters().underruns == 1);
  c.start_tick = 10;
  REQUIRE(s.begin(c) == StreamPush::ok);
  CHECK(s.counters().accepted == 0);  // the push side's from the begin()
  CHECK(s.counters().gaps == 0);
  CHECK(s.counters().underruns == 1);  // the tick's until it starts the new stream
  (void)s.step(4);
  CHECK(s.counters().underruns == 0);
}
