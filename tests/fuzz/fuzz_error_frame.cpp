// fuzz_error_frame: hal::socketcan's reading of SocketCAN error frames (next_bus_state, error_counts) over arbitrary
// can_frame contents and any valid state before: the state after is always a valid BusState, and the documented
// precedence holds (bus-off wins, a non-error frame changes nothing).
#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>
#include <cstring>

#include "fuzz_input.hpp"
#include "hal/socketcan/error_frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Reader in(data, size);
  auto state = static_cast<hal::BusState>(in.u8() % 4);
  // Several frames in a row, as the backend reads them: the state carries over.
  while (!in.empty()) {
    struct can_frame f;
    std::memset(&f, 0, sizeof f);
    f.can_id = in.u32();
    f.can_dlc = in.u8();
    for (auto& b : f.data) b = in.u8();
    const hal::BusState next = hal::socketcan::next_bus_state(state, f);
    FUZZ_CHECK(static_cast<std::uint8_t>(next) <= 3);
    if ((f.can_id & CAN_ERR_FLAG) == 0) FUZZ_CHECK(next == state);
    if ((f.can_id & CAN_ERR_FLAG) != 0 && (f.can_id & CAN_ERR_BUSOFF) != 0) FUZZ_CHECK(next == hal::BusState::bus_off);
    std::uint8_t tx = 0;
    std::uint8_t rx = 0;
    const bool counts = hal::socketcan::error_counts(f, tx, rx);
    FUZZ_CHECK(counts == ((f.can_id & CAN_ERR_FLAG) != 0 && (f.can_id & CAN_ERR_CNT) != 0));
    if (counts) FUZZ_CHECK(tx == f.data[6] && rx == f.data[7]);
    state = next;
  }
  return 0;
}
