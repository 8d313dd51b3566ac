// A simulated CiA 402 servo drive on a hal::CanBus with the plant of Eq. (22) inside: the drive a CST master
// (hal::cia402::Cia402Drive) boots, configures and closes its loop through. It speaks the shared codecs of
// hal/canopen/canopen.hpp and hal/cia402/cia402.hpp, as the master does.
//
//  - NMT slave: power_on(), reset node and reset communication send the boot-up message (0x700 + n, 0x00) and enter
//    pre-operational; start -> operational, stop -> stopped, enter pre-operational. SDO in pre-operational and
//    operational, PDOs in operational only.
//  - Object dictionary with an expedited SDO server (the objects and abort codes: cia402_drive_node.cpp, top).
//  - PDOs packed and unpacked by their mapping parameters as the master writes them; the power-on defaults are
//    deliberately not what a CST master wants (kDefault* below), so that a master that forgets to remap is caught.
//  - On each SYNC, in this order:
//      (a) the data of synchronous RPDOs (transmission type 0..240) received since the previous SYNC takes effect;
//      (b) the CiA 402 state machine steps once with the controlword (fault reset on a rising edge of bit 7);
//      (c) position and velocity are sampled and every enabled synchronous TPDO due at this SYNC is sent
//          (type 1..240: every type-th SYNC; type 0: when its content changed);
//      (d) the plant advances one period (lock-step) or the time since the previous SYNC (TimeBase::caller), with
//          the force permille_to_force_N(target torque) while operation enabled in mode 10, else 0 (quick stop:
//          braking, see Cia402DriveConfig::quick_stop_option).
//    So a torque the master computed from the TPDO of SYNC n (sent before SYNC n+1) acts over [t_{n+1}, t_{n+2}):
//    one period of transport delay.
//  - Heartbeat producer every 0x1017 ms of node time; EMCY on each fault (its code and 0x1001) and 0x0000 after reset.
//  - Fault injection for the sim-drive tool and the tests (set_* / raise_fault below).
// Fixed-size state: nothing allocates after construction; calls are bounded.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hal/can.hpp"
#include "hal/canopen/canopen.hpp"
#include "hal/cia402/cia402.hpp"
#include "sim_hal/axis_plant.hpp"
#include "sim_hal/plant.hpp"
#include "sim_hal/plant_model.hpp"

