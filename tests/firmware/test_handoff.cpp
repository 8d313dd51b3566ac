// The hand-off between the main loop and the tick (docs/architecture.md "Contexts"): a parameter write, a node
// setting, a MOVE and a CLEAR_FAULT handled with a tick preempting the main loop at every preemption point of the
// hand-off (before, between and after its steps). Every tick must run wholly on the old state or wholly on the new
// one, and after the main loop is done the next tick runs the new one. Only the firmware and fakes are linked.
#include <catch2/catch.hpp>
#include <cstring>
#include <deque>
#include <vector>

#include "firmware/axis/shipped.hpp"
#include "firmware/node/axis_node.hpp"
#include "firmware/node/handoff.hpp"

using namespace firmware;
using protocol::Command;
using protocol::ErrorCode;
using protocol::ParamId;
using protocol::ParamValue;

namespace {

// A drive that holds the axis at a fixed count (so that the PD output is Kp' * e exactly) and can fault.
class FakeDrive final : public hal::Drive {
 public:
  hal::Feedback read_feedback() noexcept override { return {position, 0.0F, false, true}; }
  void command_torque(float c) noexcept override { command = c; }
  void reset_fault() noexcept override {
    resets++;
    faulted = false;
  }
  [[nodiscard]] hal::DriveStatus status() const noexcept override {
    hal::DriveStatus s;
    s.state = faulted ? hal::DriveState::fault : hal::DriveState::enabled;
    s.fault = faulted ? hal::DriveFault::drive_reported : hal::DriveFault::none;
    return s;
  }
  std::int32_t position = 0;
  float command = 0.0F;
  bool faulted = false;
  int resets = 0;
};

class FakeBus final : public hal::CanBus {
 public:
  hal::CanStatus send(const hal::CanFrame& f) noexcept override {
    sent.push_back(f);
    return hal::CanStatus::ok;
  }
  hal::CanStatus receive(hal::CanFrame& f) noexcept override {
    if (rx.empty()) return hal::CanStatus::would_block;
    f = rx.front();
    rx.pop_front();
    return hal::CanStatus::ok;
  }
  hal::CanStatus set_filters(const hal::CanFilter*, std::size_t) noexcept override { return hal::CanStatus::ok; }
  [[nodiscard]] hal::BusState bus_state() const noexcept override { return hal::BusState::error_active; }
  [[nodiscard]] hal::CanCounters counters() const noexcept override { return {}; }
  std::vector<hal::CanFrame> sent;
  std::deque<hal::CanFrame> rx;
};

constexpr std::uint8_t kNode = 3;

// What one tick ran on, as far as the test can see it.
struct Seen {
  float u = 0.0F;   // the PD output (the axis sits still, so u = Kp' * e)
  float kp = 0.0F;  // the axis's parameters at the end of the tick
  float kd = 0.0F;
  std::int32_t target = 0;  // the axis's target this tick (the profile's setpoint)
  std::int32_t profile_target = 0;
  bool profile_active = false;
  axis::AxisState state = axis::AxisState::disabled;
  int resets = 0;
  bool operator==(const Seen& o) const {
    return u == o.u && kp == o.kp && kd == o.kd && target == o.target && profile_target == o.profile_target &&
           profile_active == o.profile_active && state == o.state && resets == o.resets;
  }
};

struct Rig {
  FakeDrive drive;
  FakeBus bus;
  axis::Axis ax{drive};
  node::AxisNode node{ax, bus, kNode};
  std::vector<Seen> seen;  // one per tick, in order

