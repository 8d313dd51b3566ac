// The simulated CiA 402 drive node (sim_hal/cia402_drive_node.hpp).
//
// Object dictionary (expedited SDO; every value at most 4 bytes). ro = read-only, T/R = mappable into TPDOs/RPDOs.
//   0x1000 00 u32 ro   device type (0x00020192: CiA 402 servo drive)
//   0x1001 00 u8  ro T error register (bit 0 generic; 1 current 0x2xxx, 2 voltage 0x3xxx, 3 temperature 0x4xxx,
//                      4 communication 0x8xxx)
//   0x1006 00 u32 rw   communication cycle period, us (0: off): with it set, more than two periods without a SYNC
//                      in operation enabled faults the drive (0x8100), its own reaction to a lost master
//   0x1017 00 u16 rw   producer heartbeat time, ms (0: off)
//   0x1018 00 u8  ro 4; 01..04 u32 ro vendor id, product code, revision, serial number
//   0x1400..0x1403 RPDO communication: 00 u8 ro (2), 01 u32 COB-ID (bit 31: disabled), 02 u8 transmission type
//                      (0..240 synchronous: acts at the next SYNC; 254, 255 at once)
//   0x1600..0x1603 RPDO mapping: 00 u8 count (0..8), 01..08 u32 entries
//   0x1800..0x1803 TPDO communication: 00 u8 ro (5), 01 u32 COB-ID, 02 u8 type (0 acyclic synchronous: at a SYNC
//                      when the content changed; 1..240 every type-th SYNC; 254, 255 on change of the content, and
//                      every event timer), 03 u16 inhibit time (100 us), 05 u16 event timer (ms); sub 04 does not
//                      exist
//   0x1A00..0x1A03 TPDO mapping, as 0x16xx
//   0x603F 00 u16 ro T error code            0x6040 00 u16 rw R controlword       0x6041 00 u16 ro T statusword
//   0x605A 00 i16 rw   quick stop option (0..8) 0x6060 00 i8 rw R modes of operation (10 only)
//   0x6061 00 i8  ro T modes of operation display
//   0x6064 00 i32 ro T position actual value (increments)  0x606C 00 i32 ro T velocity actual value (increments/s)
//   0x6071 00 i16 rw R target torque (per mille of 0x6076)  0x6072 00 u16 rw R max torque (per mille)
//   0x6076 00 u32 rw   motor rated torque (mN for this linear axis)   0x6077 00 i16 ro T torque actual value
//   0x607E 00 u8  rw   polarity (bit 7 position and torque, bit 6 velocity; other bits: value range)
//   0x6502 00 u32 ro   supported drive modes
// Abort codes: segmented/block or an unknown command specifier 0x05040001; unknown object 0x06020000; unknown
// subindex 0x06090011; write to a read-only object 0x06010002; wrong size 0x06070010; value out of range 0x06090030
// (also a COB-ID change of a valid PDO, 29-bit COB-IDs, reserved transmission types); a mapping parameter written while
// its PDO is valid, or an entry written while the count is not 0: 0x08000022; an object that cannot be mapped (not in
// the dictionary, not mappable in that direction, or a length other than the object's) 0x06040041; more than 64 bits
// 0x06040042.
#include "sim_hal/cia402_drive_node.hpp"

#include <algorithm>
#include <cmath>

#include "sim_hal/sim_drive.hpp"

