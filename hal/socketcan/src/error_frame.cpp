#include "hal/socketcan/error_frame.hpp"

#include <linux/can/error.h>

namespace hal::socketcan {

BusState next_bus_state(BusState current, const struct can_frame& error_frame) noexcept {
  const canid_t cls = error_frame.can_id & CAN_ERR_MASK;
  if ((error_frame.can_id & CAN_ERR_FLAG) == 0) return current;
  if ((cls & CAN_ERR_BUSOFF) != 0) return BusState::bus_off;
  BusState next = current;
  if ((cls & CAN_ERR_RESTARTED) != 0) next = BusState::error_active;
  if ((cls & CAN_ERR_CRTL) != 0) {
    const std::uint8_t crtl = error_frame.data[1];
    if ((crtl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0) {
      next = BusState::error_passive;
    } else if ((crtl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0) {
      next = BusState::error_warning;
    } else if ((crtl & CAN_ERR_CRTL_ACTIVE) != 0) {
      next = BusState::error_active;
    }
  }
  return next;
}

bool error_counts(const struct can_frame& error_frame, std::uint8_t& tx_errors, std::uint8_t& rx_errors) noexcept {
  if ((error_frame.can_id & CAN_ERR_FLAG) == 0 || (error_frame.can_id & CAN_ERR_CNT) == 0) return false;
  tx_errors = error_frame.data[6];
  rx_errors = error_frame.data[7];
  return true;
}

}  // namespace hal::socketcan
