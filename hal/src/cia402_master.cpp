// The CANopen master of one CiA 402 drive in cyclic synchronous torque mode (hal/cia402/master.hpp). Portable: no
// heap, exceptions, OS calls, and no loop whose length depends on the bus (poll() takes at most its budget).
#include "hal/cia402/master.hpp"

namespace hal::cia402 {

namespace co = hal::canopen;

const char* to_string(BootPhase p) noexcept {
  switch (p) {
    case BootPhase::idle: return "idle";
    case BootPhase::reset: return "reset";
    case BootPhase::configuring: return "configuring";
    case BootPhase::starting: return "starting";
    case BootPhase::operational: return "operational";
    case BootPhase::failed: return "failed";
  }
  return "unknown";
}

namespace {

constexpr std::uint32_t object_of(std::uint16_t index, std::uint8_t subindex) noexcept {
  return static_cast<std::uint32_t>(index) << 8 | subindex;
}

constexpr bool drive_faulted(std::uint16_t sw) noexcept { return (sw & kSwFault) != 0; }

// The time the master gives a drive to leave its fault after the rising edge of controlword bit 7.
constexpr std::uint32_t kFaultResetMs = 50;

}  // namespace

Cia402Drive::Cia402Drive(hal::CanBus& bus, const MasterConfig& config) noexcept : bus_(bus), config_(config) {
  if (config_.period_us == 0) config_.period_us = 1000;
  if (config_.max_missed_feedback < 1) config_.max_missed_feedback = 1;
  if (config_.max_missed_feedback > 3) config_.max_missed_feedback = 3;
  // Once here, not at every start(): start() runs in the tick (the MCU's SysTick handler), and the configuration
  // never changes afterwards.
  sdo_ticks_ = ticks_for_ms(config_.sdo_timeout_ms);
  boot_ticks_ = ticks_for_ms(config_.boot_timeout_ms);
  enable_ticks_ = ticks_for_ms(config_.enable_timeout_ms);
  reset_ticks_ = ticks_for_ms(kFaultResetMs);
  hb_ticks_ = config_.consumer_heartbeat_ms == 0 || config_.drive_heartbeat_ms == 0
                  ? 0
                  : ticks_for_ms(config_.consumer_heartbeat_ms);
}

std::uint32_t Cia402Drive::ticks_for_ms(std::uint32_t ms) const noexcept {
  // Rounded up, at least 1: a timeout is never shorter than asked. The division by shift and subtract: a 64-bit
  // '/' would link libgcc's __aeabi_uldivmod into the MCU image, which admits none (docs/fixed-point.md).
  const std::uint64_t us = static_cast<std::uint64_t>(ms) * 1000U;  // < 2^42
  const std::uint64_t p = config_.period_us;
  std::uint64_t t = 0;
  std::uint64_t rem = 0;
  for (int bit = 41; bit >= 0; --bit) {
    rem = (rem << 1U) | ((us >> bit) & 1U);
    if (rem >= p) {
      rem -= p;
      t |= std::uint64_t{1} << bit;
    }
  }
  if (rem != 0) ++t;
  if (t < 1) return 1;
  if (t > 0x7FFFFFFFU) return 0x7FFFFFFFU;
  return static_cast<std::uint32_t>(t);
}

void Cia402Drive::reset_runtime() noexcept {
  phase_ = BootPhase::idle;
  step_count_ = 0;
  step_ = 0;
  tx_pending_ = false;
  sdo_outstanding_ = false;
  phase_age_ = 0;
  hb_monitor_ = false;
  hb_age_ = 0;
  fault_ = hal::DriveFault::none;
  error_code_ = 0;
  object_ = 0;
  abort_code_ = 0;
  needs_reboot_ = false;
  quick_stop_latched_ = false;
  last_emcy_code_ = 0;
  statusword_ = 0;
  have_statusword_ = false;
  enabled_ = false;
  enable_age_ = 0;
  resetting_ = false;
  reset_rpdos_ = 0;
  reset_age_ = 0;
  controlword_ = 0;
  cycle_active_ = false;
  cycle_tpdo1_ = false;
  cycle_tpdo2_ = false;
  cycle_read_ = false;
  cycle_rpdo_ = false;
  missed_ = 0;
  cycle_result_ = {};
  last_ = {};
  has_sample_ = false;
  position_ = 0;
  velocity_raw_ = 0;
  rated_milli_ = 0;
  max_permille_ = 0;
  polarity_ = 0;
}

void Cia402Drive::add_step(const SdoStep& s) noexcept {
  if (step_count_ < kMaxSteps) steps_[step_count_++] = s;
}

// The configuration, in the order CiA 301 requires for the PDOs (disabled while remapped). docs/cia402.md.
void Cia402Drive::build_steps() noexcept {
  const std::uint8_t n = config_.drive_node;
  step_count_ = 0;
  auto read = [this](std::uint16_t index, std::uint8_t sub, std::uint8_t size, Check check, bool optional) {
    add_step({index, sub, false, size, 0, check, optional});
  };
  auto write = [this](std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value, bool optional) {
    add_step({index, sub, true, size, value, Check::none, optional});
  };

  read(kSupportedDriveModes, 0, 4, Check::cst_supported, false);
  write(kModesOfOperation, 0, 1, static_cast<std::uint8_t>(kModeCyclicSynchronousTorque), false);
  read(kModesOfOperationDisplay, 0, 1, Check::mode_is_cst, false);
  read(kMotorRatedTorque, 0, 4, Check::rated_torque, false);
  // 0x6072 and 0x607E are optional objects of CiA 402: a drive without them has no limit of its own below the int16
  // range and no polarity inversion.
  read(kMaxTorque, 0, 2, Check::max_torque, true);
  // The polarity is reported only: the drive applies it to its own position and velocity values (and, where it does,
  // to the torque), so the master never inverts anything itself.
  read(kPolarity, 0, 1, Check::polarity, true);

  // One PDO, remapped: disable, count 0, entries, count, synchronous, enable.
  auto pdo = [&](std::uint16_t comm, std::uint16_t map, std::uint32_t cob, const co::MappingEntry* entries,
                 std::uint8_t count) {
    write(comm, 1, 4, co::kCobIdInvalid | cob, false);
    write(map, 0, 1, 0, false);
    for (std::uint8_t i = 0; i < count; ++i) {
      write(map, static_cast<std::uint8_t>(i + 1), 4, co::encode_mapping(entries[i]), false);
    }
    write(map, 0, 1, count, false);
    write(comm, 2, 1, co::kTransmissionSynchronous, false);
    write(comm, 1, 4, cob, false);
  };
  // A PDO the master does not use: disabled (a drive without it answers "does not exist": fine).
  auto disable = [&](std::uint16_t comm, std::uint32_t cob) { write(comm, 1, 4, co::kCobIdInvalid | cob, true); };

  const co::MappingEntry rpdo1[] = {{kControlword, 0, 16}, {kTargetTorque, 0, 16}};
  const co::MappingEntry tpdo1[] = {{kStatusword, 0, 16}, {kPositionActualValue, 0, 32}};
  const co::MappingEntry tpdo2[] = {{kVelocityActualValue, 0, 32}};
  pdo(co::kRpdoCommunication, co::kRpdoMapping, co::rpdo_id(1, n), rpdo1, 2);
  for (int k = 2; k <= 4; ++k) {
    disable(static_cast<std::uint16_t>(co::kRpdoCommunication + k - 1), co::rpdo_id(k, n));
  }
  pdo(co::kTpdoCommunication, co::kTpdoMapping, co::tpdo_id(1, n), tpdo1, 2);
  if (config_.velocity_tpdo) {
    pdo(static_cast<std::uint16_t>(co::kTpdoCommunication + 1), static_cast<std::uint16_t>(co::kTpdoMapping + 1),
        co::tpdo_id(2, n), tpdo2, 1);
  } else {
    disable(static_cast<std::uint16_t>(co::kTpdoCommunication + 1), co::tpdo_id(2, n));
  }
  for (int k = 3; k <= 4; ++k) {
    disable(static_cast<std::uint16_t>(co::kTpdoCommunication + k - 1), co::tpdo_id(k, n));
  }
  write(co::kProducerHeartbeatTime, 0, 2, config_.drive_heartbeat_ms, false);
  // The SYNC period, so that a drive that watches it stops applying torque by itself when the SYNCs stop (the
  // master's bus gone: bus-off, a cut cable), where the master can no longer tell it anything. Optional object.
  write(co::kCommunicationCyclePeriod, 0, 4, config_.period_us, true);
}

void Cia402Drive::start() noexcept {
  const bool want = want_enabled_;
  const hal::Feedback last = last_;
  const bool has_sample = has_sample_;
  reset_runtime();
  want_enabled_ = want;
  last_ = last;  // the drive's last known position survives a reboot (read_feedback() holds it meanwhile)
  has_sample_ = has_sample;
  if (!co::valid_node(config_.drive_node)) {
    phase_ = BootPhase::reset;
    latch(hal::DriveFault::boot_failed, 0, 0, master_code::kValueRefused, true);
    return;
  }
  build_steps();
  phase_ = BootPhase::reset;
  send_nmt(co::NmtCommand::reset_communication);
}

bool Cia402Drive::send(const hal::CanFrame& f) noexcept {
  const hal::CanStatus s = bus_.send(f);
  if (s == hal::CanStatus::ok) return true;
  counters_.tx_failed++;  // bus off itself is noticed by begin_cycle() (bus_state())
  return false;
}

void Cia402Drive::send_nmt(co::NmtCommand c) noexcept { tx_pending_ = !send(co::encode_nmt(c, config_.drive_node)); }

void Cia402Drive::send_sdo() noexcept {
  const SdoStep& s = steps_[step_];
  co::SdoMessage m;
  m.kind = s.write ? co::SdoKind::download_request : co::SdoKind::upload_request;
  m.index = s.index;
  m.subindex = s.subindex;
  m.size = s.write ? s.size : 0;
  m.value = s.write ? s.value : 0;
  if (send(co::encode_sdo_request(config_.drive_node, m))) {
    counters_.sdo_requests++;
    tx_pending_ = false;
    sdo_outstanding_ = true;
  } else {
    tx_pending_ = true;  // tried again by begin_cycle(), within the same timeout
    sdo_outstanding_ = false;
  }
}

void Cia402Drive::send_sdo_abort(std::uint32_t code) noexcept {
  co::SdoMessage m;
  m.kind = co::SdoKind::abort;
  m.index = steps_[step_].index;
  m.subindex = steps_[step_].subindex;
  m.value = code;
  (void)send(co::encode_sdo_request(config_.drive_node, m));
}

void Cia402Drive::fail_step(std::uint32_t code) noexcept {
  const SdoStep& s = steps_[step_];
  sdo_outstanding_ = false;
  tx_pending_ = false;
  latch(hal::DriveFault::boot_failed, 0, object_of(s.index, s.subindex), code, true);
}

void Cia402Drive::advance_sdo() noexcept {
  sdo_outstanding_ = false;
  if (steps_[step_].index == co::kProducerHeartbeatTime && hb_ticks_ > 0) {
    hb_monitor_ = true;  // the drive now produces its heartbeat at the time we asked for
    hb_age_ = 0;
  }
  ++step_;
  phase_age_ = 0;
  if (step_ < step_count_) {
    send_sdo();
    return;
  }
  phase_ = BootPhase::starting;
  send_nmt(co::NmtCommand::start);
  // Without a heartbeat the NMT state cannot be observed: operational once NMT start went out.
  if (!tx_pending_ && hb_ticks_ == 0) enter_operational();
}

void Cia402Drive::latch(hal::DriveFault f, std::uint16_t error_code, std::uint32_t object, std::uint32_t abort_code,
                        bool reboot) noexcept {
  if (fault_ != hal::DriveFault::none) return;  // the first fault is the one reported
  fault_ = f;
  error_code_ = error_code;
  object_ = object;
  abort_code_ = abort_code;
  needs_reboot_ = reboot || phase_ != BootPhase::operational;
  // The configured reaction for a fault that found the drive enabled; a drive in its own fault reacts by itself.
  quick_stop_latched_ = enabled_ && config_.reaction == FaultReaction::quick_stop && !drive_faulted(statusword_);
  enabled_ = false;
  want_enabled_ = false;
  resetting_ = false;
  if (phase_ != BootPhase::operational) {
    phase_ = BootPhase::failed;  // the boot does not go on; reset_fault() starts it over
    tx_pending_ = false;
    sdo_outstanding_ = false;
    hb_monitor_ = false;
  }
}

void Cia402Drive::enter_operational() noexcept {
  torque_scale_ = torque_scale(config_.kt, rated_milli_, max_permille_);  // 0x6076 and 0x6072 as read at boot
  phase_ = BootPhase::operational;
  phase_age_ = 0;
  enable_age_ = 0;  // an enable() remembered from the boot is timed from here
  cycle_active_ = false;
  missed_ = 0;
}

void Cia402Drive::poll(int max_frames) noexcept {
  hal::CanFrame f;
  for (int i = 0; i < max_frames; ++i) {
    if (bus_.receive(f) != hal::CanStatus::ok) break;
    handle(f);
  }
}

void Cia402Drive::handle(const hal::CanFrame& f) noexcept {
  const std::uint8_t n = config_.drive_node;
  if ((f.flags & (hal::CanFrame::kExtended | hal::CanFrame::kRemote | hal::CanFrame::kFd)) != 0 ||
      phase_ == BootPhase::idle) {
    counters_.ignored++;
    return;
  }
  if (f.id == co::heartbeat_id(n)) {
    std::uint8_t node = 0;
    co::NmtState s{};
    if (co::decode_heartbeat(f, node, s)) {
      on_heartbeat(s);
    } else {
      counters_.ignored++;
    }
  } else if (f.id == co::emcy_id(n)) {
    co::Emcy e;
    if (co::decode_emcy(f, n, e)) {
      on_emcy(e);
    } else {
      counters_.ignored++;
    }
  } else if (f.id == co::sdo_response_id(n)) {
    on_sdo(f);
  } else if (f.id == co::tpdo_id(1, n)) {
    on_tpdo1(f);
  } else if (f.id == co::tpdo_id(2, n) && config_.velocity_tpdo) {
    on_tpdo2(f);
  } else {
    counters_.ignored++;
  }
}

void Cia402Drive::on_heartbeat(co::NmtState s) noexcept {
  counters_.heartbeats++;
  hb_age_ = 0;
  switch (phase_) {
    case BootPhase::reset:
      if (s == co::NmtState::boot_up) {  // other states: heartbeats from before the reset
        phase_ = BootPhase::configuring;
        phase_age_ = 0;
        step_ = 0;
        send_sdo();
      }
      break;
    case BootPhase::configuring:
      // A second boot-up before the first response: the first one was the drive's power-on message, still queued
      // when start() ran (this one answers our reset). Nothing is configured yet, so this is harmless; a drive that
      // really reset after taking our first request does not answer it, and that ends in the SDO timeout. Later, a
      // boot-up means the drive reset itself and lost what was configured.
      if (s == co::NmtState::boot_up && step_ > 0) latch(hal::DriveFault::state_lost, 0, 0, 0, true);
      break;
    case BootPhase::starting:
      if (s == co::NmtState::operational) {
        enter_operational();
      } else if (s != co::NmtState::pre_operational) {
        latch(hal::DriveFault::state_lost, 0, 0, 0, true);
      }
      break;
    case BootPhase::operational:
      if (s != co::NmtState::operational) latch(hal::DriveFault::state_lost, 0, 0, 0, true);
      break;
    case BootPhase::idle:
    case BootPhase::failed: break;
  }
}

void Cia402Drive::on_emcy(const co::Emcy& e) noexcept {
  counters_.emcys++;
  if (e.error_code == 0) {  // "error reset or no error"
    last_emcy_code_ = 0;
    return;
  }
  last_emcy_code_ = e.error_code;
  if (phase_ == BootPhase::reset || phase_ == BootPhase::failed) return;  // from before our reset
  latch(hal::DriveFault::drive_reported, e.error_code, 0, 0, false);
}

void Cia402Drive::on_sdo(const hal::CanFrame& f) noexcept {
  if (phase_ != BootPhase::configuring || !sdo_outstanding_) {
    counters_.ignored++;
    return;
  }
  const SdoStep& s = steps_[step_];
  const co::SdoMessage m = co::decode_sdo_response(f, config_.drive_node);
  if (m.kind == co::SdoKind::abort) {
    if (s.optional && (m.value == co::abort_code::kNoObject || m.value == co::abort_code::kNoSubindex)) {
      advance_sdo();
    } else {
      fail_step(m.value);  // the drive aborted: nothing to answer
    }
    return;
  }
  const co::SdoKind expected = s.write ? co::SdoKind::download_response : co::SdoKind::upload_response;
  std::uint32_t problem = 0;
  if (m.kind != expected) {
    problem = master_code::kUnexpectedResponse;
  } else if (m.index != s.index || m.subindex != s.subindex) {
    problem = master_code::kWrongObject;
  } else if (!s.write && m.size != 0 && m.size != s.size) {
    problem = master_code::kWrongSize;
  }
  if (problem != 0) {
    send_sdo_abort(problem);  // CiA 301: the client aborts a transfer it cannot continue
    fail_step(problem);
    return;
  }
  if (!s.write) {
    switch (s.check) {
      case Check::cst_supported:
        if ((m.value & kSupportedModeCst) == 0) {
          fail_step(master_code::kValueRefused);
          return;
        }
        break;
      case Check::mode_is_cst:
        if (co::sdo_signed(m) != kModeCyclicSynchronousTorque) {
          fail_step(master_code::kValueRefused);
          return;
        }
        break;
      case Check::rated_torque:
        if (m.value == 0) {
          fail_step(master_code::kValueRefused);
          return;
        }
        rated_milli_ = m.value;
        break;
      case Check::max_torque: max_permille_ = static_cast<std::uint16_t>(m.value); break;
      case Check::polarity: polarity_ = static_cast<std::uint8_t>(m.value); break;
      case Check::none: break;
    }
  }
  advance_sdo();
}

void Cia402Drive::on_tpdo1(const hal::CanFrame& f) noexcept {
  if (phase_ != BootPhase::operational) {
    counters_.ignored++;
    return;
  }
  if (f.len != 6) {
    counters_.bad_tpdos++;  // not this cycle's sample: read_feedback() counts the miss
    return;
  }
  counters_.tpdos++;
  statusword_ = static_cast<std::uint16_t>(co::get_le(f, 0, 2));
  have_statusword_ = true;
  position_ = static_cast<std::int32_t>(co::get_le(f, 2, 4));
  cycle_tpdo1_ = true;
  const State s = decode_state(statusword_);
  if (reset_after_boot_) {
    reset_after_boot_ = false;
    if (drive_faulted(statusword_) && fault_ == hal::DriveFault::none) {
      resetting_ = true;
      reset_rpdos_ = 0;
      reset_age_ = 0;
      return;
    }
  }
  if (resetting_) {
    if (!drive_faulted(statusword_)) resetting_ = false;  // fault reset done: switch on disabled
    return;
  }
  if (fault_ != hal::DriveFault::none) return;
  if (drive_faulted(statusword_)) {
    latch(hal::DriveFault::drive_reported, last_emcy_code_, 0, 0, false);
    return;
  }
  if (enabled_ && s != State::operation_enabled) {
    latch(hal::DriveFault::state_lost, 0, 0, 0, false);
    return;
  }
  if (want_enabled_ && !enabled_ && s == State::operation_enabled) enabled_ = true;
}

void Cia402Drive::on_tpdo2(const hal::CanFrame& f) noexcept {
  if (phase_ != BootPhase::operational) {
    counters_.ignored++;
    return;
  }
  if (f.len != 4) {
    counters_.bad_tpdos++;
    return;
  }
  counters_.tpdos++;
  velocity_raw_ = static_cast<std::int32_t>(co::get_le(f, 0, 4));
  cycle_tpdo2_ = true;
}

void Cia402Drive::begin_cycle() noexcept {
  if (phase_ == BootPhase::idle) return;
  if (bus_.bus_state() == hal::BusState::bus_off) latch(hal::DriveFault::bus_off, 0, 0, 0, true);

  switch (phase_) {
    case BootPhase::reset:
      if (tx_pending_) send_nmt(co::NmtCommand::reset_communication);
      if (++phase_age_ > boot_ticks_) latch(hal::DriveFault::boot_failed, 0, 0, master_code::kTimeout, true);
      break;
    case BootPhase::configuring:
      if (tx_pending_) send_sdo();
      if (++phase_age_ > sdo_ticks_) {
        if (sdo_outstanding_) send_sdo_abort(master_code::kTimeout);
        fail_step(master_code::kTimeout);
      }
      break;
    case BootPhase::starting:
      if (tx_pending_) {
        send_nmt(co::NmtCommand::start);
        if (!tx_pending_ && hb_ticks_ == 0) enter_operational();
      }
      if (phase_ == BootPhase::starting && ++phase_age_ > boot_ticks_) {
        latch(hal::DriveFault::boot_failed, 0, 0, master_code::kNotOperational, true);
      }
      break;
    case BootPhase::idle:
    case BootPhase::operational:
    case BootPhase::failed: break;
  }

  if (hb_monitor_ && ++hb_age_ > hb_ticks_) latch(hal::DriveFault::heartbeat_lost, 0, 0, 0, true);

  if (phase_ != BootPhase::operational) return;
  if (fault_ == hal::DriveFault::none) {
    if (want_enabled_ && !enabled_ && !resetting_ && ++enable_age_ > enable_ticks_) {
      latch(hal::DriveFault::enable_timeout, 0, 0, 0, false);
    }
    if (resetting_ && ++reset_age_ > reset_ticks_) {
      latch(hal::DriveFault::drive_reported, last_emcy_code_, 0, 0, false);  // still faulted after the reset
    }
  }
  // The cycle: SYNC, then the drive's TPDO(s) sampled at it. Sent also while faulted, so that the reaction in the
  // RPDO takes effect (a synchronous RPDO is applied at the next SYNC).
  cycle_active_ = true;
  cycle_tpdo1_ = false;
  cycle_tpdo2_ = false;
  cycle_read_ = false;
  cycle_rpdo_ = false;
  if (send(co::encode_sync())) counters_.syncs++;
}

bool Cia402Drive::feedback_ready() const noexcept {
  return phase_ == BootPhase::operational && cycle_active_ && cycle_tpdo1_ && (!config_.velocity_tpdo || cycle_tpdo2_);
}

hal::Feedback Cia402Drive::read_feedback() noexcept {
  if (phase_ != BootPhase::operational) {
    // Booting (also again after reset_fault): the last sample held, valid only if there ever was one.
    hal::Feedback fb = last_;
    fb.valid = has_sample_;
    fb.velocity_valid = false;
    return fb;
  }
  if (!cycle_active_) {  // operational, but no SYNC sent yet
    hal::Feedback fb = last_;
    fb.valid = has_sample_;
    return fb;
  }
  if (cycle_read_) return cycle_result_;
  cycle_read_ = true;
  if (cycle_tpdo1_) {
    missed_ = 0;
    has_sample_ = true;
    last_.position_counts = position_;
    last_.velocity_valid = config_.velocity_tpdo && cycle_tpdo2_;
    last_.velocity_mps = last_.velocity_valid ? static_cast<float>(velocity_raw_) * config_.metres_per_increment : 0.0F;
    last_.valid = true;
    cycle_result_ = last_;
    return cycle_result_;
  }
  counters_.feedback_missed++;
  if (missed_ < 255) ++missed_;
  cycle_result_ = last_;
  cycle_result_.velocity_valid = false;
  cycle_result_.valid = has_sample_;
  if (missed_ >= config_.max_missed_feedback) {
    latch(hal::DriveFault::feedback_timeout, 0, 0, 0, false);
    cycle_result_.valid = false;
  }
  return cycle_result_;
}

std::uint16_t Cia402Drive::next_controlword() const noexcept {
  if (resetting_) return reset_rpdos_ == 0 ? kCwDisableVoltage : kCwFaultReset;  // the rising edge of bit 7
  if (fault_ != hal::DriveFault::none && quick_stop_latched_) return kCwQuickStop;
  const State s = have_statusword_ ? decode_state(statusword_) : State::switch_on_disabled;
  if (fault_ == hal::DriveFault::none && want_enabled_) {
    switch (s) {
      case State::switch_on_disabled: return kCwShutdown;
      case State::ready_to_switch_on: return kCwSwitchOn;
      case State::switched_on:
      case State::operation_enabled: return kCwEnableOperation;
      default: return kCwDisableVoltage;  // quick stop active: back to switch on disabled first; others: wait
    }
  }
  // Disabled (or a fault with the zero-torque reaction): step down without switching anything on.
  switch (s) {
    case State::operation_enabled: return kCwDisableOperation;
    case State::switched_on:
    case State::ready_to_switch_on: return kCwShutdown;
    default: return kCwDisableVoltage;
  }
}

void Cia402Drive::command_torque(float command) noexcept {
  if (phase_ != BootPhase::operational || !cycle_active_ || cycle_rpdo_) return;
  cycle_rpdo_ = true;
  const std::uint16_t cw = next_controlword();
  const bool apply = enabled_ && fault_ == hal::DriveFault::none && !resetting_;
  const std::int16_t torque = apply ? force_to_permille(command, torque_scale_) : 0;
  hal::CanFrame f;
  f.id = co::rpdo_id(1, config_.drive_node);
  f.len = 4;
  co::put_le(f, 0, 2, cw);
  co::put_le(f, 2, 2, static_cast<std::uint16_t>(torque));
  if (send(f)) {
    counters_.rpdos++;
    controlword_ = cw;
    if (resetting_ && reset_rpdos_ < 2) ++reset_rpdos_;
  }
}

void Cia402Drive::enable() noexcept {
  if (fault_ != hal::DriveFault::none || want_enabled_) return;
  want_enabled_ = true;
  enable_age_ = 0;
}

void Cia402Drive::disable() noexcept {
  want_enabled_ = false;
  enabled_ = false;
  enable_age_ = 0;
}

void Cia402Drive::reset_fault() noexcept {
  const bool faulted = fault_ != hal::DriveFault::none;
  if (!faulted && phase_ != BootPhase::failed) {
    // Nothing latched by the master; a drive in its own fault is still reset on request.
    if (phase_ == BootPhase::operational && drive_faulted(statusword_) && !resetting_) {
      resetting_ = true;
      reset_rpdos_ = 0;
      reset_age_ = 0;
    }
    return;
  }
  const bool reboot = needs_reboot_ || phase_ != BootPhase::operational;
  want_enabled_ = false;
  if (reboot) {
    start();
    // A drive that took its own fault reaction while the link was gone (its SYNC watch) is still in fault after the
    // boot: this CLEAR_FAULT resets that too, at the first statusword, rather than latching it as a new fault.
    reset_after_boot_ = true;
    return;
  }
  fault_ = hal::DriveFault::none;
  error_code_ = 0;
  object_ = 0;
  abort_code_ = 0;
  quick_stop_latched_ = false;
  enabled_ = false;
  missed_ = 0;
  if (drive_faulted(statusword_)) {
    resetting_ = true;
    reset_rpdos_ = 0;
    reset_age_ = 0;
  }
}

hal::DriveStatus Cia402Drive::status() const noexcept {
  hal::DriveStatus st;
  if (fault_ != hal::DriveFault::none) {
    st.state = hal::DriveState::fault;
    st.fault = fault_;
    st.error_code = error_code_;
    st.object = object_;
    st.abort_code = abort_code_;
    return st;
  }
  if (phase_ != BootPhase::operational || resetting_) {
    st.state = hal::DriveState::not_ready;
  } else if (enabled_) {
    st.state = hal::DriveState::enabled;
  } else if (want_enabled_) {
    st.state = hal::DriveState::enabling;
  } else {
    st.state = hal::DriveState::disabled;
  }
  return st;
}

}  // namespace hal::cia402