namespace sim_hal {
namespace {

namespace co = hal::canopen;
namespace ab = hal::canopen::abort_code;
namespace ds = hal::cia402;

constexpr std::uint32_t kCobIdMask = 0x7FFU;
constexpr std::uint32_t kCobIdExtended = 1U << 29;
constexpr std::uint32_t kCobIdNoRtr = 1U << 30;
constexpr double kQuickStopSubstepS = 20e-6;

// CiA 301's restricted CAN-IDs (NMT, TIME's range, SDO, NMT error control, LSS...): no PDO may use one. A TPDO on
// 0x580 + n was accepted and then answered SDO requests' id with PDO data (found by tests/fuzz/fuzz_drive_node).
constexpr bool restricted_cob_id(std::uint32_t id) noexcept {
  return id <= 0x07FU || (id >= 0x101U && id <= 0x180U) || (id >= 0x581U && id <= 0x5FFU) ||
         (id >= 0x601U && id <= 0x67FU) || (id >= 0x6E0U && id <= 0x6FFU) || id >= 0x701U;
}

constexpr std::uint32_t size_mask(std::uint8_t size) noexcept {
  return size >= 4 ? 0xFFFFFFFFU : (1U << (8U * size)) - 1U;
}

bool valid_pdo(std::uint32_t cob_id) noexcept { return (cob_id & co::kCobIdInvalid) == 0; }

std::uint8_t error_register_for(std::uint16_t code) noexcept {
  std::uint8_t r = 0x01;
  switch (code >> 12) {
    case 0x2: r |= 0x02; break;
    case 0x3: r |= 0x04; break;
    case 0x4: r |= 0x08; break;
    case 0x8: r |= 0x10; break;
    default: break;
  }
  return r;
}

std::int32_t negate_saturated(std::int32_t v) noexcept { return v == INT32_MIN ? INT32_MAX : -v; }

std::uint8_t mapped_bytes(const std::array<std::uint32_t, co::kMaxMappedObjects>& map, std::uint8_t count) noexcept {
  unsigned bits = 0;
  for (std::uint8_t i = 0; i < count && i < co::kMaxMappedObjects; ++i) bits += co::decode_mapping(map[i]).bits;
  return static_cast<std::uint8_t>(bits / 8U);
}

}  // namespace

const char* to_string(ModeRefusal m) noexcept {
  switch (m) {
    case ModeRefusal::none: return "none";
    case ModeRefusal::readback: return "readback";
    case ModeRefusal::abort: return "abort";
  }
  return "unknown";
}

Cia402DriveNode::Cia402DriveNode(hal::CanBus& bus, const Cia402DriveConfig& config) noexcept
    : bus_(bus),
      config_(config),
      plant_(config.plant),
      model_(is_plain_rigid(config.plant_model) ? nullptr : make_axis_plant(config.plant, config.plant_model)) {
  if (!co::valid_node(config_.node_id)) config_.node_id = 1;
  if (config_.period_us == 0) config_.period_us = 1000;
  if (config_.max_sync_gap_periods == 0) config_.max_sync_gap_periods = 1;
  if (!(config_.metres_per_count > 0.0)) config_.metres_per_count = 1e-6;
  if (config_.serial == 0) config_.serial = config_.node_id;
  reset_communication_objects();
  reset_application_objects();
  plant_reset(config_.initial_position_m);
}

// ---- Power, NMT -------------------------------------------------------------------------------------------------

void Cia402DriveNode::power_on() noexcept {
  powered_ = true;
  reset_communication_objects();
  reset_application_objects();
  plant_reset(config_.initial_position_m);
  now_us_ = 0;
  last_sync_us_ = 0;
  synced_once_ = false;
  sync_since_elapse_ = false;
  last_sync_ = SyncSample{};
  boot();
}

void Cia402DriveNode::set_position_m(double x_m) noexcept {
  config_.initial_position_m = x_m;
  plant_reset(x_m);
}

void Cia402DriveNode::reset_communication_objects() noexcept {
  sync_period_us_ = 0;  // 0x1006: SYNCs not watched until the master sets the period
  sync_watch_us_ = now_us_;
  heartbeat_ms_ = config_.heartbeat_ms;
  heartbeat_elapsed_us_ = 0;
  const std::uint32_t n = config_.node_id;
  for (int k = 0; k < kPdoCount; ++k) {
    rpdo_[k] = Pdo{};
    tpdo_[k] = Pdo{};
    rpdo_[k].cob_id = co::rpdo_id(k + 1, static_cast<std::uint8_t>(n)) | co::kCobIdInvalid;
    tpdo_[k].cob_id = co::tpdo_id(k + 1, static_cast<std::uint8_t>(n)) | co::kCobIdInvalid | kCobIdNoRtr;
  }
  // RPDO1: controlword only, valid, asynchronous.
  rpdo_[0].cob_id &= ~co::kCobIdInvalid;
  rpdo_[0].count = 1;
  rpdo_[0].map[0] = co::encode_mapping({ds::kControlword, 0, 16});
  // RPDO2: controlword + modes of operation, disabled.
  rpdo_[1].count = 2;
  rpdo_[1].map[0] = co::encode_mapping({ds::kControlword, 0, 16});
  rpdo_[1].map[1] = co::encode_mapping({ds::kModesOfOperation, 0, 8});
  // TPDO1: statusword only, valid, on change.
  tpdo_[0].cob_id &= ~co::kCobIdInvalid;
  tpdo_[0].count = 1;
  tpdo_[0].map[0] = co::encode_mapping({ds::kStatusword, 0, 16});
  // TPDO2: statusword + position, valid, every SYNC.
  tpdo_[1].cob_id &= ~co::kCobIdInvalid;
  tpdo_[1].type = 1;
  tpdo_[1].count = 2;
  tpdo_[1].map[0] = co::encode_mapping({ds::kStatusword, 0, 16});
  tpdo_[1].map[1] = co::encode_mapping({ds::kPositionActualValue, 0, 32});
  // TPDO3: velocity, disabled. TPDO4: nothing, disabled.
  tpdo_[2].count = 1;
  tpdo_[2].map[0] = co::encode_mapping({ds::kVelocityActualValue, 0, 32});
  delayed_count_ = 0;
  delayed_head_ = 0;
}

void Cia402DriveNode::reset_application_objects() noexcept {
  state_ = ds::State::switch_on_disabled;  // transitions 0 and 1 at once
  controlword_ = 0;
  last_bit7_ = false;
  target_torque_ = 0;
  max_torque_ = config_.max_torque_permille;
  rated_torque_ = config_.rated_torque_mN;
  polarity_ = config_.polarity;
  quick_stop_option_ = config_.quick_stop_option;
  mode_ = 0;
  mode_display_ = 0;
  error_code_ = 0;
  error_register_ = 0;
  torque_actual_ = 0;
  internal_limit_ = false;
  quick_stop_direction_ = 0;
}

void Cia402DriveNode::boot() noexcept {
  if (nmt_ == co::NmtState::operational) target_torque_ = 0;
  send(co::encode_heartbeat(config_.node_id, co::NmtState::boot_up), counters_.tx_bootup);
  nmt_ = co::NmtState::pre_operational;
  heartbeat_elapsed_us_ = 0;
}

void Cia402DriveNode::handle_nmt(co::NmtCommand c) noexcept {
  const bool was_operational = nmt_ == co::NmtState::operational;
  switch (c) {
    case co::NmtCommand::start:
      if (!was_operational) {
        for (auto& t : tpdo_) {
          t.sync_counter = 0;
          t.sent_once = false;
        }
        for (auto& r : rpdo_) r.pending = false;
      }
      nmt_ = co::NmtState::operational;
      return;
    case co::NmtCommand::stop: nmt_ = co::NmtState::stopped; break;
    case co::NmtCommand::enter_pre_operational: nmt_ = co::NmtState::pre_operational; break;
    case co::NmtCommand::reset_node:
      reset_application_objects();
      reset_communication_objects();
      boot();
      return;
    case co::NmtCommand::reset_communication:
      reset_communication_objects();
      boot();
      return;
  }
  // Leaving operational: the RPDOs stop, so a torque received by them is not kept; and the PDOs stop, so TPDOs held
  // by an injected delay are dropped (a stopped node sent them at its next SYNC: found by tests/fuzz/fuzz_drive_node).
  if (was_operational) {
    target_torque_ = 0;
    delayed_count_ = 0;
  }
}

// ---- Frames -----------------------------------------------------------------------------------------------------

int Cia402DriveNode::poll(int max_frames) noexcept {
  int n = 0;
  hal::CanFrame f;
  while (n < max_frames && bus_.receive(f) == hal::CanStatus::ok) {
    handle(f);
    ++n;
  }
  return n;
}

void Cia402DriveNode::handle(const hal::CanFrame& f) noexcept {
  if (!powered_) return;
  if ((f.flags & (hal::CanFrame::kExtended | hal::CanFrame::kRemote | hal::CanFrame::kFd)) != 0) {
    counters_.rx_ignored++;
    return;
  }
  co::NmtCommand cmd{};
  std::uint8_t target = 0;
  if (f.id == co::kNmtId) {
    if (co::decode_nmt(f, cmd, target) && (target == 0 || target == config_.node_id)) {
      counters_.rx_nmt++;
      handle_nmt(cmd);
    } else {
      counters_.rx_ignored++;
    }
    service_event_tpdos();
    return;
  }
  if (co::is_sync(f)) {
    on_sync();
    return;
  }
  if (nmt_ == co::NmtState::stopped) {
    counters_.rx_ignored++;
    return;
  }
  if (f.id == co::sdo_request_id(config_.node_id)) {
    handle_sdo(f);
    service_event_tpdos();
    return;
  }
  for (int k = 0; k < kPdoCount; ++k) {
    if (valid_pdo(rpdo_[k].cob_id) && f.id == (rpdo_[k].cob_id & kCobIdMask)) {
      handle_rpdo(k, f);
      service_event_tpdos();
      return;
    }
  }
  counters_.rx_ignored++;
}

void Cia402DriveNode::elapse_us(std::uint32_t us) noexcept {
  if (!powered_) return;
  // Lock-step: SYNCs are the time base; caller time counts only while they do not flow.
  const bool ignore = config_.time_base == TimeBase::sync_count && sync_since_elapse_;
  sync_since_elapse_ = false;
  if (!ignore) advance_time(us);
  service_event_tpdos();
}

void Cia402DriveNode::advance_time(std::uint64_t us) noexcept {
  now_us_ += us;
  // SYNC watch (0x1006 set): more than two periods without a SYNC while applying torque is a lost master. The
  // drive's own fault reaction takes the torque off (EMCY 0x8100, communication), as a real drive's would.
  if (config_.watch_sync && sync_period_us_ > 0 && state_ == ds::State::operation_enabled &&
      now_us_ - sync_watch_us_ > 2ULL * sync_period_us_) {
    enter_fault(kSyncLostErrorCode);
  }
  if (heartbeat_ms_ > 0) {
    const std::uint64_t period = static_cast<std::uint64_t>(heartbeat_ms_) * 1000U;
    heartbeat_elapsed_us_ += us;
    if (heartbeat_elapsed_us_ >= period) {
      if (heartbeat_enabled_) send(co::encode_heartbeat(config_.node_id, nmt_), counters_.tx_heartbeat);
      heartbeat_elapsed_us_ -= period;
      if (heartbeat_elapsed_us_ >= period) heartbeat_elapsed_us_ = 0;  // long gap: one heartbeat, not a burst
    }
  }
  release_delayed();
}

void Cia402DriveNode::send(const hal::CanFrame& f, std::uint32_t& counter) noexcept {
  if (bus_.send(f) == hal::CanStatus::ok) {
    counter++;
  } else {
    counters_.tx_failed++;
  }
}

void Cia402DriveNode::send_emcy(std::uint16_t code) noexcept {
  if (nmt_ == co::NmtState::stopped) return;
  co::Emcy e;
  e.error_code = code;
  e.error_register = error_register_;
  send(co::encode_emcy(config_.node_id, e), counters_.tx_emcy);
}

// ---- SYNC -------------------------------------------------------------------------------------------------------

void Cia402DriveNode::on_sync() noexcept {
  counters_.rx_sync++;
  counters_.syncs++;
  sync_since_elapse_ = true;
  const double period_s = static_cast<double>(config_.period_us) * 1e-6;
  double dt_s = period_s;
  if (config_.time_base == TimeBase::sync_count) {
    advance_time(config_.period_us);  // also releases TPDOs held until this SYNC
  } else {
    if (synced_once_) {
      const double gap = static_cast<double>(now_us_ - last_sync_us_) * 1e-6;
      dt_s = std::clamp(gap, 0.0, period_s * static_cast<double>(config_.max_sync_gap_periods));
    }
    last_sync_us_ = now_us_;
    release_delayed();
  }
  synced_once_ = true;
  sync_watch_us_ = now_us_;
  const bool operational = nmt_ == co::NmtState::operational;

  // (a) synchronous RPDOs received since the previous SYNC take effect.
  if (operational) {
    applying_sync_ = true;
    for (auto& r : rpdo_) {
      if (r.pending && valid_pdo(r.cob_id) && r.type <= 240) unpack_rpdo(r, r.pending_data.data());
      r.pending = false;
    }
    applying_sync_ = false;
  }
  // (b) the state machine steps with the controlword.
  step_state(controlword_);
  // (c) sample and send the synchronous TPDOs due at this SYNC.
  last_sync_.index = counters_.syncs;
  last_sync_.position_counts = position_counts();
  last_sync_.velocity_counts_per_s = velocity_counts_per_s();
  last_sync_.statusword = statusword();
  if (operational) {
    for (int k = 0; k < kPdoCount; ++k) {
      Pdo& t = tpdo_[k];
      if (!valid_pdo(t.cob_id) || t.type > 240) continue;
      if (t.type == 0) {
        hal::CanFrame f;
        if (pack_tpdo(t, f) && (!t.sent_once || f.len != t.last_len ||
                                !std::equal(f.data.begin(), f.data.begin() + f.len, t.last_data.begin()))) {
          send_tpdo(k);
        }
        continue;
      }
      if (++t.sync_counter >= t.type) {
        t.sync_counter = 0;
        send_tpdo(k);
      }
    }
  }
  // (d) the plant over the coming period.
  advance_plant(dt_s);
  last_sync_.applied_force_N = applied_force_N_;
  service_event_tpdos();
}

void Cia402DriveNode::step_state(std::uint16_t cw) noexcept {
  const bool bit7 = (cw & 0x80U) != 0;
  const bool edge = bit7 && !last_bit7_;
  last_bit7_ = bit7;
  const ds::State before = state_;
  ds::State next = ds::next_state(before, ds::decode_command(cw), edge);
  if (before == ds::State::fault && next != ds::State::fault) {
    error_code_ = 0;
    error_register_ = 0;
    send_emcy(0x0000);  // error reset
  }
  if (next == ds::State::quick_stop_active && before != ds::State::quick_stop_active) {
    const double v = model_ ? model_->motor().v_mps : plant_.state().v_mps;  // the drive brakes on its motor
    quick_stop_direction_ = v > 0.0 ? 1 : (v < 0.0 ? -1 : 0);
    if (quick_stop_option_ == 0) next = ds::State::switch_on_disabled;  // coast: power stage off at once
  }
  state_ = next;
}

void Cia402DriveNode::raise_fault(std::uint16_t error_code) noexcept { enter_fault(error_code); }

void Cia402DriveNode::enter_fault(std::uint16_t code) noexcept {
  state_ = ds::State::fault;  // the fault reaction (power stage off) takes no time here
  error_code_ = code;
  error_register_ = error_register_for(code);
  torque_actual_ = 0;
  internal_limit_ = false;
  send_emcy(code);
  service_event_tpdos();
}

void Cia402DriveNode::advance_plant(double dt_s) noexcept {
  const double kt = config_.plant.Kt;
  auto command = [kt](double force_N) { return kt != 0.0 ? force_N / kt : 0.0; };
  const double sign = (polarity_ & ds::kPolarityPosition) != 0 ? -1.0 : 1.0;
  const int limit = std::min<int>(max_torque_, 32767);
  applied_force_N_ = 0.0;
  torque_actual_ = 0;
  internal_limit_ = false;
  if (state_ == ds::State::operation_enabled && mode_display_ == ds::kModeCyclicSynchronousTorque) {
    int t = target_torque_;
    if (t > limit || t < -limit) {
      t = std::clamp(t, -limit, limit);
      internal_limit_ = true;
    }
    torque_actual_ = static_cast<std::int16_t>(t);
    applied_force_N_ = sign * static_cast<double>(ds::permille_to_force_N(torque_actual_, rated_torque_));
    if (dt_s > 0.0) plant_advance(command(applied_force_N_), dt_s);
    return;
  }
  if (state_ == ds::State::quick_stop_active) {
    const double fmax = static_cast<double>(ds::permille_to_force_N(static_cast<std::int16_t>(limit), rated_torque_));
    const double j = model_ ? model_->total_mass_kg() : config_.plant.J_kg;
    const int steps = std::clamp(static_cast<int>(std::ceil(dt_s / kQuickStopSubstepS - 1e-9)), 1, 100000);
    const double h = dt_s / steps;
    double impulse = 0.0;
    for (int i = 0; i < steps && dt_s > 0.0; ++i) {
      const double v = model_ ? model_->motor().v_mps : plant_.state().v_mps;
      double f = 0.0;
      if (v * quick_stop_direction_ > 0.0) {
        // Full braking force while it cannot stop the motion within this sub-step; near rest a force below the
        // break-away force, so that the motion ends stuck instead of reversing.
        const double friction = model_ ? model_->sliding_friction_N(quick_stop_direction_, std::abs(v))
                                       : plant_.sliding_friction_N(quick_stop_direction_, std::abs(v));
        const double breakaway =
            model_ ? model_->breakaway_N(-quick_stop_direction_) : plant_.breakaway_N(-quick_stop_direction_);
        f = (fmax + friction) * h / j < std::abs(v) ? fmax : std::min(fmax, 0.9 * breakaway);
        f *= -quick_stop_direction_;
      }
      plant_advance(command(f), h);
      impulse += f * h;
    }
    applied_force_N_ = dt_s > 0.0 ? impulse / dt_s : 0.0;
    const double permille = rated_torque_ > 0 ? sign * applied_force_N_ * 1e6 / rated_torque_ : 0.0;
    torque_actual_ = static_cast<std::int16_t>(std::clamp(std::round(permille), -32767.0, 32767.0));
    const bool at_rest = model_ ? model_->at_rest() : plant_.state().motion == Motion::stuck;
    if (at_rest && quick_stop_option_ >= 1 && quick_stop_option_ <= 4) {
      state_ = ds::State::switch_on_disabled;
    }
    return;
  }
  if (dt_s > 0.0) plant_advance(0.0, dt_s);
}

void Cia402DriveNode::plant_advance(double command, double dt_s) noexcept {
  if (model_) {
    model_->advance(command, dt_s);
  } else {
    plant_.advance(command, dt_s);
  }
}

void Cia402DriveNode::plant_reset(double x_m) noexcept {
  plant_.reset(x_m);
  if (model_) model_->reset(x_m);
}

// ---- PDOs -------------------------------------------------------------------------------------------------------

bool Cia402DriveNode::pack_tpdo(const Pdo& p, hal::CanFrame& f) const noexcept {
  f = hal::CanFrame{};
  f.id = p.cob_id & kCobIdMask;
  std::size_t offset = 0;
  for (std::uint8_t i = 0; i < p.count && i < co::kMaxMappedObjects; ++i) {
    const co::MappingEntry e = co::decode_mapping(p.map[i]);
    const std::size_t bytes = e.bits / 8U;
    std::uint32_t value = 0;
    if (read(e.index, e.subindex, value) != 0 || offset + bytes > 8) return false;
    co::put_le(f, offset, bytes, value);
    offset += bytes;
  }
  f.len = static_cast<std::uint8_t>(offset);
  return true;
}

void Cia402DriveNode::send_tpdo(int k) noexcept {
  Pdo& t = tpdo_[k];
  hal::CanFrame f;
  if (!pack_tpdo(t, f)) return;
  t.sent_once = true;
  t.last_len = f.len;
  std::copy(f.data.begin(), f.data.begin() + 8, t.last_data.begin());
  t.last_send_us = now_us_;
  send_tpdo_frame(k, f);
}

void Cia402DriveNode::send_tpdo_frame(int k, const hal::CanFrame& f) noexcept {
  if (drop_all_ || drop_next_ > 0) {
    if (!drop_all_) drop_next_--;
    counters_.tpdo_dropped++;
    return;
  }
  if (delay_us_ > 0 || delay_syncs_ > 0) {
    // A TPDO has one transmit buffer: an event-driven frame still held is replaced by the newer one, so time passing
    // without SYNCs cannot pile them up into a burst (found by tests/fuzz/fuzz_drive_node: 25 TPDO1 at one SYNC).
    // Synchronous TPDOs keep one frame per SYNC of delay: that is the delay being modelled.
    const bool event = tpdo_[k].type >= 254;
    if (event) {
      for (std::size_t i = 0; i < delayed_count_; ++i) {
        Delayed& held = delayed_[(delayed_head_ + i) % kMaxDelayed];
        if (held.event && held.pdo == k) {
          held.frame = f;
          counters_.tpdo_dropped++;
          return;
        }
      }
    }
    if (delayed_count_ == kMaxDelayed) {  // full: the oldest is lost
      delayed_head_ = (delayed_head_ + 1) % kMaxDelayed;
      delayed_count_--;
      counters_.tpdo_dropped++;
    }
    Delayed& d = delayed_[(delayed_head_ + delayed_count_) % kMaxDelayed];
    d.frame = f;
    d.due_sync = counters_.syncs + delay_syncs_;
    d.due_us = now_us_ + delay_us_;
    d.pdo = k;
    d.event = event;
    delayed_count_++;
    counters_.tpdo_delayed++;
    return;
  }
  send(f, counters_.tx_tpdo);
}

void Cia402DriveNode::release_delayed() noexcept {
  while (delayed_count_ > 0) {
    const Delayed& d = delayed_[delayed_head_];
    if (d.due_sync > counters_.syncs || d.due_us > now_us_) return;  // in order: later ones are due later
    send(d.frame, counters_.tx_tpdo);
    delayed_head_ = (delayed_head_ + 1) % kMaxDelayed;
    delayed_count_--;
  }
}

void Cia402DriveNode::service_event_tpdos() noexcept {
  if (nmt_ != co::NmtState::operational) return;
  for (int k = 0; k < kPdoCount; ++k) {
    Pdo& t = tpdo_[k];
    if (!valid_pdo(t.cob_id) || t.type < 254) continue;
    const std::uint64_t since = now_us_ - t.last_send_us;
    if (t.sent_once && since < static_cast<std::uint64_t>(t.inhibit_100us) * 100U) continue;
    hal::CanFrame f;
    if (!pack_tpdo(t, f)) continue;
    const bool changed =
        !t.sent_once || f.len != t.last_len || !std::equal(f.data.begin(), f.data.begin() + f.len, t.last_data.begin());
    const bool timer = t.event_timer_ms > 0 && since >= static_cast<std::uint64_t>(t.event_timer_ms) * 1000U;
    if (changed || timer) send_tpdo(k);
  }
}

void Cia402DriveNode::handle_rpdo(int k, const hal::CanFrame& f) noexcept {
  if (nmt_ != co::NmtState::operational) {
    counters_.rx_ignored++;
    return;
  }
  counters_.rx_rpdo++;
  Pdo& r = rpdo_[k];
  if (f.len < mapped_bytes(r.map, r.count)) {
    counters_.rpdo_length_errors++;
    return;
  }
  if (r.type <= 240) {
    std::copy(f.data.begin(), f.data.begin() + 8, r.pending_data.begin());
    r.pending_len = f.len;
    r.pending = true;
    return;
  }
  unpack_rpdo(r, f.data.data());
}

void Cia402DriveNode::unpack_rpdo(const Pdo& p, const std::uint8_t* data) noexcept {
  hal::CanFrame f;
  std::copy(data, data + 8, f.data.begin());
  std::size_t offset = 0;
  for (std::uint8_t i = 0; i < p.count && i < co::kMaxMappedObjects; ++i) {
    const co::MappingEntry e = co::decode_mapping(p.map[i]);
    const std::size_t bytes = e.bits / 8U;
    if (offset + bytes > 8) return;
    (void)write(e.index, e.subindex, co::get_le(f, offset, bytes), 0, true);
    offset += bytes;
  }
}

// ---- Object dictionary ------------------------------------------------------------------------------------------

Cia402DriveNode::ObjectInfo Cia402DriveNode::info(std::uint16_t index, std::uint8_t sub) const noexcept {
  ObjectInfo o;
  auto single = [&](std::uint8_t size, bool writable, bool tx, bool rx) {
    o.index_exists = true;
    o.sub_exists = sub == 0;
    o.size = size;
    o.writable = writable;
    o.tx_mappable = tx;
    o.rx_mappable = rx;
  };
  if (index >= co::kRpdoCommunication && index < co::kRpdoCommunication + kPdoCount) {
    o.index_exists = true;
    o.sub_exists = sub <= 2;
    o.size = sub == 1 ? 4 : 1;
    o.writable = sub != 0;
    return o;
  }
  if (index >= co::kTpdoCommunication && index < co::kTpdoCommunication + kPdoCount) {
    o.index_exists = true;
    o.sub_exists = sub <= 3 || sub == 5;
    o.size = sub == 1 ? 4 : (sub == 3 || sub == 5 ? 2 : 1);
    o.writable = sub != 0;
    return o;
  }
  if ((index >= co::kRpdoMapping && index < co::kRpdoMapping + kPdoCount) ||
      (index >= co::kTpdoMapping && index < co::kTpdoMapping + kPdoCount)) {
    o.index_exists = true;
    o.sub_exists = sub <= co::kMaxMappedObjects;
    o.size = sub == 0 ? 1 : 4;
    o.writable = true;
    return o;
  }
  switch (index) {
    case 0x1000: single(4, false, false, false); break;
    case co::kErrorRegister: single(1, false, true, false); break;
    case co::kProducerHeartbeatTime: single(2, true, false, false); break;
    case co::kCommunicationCyclePeriod: single(4, true, false, false); break;
    case 0x1018:
      single(sub == 0 ? 1 : 4, false, false, false);
      o.sub_exists = sub <= 4;
      break;
    case ds::kErrorCode: single(2, false, true, false); break;
    case ds::kControlword: single(2, true, false, true); break;
    case ds::kStatusword: single(2, false, true, false); break;
    case ds::kQuickStopOptionCode: single(2, true, false, false); break;
    case ds::kModesOfOperation: single(1, true, false, true); break;
    case ds::kModesOfOperationDisplay: single(1, false, true, false); break;
    case ds::kPositionActualValue: single(4, false, true, false); break;
    case ds::kVelocityActualValue: single(4, false, true, false); break;
    case ds::kTargetTorque: single(2, true, false, true); break;
    case ds::kMaxTorque: single(2, true, false, true); break;
    case ds::kMotorRatedTorque: single(4, true, false, false); break;
    case ds::kTorqueActualValue: single(2, false, true, false); break;
    case ds::kPolarity: single(1, true, false, false); break;
    case ds::kSupportedDriveModes: single(4, false, false, false); break;
    default: break;
  }
  return o;
}

std::uint32_t Cia402DriveNode::read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value) const noexcept {
  const ObjectInfo o = info(index, sub);
  if (!o.index_exists) return ab::kNoObject;
  if (!o.sub_exists) return ab::kNoSubindex;
  const int k = index & 0xFF;
  if (index >= co::kRpdoCommunication && index < co::kRpdoCommunication + kPdoCount) {
    value = sub == 0 ? 2U : (sub == 1 ? rpdo_[k].cob_id : rpdo_[k].type);
    return 0;
  }
  if (index >= co::kTpdoCommunication && index < co::kTpdoCommunication + kPdoCount) {
    const Pdo& t = tpdo_[k];
    switch (sub) {
      case 0: value = 5; break;
      case 1: value = t.cob_id; break;
      case 2: value = t.type; break;
      case 3: value = t.inhibit_100us; break;
      default: value = t.event_timer_ms; break;
    }
    return 0;
  }
  if (index >= co::kRpdoMapping && index < co::kRpdoMapping + kPdoCount) {
    value = sub == 0 ? rpdo_[k].count : rpdo_[k].map[sub - 1U];
    return 0;
  }
  if (index >= co::kTpdoMapping && index < co::kTpdoMapping + kPdoCount) {
    value = sub == 0 ? tpdo_[k].count : tpdo_[k].map[sub - 1U];
    return 0;
  }
  auto s16 = [](std::int32_t v) { return static_cast<std::uint32_t>(v) & 0xFFFFU; };
  auto s8 = [](std::int32_t v) { return static_cast<std::uint32_t>(v) & 0xFFU; };
  switch (index) {
    case 0x1000: value = config_.device_type; break;
    case co::kErrorRegister: value = error_register_; break;
    case co::kProducerHeartbeatTime: value = heartbeat_ms_; break;
    case co::kCommunicationCyclePeriod: value = sync_period_us_; break;
    case 0x1018:
      switch (sub) {
        case 0: value = 4; break;
        case 1: value = config_.vendor_id; break;
        case 2: value = config_.product_code; break;
        case 3: value = config_.revision; break;
        default: value = config_.serial; break;
      }
      break;
    case ds::kErrorCode: value = error_code_; break;
    case ds::kControlword: value = controlword_; break;
    case ds::kStatusword: value = statusword(); break;
    case ds::kQuickStopOptionCode: value = s16(quick_stop_option_); break;
    case ds::kModesOfOperation: value = s8(mode_); break;
    case ds::kModesOfOperationDisplay: value = s8(mode_display_); break;
    case ds::kPositionActualValue: value = static_cast<std::uint32_t>(position_counts()); break;
    case ds::kVelocityActualValue: value = static_cast<std::uint32_t>(velocity_counts_per_s()); break;
    case ds::kTargetTorque: value = s16(target_torque_); break;
    case ds::kMaxTorque: value = max_torque_; break;
    case ds::kMotorRatedTorque: value = rated_torque_; break;
    case ds::kTorqueActualValue: value = s16(torque_actual_); break;
    case ds::kPolarity: value = polarity_; break;
    case ds::kSupportedDriveModes: value = config_.supported_modes; break;
    default: return ab::kNoObject;
  }
  return 0;
}

