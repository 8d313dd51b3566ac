// A streamed trajectory for the axis (issue 14, docs/tracking.md): position setpoints at a fixed period with a
// sequence number and optional velocity and acceleration, interpolated per tick by cubic Hermite segments.
//
// Contexts (docs/architecture.md "Contexts"): begin(), push() and abort() are the main loop's; step() is the tick's.
// push() does all the work a setpoint needs (validation, the sequence, the tangents, the segment's coefficients) and
// hands the tick whole segments through a bounded single-producer single-consumer ring, published by one release
// store: the tick evaluates one cubic and never sees half a segment. No heap, no exceptions, no loops in step().
//
// Timing: setpoint i belongs to tick start_tick + i * period_ticks. Segment i (setpoint i -> i+1) is interpolated
// over the period_ticks ticks that follow, so it must be in the ring by tick start_tick + i * period_ticks: the host
// runs one period ahead (two when it sends no velocities, since the tangent at i+1 then needs setpoint i+2).
// Tangents: the given velocity, else Catmull-Rom (P[i+1] - P[i-1]) / 2 periods; the first and the last setpoint
// without a velocity have tangent 0 (a stream starts and ends at rest). Exact on any cubic whose velocities are sent.
//
// Faults and their reactions (every one bounded: the reference then holds still, the command is the PD's on it):
//   overrun    push() into a full ring: refused (StreamPush::overrun), counted; the stream runs on, the host may
//              send the same sequence number again (if it sends the next, that is a gap)
//   gap        a sequence number ahead of the expected one: refused, counted; the path is broken, so no later
//              setpoint is taken: the stream runs out what it has, then underruns
//   late       a sequence number behind the expected one (a repeat), or any setpoint after the tick underran:
//              refused, counted
//   underrun   the tick needs a segment that is not there: the reference holds the last position it gave, velocity
//              and acceleration 0 (counted), and after timeout_ticks of holding step() reports timed_out once (the
//              runner raises the stream timeout fault, Fault::stream_timeout); a new begin() ends the hold
//   invalid    a velocity or acceleration not finite or out of range, a step of more than 2^23 counts from the last
//              setpoint, or a velocity of more than 2^23 counts per period: refused, counted (send it corrected)
// A setpoint flagged `last` ends the stream at rest on it, without an underrun; so does a begin() queued behind a
// stream without one, when that stream runs out.
#pragma once

#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>

namespace firmware::axis {

struct StreamSetpoint {
  std::uint16_t sequence = 0;
  std::int32_t position_counts = 0;
  bool has_velocity = false;
  float velocity_cps = 0.0F;  // counts/s
  bool has_acceleration = false;
  float accel_cps2 = 0.0F;  // counts/s^2
  bool last = false;        // the stream ends at rest here
};

struct StreamConfig {
  static constexpr std::int32_t kMaxPeriodTicks = 1000;
  std::uint32_t start_tick = 0;      // the tick (BasicAxis telemetry().tick numbering) of setpoint 0
  std::int32_t period_ticks = 1;     // ticks per setpoint: 1 = 1 kHz at a 1 kHz tick; [1, kMaxPeriodTicks]
  std::int32_t timeout_ticks = 100;  // holding after an underrun this long trips the timeout; [0, 1e6]
  std::uint16_t first_sequence = 0;
  // Start on a release instead of at start_tick: the stream is armed until the main loop calls release(tick) (the
  // node does on the next SYNC, so that every axis on the bus starts on the same tick), then starts at that tick.
  bool start_on_release = false;
};

enum class StreamPush : std::uint8_t { ok = 0, not_started, invalid, overrun, gap, late, after_end };
enum class StreamState : std::uint8_t { idle = 0, armed, running, finished, held };
// Running, or holding after an underrun: the states in which the stream, not the axis's own target, leads.
constexpr bool live(StreamState s) noexcept { return s == StreamState::running || s == StreamState::held; }

// Their values travel on the wire (ERROR stream_refused's detail, STREAM_STATUS's state: docs/protocol.md).
constexpr const char* to_string(StreamPush p) noexcept {
  switch (p) {
    case StreamPush::ok: return "ok";
    case StreamPush::not_started: return "not_started";
    case StreamPush::invalid: return "invalid";
    case StreamPush::overrun: return "overrun";
    case StreamPush::gap: return "gap";
    case StreamPush::late: return "late";
    case StreamPush::after_end: return "after_end";
  }
  return "unknown";
}
constexpr const char* to_string(StreamState s) noexcept {
  switch (s) {
    case StreamState::idle: return "idle";
    case StreamState::armed: return "armed";
    case StreamState::running: return "running";
    case StreamState::finished: return "finished";
    case StreamState::held: return "held";
  }
  return "unknown";
}

// What the tick gives the axis. active false: the stream does not drive the axis (idle, or armed before its start).
struct StreamReference {
  bool active = false;
  bool timed_out = false;  // true at the one tick at which the hold after an underrun exceeded timeout_ticks
  std::int32_t position_counts = 0;
  float velocity_cps = 0.0F;
  float accel_cps2 = 0.0F;
};

struct StreamCounters {
  std::uint32_t accepted = 0, invalid = 0, overruns = 0, gaps = 0, late = 0;  // push() side
  std::uint32_t underruns = 0, timeouts = 0;                                  // step() side
};

template <std::size_t kDepth = 32>
class SetpointStream {
  static_assert(kDepth >= 4 && (kDepth & (kDepth - 1)) == 0, "kDepth must be a power of two");