  Rig() {
    protocol::NodeConfig c;
    c.axis = axis::shipped_params();
    REQUIRE(node.configure(c) == ErrorCode::none);
    tick();
  }
  void tick() {
    node.tick();
    Seen s;
    s.u = ax.telemetry().law.u;
    s.kp = ax.params().gains.kp;
    s.kd = ax.params().gains.kd;
    s.target = ax.telemetry().target_counts;
    s.profile_target = node.profile().target_counts();
    s.profile_active = node.profile().active();
    s.state = ax.state();
    s.resets = drive.resets;
    seen.push_back(s);
  }
  void handle(const hal::CanFrame& f) { node.handle(f); }
};

// Runs `frames` through the main loop of a fresh rig (prepared by `setup`), with one tick preempting it at the
// `preempt_at`-th preemption point (-1: none), then one more tick. Returns the ticks seen after setup.
template <typename Setup>
std::vector<Seen> run(Setup setup, const std::vector<hal::CanFrame>& frames, int preempt_at, int* points = nullptr) {
  Rig rig;
  setup(rig);
  const std::size_t from = rig.seen.size();
  struct Ctx {
    Rig* rig;
    int at;
    int count = 0;
    bool in_tick = false;
  } ctx{&rig, preempt_at};
  handoff::set_preemption_hook(
      [](handoff::Point, void* p) {
        auto* c = static_cast<Ctx*>(p);
        if (c->in_tick) return;  // the tick's own queue pushes (tick -> main loop) are not main-loop points
        if (c->count++ == c->at) {
          c->in_tick = true;
          c->rig->tick();
          c->in_tick = false;
        }
      },
      &ctx);
  for (const auto& f : frames) rig.handle(f);
  handoff::set_preemption_hook(nullptr, nullptr);
  if (points != nullptr) *points = ctx.count;
  rig.tick();
  return {rig.seen.begin() + static_cast<std::ptrdiff_t>(from), rig.seen.end()};
}

// The reference without preemption: the first k frames, a tick, the rest, a tick.
template <typename Setup>
std::vector<Seen> run_split(Setup setup, const std::vector<hal::CanFrame>& frames, std::size_t k) {
  Rig rig;
  setup(rig);
  const std::size_t from = rig.seen.size();
  for (std::size_t i = 0; i < k; ++i) rig.handle(frames[i]);
  rig.tick();
  for (std::size_t i = k; i < frames.size(); ++i) rig.handle(frames[i]);
  rig.tick();
  return {rig.seen.begin() + static_cast<std::ptrdiff_t>(from), rig.seen.end()};
}

// Every preemption point in turn: the two ticks must be those of a run in which the preempting tick came between
// two whole frames (after the first k, for some k): never a tick on half a change, never a change out of order.
template <typename Setup>
void check_every_point(Setup setup, const std::vector<hal::CanFrame>& frames) {
  int points = 0;
  (void)run(setup, frames, -1, &points);
  REQUIRE(points >= 3 * static_cast<int>(frames.size()));
  std::vector<std::vector<Seen>> refs;
  for (std::size_t k = 0; k <= frames.size(); ++k) refs.push_back(run_split(setup, frames, k));
  REQUIRE_FALSE(refs.front() == refs.back());  // the change must be visible, or the test proves nothing
  bool saw_old = false, saw_new = false;
  for (int at = 0; at < points; ++at) {
    INFO("preempted at point " << at << " of " << points);
    const std::vector<Seen> ticks = run(setup, frames, at);
    REQUIRE(ticks.size() == 2);
    std::size_t match = refs.size();
    for (std::size_t k = 0; k < refs.size() && match == refs.size(); ++k) {
      if (ticks == refs[k]) match = k;
    }
    CHECK(match < refs.size());
    saw_old = saw_old || match == 0;
    saw_new = saw_new || match == frames.size();
  }
  CHECK(saw_old);  // a tick before the first frame's hand-off completed ran the old state
  CHECK(saw_new);  // and one after the last ran the new state
}

void enabled_off_target(Rig& rig) {
  rig.drive.position = -200;  // 200 counts short of the held target 0 below
  rig.handle(protocol::encode_simple(kNode, Command::enable));
  rig.tick();
  rig.handle(protocol::encode_move(kNode, 0));
  for (int i = 0; i < 5; ++i) rig.tick();  // no profile limit reached: the target is 0, the error 200 counts
}

}  // namespace