namespace sim_hal {

// Where the node's time comes from (heartbeat, TPDO delays in us, and in caller mode the plant's step).
enum class TimeBase : std::uint8_t {
  // Lock-step: every SYNC advances the node's time and the plant by exactly period_us (deterministic). elapse_us()
  // also advances the node's time (not the plant), for the heartbeat before SYNCs flow, but only while they do not:
  // a call is ignored when a SYNC came since the previous call (so a runner may call it every cycle).
  sync_count = 0,
  // Real time: only elapse_us() advances the node's time (the caller passes its clock); a SYNC advances the plant by
  // the node time since the previous SYNC, clamped to [0, max_sync_gap_periods * period] (the first SYNC: one
  // period).
  caller = 1,
};

// How 0x6060 = 10 is refused when that fault is injected.
enum class ModeRefusal : std::uint8_t {
  none = 0,      // mode 10 accepted (the default)
  readback = 1,  // the write is acknowledged but 0x6061 keeps showing the old mode
  abort = 2,     // the write is aborted with 0x06090030 (value range exceeded)
};
const char* to_string(ModeRefusal m) noexcept;

struct Cia402DriveConfig {
  std::uint8_t node_id = 1;  // 1..127
  std::uint32_t period_us = 1000;
  TimeBase time_base = TimeBase::sync_count;
  // The SYNC watch (0x1006 set by the master: more than two periods without a SYNC in operation enabled faults the
  // drive, 0x8100). Off where the caller's time is not the bus's: sim-drive's lock-step mode, whose host pauses the
  // SYNCs at will (elapse_us() then carries wall time between them).
  bool watch_sync = true;
  std::uint32_t max_sync_gap_periods = 4;  // TimeBase::caller: the plant's step per SYNC is clamped to this
  PlantParams plant{};
  // The plant's model beyond PlantParams (plant_model.hpp); the default is today's rigid plant, run as before. Checked
  // with validate() first: parameters it refuses leave the node on the rigid plant, as does a build without the
  // state-space plants (the emulator image). The position and velocity objects read the encoder's side.
  PlantModelParams plant_model{};
  double metres_per_count = 1e-6;  // 0x6064 = round(x / metres_per_count); 0x606C = round(v / metres_per_count)
  double initial_position_m = 0.0;
  // Power-on values of objects the master may change.
  std::uint32_t rated_torque_mN = 10000;      // 0x6076: 1 per mille = rated / 1000 mN (10 N rated: 0.01 N)
  std::uint16_t max_torque_permille = 10000;  // 0x6072
  std::uint16_t heartbeat_ms = 1000;          // 0x1017 (0: no heartbeat)
  std::uint8_t polarity = 0;                  // 0x607E
  // 0x605A: 0 coast (zero torque) and switch on disabled at once; 1..4 brake (torque against the velocity at max
  // torque 0x6072 in 20 us sub-steps, below the break-away force in the last ones so that the motion ends stuck and
  // does not reverse) until v == 0, then switch on disabled; 5..8 the same braking, then stay in quick stop active.
  std::int16_t quick_stop_option = 2;
  std::uint32_t supported_modes = 0x00000380;  // 0x6502: CSP (bit 7), CSV (bit 8), CST (bit 9); only CST is run
  std::uint32_t device_type = 0x00020192;      // 0x1000: CiA 402, servo drive
  std::uint32_t vendor_id = 0;                 // 0x1018 sub 1..4
  std::uint32_t product_code = 0x00000402;
  std::uint32_t revision = 0x00010000;
  std::uint32_t serial = 0;  // 0: the node id
};

// Power-on PDO configuration (deliberately not a CST master's; every mapping entry is index << 16 | sub << 8 | bits).
//   RPDO1 0x200+n valid,    type 255, 0x6040 controlword
//   RPDO2 0x300+n disabled, type 255, 0x6040 controlword, 0x6060 modes of operation
//   RPDO3 0x400+n disabled, type 255, (none)          RPDO4 0x500+n disabled, type 255, (none)
//   TPDO1 0x180+n valid,    type 255 (on change), 0x6041 statusword
//   TPDO2 0x280+n valid,    type 1 (every SYNC),  0x6041 statusword, 0x6064 position actual value
//   TPDO3 0x380+n disabled, type 255, 0x606C velocity actual value
//   TPDO4 0x480+n disabled, type 255, (none)

struct DriveNodeCounters {
  // Frames in, by kind.
  std::uint32_t rx_nmt = 0;
  std::uint32_t rx_sync = 0;
  std::uint32_t rx_sdo = 0;
  std::uint32_t rx_rpdo = 0;
  std::uint32_t rx_ignored = 0;          // other nodes' frames, unknown ids, frames not allowed in the NMT state
  std::uint32_t rpdo_length_errors = 0;  // an RPDO shorter than its mapping (ignored)
  // Frames out, by kind.
  std::uint32_t tx_bootup = 0;
  std::uint32_t tx_heartbeat = 0;
  std::uint32_t tx_emcy = 0;
  std::uint32_t tx_sdo = 0;  // responses, aborts included
  std::uint32_t tx_sdo_abort = 0;
  std::uint32_t tx_tpdo = 0;
  std::uint32_t tx_failed = 0;  // sends the bus refused
  // Fault injection effects.
  std::uint32_t tpdo_dropped = 0;
  std::uint32_t tpdo_delayed = 0;
  std::uint32_t sdo_ignored = 0;  // requests left unanswered (sdo silent)
  std::uint64_t syncs = 0;
};

// What the last SYNC sampled and applied (for the tool's log).
struct SyncSample {
  std::uint64_t index = 0;                 // 1 for the first SYNC after power-on
  std::int32_t position_counts = 0;        // 0x6064 as sampled at (c)
  std::int32_t velocity_counts_per_s = 0;  // 0x606C as sampled at (c)
  double applied_force_N = 0.0;            // the force over the period of (d), in the plant's frame (polarity applied)
  std::uint16_t statusword = 0;            // after (b)
};

class Cia402DriveNode {
 public:
  // EMCY / 0x603F code of the SYNC watch's fault (more than two 0x1006 periods without a SYNC while enabled):
  // CiA 301's "communication" class.
  static constexpr std::uint16_t kSyncLostErrorCode = 0x8100;
  static constexpr int kPdoCount = 4;
  static constexpr std::size_t kMaxDelayed = 64;  // TPDOs held by an injected delay (more: the oldest is dropped)
  static constexpr std::size_t kMaxSdoAborts = 8;