 public:
  // Main loop, before begin(): the tick rate (AxisParams::control_rate_hz) that converts velocities; 1 kHz unless set.
  void set_tick_rate_hz(float hz) noexcept { tick_rate_hz_ = hz; }

  // Main loop: a new stream (ends any hold). Queued behind what the ring still holds of a previous stream, which
  // runs out first; abort() first to drop it. invalid: a period or timeout out of range.
  StreamPush begin(const StreamConfig& c) noexcept {
    if (c.period_ticks < 1 || c.period_ticks > StreamConfig::kMaxPeriodTicks || c.timeout_ticks < 0 ||
        c.timeout_ticks > 1000000) {
      return StreamPush::invalid;
    }
    Item it;
    it.start = true;
    it.start_tick = c.start_tick;
    it.period_ticks = c.period_ticks;
    it.timeout_ticks = c.timeout_ticks;
    it.on_release = c.start_on_release;
    it.release_gen = release_gen_main_ + 1;
    if (!put(it)) return StreamPush::overrun;
    awaiting_release_ = c.start_on_release;
    cfg_ = c;
    expected_ = c.first_sequence;
    started_ = true;
    broken_ = false;
    ended_ = false;
    pending_ = 0;
    seen_held_ = held_epoch_.load(std::memory_order_acquire);
    // The counters are the stream's: the push side's from here, the tick's when it starts this stream.
    for (auto* n : {&accepted_, &invalid_, &overruns_, &gaps_, &late_}) n->store(0, std::memory_order_relaxed);
    return StreamPush::ok;
  }

  // Main loop: one setpoint. At most two segments are queued by one push (a point without a velocity completes the
  // segment before it), so a push is refused unless both fit.
  StreamPush push(const StreamSetpoint& s) noexcept {
    if (!started_) return StreamPush::not_started;
    if (ended_) return StreamPush::after_end;
    const auto ahead = static_cast<std::uint16_t>(s.sequence - expected_);
    if (ahead != 0) {
      if (ahead < 0x8000U) {
        bump(gaps_);
        broken_ = true;
        return StreamPush::gap;
      }
      bump(late_);
      return StreamPush::late;
    }
    if (broken_ || held_epoch_.load(std::memory_order_acquire) != seen_held_) {
      bump(late_);  // the tick has underrun (or the path has a hole): the setpoint's time has passed
      broken_ = true;
      return StreamPush::late;
    }
    // The segment's offsets stay below 2^23 counts, where float is exact to a fraction of a count and the sum with
    // its base cannot leave the 32-bit range by more than the saturation below catches.
    const bool step_ok =
        pending_ == 0 || std::abs(static_cast<std::int64_t>(s.position_counts) - last_position_) <= kMaxStepCounts;
    if (!valid(s) || !step_ok || !(std::fabs(s.velocity_cps) * period_s() <= static_cast<float>(kMaxStepCounts))) {
      bump(invalid_);
      return StreamPush::invalid;
    }
    if (free_slots() < 2) {
      bump(overruns_);
      return StreamPush::overrun;
    }
    Point x{s.position_counts,
            s.has_velocity ? s.velocity_cps * period_s() : 0.0F,
            s.has_velocity || s.last,
            s.has_acceleration,
            s.accel_cps2,
            s.has_velocity};
    if (pending_ == 0) {
      x.tangent_known = true;  // the first setpoint: its velocity, or 0 (at rest)
      a_ = x;
      pending_ = 1;
      if (s.last) emit(x, x, true);  // a stream of one setpoint: go there and stay
    } else {
      if (pending_ == 2) {  // b_'s tangent by Catmull-Rom, now that its successor is here
        b_.tangent = 0.5F * static_cast<float>(static_cast<std::int64_t>(x.position) - a_.position);
        emit(a_, b_, false);
        a_ = b_;
        pending_ = 1;
      }
      if (x.tangent_known) {
        emit(a_, x, s.last);
        a_ = x;
      } else {
        b_ = x;
        pending_ = 2;
      }
    }
    last_position_ = s.position_counts;
    expected_++;
    bump(accepted_);
    ended_ = s.last;
    return StreamPush::ok;
  }

