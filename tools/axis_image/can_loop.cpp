#include "can_loop.hpp"

#include <cstring>

#include "firmware/axis/shipped.hpp"
#include "firmware/protocol/protocol.hpp"

namespace axis_image {

namespace protocol = firmware::protocol;

namespace {

using Kind = ScriptStep::Kind;

// Enable once the drive has booted (127 ticks), a long and a short move each way, a disable; the second case powers
// on 10 mm from zero. No parameter writes: the certificate takes the M4F longer than a period, so the tick then
// preempts the main loop at points the host twin cannot reproduce (the image measures that case on its own).
constexpr ScriptStep kMoves[] = {
    {150, Kind::enable, 0},     {200, Kind::move, 3000}, {1200, Kind::move, -500}, {1700, Kind::move, -480},
    {2100, Kind::heartbeat, 0}, {2300, Kind::move, 0},   {2900, Kind::disable, 0},
};
constexpr ScriptStep kOffset[] = {
    {100, Kind::enable, 0},
    {120, Kind::move, 11000},
    {900, Kind::move, 9990},
};

constexpr CanLoopCase kCases[] = {
    {"can_moves", 0.0, kMoves, sizeof kMoves / sizeof kMoves[0], 3000},
    {"can_offset_10mm", 0.010, kOffset, sizeof kOffset / sizeof kOffset[0], 1500},
};

sim_hal::Cia402DriveConfig drive_config() noexcept {
  sim_hal::Cia402DriveConfig c;
  c.node_id = CanLoop::kDriveNode;
  c.time_base = sim_hal::TimeBase::sync_count;
  // The emulator runs the plant in software double: the emulator cases' coarser step (sim_hal/emu_cases.hpp), the
  // same on host and target.
  c.plant.max_step_s = 1e-4;
  return c;
}

hal::cia402::MasterConfig master_config() noexcept {
  hal::cia402::MasterConfig m;
  m.drive_node = CanLoop::kDriveNode;
  return m;
}

void fnv(std::uint64_t& h, const void* p, std::size_t n) noexcept {
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) {
    h ^= b[i];
    h *= 0x100000001b3ULL;
  }
}

}  // namespace

std::size_t can_loop_case_count() noexcept { return sizeof kCases / sizeof kCases[0]; }
const CanLoopCase& can_loop_case_at(std::size_t i) noexcept { return kCases[i < can_loop_case_count() ? i : 0]; }

CanLoop::CanLoop() noexcept
    : drive_(drive_bus_.b(), drive_config()),
      master_(drive_bus_.a(), master_config()),
      axis_(master_),
      node_(axis_, protocol_bus_.b(), kNode),
      runner_(node_, master_) {}

bool CanLoop::start(const CanLoopCase& c) noexcept {
  case_ = &c;
  next_step_ = 0;
  k_ = 0;
  result_ = {};
  result_.hash = 0xcbf29ce484222325ULL;
  drive_.set_position_m(c.initial_position_m);
  drive_.power_on();
  protocol::NodeConfig nc;
  nc.axis = firmware::axis::shipped_params();
  if (node_.configure(nc) != protocol::ErrorCode::none) return false;
  host_step();  // frames for tick 0
  return true;
}

void CanLoop::tick(Probe probe, TickSplit* split) noexcept {
  if (probe == nullptr || split == nullptr) {
    runner_.tick();
  } else {
    const std::uint32_t t0 = probe();
    runner_.drive_frames_in();
    const std::uint32_t t1 = probe();
    runner_.node_tick();
    const std::uint32_t t2 = probe();
    runner_.sync_out();
    const std::uint32_t t3 = probe();
    *split = {t0 - t1, t1 - t2, t2 - t3};
  }
  const auto& t = node_.axis().telemetry();
  fnv(result_.hash, &t.position_counts, sizeof t.position_counts);
  std::uint32_t bits = 0;
  std::memcpy(&bits, &t.law.u_c, sizeof bits);
  fnv(result_.hash, &bits, sizeof bits);
  if (result_.boot_ticks == 0 && master_.boot_phase() == hal::cia402::BootPhase::operational) {
    result_.boot_ticks = k_ + 1;
  }
}

void CanLoop::drive() noexcept {
  // SYNC (its plant advances a period, it samples and sends its TPDO), the RPDO, SDOs. Before SYNCs flow its clock
  // runs by a period per tick, for its heartbeat.
  const std::uint64_t syncs = drive_.counters().syncs;
  drive_.poll(64);
  if (drive_.counters().syncs == syncs) drive_.elapse_us(1000);
}

bool CanLoop::host() noexcept {
  drain_host();
  k_++;
  const auto& t = node_.axis().telemetry();
  result_.ticks = k_;
  result_.final_counts = t.position_counts;
  result_.state = static_cast<std::uint8_t>(node_.axis().state());
  result_.fault = static_cast<std::uint8_t>(node_.axis().fault());
  if (k_ >= case_->ticks) return false;
  host_step();
  const std::uint32_t t0 = service_probe_ != nullptr ? service_probe_() : 0U;
  service_frames_ = runner_.service();
  service_counts_ = service_probe_ != nullptr ? t0 - service_probe_() : 0U;
  return true;
}

sim_hal::emu::Line CanLoop::summary() const noexcept {
  sim_hal::emu::Line l;
  const CanLoopResult& r = result_;
  l.str("case ").str(case_ != nullptr ? case_->name : "?").str(" numeric=float ticks=").num(r.ticks);
  l.str(" final=").num(r.final_counts).str(" boot_ticks=").num(r.boot_ticks).str(" replies=").num(r.replies);
  l.str(" errors=").num(r.errors).str(" state=").num(r.state).str(" fault=").num(r.fault);
  l.str(" hash=").hex64(r.hash);
  return l.end();
}

void CanLoop::host_step() noexcept {
  while (next_step_ < case_->steps && case_->script[next_step_].tick <= k_) {
    const ScriptStep& s = case_->script[next_step_++];
    hal::CanFrame f;
    switch (s.kind) {
      case Kind::enable: f = protocol::encode_simple(kNode, protocol::Command::enable); break;
      case Kind::disable: f = protocol::encode_simple(kNode, protocol::Command::disable); break;
      case Kind::heartbeat: f = protocol::encode_simple(kNode, protocol::Command::host_heartbeat); break;
      case Kind::move: f = protocol::encode_move(kNode, s.value); break;
      case Kind::set_fo_pos:
        f = protocol::encode_set_param(kNode, protocol::ParamId::fo_pos,
                                       protocol::ParamValue::of_float(static_cast<float>(s.value) * 1e-3F));
        break;
    }
    (void)host_port().send(f);
  }
}

void CanLoop::drain_host() noexcept {
  hal::CanFrame f;
  while (host_port().receive(f) == hal::CanStatus::ok) {
    result_.replies++;
    if (protocol::decode_reply(f).kind == protocol::Reply::Kind::error) result_.errors++;
  }
}

}  // namespace axis_image