std::uint32_t Cia402DriveNode::write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                                     bool from_pdo) noexcept {
  const ObjectInfo o = info(index, sub);
  if (!o.index_exists) return ab::kNoObject;
  if (!o.sub_exists) return ab::kNoSubindex;
  if (!o.writable) return ab::kReadOnly;
  if (size != 0 && size != o.size) return ab::kLength;
  value &= size_mask(o.size);
  if (index >= 0x1400 && index < 0x1C00) return write_pdo_parameter(index, sub, value);
  switch (index) {
    case co::kProducerHeartbeatTime:
      heartbeat_ms_ = static_cast<std::uint16_t>(value);
      heartbeat_elapsed_us_ = 0;
      return 0;
    case co::kCommunicationCyclePeriod:
      sync_period_us_ = value;
      sync_watch_us_ = now_us_;
      return 0;
    case ds::kControlword:
      controlword_ = static_cast<std::uint16_t>(value);
      if (!applying_sync_) step_state(controlword_);  // SDO and asynchronous RPDOs act at once
      return 0;
    case ds::kQuickStopOptionCode: {
      const auto q = static_cast<std::int16_t>(value);
      if (q < 0 || q > 8) return ab::kValueRange;
      quick_stop_option_ = q;
      return 0;
    }
    case ds::kModesOfOperation: {
      const auto m = static_cast<std::int8_t>(value);
      if (m != ds::kModeCyclicSynchronousTorque) return ab::kValueRange;
      if (mode_refusal_ == ModeRefusal::abort) return ab::kValueRange;
      mode_ = m;
      if (mode_refusal_ == ModeRefusal::none) mode_display_ = m;
      return 0;
    }
    case ds::kTargetTorque: target_torque_ = static_cast<std::int16_t>(value); return 0;
    case ds::kMaxTorque: max_torque_ = static_cast<std::uint16_t>(value); return 0;
    case ds::kMotorRatedTorque: rated_torque_ = value; return 0;
    case ds::kPolarity:
      if ((value & ~static_cast<std::uint32_t>(ds::kPolarityPosition | ds::kPolarityVelocity)) != 0) {
        return ab::kValueRange;
      }
      polarity_ = static_cast<std::uint8_t>(value);
      return 0;
    default: break;
  }
  (void)from_pdo;
  return ab::kReadOnly;
}