  // Main loop: the start of a stream begun with start_on_release: it starts at `start_tick` (a tick already past
  // starts it at the next). false: no stream waits for a release.
  bool release(std::uint32_t start_tick) noexcept {
    if (!awaiting_release_) return false;
    awaiting_release_ = false;
    release_tick_.store(start_tick, std::memory_order_relaxed);
    release_gen_.store(++release_gen_main_, std::memory_order_release);
    return true;
  }
  [[nodiscard]] bool awaiting_release() const noexcept { return awaiting_release_; }  // main loop

  // Main loop: drops the stream, what it has queued included, at the next tick. From there step() gives no reference
  // (active false) until a new stream starts: the axis keeps the target it was given last, so it holds where the
  // stream left it. A begin() after it starts a new stream that the drop does not touch: only what was queued before
  // the abort goes.
  void abort() noexcept {
    abort_upto_.store(head_.load(std::memory_order_relaxed), std::memory_order_relaxed);
    abort_.store(true, std::memory_order_release);
    started_ = false;
    awaiting_release_ = false;
  }

  // Tick: the reference of this tick (numbered as the axis's telemetry().tick). Bounded: at most one pop.
  StreamReference step(std::uint32_t tick) noexcept {
    if (abort_.load(std::memory_order_acquire)) [[unlikely]] {
      abort_.store(false, std::memory_order_relaxed);
      tail_.store(abort_upto_.load(std::memory_order_relaxed), std::memory_order_release);
      if (state_ != StreamState::idle) state_ = StreamState::finished;
      have_last_ = false;  // no reference from here: the axis keeps the target it was given last
    }
    StreamReference r;
    if (state_ != StreamState::running && state_ != StreamState::armed) {
      const Item* front = peek();
      if (front != nullptr && front->start) {  // a new stream: ends a finish or a hold
        period_ = front->period_ticks;
        underruns_.store(0, std::memory_order_relaxed);  // this stream's from here (the tick is their only writer)
        timeouts_.store(0, std::memory_order_relaxed);
        inv_period_ = 1.0F / static_cast<float>(period_);
        start_tick_ = front->start_tick;
        timeout_ticks_ = front->timeout_ticks;
        awaiting_ = front->on_release;
        wait_gen_ = front->release_gen;
        pop();
        state_ = StreamState::armed;
        phase_ = 0;
        have_last_ = false;
      }
    }
    switch (state_) {
      case StreamState::idle: return r;
      case StreamState::armed:
        if (awaiting_) {
          if (release_gen_.load(std::memory_order_acquire) != wait_gen_) return r;
          start_tick_ = release_tick_.load(std::memory_order_relaxed);
          awaiting_ = false;
        }
        if (static_cast<std::int32_t>(tick - start_tick_) < 0) return r;
        state_ = StreamState::running;
        [[fallthrough]];
      case StreamState::running: {
        if (phase_ == 0) {
          const Item* front = peek();
          if (front != nullptr && front->start) {  // a stream without `last`, followed by a new one: it ends here
            state_ = StreamState::finished;
            return held_reference();
          }
          if (front == nullptr) {
            underrun();
            return held_reference();
          }
          seg_ = front;  // evaluated in place: the producer cannot reuse the slot before the pop at its end
        }
        const float s = static_cast<float>(phase_) * inv_period_;
        const Item& g = *seg_;
        const float p = ((g.c3 * s + g.c2) * s + g.c1) * s;
        r.active = true;
        // Round half away from zero without nearbyint (a libm call on some targets); |p| < 2^26 (push's limits),
        // and the sum saturates at the count range's ends.
        const std::int64_t pos = g.p0 + static_cast<std::int64_t>(p >= 0.0F ? static_cast<std::int32_t>(p + 0.5F)
                                                                            : -static_cast<std::int32_t>(0.5F - p));
        r.position_counts =
            static_cast<std::int32_t>(pos > kMaxCount ? kMaxCount : (pos < kMinCount ? kMinCount : pos));
        r.velocity_cps = ((3.0F * g.c3 * s + 2.0F * g.c2) * s + g.c1) * g.to_cps;
        r.accel_cps2 =
            g.linear_accel ? g.a0 + (g.a1 - g.a0) * s : (6.0F * g.c3 * s + 2.0F * g.c2) * g.to_cps * g.to_cps_per_c;
        last_ = r;
        have_last_ = true;
        if (++phase_ == period_) {
          phase_ = 0;
          if (g.last) {  // at rest on the last setpoint: exactly its count
            state_ = StreamState::finished;
            last_.position_counts = g.p1;
            last_.velocity_cps = 0.0F;
            last_.accel_cps2 = 0.0F;
          }
          pop();
        }
        return r;
      }
      case StreamState::finished: return held_reference();
      case StreamState::held: {
        StreamReference h = held_reference();
        if (hold_ticks_ <= timeout_ticks_) {
          hold_ticks_++;
          if (hold_ticks_ > timeout_ticks_) {
            h.timed_out = true;
            timeouts_.fetch_add(1, std::memory_order_relaxed);
          }
        }
        return h;
      }
    }
    return r;
  }

