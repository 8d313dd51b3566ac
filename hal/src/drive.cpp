// Names of the drive interface's states and faults, for logs and tools (hal/drive.hpp).
#include "hal/drive.hpp"

namespace hal {

const char* to_string(DriveState s) noexcept {
  switch (s) {
    case DriveState::not_ready: return "not_ready";
    case DriveState::disabled: return "disabled";
    case DriveState::enabling: return "enabling";
    case DriveState::enabled: return "enabled";
    case DriveState::fault: return "fault";
  }
  return "unknown";
}

const char* to_string(DriveFault f) noexcept {
  switch (f) {
    case DriveFault::none: return "none";
    case DriveFault::drive_reported: return "drive_reported";
    case DriveFault::heartbeat_lost: return "heartbeat_lost";
    case DriveFault::feedback_timeout: return "feedback_timeout";
    case DriveFault::boot_failed: return "boot_failed";
    case DriveFault::bus_off: return "bus_off";
    case DriveFault::enable_timeout: return "enable_timeout";
    case DriveFault::state_lost: return "state_lost";
  }
  return "unknown";
}

}  // namespace hal