std::uint32_t Cia402DriveNode::check_mapping_entry(bool tx, std::uint32_t entry) const noexcept {
  const co::MappingEntry e = co::decode_mapping(entry);
  const ObjectInfo o = info(e.index, e.subindex);
  if (!o.index_exists || !o.sub_exists) return ab::kNotMappable;
  if (tx ? !o.tx_mappable : !o.rx_mappable) return ab::kNotMappable;
  if (e.bits != o.size * 8U) return ab::kNotMappable;
  return 0;
}

std::uint32_t Cia402DriveNode::write_pdo_parameter(std::uint16_t index, std::uint8_t sub,
                                                   std::uint32_t value) noexcept {
  const bool tx = index >= co::kTpdoCommunication;
  const bool mapping = (index & 0x0200U) != 0;  // 0x16xx, 0x1Axx
  Pdo& p = tx ? tpdo_[index & 0xFF] : rpdo_[index & 0xFF];
  if (!mapping) {
    switch (sub) {
      case 1: {
        if ((value & kCobIdExtended) != 0) return ab::kValueRange;  // 29-bit identifiers: not supported
        const bool enable = valid_pdo(value);
        if (enable && restricted_cob_id(value & kCobIdMask)) return ab::kValueRange;
        // CiA 301: the identifier of a valid PDO may not change (disable it first).
        if (enable && valid_pdo(p.cob_id) && (value & kCobIdMask) != (p.cob_id & kCobIdMask)) return ab::kValueRange;
        const std::uint32_t keep = co::kCobIdInvalid | kCobIdNoRtr | kCobIdMask;
        if (enable && !valid_pdo(p.cob_id)) {
          p.sync_counter = 0;
          p.sent_once = false;
          p.pending = false;
        }
        p.cob_id = value & keep;
        return 0;
      }
      case 2:
        if (value > 240 && value != 254 && value != 255) return ab::kValueRange;
        p.type = static_cast<std::uint8_t>(value);
        p.sync_counter = 0;
        return 0;
      case 3: p.inhibit_100us = static_cast<std::uint16_t>(value); return 0;
      case 5: p.event_timer_ms = static_cast<std::uint16_t>(value); return 0;
      default: return ab::kNoSubindex;
    }
  }
  if (valid_pdo(p.cob_id)) return ab::kDeviceState;  // CiA 301: disable the PDO before remapping it
  if (sub == 0) {
    if (value > co::kMaxMappedObjects) return ab::kValueRange;
    unsigned bits = 0;
    for (std::uint32_t i = 0; i < value; ++i) {
      if (const std::uint32_t code = check_mapping_entry(tx, p.map[i]); code != 0) return code;
      bits += co::decode_mapping(p.map[i]).bits;
    }
    if (bits > 64) return ab::kPdoLength;
    p.count = static_cast<std::uint8_t>(value);
    return 0;
  }
  if (p.count != 0) return ab::kDeviceState;  // CiA 301: set the count to 0 before writing entries
  if (const std::uint32_t code = check_mapping_entry(tx, value); code != 0) return code;
  p.map[sub - 1U] = value;
  return 0;
}