  Cia402DriveNode(hal::CanBus& bus, const Cia402DriveConfig& config) noexcept;
  Cia402DriveNode(const Cia402DriveNode&) = delete;
  Cia402DriveNode& operator=(const Cia402DriveNode&) = delete;

  // Power on: every object to its default, the plant at rest at initial_position_m, the boot-up message, NMT
  // pre-operational, CiA 402 switch on disabled (the automatic transitions 0 and 1 are immediate).
  void power_on() noexcept;
  // Takes up to max_frames frames from the bus and handles them; returns how many it took.
  int poll(int max_frames) noexcept;
  void handle(const hal::CanFrame& f) noexcept;
  // Time passing without (or between) SYNCs: heartbeat, TPDOs delayed in us, event timers. See TimeBase.
  void elapse_us(std::uint32_t us) noexcept;

  // ---- Fault injection --------------------------------------------------------------------------------------------
  void set_heartbeat_enabled(bool on) noexcept { heartbeat_enabled_ = on; }
  // A drive fault with this EMCY error code: state fault, statusword bit 3, 0x603F = code, 0x1001 set, one EMCY.
  // Left through a fault reset (controlword bit 7 rising), which clears 0x603F and sends EMCY 0x0000.
  void raise_fault(std::uint16_t error_code) noexcept;
  void drop_tpdos(std::uint32_t count) noexcept { drop_next_ = count; }  // the next `count` TPDO frames
  void set_drop_all_tpdos(bool on) noexcept { drop_all_ = on; }
  // Every TPDO held this long (node time) and/or until this many further SYNCs; 0 and 0: sent at once.
  void set_tpdo_delay_us(std::uint32_t us) noexcept { delay_us_ = us; }
  void set_tpdo_delay_syncs(std::uint32_t syncs) noexcept { delay_syncs_ = syncs; }
  void set_sdo_silent(bool on) noexcept { sdo_silent_ = on; }
  // Reads and writes of index:subindex (subindex 0xFF: every subindex) are aborted with `code`. False when full.
  bool add_sdo_abort(std::uint16_t index, std::uint8_t subindex, std::uint32_t code) noexcept;
  void clear_sdo_aborts() noexcept { abort_count_ = 0; }
  void set_mode_refusal(ModeRefusal m) noexcept { mode_refusal_ = m; }
  // The encoder as the drive reads it (0x6064, 0x606C; the plant moves on regardless): a glitch, a jump of `counts`
  // that stays (a burst of lost or spurious counts), and a frozen reading (position held, velocity 0).
  void add_encoder_jump_counts(std::int32_t counts) noexcept { encoder_offset_counts_ += counts; }
  void set_encoder_frozen(bool on) noexcept;
  // Moves the plant (at rest) to x_m, e.g. before power_on(); the plant's time restarts at 0.
  void set_position_m(double x_m) noexcept;

