// The CAN interface's portable helpers (hal/can.hpp, hal/src/can.cpp): the names of states and statuses, frame
// validity, and the acceptance filter rule every backend follows.
#include <catch2/catch.hpp>
#include <cstdint>
#include <string>

#include "hal/can.hpp"

using hal::BusState;
using hal::CanFilter;
using hal::CanFrame;
using hal::CanStatus;

namespace {

CanFrame frame(std::uint32_t id, std::uint8_t len = 0, std::uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.len = len;
  f.flags = flags;
  for (std::size_t i = 0; i < len && i < f.data.size() && (flags & CanFrame::kRemote) == 0; ++i)
    f.data[i] = static_cast<std::uint8_t>(i + 1);
  return f;
}

}  // namespace

TEST_CASE("can: to_string names every state and status", "[can]") {
  CHECK(std::string(hal::to_string(BusState::error_active)) == "error_active");
  CHECK(std::string(hal::to_string(BusState::error_warning)) == "error_warning");
  CHECK(std::string(hal::to_string(BusState::error_passive)) == "error_passive");
  CHECK(std::string(hal::to_string(BusState::bus_off)) == "bus_off");
  CHECK(std::string(hal::to_string(CanStatus::ok)) == "ok");
  CHECK(std::string(hal::to_string(CanStatus::would_block)) == "would_block");
  CHECK(std::string(hal::to_string(CanStatus::bus_off)) == "bus_off");
  CHECK(std::string(hal::to_string(CanStatus::invalid_frame)) == "invalid_frame");
  CHECK(std::string(hal::to_string(CanStatus::io_error)) == "io_error");
  CHECK(std::string(hal::to_string(static_cast<BusState>(99))) == "unknown");
}

TEST_CASE("can: is_valid checks ids, lengths and flags", "[can]") {
  CHECK(hal::is_valid(frame(0x000)));
  CHECK(hal::is_valid(frame(0x7FF, 8)));
  CHECK_FALSE(hal::is_valid(frame(0x800)));
  CHECK_FALSE(hal::is_valid(frame(0x123, 9)));
  CHECK(hal::is_valid(frame(0x1FFFFFFF, 8, CanFrame::kExtended)));
  CHECK_FALSE(hal::is_valid(frame(0x20000000, 0, CanFrame::kExtended)));
  // Remote: len is the requested length, no data; no remote frames in CAN FD.
  CHECK(hal::is_valid(frame(0x123, 8, CanFrame::kRemote)));
  CHECK_FALSE(hal::is_valid(frame(0x123, 9, CanFrame::kRemote)));
  CHECK_FALSE(hal::is_valid(frame(0x123, 0, CanFrame::kRemote | CanFrame::kFd)));
  // CAN FD lengths: 0..8, 12, 16, 20, 24, 32, 48, 64.
  for (int len = 0; len <= 70; ++len) {
    const bool fd_length =
        len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 || len == 48 || len == 64;
    INFO("len " << len);
    CHECK(hal::is_valid(frame(0x10, static_cast<std::uint8_t>(len), CanFrame::kFd)) == fd_length);
  }
  CHECK(hal::is_valid(frame(0x1234567, 64, CanFrame::kFd | CanFrame::kExtended)));
  CHECK_FALSE(hal::is_valid(frame(0x10, 0, 1U << 5)));  // unknown flag
}

TEST_CASE("can: accepts applies id, mask and the extended bit", "[can]") {
  CHECK(hal::accepts(nullptr, 0, frame(0x123)));
  const CanFilter only_0x120_block[] = {{0x120, 0x7F0, false}};
  CHECK(hal::accepts(only_0x120_block, 1, frame(0x120)));
  CHECK(hal::accepts(only_0x120_block, 1, frame(0x12F)));
  CHECK(hal::accepts(only_0x120_block, 1, frame(0x12F, 2, CanFrame::kRemote)));
  CHECK_FALSE(hal::accepts(only_0x120_block, 1, frame(0x130)));
  CHECK_FALSE(hal::accepts(only_0x120_block, 1, frame(0x120, 0, CanFrame::kExtended)));  // format must match
  const CanFilter ext_any[] = {{0, 0, true}};
  CHECK(hal::accepts(ext_any, 1, frame(0x1ABCDEF, 0, CanFrame::kExtended)));
  CHECK_FALSE(hal::accepts(ext_any, 1, frame(0x123)));
  const CanFilter two[] = {{0x100, 0x7FF, false}, {0x200, 0x7FF, false}};
  CHECK(hal::accepts(two, 2, frame(0x200)));
  CHECK_FALSE(hal::accepts(two, 2, frame(0x300)));
  // An id bit outside the 11-bit range that the mask keeps: nothing can match.
  const CanFilter impossible[] = {{0x1000, 0x1FFF, false}};
  CHECK_FALSE(hal::accepts(impossible, 1, frame(0x000)));
}