bool Cia402DriveNode::add_sdo_abort(std::uint16_t index, std::uint8_t subindex, std::uint32_t code) noexcept {
  if (abort_count_ >= kMaxSdoAborts) return false;
  aborts_[abort_count_++] = {index, subindex, code};
  return true;
}

void Cia402DriveNode::handle_sdo(const hal::CanFrame& f) noexcept {
  counters_.rx_sdo++;
  if (f.len != 8) {
    counters_.rx_ignored++;
    return;
  }
  if (sdo_silent_) {
    counters_.sdo_ignored++;
    return;
  }
  const co::SdoMessage m = co::decode_sdo_request(f, config_.node_id);
  co::SdoMessage r;
  r.index = m.index;
  r.subindex = m.subindex;
  auto abort = [&](std::uint32_t code) {
    r.kind = co::SdoKind::abort;
    r.value = code;
    counters_.tx_sdo_abort++;
  };
  switch (m.kind) {
    case co::SdoKind::abort: return;  // the client gave up; no transfer of ours is in progress
    case co::SdoKind::download_request:
    case co::SdoKind::upload_request: {
      for (std::size_t i = 0; i < abort_count_; ++i) {
        const SdoAbort& a = aborts_[i];
        if (a.index == m.index && (a.subindex == m.subindex || a.subindex == 0xFF)) {
          abort(a.code);
          send(co::encode_sdo_response(config_.node_id, r), counters_.tx_sdo);
          return;
        }
      }
      if (m.kind == co::SdoKind::upload_request) {
        std::uint32_t value = 0;
        if (const std::uint32_t code = read(m.index, m.subindex, value); code != 0) {
          abort(code);
        } else {
          r.kind = co::SdoKind::upload_response;
          r.size = info(m.index, m.subindex).size;
          r.value = value;
        }
      } else if (const std::uint32_t code = write(m.index, m.subindex, m.value, m.size, false); code != 0) {
        abort(code);
      } else {
        r.kind = co::SdoKind::download_response;
      }
      break;
    }
    default: abort(ab::kCommandSpecifier); break;  // segmented, block, or an unknown command specifier
  }
  send(co::encode_sdo_response(config_.node_id, r), counters_.tx_sdo);
}

