// What every fuzz target shares: a reader over the fuzzer's bytes (front to back, so that a seed is easy to write by
// hand: tests/fuzz/make_seeds.py) and the invariant check that makes libFuzzer report a violation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "hal/can.hpp"

namespace fuzz {

// Little-endian fields from the input; past its end every field reads 0 (so every input is a complete run).
class Reader {
 public:
  Reader(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}
  [[nodiscard]] bool empty() const noexcept { return pos_ >= size_; }
  [[nodiscard]] std::size_t remaining() const noexcept { return pos_ < size_ ? size_ - pos_ : 0; }
  std::uint8_t u8() noexcept { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() noexcept { return static_cast<std::uint16_t>(u8() | u8() << 8); }
  std::uint32_t u32() noexcept { return static_cast<std::uint32_t>(u16()) | static_cast<std::uint32_t>(u16()) << 16; }
  std::int32_t i32() noexcept { return static_cast<std::int32_t>(u32()); }
  // Any 32 bits as a float: NaNs, infinities, denormals and the extremes all come out of random bytes.
  float f32() noexcept {
    const std::uint32_t b = u32();
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
  }
  // A frame as its fields: flags (extended, remote, FD: the low 3 bits), id (32 bits, beyond the masks too), len
  // (any byte) and 8 data bytes (64 when it says FD).
  hal::CanFrame frame() noexcept {
    hal::CanFrame f;
    f.flags = static_cast<std::uint8_t>(u8() & 0x07U);
    f.id = u32();
    f.len = u8();
    const std::size_t n = (f.flags & hal::CanFrame::kFd) != 0 ? hal::CanFrame::kMaxFdData : 8;
    for (std::size_t i = 0; i < n; ++i) f.data[i] = u8();
    return f;
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

// Frames the loopback bus accepts: the id masked to its width and the length clamped, so that the node or the master
// sees the frame (an invalid frame would only test the bus's refusal).
inline hal::CanFrame sendable(hal::CanFrame f) noexcept {
  f.flags = static_cast<std::uint8_t>(f.flags & (hal::CanFrame::kExtended | hal::CanFrame::kRemote));
  f.id &= (f.flags & hal::CanFrame::kExtended) != 0 ? hal::CanFrame::kExtendedIdMask : hal::CanFrame::kStandardIdMask;
  f.len = static_cast<std::uint8_t>(f.len % 9U);
  if ((f.flags & hal::CanFrame::kRemote) != 0) f.data.fill(0);
  return f;
}

}  // namespace fuzz

// An invariant broken: say which, then abort() so that libFuzzer saves the input as a crash-* file.
#define FUZZ_CHECK(cond)                                                                  \
  do {                                                                                    \
    if (!(cond)) {                                                                        \
      std::fprintf(stderr, "%s:%d: invariant violated: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                       \
    }                                                                                     \
  } while (false)
