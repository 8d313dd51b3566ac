// The bxCAN register map of the STM32F405 (RM0090, "Controller area network (bxCAN)"): offsets from a controller's
// base and the bit names of the reference manual, shared by the driver, the silicon access policy and the host model.
#pragma once

#include <cstdint>

namespace hal::stm32::bxcan {

// Register offsets from the controller's base. The filter block (FMR onwards) exists only in CAN1's register block;
// CAN2 reaches it through CAN1 (see Mmio).
enum class Reg : std::uint16_t {
  MCR = 0x000,
  MSR = 0x004,
  TSR = 0x008,
  RF0R = 0x00C,
  RF1R = 0x010,
  IER = 0x014,
  ESR = 0x018,
  BTR = 0x01C,
  TI0R = 0x180,  // TX mailbox m: TImR, TDTmR, TDLmR, TDHmR at 0x180 + 0x10 * m
  RI0R = 0x1B0,  // RX FIFO f: RIfR, RDTfR, RDLfR, RDHfR at 0x1B0 + 0x10 * f
  FMR = 0x200,
  FM1R = 0x204,
  FS1R = 0x20C,
  FFA1R = 0x214,
  FA1R = 0x21C,
  F0R1 = 0x240,  // filter bank i: FiR1, FiR2 at 0x240 + 8 * i
};

constexpr unsigned kMailboxes = 3;
constexpr unsigned kFifos = 2;
constexpr unsigned kFifoDepth = 3;
constexpr unsigned kFilterBanks = 28;    // shared by CAN1 and CAN2
constexpr unsigned kCan2StartBank = 14;  // CAN2SB: CAN1 owns banks 0..13, CAN2 banks 14..27
constexpr unsigned kBanksPerController = 14;

constexpr Reg at(Reg base, unsigned byte_offset) noexcept {
  return static_cast<Reg>(static_cast<unsigned>(base) + byte_offset);
}
constexpr Reg tir(unsigned mailbox) noexcept { return at(Reg::TI0R, 0x10U * mailbox); }
constexpr Reg tdtr(unsigned mailbox) noexcept { return at(Reg::TI0R, 0x10U * mailbox + 0x4U); }
constexpr Reg tdlr(unsigned mailbox) noexcept { return at(Reg::TI0R, 0x10U * mailbox + 0x8U); }
constexpr Reg tdhr(unsigned mailbox) noexcept { return at(Reg::TI0R, 0x10U * mailbox + 0xCU); }
constexpr Reg rir(unsigned fifo) noexcept { return at(Reg::RI0R, 0x10U * fifo); }
constexpr Reg rdtr(unsigned fifo) noexcept { return at(Reg::RI0R, 0x10U * fifo + 0x4U); }
constexpr Reg rdlr(unsigned fifo) noexcept { return at(Reg::RI0R, 0x10U * fifo + 0x8U); }
constexpr Reg rdhr(unsigned fifo) noexcept { return at(Reg::RI0R, 0x10U * fifo + 0xCU); }
constexpr Reg rfxr(unsigned fifo) noexcept { return fifo == 0 ? Reg::RF0R : Reg::RF1R; }
constexpr Reg fr1(unsigned bank) noexcept { return at(Reg::F0R1, 8U * bank); }
constexpr Reg fr2(unsigned bank) noexcept { return at(Reg::F0R1, 8U * bank + 4U); }

// Bit names as in RM0090.
namespace mcr {
constexpr std::uint32_t INRQ = 1U << 0;
constexpr std::uint32_t SLEEP = 1U << 1;
constexpr std::uint32_t TXFP = 1U << 2;
constexpr std::uint32_t RFLM = 1U << 3;
constexpr std::uint32_t NART = 1U << 4;
constexpr std::uint32_t AWUM = 1U << 5;
constexpr std::uint32_t ABOM = 1U << 6;
constexpr std::uint32_t TTCM = 1U << 7;
constexpr std::uint32_t RESET = 1U << 15;
constexpr std::uint32_t DBF = 1U << 16;
}  // namespace mcr

namespace msr {
constexpr std::uint32_t INAK = 1U << 0;
constexpr std::uint32_t SLAK = 1U << 1;
constexpr std::uint32_t ERRI = 1U << 2;
constexpr std::uint32_t WKUI = 1U << 3;
constexpr std::uint32_t SLAKI = 1U << 4;
}  // namespace msr

namespace tsr {
// Per mailbox m the status byte sits at 8 * m: RQCPm, TXOKm, ALSTm, TERRm, ABRQm.
constexpr std::uint32_t RQCP(unsigned m) noexcept { return 1U << (8U * m + 0U); }
constexpr std::uint32_t TXOK(unsigned m) noexcept { return 1U << (8U * m + 1U); }
constexpr std::uint32_t ALST(unsigned m) noexcept { return 1U << (8U * m + 2U); }
constexpr std::uint32_t TERR(unsigned m) noexcept { return 1U << (8U * m + 3U); }
constexpr std::uint32_t ABRQ(unsigned m) noexcept { return 1U << (8U * m + 7U); }
constexpr unsigned CODE_SHIFT = 24;
constexpr std::uint32_t CODE_MASK = 3U << CODE_SHIFT;
constexpr std::uint32_t TME(unsigned m) noexcept { return 1U << (26U + m); }
constexpr std::uint32_t LOW(unsigned m) noexcept { return 1U << (29U + m); }
}  // namespace tsr

namespace rfr {  // RF0R and RF1R
constexpr std::uint32_t FMP_MASK = 3U;
constexpr std::uint32_t FULL = 1U << 3;
constexpr std::uint32_t FOVR = 1U << 4;
constexpr std::uint32_t RFOM = 1U << 5;
}  // namespace rfr

namespace ier {
constexpr std::uint32_t TMEIE = 1U << 0;
constexpr std::uint32_t FMPIE0 = 1U << 1;
constexpr std::uint32_t FFIE0 = 1U << 2;
constexpr std::uint32_t FOVIE0 = 1U << 3;
constexpr std::uint32_t FMPIE1 = 1U << 4;
constexpr std::uint32_t FFIE1 = 1U << 5;
constexpr std::uint32_t FOVIE1 = 1U << 6;
constexpr std::uint32_t EWGIE = 1U << 8;
constexpr std::uint32_t EPVIE = 1U << 9;
constexpr std::uint32_t BOFIE = 1U << 10;
constexpr std::uint32_t LECIE = 1U << 11;
constexpr std::uint32_t ERRIE = 1U << 15;
constexpr std::uint32_t WKUIE = 1U << 16;
constexpr std::uint32_t SLKIE = 1U << 17;
}  // namespace ier

namespace esr {
constexpr std::uint32_t EWGF = 1U << 0;
constexpr std::uint32_t EPVF = 1U << 1;
constexpr std::uint32_t BOFF = 1U << 2;
constexpr unsigned LEC_SHIFT = 4;
constexpr std::uint32_t LEC_MASK = 7U << LEC_SHIFT;
constexpr std::uint32_t LEC_SET_BY_SOFTWARE = 7U;  // 0b111: never written by hardware, marks "seen"
constexpr unsigned TEC_SHIFT = 16;
constexpr unsigned REC_SHIFT = 24;
}  // namespace esr

namespace btr {
constexpr unsigned BRP_SHIFT = 0;   // BRP[9:0]: prescaler - 1
constexpr unsigned TS1_SHIFT = 16;  // TS1[3:0]: BS1 - 1
constexpr unsigned TS2_SHIFT = 20;  // TS2[2:0]: BS2 - 1
constexpr unsigned SJW_SHIFT = 24;  // SJW[1:0]: SJW - 1
constexpr std::uint32_t LBKM = 1U << 30;
constexpr std::uint32_t SILM = 1U << 31;
}  // namespace btr

// TIxR / RIxR (and the filter bank registers in 32-bit scale share the layout).
namespace ir {
constexpr std::uint32_t TXRQ = 1U << 0;
constexpr std::uint32_t RTR = 1U << 1;
constexpr std::uint32_t IDE = 1U << 2;
constexpr unsigned EXID_SHIFT = 3;   // EXID[17:0] at 20:3 with STID above: the 29-bit id at 31:3
constexpr unsigned STID_SHIFT = 21;  // STID[10:0] at 31:21
}  // namespace ir

namespace dtr {  // TDTxR / RDTxR
constexpr std::uint32_t DLC_MASK = 0xFU;
constexpr unsigned FMI_SHIFT = 8;
}  // namespace dtr

namespace fmr {
constexpr std::uint32_t FINIT = 1U << 0;
constexpr unsigned CAN2SB_SHIFT = 8;
constexpr std::uint32_t CAN2SB_MASK = 0x3FU << CAN2SB_SHIFT;
}  // namespace fmr

}  // namespace hal::stm32::bxcan
