// SocketCAN error frames (CAN_ERR_FLAG, linux/can/error.h) read as the controller's bus state. Pure functions, so
// they are testable without a kernel that has CAN.
#pragma once

#include <linux/can.h>

#include <cstdint>

#include "hal/can.hpp"

namespace hal::socketcan {

// The bus state after `error_frame`, given the state before it. Bus off wins over everything in the same frame; a
// restart (CAN_ERR_RESTARTED) returns to error active; a controller-state report (CAN_ERR_CRTL, data[1]) sets the
// state it names (passive over warning over active when several bits are set). Anything else (protocol errors, lost
// arbitration, unspecified controller problems) leaves the state as it was.
BusState next_bus_state(BusState current, const struct can_frame& error_frame) noexcept;

// The controller's error counters, when the frame carries them (CAN_ERR_CNT: data[6] transmit, data[7] receive).
bool error_counts(const struct can_frame& error_frame, std::uint8_t& tx_errors, std::uint8_t& rx_errors) noexcept;

}  // namespace hal::socketcan