TEST_CASE("handoff: a parameter write preempted at every point runs old or new never a mix", "[handoff]") {
  // Kp changes the PD output at once (the axis is 200 counts off its target); the tick must never run the new
  // gain with the old parameters or the reverse.
  check_every_point(enabled_off_target,
                    {protocol::encode_set_param(kNode, ParamId::kp, ParamValue::of_float(90'000.0F))});
}

TEST_CASE("handoff: a MOVE preempted at every point is carried out whole or not yet", "[handoff]") {
  check_every_point(enabled_off_target, {protocol::encode_move(kNode, 3000, 0.05F, 1.0F)});
}

TEST_CASE("handoff: a narrowed soft limit and a MOVE preempted at every point keep their order", "[handoff]") {
  // The limit written before the MOVE applies to it, whichever tick takes them over; a MOVE to 900 passes it.
  check_every_point(enabled_off_target,
                    {protocol::encode_set_param(kNode, ParamId::soft_limit_max_counts, ParamValue::of_int(1000)),
                     protocol::encode_move(kNode, 900, 0.05F, 1.0F),
                     protocol::encode_set_param(kNode, ParamId::soft_limit_max_counts, ParamValue::of_int(500))});
}

TEST_CASE("handoff: CLEAR_FAULT preempted at every point resets the drive once", "[handoff]") {
  const auto faulted = [](Rig& rig) {
    rig.drive.faulted = true;
    rig.tick();
    REQUIRE(rig.ax.state() == axis::AxisState::fault);
    rig.drive.faulted = false;  // the drive's cause is gone; the axis stays latched until CLEAR_FAULT
  };
  check_every_point(faulted, {protocol::encode_simple(kNode, Command::clear_fault)});
}

TEST_CASE("handoff: a burst of writes and commands preempted at every point ends in the last state", "[handoff]") {
  check_every_point(enabled_off_target,
                    {protocol::encode_set_param(kNode, ParamId::kp, ParamValue::of_float(90'000.0F)),
                     protocol::encode_move(kNode, 2000, 0.05F, 1.0F),
                     protocol::encode_set_param(kNode, ParamId::kd, ParamValue::of_float(300.0F)),
                     protocol::encode_simple(kNode, Command::disable)});
}

TEST_CASE("handoff: the main loop never writes what the tick reads before the tick takes it", "[handoff]") {
  // A parameter write without a tick: the tick's state, its configuration and its profile are unchanged, and the
  // main loop's view (GET_PARAM) already has the new value.
  Rig rig;
  enabled_off_target(rig);
  const Seen before = rig.seen.back();
  rig.handle(protocol::encode_set_param(kNode, ParamId::kp, ParamValue::of_float(90'000.0F)));
  CHECK(rig.ax.params().gains.kp == before.kp);
  CHECK(rig.node.config().axis.gains.kp == 90'000.0F);
  rig.tick();
  CHECK(rig.ax.params().gains.kp == 90'000.0F);
  CHECK(rig.node.counters().configs_taken >= 1);
}

TEST_CASE("handoff: more commands than the queue holds between two ticks are refused with busy", "[handoff]") {
  Rig rig;
  rig.bus.sent.clear();
  const std::size_t n = node::AxisNode::kCommandQueueDepth + 3;
  for (std::size_t i = 0; i < n; ++i) rig.handle(protocol::encode_simple(kNode, Command::disable));
  int acks = 0, busy = 0;
  for (const auto& f : rig.bus.sent) {
    const protocol::Reply r = protocol::decode_reply(f);
    acks += r.kind == protocol::Reply::Kind::ack;
    busy += r.kind == protocol::Reply::Kind::error && r.error == ErrorCode::busy;
  }
  CHECK(acks == static_cast<int>(node::AxisNode::kCommandQueueDepth));
  CHECK(busy == 3);
  rig.tick();  // all carried out: room again
  rig.bus.sent.clear();
  rig.handle(protocol::encode_simple(kNode, Command::disable));
  REQUIRE(rig.bus.sent.size() == 1);
  CHECK(protocol::decode_reply(rig.bus.sent[0]).kind == protocol::Reply::Kind::ack);
}

TEST_CASE("handoff: the latest value and the queue hand over whole values", "[handoff]") {
  handoff::LatestValue<std::array<int, 4>> v;
  CHECK(v.take() == nullptr);
  v.write_buffer() = {1, 1, 1, 1};
  v.publish();
  v.write_buffer() = {2, 2, 2, 2};  // a buffer the reader cannot be reading
  v.publish();
  const auto* got = v.take();
  REQUIRE(got != nullptr);
  CHECK(*got == std::array<int, 4>{2, 2, 2, 2});  // the newest, whole
  CHECK(v.take() == nullptr);
  v.write_buffer() = {3, 3, 3, 3};
  CHECK(*got == std::array<int, 4>{2, 2, 2, 2});  // the reader's value stays put until its next take
  handoff::SpscQueue<int, 4> q;
  for (int i = 0; i < 4; ++i) CHECK(q.push(i));
  CHECK_FALSE(q.push(4));
  int x = -1;
  for (int i = 0; i < 4; ++i) {
    REQUIRE(q.pop(x));
    CHECK(x == i);
  }
  CHECK_FALSE(q.pop(x));
}