// ---- Values -----------------------------------------------------------------------------------------------------

std::uint16_t Cia402DriveNode::statusword() const noexcept {
  std::uint16_t sw = ds::encode_state(state_);
  sw = static_cast<std::uint16_t>(sw | ds::kSwRemote);
  if (internal_limit_) sw = static_cast<std::uint16_t>(sw | ds::kSwInternalLimit);
  return sw;
}

void Cia402DriveNode::set_encoder_frozen(bool on) noexcept {
  if (on && !encoder_frozen_) frozen_counts_ = position_counts();
  encoder_frozen_ = on;
}

std::int32_t Cia402DriveNode::position_counts() const noexcept {
  if (encoder_frozen_) return frozen_counts_;
  const auto c = static_cast<std::int32_t>(
      static_cast<std::uint32_t>(encoder_counts(sensed_state().x_m, config_.metres_per_count)) +
      static_cast<std::uint32_t>(encoder_offset_counts_));
  return (polarity_ & ds::kPolarityPosition) != 0 ? negate_saturated(c) : c;
}

std::int32_t Cia402DriveNode::velocity_counts_per_s() const noexcept {
  if (encoder_frozen_) return 0;
  const double v = std::nearbyint(sensed_state().v_mps / config_.metres_per_count);
  std::int32_t c = 0;
  if (!(v > -2147483648.0)) {
    c = INT32_MIN;
  } else if (!(v < 2147483647.0)) {
    c = INT32_MAX;
  } else {
    c = static_cast<std::int32_t>(v);
  }
  return (polarity_ & ds::kPolarityVelocity) != 0 ? negate_saturated(c) : c;
}

}  // namespace sim_hal