  // ---- Observers -------------------------------------------------------------------------------------------------
  [[nodiscard]] hal::canopen::NmtState nmt_state() const noexcept { return nmt_; }
  [[nodiscard]] hal::cia402::State state() const noexcept { return state_; }
  [[nodiscard]] std::uint16_t statusword() const noexcept;
  [[nodiscard]] std::uint16_t controlword() const noexcept { return controlword_; }
  [[nodiscard]] std::int16_t target_torque() const noexcept { return target_torque_; }
  [[nodiscard]] std::int16_t torque_actual() const noexcept { return torque_actual_; }
  // The force over the last plant period, N, in the plant's frame (polarity applied).
  [[nodiscard]] double applied_force_N() const noexcept { return applied_force_N_; }
  [[nodiscard]] std::int8_t mode_display() const noexcept { return mode_display_; }
  [[nodiscard]] std::uint16_t error_code() const noexcept { return error_code_; }
  [[nodiscard]] std::uint16_t heartbeat_ms() const noexcept { return heartbeat_ms_; }
  [[nodiscard]] std::int32_t position_counts() const noexcept;        // 0x6064 now
  [[nodiscard]] std::int32_t velocity_counts_per_s() const noexcept;  // 0x606C now
  [[nodiscard]] const SyncSample& last_sync() const noexcept { return last_sync_; }
  [[nodiscard]] const DriveNodeCounters& counters() const noexcept { return counters_; }
  // The rigid plant: the one that moves when plant_model is the default, idle otherwise (see axis_plant()).
  [[nodiscard]] const Plant& plant() const noexcept { return plant_; }
  // The plant_model's plant, null while the rigid Plant runs.
  [[nodiscard]] const AxisPlant* axis_plant() const noexcept { return model_.get(); }
  // What the encoder reads of whichever plant runs (its side of the plant; before injected encoder faults).
  [[nodiscard]] PlantState sensed_state() const noexcept { return model_ ? model_->sensed() : plant_.state(); }
  [[nodiscard]] const Cia402DriveConfig& config() const noexcept { return config_; }
  [[nodiscard]] std::uint64_t now_us() const noexcept { return now_us_; }
  [[nodiscard]] bool sdo_silent() const noexcept { return sdo_silent_; }
  [[nodiscard]] bool heartbeat_enabled() const noexcept { return heartbeat_enabled_; }
  [[nodiscard]] ModeRefusal mode_refusal() const noexcept { return mode_refusal_; }

 private:
  struct Pdo {
    std::uint32_t cob_id = hal::canopen::kCobIdInvalid;
    std::uint8_t type = 255;
    std::uint16_t inhibit_100us = 0;   // TPDO sub 3
    std::uint16_t event_timer_ms = 0;  // TPDO sub 5
    std::uint8_t count = 0;
    std::array<std::uint32_t, hal::canopen::kMaxMappedObjects> map{};
    // Run time.
    std::uint32_t sync_counter = 0;  // TPDO: SYNCs since the last synchronous send
    bool sent_once = false;          // TPDO: content of the last send is in last_data
    std::array<std::uint8_t, 8> last_data{};
    std::uint8_t last_len = 0;
    std::uint64_t last_send_us = 0;
    bool pending = false;  // RPDO: data received since the last SYNC
    std::array<std::uint8_t, 8> pending_data{};
    std::uint8_t pending_len = 0;
  };
  struct Delayed {
    hal::CanFrame frame;
    std::uint64_t due_sync = 0;
    std::uint64_t due_us = 0;
    int pdo = 0;         // which TPDO
    bool event = false;  // event-driven (type 254/255): a newer one replaces it while held
  };
  struct SdoAbort {
    std::uint16_t index = 0;
    std::uint8_t subindex = 0;
    std::uint32_t code = 0;
  };
  // An object's properties (exists, size in bytes, writable, mappable into TPDOs / RPDOs).
  struct ObjectInfo {
    bool index_exists = false;
    bool sub_exists = false;
    std::uint8_t size = 0;
    bool writable = false;
    bool tx_mappable = false;
    bool rx_mappable = false;
  };

