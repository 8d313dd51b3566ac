#include "sim_hal/emu_cases.hpp"

#include <cstring>

#include "firmware/axis/shipped.hpp"

namespace sim_hal::emu {
namespace {

using firmware::control::CompensatorKind;
constexpr CompensatorKind kNone = CompensatorKind::none;
constexpr CompensatorKind kConv = CompensatorKind::conventional;
constexpr CompensatorKind kKubo = CompensatorKind::kubo;
constexpr CompensatorKind kProp = CompensatorKind::proposed;
constexpr CompensatorKind kPs = CompensatorKind::proposed_sampled;

// The paper's cases as tools/axis_sim/paper_cases.cpp builds them (Table 2: J = 2 kg, fs/fc = 13/10 N, a 1 mm step
// read by a 1 um encoder), then steps of other lengths and signs, other friction and inertia. 1.2 s each: the
// responses settle within about 0.5 s, and the whole list stays within seconds of emulation.
constexpr std::uint32_t kT = 1200;
constexpr Case kCases[] = {
    {"exact", kNone, true, 0, 0, 0, 13, 10, 13, 10, 2, 1000, kT, false},
    {"over", kConv, false, 14, 0, 0, 13, 10, 13, 10, 2, 1000, kT, false},
    {"over_kubo", kKubo, false, 14, 0, 0, 13, 10, 13, 10, 2, 1000, kT, false},
    {"under", kConv, false, 9, 0, 0, 13, 10, 13, 10, 2, 1000, kT, false},
    {"under_kubo", kKubo, false, 9, 0, 0, 13, 10, 13, 10, 2, 1000, kT, false},
    {"proposed", kProp, false, 0, 19.5F, 5, 13, 10, 13, 10, 2, 1000, kT, false},
    {"proposed_sampled", kPs, false, 0, 0, 0, 13, 10, 13, 10, 2, 1000, kT, false},
    {"ps_step_p20", kPs, false, 0, 0, 0, 13, 10, 13, 10, 2, 20, kT, false},
    {"ps_step_p200", kPs, false, 0, 0, 0, 13, 10, 13, 10, 2, 200, kT, false},
    {"ps_step_m3000", kPs, false, 0, 0, 0, 13, 10, 13, 10, 2, -3000, kT, false},
    {"ps_f15.5_7", kPs, false, 0, 0, 0, 15.5, 7, 15.5, 7, 2, 1000, kT, false},
    {"ps_f11_10", kPs, false, 0, 0, 0, 11, 10, 11, 10, 2, 1000, kT, false},
    {"ps_asym_m1000", kPs, false, 0, 0, 0, 13, 10, 15.5, 7, 2, -1000, kT, false},
    {"ps_J1", kPs, false, 0, 0, 0, 13, 10, 13, 10, 1, 1000, kT, false},
    {"ps_J4", kPs, false, 0, 0, 0, 13, 10, 13, 10, 4, 1000, kT, false},
    {"proposed_J4", kProp, false, 0, 19.5F, 5, 13, 10, 13, 10, 4, 1000, kT, false},
    {"ps_float", kPs, false, 0, 0, 0, 13, 10, 13, 10, 2, 1000, kT, true},
    {"proposed_float_m500", kProp, false, 0, 19.5F, 5, 13, 10, 13, 10, 2, -500, kT, true},
};

constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
constexpr std::uint64_t kFnvPrime = 0x100000001b3ULL;

std::uint64_t fnv1a(std::uint64_t h, std::uint32_t word) noexcept {
  for (int i = 0; i < 4; ++i) {  // little-endian bytes, the same on both ends whatever the host's order
    h ^= (word >> (8 * i)) & 0xFFU;
    h *= kFnvPrime;
  }
  return h;
}

firmware::axis::AxisParams params_of(const Case& c) noexcept {
  auto p = firmware::axis::shipped_params(c.kind);
  auto& k = p.compensator;
  if (c.f_hat_N > 0.0F) k.conventional_f_pos = k.conventional_f_neg = c.f_hat_N;
  if (c.fo_N > 0.0F) k.fo_pos = k.fo_neg = c.fo_N;
  if (c.fu_N > 0.0F) k.fu_pos = k.fu_neg = c.fu_N;
  p.plant.J_kg = static_cast<float>(c.J_kg);
  return p;
}

}  // namespace

std::size_t case_count() noexcept { return sizeof kCases / sizeof kCases[0]; }
const Case& case_at(std::size_t i) noexcept { return kCases[i]; }

Line& Line::str(const char* s) noexcept {
  while (*s != '\0' && n_ + 1 < sizeof buf_) buf_[n_++] = *s++;
  buf_[n_] = '\0';
  return *this;
}

Line& Line::num(std::int64_t v) noexcept {
  char d[24];
  int i = 0;
  const bool neg = v < 0;
  // 32-bit digits where the value fits, so the image's formatting needs no 64-bit division.
  auto u = static_cast<std::uint32_t>(neg ? -v : v);
  do {
    d[i++] = static_cast<char>('0' + u % 10U);
    u /= 10U;
  } while (u != 0U);
  if (neg) d[i++] = '-';
  char out[24];
  for (int j = 0; j < i; ++j) out[j] = d[i - 1 - j];
  out[i] = '\0';
  return str(out);
}

Line& Line::hex64(std::uint64_t v) noexcept {
  char out[17];
  for (int i = 0; i < 16; ++i) out[i] = "0123456789abcdef"[(v >> (60 - 4 * i)) & 0xFU];
  out[16] = '\0';
  return str(out);
}

Line& Line::fixed1(double v) noexcept {
  const auto tenths = static_cast<std::int64_t>(v * 10.0 + 0.5);
  num(tenths / 10);
  char frac[3] = {'.', static_cast<char>('0' + tenths % 10), '\0'};
  return str(frac);
}

hal::Feedback ProbedDrive::read_feedback() noexcept {
  if (probe_ == nullptr) return inner_.read_feedback();
  const std::uint32_t t0 = probe_();
  const hal::Feedback f = inner_.read_feedback();
  counts_ += t0 - probe_();
  return f;
}

void ProbedDrive::command_torque(float command) noexcept {
  if (probe_ == nullptr) return inner_.command_torque(command);
  const std::uint32_t t0 = probe_();
  inner_.command_torque(command);
  counts_ += t0 - probe_();
}

bool Runner::start(const Case& c, bool image_fixed, Probe probe) noexcept {
  case_ = &c;
  fixed_ = image_fixed && !c.force_float;
  k_ = 0;
  final_ = 0;
  overshoot_ = 0;
  last_outside_ = -1;
  hash_ = kFnvOffset;
  axis_float_.reset();
  axis_fixed_.reset();
  probed_.reset();
  drive_.reset();
  plant_.reset();

  PlantParams pp;
  pp.J_kg = c.J_kg;
  pp.friction.fs_pos_N = c.fs_pos_N;
  pp.friction.fc_pos_N = c.fc_pos_N;
  pp.friction.fs_neg_N = c.fs_neg_N;
  pp.friction.fc_neg_N = c.fc_neg_N;
  pp.friction_enabled = !c.exact;
  pp.max_step_s = kMaxStep_s;
  plant_.emplace(pp);
  SimDriveParams dp;  // 1 um encoder, 100 N, no delay: as axis-sim's defaults
  drive_.emplace(*plant_, dp);
  probed_.emplace(*drive_, probe);

  const auto p = params_of(c);
  dt_s_ = 1.0 / static_cast<double>(p.control_rate_hz);
  const auto target = c.step_counts;
  firmware::axis::ParamError e = firmware::axis::ParamError::ok;
  if (fixed_) {
    auto& a = axis_fixed_.emplace(*probed_);
    e = a.configure(p);
    a.enable();
    a.set_target_counts(target);
  } else {
    auto& a = axis_float_.emplace(*probed_);
    e = a.configure(p);
    a.enable();
    a.set_target_counts(target);
  }
  refused_ = e != firmware::axis::ParamError::ok;
  return !refused_;
}

void Runner::tick() noexcept {
  if (refused_) return;
  if (fixed_) {
    axis_fixed_->tick();
  } else {
    axis_float_->tick();
  }
}

bool Runner::after_tick() noexcept {
  if (refused_) return false;
  const auto& t = fixed_ ? axis_fixed_->telemetry() : axis_float_->telemetry();
  const std::int32_t pos = t.position_counts;
  std::uint32_t u_bits = 0;
  static_assert(sizeof u_bits == sizeof t.law.u_c);
  std::memcpy(&u_bits, &t.law.u_c, sizeof u_bits);
  hash_ = fnv1a(fnv1a(hash_, static_cast<std::uint32_t>(pos)), u_bits);
  const std::int32_t target = case_->step_counts;
  const std::int32_t past = target >= 0 ? pos - target : target - pos;  // in the step's direction
  if (past > overshoot_) overshoot_ = past;
  if (pos - target > 1 || target - pos > 1) last_outside_ = k_;
  final_ = pos;
  ++k_;
  drive_->advance(dt_s_);
  return k_ < case_->ticks;
}

Line Runner::summary() const noexcept {
  Line l;
  l.str("case ").str(case_->name).str(" numeric=").str(fixed_ ? "fixed" : "float");
  if (refused_) return l.str(" refused").end();
  // settle: the first tick from which the position stays within one count of the target; -1 if it is outside at
  // the last tick.
  const std::int64_t settle = last_outside_ + 1 >= static_cast<std::int64_t>(k_) ? -1 : last_outside_ + 1;
  l.str(" ticks=").num(k_).str(" final=").num(final_).str(" overshoot=").num(overshoot_).str(" settle=").num(settle);
  return l.str(" hash=").hex64(hash_).end();
}

}  // namespace sim_hal::emu
