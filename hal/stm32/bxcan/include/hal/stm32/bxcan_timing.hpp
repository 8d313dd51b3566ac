// Bit timing of the bxCAN from its clock (APB1) and the bitrate, as a constexpr function so a board's configuration
// can be checked at compile time. RM0090: tq = (BRP + 1) / f_APB1, bit time = tq * (1 + (TS1 + 1) + (TS2 + 1)).
#pragma once

#include <cstdint>
#include <optional>

#include "hal/stm32/bxcan_regs.hpp"

namespace hal::stm32::bxcan {

struct BitTiming {
  std::uint16_t prescaler = 0;  // 1..1024 (BRP + 1)
  std::uint8_t bs1 = 0;         // time segment 1 in tq, 1..16 (propagation + phase 1)
  std::uint8_t bs2 = 0;         // time segment 2 in tq, 1..8
  std::uint8_t sjw = 0;         // resynchronisation jump width in tq, 1..4

  [[nodiscard]] constexpr unsigned tq_per_bit() const noexcept { return 1U + bs1 + bs2; }
  // Sample point in per mille of the bit (the end of BS1).
  [[nodiscard]] constexpr unsigned sample_point_permille() const noexcept {
    return (1000U * (1U + bs1) + tq_per_bit() / 2U) / tq_per_bit();
  }
  // The CAN_BTR value (normal mode: SILM and LBKM clear).
  [[nodiscard]] constexpr std::uint32_t btr() const noexcept {
    return (static_cast<std::uint32_t>(prescaler - 1U) << btr::BRP_SHIFT) |
           (static_cast<std::uint32_t>(bs1 - 1U) << btr::TS1_SHIFT) |
           (static_cast<std::uint32_t>(bs2 - 1U) << btr::TS2_SHIFT) |
           (static_cast<std::uint32_t>(sjw - 1U) << btr::SJW_SHIFT);
  }
};

constexpr std::uint32_t kApb1Hz = 42'000'000;  // STM32F405 at 168 MHz, APB1 = HCLK / 4
constexpr std::uint32_t kMaxClassicBitrate = 1'000'000;

// Prescaler, BS1, BS2 and SJW for `bitrate` from `clock_hz`, with the sample point nearest 87.5 % (CiA 301) among
// 8..25 tq per bit; ties go to more tq (finer resynchronisation). BS2 is at least 2 tq: ISO 11898-1's information
// processing time after the sample point is 2 tq (the register would accept 1). SJW = min(BS2, 4), the widest the
// segment allows. No value when no prescaler divides the clock into a whole number of tq per bit (e.g. 800 kbit/s
// from 42 MHz), or when the bitrate is 0 or above 1 Mbit/s.
constexpr std::optional<BitTiming> compute_bit_timing(std::uint32_t clock_hz, std::uint32_t bitrate) noexcept {
  if (bitrate == 0 || bitrate > kMaxClassicBitrate || clock_hz == 0) return std::nullopt;
  std::optional<BitTiming> best;
  std::uint32_t best_err_num = 0;  // |sample point - 7/8| as err_num / (8 * tq)
  std::uint32_t best_tq = 1;
  for (std::uint32_t tq = 25; tq >= 8; --tq) {
    const std::uint32_t per_bit = bitrate * tq;  // <= 25 MHz: 32 bits suffice (no 64-bit divide on the M4)
    if (clock_hz % per_bit != 0) continue;
    const std::uint32_t prescaler = clock_hz / per_bit;
    if (prescaler < 1 || prescaler > 1024) continue;
    for (std::uint32_t bs2 = 2; bs2 <= 8; ++bs2) {
      const std::uint32_t bs1 = tq - 1U - bs2;
      if (bs1 < 1 || bs1 > 16) continue;
      const std::uint32_t sp8 = 8U * (1U + bs1);  // 8 * tq * sample point
      const std::uint32_t err_num = sp8 > 7U * tq ? sp8 - 7U * tq : 7U * tq - sp8;
      // Compare err_num / (8 tq) with best_err_num / (8 best_tq) without division; strict: the first (most tq) wins.
      if (!best || err_num * best_tq < best_err_num * tq) {
        best = BitTiming{static_cast<std::uint16_t>(prescaler), static_cast<std::uint8_t>(bs1),
                         static_cast<std::uint8_t>(bs2), static_cast<std::uint8_t>(bs2 < 4U ? bs2 : 4U)};
        best_err_num = err_num;
        best_tq = tq;
      }
    }
  }
  return best;
}

}  // namespace hal::stm32::bxcan