  [[nodiscard]] StreamState state() const noexcept { return state_; }  // the tick's view
  // Either context (each counter exact, read at slightly different times). Per stream: the push side's since the last
  // begin(), the tick's (underruns, timeouts) since the tick started the stream it runs.
  [[nodiscard]] StreamCounters counters() const noexcept {
    StreamCounters c;
    c.accepted = accepted_.load(std::memory_order_relaxed);
    c.invalid = invalid_.load(std::memory_order_relaxed);
    c.overruns = overruns_.load(std::memory_order_relaxed);
    c.gaps = gaps_.load(std::memory_order_relaxed);
    c.late = late_.load(std::memory_order_relaxed);
    c.underruns = underruns_.load(std::memory_order_relaxed);
    c.timeouts = timeouts_.load(std::memory_order_relaxed);
    return c;
  }
  [[nodiscard]] std::size_t free_slots() const noexcept {
    return kDepth - (head_.load(std::memory_order_relaxed) - tail_.load(std::memory_order_acquire));
  }
  static constexpr std::size_t kCapacity = kDepth;

 private:
  struct Point {
    std::int32_t position = 0;
    float tangent = 0.0F;  // counts per period
    bool tangent_known = false;
    bool has_accel = false;
    float accel_cps2 = 0.0F;
    bool sent_velocity = false;
  };
  // A start marker or one cubic Hermite segment, p(s) = p0 + c1 s + c2 s^2 + c3 s^3 (counts) for s in [0, 1).
  struct Item {
    bool start = false;
    std::uint32_t start_tick = 0;
    std::int32_t period_ticks = 1;
    std::int32_t timeout_ticks = 0;
    bool on_release = false;
    std::uint32_t release_gen = 0;
    std::int32_t p0 = 0, p1 = 0;
    float c1 = 0.0F, c2 = 0.0F, c3 = 0.0F;
    float to_cps = 0.0F;        // d/ds -> per second: 1 / period in s
    float to_cps_per_c = 0.0F;  // the same again for the second derivative
    bool linear_accel = false;  // both ends gave an acceleration: interpolate it linearly instead
    float a0 = 0.0F, a1 = 0.0F;
    bool last = false;
  };

  // Velocities are counts/s and the period is in ticks: the tick rate converts (set_tick_rate_hz).
  [[nodiscard]] float period_s() const noexcept { return static_cast<float>(cfg_.period_ticks) / tick_rate_hz_; }

  static bool valid(const StreamSetpoint& s) noexcept {
    const bool v_ok = !s.has_velocity || (std::isfinite(s.velocity_cps) && std::fabs(s.velocity_cps) <= 1e9F);
    const bool a_ok = !s.has_acceleration || (std::isfinite(s.accel_cps2) && std::fabs(s.accel_cps2) <= 1e12F);
    return v_ok && a_ok;
  }