  void reset_communication_objects() noexcept;
  void reset_application_objects() noexcept;
  void boot() noexcept;  // boot-up message, pre-operational
  void handle_nmt(hal::canopen::NmtCommand c) noexcept;
  void handle_sdo(const hal::CanFrame& f) noexcept;
  void handle_rpdo(int k, const hal::CanFrame& f) noexcept;
  void on_sync() noexcept;
  void advance_time(std::uint64_t us) noexcept;
  void step_state(std::uint16_t cw) noexcept;
  void enter_fault(std::uint16_t code) noexcept;
  void advance_plant(double dt_s) noexcept;
  void plant_advance(double command, double dt_s) noexcept;
  void plant_reset(double x_m) noexcept;
  void send_tpdo(int k) noexcept;
  void send_tpdo_frame(int k, const hal::CanFrame& f) noexcept;
  void release_delayed() noexcept;
  void service_event_tpdos() noexcept;
  bool pack_tpdo(const Pdo& p, hal::CanFrame& f) const noexcept;
  void unpack_rpdo(const Pdo& p, const std::uint8_t* data) noexcept;
  void send(const hal::CanFrame& f, std::uint32_t& counter) noexcept;
  void send_emcy(std::uint16_t code) noexcept;

  [[nodiscard]] ObjectInfo info(std::uint16_t index, std::uint8_t sub) const noexcept;
  // Reads: 0 with value, or an abort code.
  std::uint32_t read(std::uint16_t index, std::uint8_t sub, std::uint32_t& value) const noexcept;
  // Writes by SDO and by RPDO (from_pdo: an abort code is not sent anywhere, the value is just not taken). size:
  // the SDO's data size, 0 when not indicated.
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size,
                      bool from_pdo) noexcept;
  std::uint32_t write_pdo_parameter(std::uint16_t index, std::uint8_t sub, std::uint32_t value) noexcept;
  std::uint32_t check_mapping_entry(bool tx, std::uint32_t entry) const noexcept;

  hal::CanBus& bus_;
  Cia402DriveConfig config_;
  Plant plant_;
  AxisPlantPtr model_;

  // Communication.
  hal::canopen::NmtState nmt_ = hal::canopen::NmtState::pre_operational;
  bool powered_ = false;
  std::uint16_t heartbeat_ms_ = 0;
  std::uint64_t heartbeat_elapsed_us_ = 0;
  std::array<Pdo, kPdoCount> rpdo_{};
  std::array<Pdo, kPdoCount> tpdo_{};
  std::uint64_t now_us_ = 0;
  std::uint64_t last_sync_us_ = 0;
  bool synced_once_ = false;
  std::uint32_t sync_period_us_ = 0;  // 0x1006
  std::uint64_t sync_watch_us_ = 0;   // the node time of the last SYNC (or of the 0x1006 write)
  bool sync_since_elapse_ = false;

  // Application (CiA 402).
  hal::cia402::State state_ = hal::cia402::State::switch_on_disabled;
  std::uint16_t controlword_ = 0;
  bool last_bit7_ = false;
  std::int16_t target_torque_ = 0;
  std::uint16_t max_torque_ = 0;
  std::uint32_t rated_torque_ = 0;
  std::uint8_t polarity_ = 0;
  std::int16_t quick_stop_option_ = 0;
  std::int8_t mode_ = 0;
  std::int8_t mode_display_ = 0;
  std::uint16_t error_code_ = 0;
  std::uint8_t error_register_ = 0;
  std::int16_t torque_actual_ = 0;
  bool internal_limit_ = false;
  int quick_stop_direction_ = 0;
  double applied_force_N_ = 0.0;
  bool applying_sync_ = false;  // (a) of a SYNC: controlword writes wait for (b)
  SyncSample last_sync_{};

  // Fault injection.
  bool heartbeat_enabled_ = true;
  std::uint32_t drop_next_ = 0;
  bool drop_all_ = false;
  std::int32_t encoder_offset_counts_ = 0;
  bool encoder_frozen_ = false;
  std::int32_t frozen_counts_ = 0;
  std::uint32_t delay_us_ = 0;
  std::uint32_t delay_syncs_ = 0;
  bool sdo_silent_ = false;
  std::array<SdoAbort, kMaxSdoAborts> aborts_{};
  std::size_t abort_count_ = 0;
  ModeRefusal mode_refusal_ = ModeRefusal::none;
  std::array<Delayed, kMaxDelayed> delayed_{};
  std::size_t delayed_head_ = 0;
  std::size_t delayed_count_ = 0;

  DriveNodeCounters counters_{};
};

}  // namespace sim_hal