  void emit(const Point& a, const Point& b, bool last) noexcept {
    const float d = static_cast<float>(static_cast<std::int64_t>(b.position) - a.position);
    Item it;
    it.p0 = a.position;
    it.p1 = b.position;
    it.c1 = a.tangent;
    it.c2 = 3.0F * d - 2.0F * a.tangent - b.tangent;
    it.c3 = a.tangent + b.tangent - 2.0F * d;
    it.to_cps = 1.0F / period_s();
    it.to_cps_per_c = it.to_cps;
    it.linear_accel = a.has_accel && b.has_accel;
    it.a0 = a.accel_cps2;
    it.a1 = b.accel_cps2;
    if (!it.linear_accel && a.sent_velocity && b.sent_velocity) {
      // Velocities but no accelerations (STREAM_POINT carries none): the segment's mean acceleration from the two
      // velocities. The cubic's own second derivative, 2 (3 d - 2 t0 - t1) / T^2, takes the counts' rounding of d
      // times 6 / T^2: at a 1 ms period +-3 counts/ms^2, several m/s^2 at 1 um, against the sent velocities' 2^k
      // counts/s / T. Measured on the circle over CAN: docs/tracking.md "Over CAN".
      it.linear_accel = true;
      it.a0 = it.a1 = (b.tangent - a.tangent) * it.to_cps * it.to_cps;
    }
    it.last = last;
    put(it);  // room checked by push()
  }

  bool put(const Item& it) noexcept {
    const std::uint32_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) >= kDepth) return false;
    ring_[h & (kDepth - 1)] = it;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  const Item* peek() const noexcept {
    const std::uint32_t t = tail_.load(std::memory_order_relaxed);
    if (head_.load(std::memory_order_acquire) == t) return nullptr;
    return &ring_[t & (kDepth - 1)];
  }
  void pop() noexcept { tail_.store(tail_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  void underrun() noexcept {
    state_ = StreamState::held;
    hold_ticks_ = 0;
    underruns_.fetch_add(1, std::memory_order_relaxed);
    held_epoch_.fetch_add(1, std::memory_order_release);
  }
  StreamReference held_reference() const noexcept {
    StreamReference h;  // before the first reference, nothing to hold: the axis keeps its own target
    h.active = have_last_;
    h.position_counts = last_.position_counts;
    return h;
  }

  std::array<Item, kDepth> ring_{};
  std::atomic<std::uint32_t> head_{0};  // the main loop's
  std::atomic<std::uint32_t> tail_{0};  // the tick's
  std::atomic<bool> abort_{false};
  std::atomic<std::uint32_t> abort_upto_{0};  // the head when abort() was called: the tick drops up to there
  std::atomic<std::uint32_t> held_epoch_{0};  // bumped by each underrun: a push after it is late
  std::atomic<std::uint32_t> underruns_{0};
  std::atomic<std::uint32_t> timeouts_{0};
  std::atomic<std::uint32_t> release_gen_{0};  // bumped by each release()
  std::atomic<std::uint32_t> release_tick_{0};
  // Written by the main loop only, atomic so that the tick may read them (STREAM_STATUS).
  std::atomic<std::uint32_t> accepted_{0}, invalid_{0}, overruns_{0}, gaps_{0}, late_{0};
  static void bump(std::atomic<std::uint32_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  // Main loop's.
  std::uint32_t release_gen_main_ = 0;
  bool awaiting_release_ = false;
  StreamConfig cfg_{};
  float tick_rate_hz_ = 1000.0F;
  std::uint16_t expected_ = 0;
  bool started_ = false, broken_ = false, ended_ = false;
  int pending_ = 0;  // 1: a_ waits for its successor; 2: b_ also waits, for its tangent
  Point a_{}, b_{};
  std::uint32_t seen_held_ = 0;
  std::int32_t last_position_ = 0;  // of the last accepted setpoint
  static constexpr std::int64_t kMaxStepCounts = std::int64_t{1} << 23;
  static constexpr std::int64_t kMaxCount = 2147483647, kMinCount = -kMaxCount - 1;
  // Tick's.
  bool awaiting_ = false;  // armed, waiting for the release numbered wait_gen_
  std::uint32_t wait_gen_ = 0;
  StreamState state_ = StreamState::idle;
  std::uint32_t start_tick_ = 0;
  std::int32_t period_ = 1;
  float inv_period_ = 1.0F;
  std::int32_t timeout_ticks_ = 0;
  std::int32_t phase_ = 0;
  std::int32_t hold_ticks_ = 0;
  const Item* seg_ = nullptr;  // the segment being interpolated, in its ring slot
  StreamReference last_{};
  bool have_last_ = false;
};

}  // namespace firmware::axis
