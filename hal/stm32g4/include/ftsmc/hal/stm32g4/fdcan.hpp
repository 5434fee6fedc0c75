// Register-level driver for one STM32G4 FDCAN instance, classic CAN frames
// (11- and 29-bit ids, DLC 0..8) at 1 Mbit/s, 500 kbit/s or any rate the
// kernel clock divides exactly. No vendor HAL: the registers and the message
// RAM are as documented in ST's RM0440, chapter 44 "FD controller
// area network (FDCAN)"; section numbers are cited where a fact is used.
//
// UNTESTED ON SILICON. Host unit tests (tests/unit/fdcan_test.cpp) run it
// against a register block and a message RAM in ordinary memory and check
// the values against RM0440 and ST's CMSIS header; no STM32G4 has run it.
// What a board must do before init() (clock, pins, NVIC): docs/fdcan.md.
//
// The driver takes its register block as a reference to FdcanRegisters,
// whose layout equals RM0440 44.4.38 (static_asserts below; the test also
// compares it with CMSIS FDCAN_GlobalTypeDef), and its message RAM as a
// pointer to the instance's 212 words (RM0440 44.3.6: SRAMCAN_BASE +
// instance * 0x350). FdcanPort meets the CanPort contract (hal/can.hpp):
// send() writes the TX FIFO, receive() pops the ring that on_interrupt()
// fills from RX FIFO 0, bus_state() reads PSR.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/spsc_ring.hpp"

namespace ftsmc::hal::stm32g4 {

// ---- register block (RM0440 44.4.38, register map) ----
struct FdcanRegisters {
  volatile uint32_t CREL;    // 0x000 core release
  volatile uint32_t ENDN;    // 0x004 endian (reads 0x87654321)
  uint32_t reserved0;        // 0x008
  volatile uint32_t DBTP;    // 0x00C data bit timing (CAN FD only; unused)
  volatile uint32_t TEST;    // 0x010
  volatile uint32_t RWD;     // 0x014 RAM watchdog
  volatile uint32_t CCCR;    // 0x018 CC control
  volatile uint32_t NBTP;    // 0x01C nominal bit timing
  volatile uint32_t TSCC;    // 0x020
  volatile uint32_t TSCV;    // 0x024
  volatile uint32_t TOCC;    // 0x028
  volatile uint32_t TOCV;    // 0x02C
  uint32_t reserved1[4];     // 0x030..0x03C
  volatile uint32_t ECR;     // 0x040 error counters
  volatile uint32_t PSR;     // 0x044 protocol status
  volatile uint32_t TDCR;    // 0x048
  uint32_t reserved2;        // 0x04C
  volatile uint32_t IR;      // 0x050 interrupt flags (write 1 to clear)
  volatile uint32_t IE;      // 0x054 interrupt enable
  volatile uint32_t ILS;     // 0x058 interrupt line select
  volatile uint32_t ILE;     // 0x05C interrupt line enable
  uint32_t reserved3[8];     // 0x060..0x07C
  volatile uint32_t RXGFC;   // 0x080 global filter configuration
  volatile uint32_t XIDAM;   // 0x084
  volatile uint32_t HPMS;    // 0x088
  uint32_t reserved4;        // 0x08C
  volatile uint32_t RXF0S;   // 0x090 RX FIFO 0 status
  volatile uint32_t RXF0A;   // 0x094 RX FIFO 0 acknowledge
  volatile uint32_t RXF1S;   // 0x098
  volatile uint32_t RXF1A;   // 0x09C
  uint32_t reserved5[8];     // 0x0A0..0x0BC
  volatile uint32_t TXBC;    // 0x0C0 TX buffer configuration
  volatile uint32_t TXFQS;   // 0x0C4 TX FIFO/queue status
  volatile uint32_t TXBRP;   // 0x0C8
  volatile uint32_t TXBAR;   // 0x0CC TX buffer add request
  volatile uint32_t TXBCR;   // 0x0D0
  volatile uint32_t TXBTO;   // 0x0D4
  volatile uint32_t TXBCF;   // 0x0D8
  volatile uint32_t TXBTIE;  // 0x0DC
  volatile uint32_t TXBCIE;  // 0x0E0
  volatile uint32_t TXEFS;   // 0x0E4
  volatile uint32_t TXEFA;   // 0x0E8
};
static_assert(offsetof(FdcanRegisters, CCCR) == 0x018, "RM0440 44.4.6");
static_assert(offsetof(FdcanRegisters, NBTP) == 0x01C, "RM0440 44.4.7");
static_assert(offsetof(FdcanRegisters, ECR) == 0x040, "RM0440 44.4.12");
static_assert(offsetof(FdcanRegisters, PSR) == 0x044, "RM0440 44.4.13");
static_assert(offsetof(FdcanRegisters, IR) == 0x050, "RM0440 44.4.15");
static_assert(offsetof(FdcanRegisters, ILE) == 0x05C, "RM0440 44.4.18");
static_assert(offsetof(FdcanRegisters, RXGFC) == 0x080, "RM0440 44.4.19");
static_assert(offsetof(FdcanRegisters, RXF0S) == 0x090, "RM0440 44.4.22");
static_assert(offsetof(FdcanRegisters, RXF0A) == 0x094, "RM0440 44.4.23");
static_assert(offsetof(FdcanRegisters, TXBC) == 0x0C0, "RM0440 44.4.26");
static_assert(offsetof(FdcanRegisters, TXFQS) == 0x0C4, "RM0440 44.4.27");
static_assert(offsetof(FdcanRegisters, TXBAR) == 0x0CC, "RM0440 44.4.29");
static_assert(offsetof(FdcanRegisters, TXEFA) == 0x0E8, "RM0440 44.4.36");
static_assert(sizeof(FdcanRegisters) == 0x0EC, "last register TXEFA at 0x0E8");

// ---- register bits (RM0440 44.4.x) ----
namespace reg {
// CCCR (44.4.6)
constexpr uint32_t kCccrInit = 1u << 0;
constexpr uint32_t kCccrCce = 1u << 1;
constexpr uint32_t kCccrAsm = 1u << 2;
constexpr uint32_t kCccrCsa = 1u << 3;
constexpr uint32_t kCccrCsr = 1u << 4;
constexpr uint32_t kCccrMon = 1u << 5;
constexpr uint32_t kCccrDar = 1u << 6;
constexpr uint32_t kCccrTest = 1u << 7;
constexpr uint32_t kCccrFdoe = 1u << 8;
constexpr uint32_t kCccrBrse = 1u << 9;
// NBTP (44.4.7): every field holds "value - 1".
constexpr uint32_t kNbtpNtseg2Pos = 0;   // 7 bits
constexpr uint32_t kNbtpNtseg1Pos = 8;   // 8 bits
constexpr uint32_t kNbtpNbrpPos = 16;    // 9 bits
constexpr uint32_t kNbtpNsjwPos = 25;    // 7 bits
constexpr uint32_t kNbtpNtseg2Mask = 0x7Fu;
constexpr uint32_t kNbtpNtseg1Mask = 0xFFu;
constexpr uint32_t kNbtpNbrpMask = 0x1FFu;
constexpr uint32_t kNbtpNsjwMask = 0x7Fu;
// ECR (44.4.12)
constexpr uint32_t kEcrTecPos = 0;   // 8 bits
constexpr uint32_t kEcrRecPos = 8;   // 7 bits
// PSR (44.4.13). Reading PSR resets LEC and DLEC to 7 and clears PXE,
// REDL, RBRS and RESI: the driver reads it in one place (poll_status()).
constexpr uint32_t kPsrLecMask = 0x7u;  // last error code, bits 2:0
constexpr uint32_t kPsrLecNoError = 0u;
constexpr uint32_t kPsrLecNoChange = 7u;
constexpr uint32_t kPsrEp = 1u << 5;
constexpr uint32_t kPsrEw = 1u << 6;
constexpr uint32_t kPsrBo = 1u << 7;
// IR / IE (44.4.15, 44.4.16): same bit positions in both.
constexpr uint32_t kIrRf0n = 1u << 0;   // RX FIFO 0 new message
constexpr uint32_t kIrRf0f = 1u << 1;   // RX FIFO 0 full
constexpr uint32_t kIrRf0l = 1u << 2;   // RX FIFO 0 message lost
constexpr uint32_t kIrMraf = 1u << 14;  // message RAM access failure (sets CCCR.ASM)
constexpr uint32_t kIrEp = 1u << 17;    // error-passive status changed
constexpr uint32_t kIrEw = 1u << 18;    // error-warning status changed
constexpr uint32_t kIrBo = 1u << 19;    // bus-off status changed
constexpr uint32_t kIrAll = 0x00FFFFFFu;  // bits 23:0 defined
// ILS (44.4.17) groups: RXFIFO0 bit 0, BERR (EP) bit 5, PERR (BO, EW) bit 6.
// ILE (44.4.18)
constexpr uint32_t kIleEint0 = 1u << 0;
// RXGFC (44.4.19)
constexpr uint32_t kRxgfcRrfe = 1u << 0;    // reject remote frames, extended
constexpr uint32_t kRxgfcRrfs = 1u << 1;    // reject remote frames, standard
constexpr uint32_t kRxgfcAnfePos = 2;       // 2 bits: non-matching extended: 2 = reject
constexpr uint32_t kRxgfcAnfsPos = 4;       // 2 bits: non-matching standard: 2 = reject
constexpr uint32_t kRxgfcF0om = 1u << 9;    // FIFO 0 overwrite mode (0 = blocking)
constexpr uint32_t kRxgfcLssPos = 16;       // 5 bits: standard filter elements
constexpr uint32_t kRxgfcLsePos = 24;       // 4 bits: extended filter elements
constexpr uint32_t kAnfReject = 2u;
// RXF0S (44.4.22), RXF0A (44.4.23)
constexpr uint32_t kRxf0sFlMask = 0xFu;     // fill level, bits 3:0
constexpr uint32_t kRxf0sGiPos = 8;         // get index, bits 9:8
constexpr uint32_t kRxf0sGiMask = 0x3u;
// TXBC (44.4.26)
constexpr uint32_t kTxbcTfqm = 1u << 24;    // 0 = TX FIFO, 1 = TX queue
// TXFQS (44.4.27)
constexpr uint32_t kTxfqsTfqpiPos = 16;     // put index, bits 17:16
constexpr uint32_t kTxfqsTfqpiMask = 0x3u;
constexpr uint32_t kTxfqsTfqf = 1u << 21;   // FIFO/queue full
}  // namespace reg

// ---- message RAM (RM0440 44.3.6 and figure 670; element formats 44.3.8-44.3.12) ----
// The G4's layout is fixed (no start-address registers): per instance 212
// words = 0x350 bytes, in this order. Offsets in 32-bit words.
namespace ram {
constexpr uint32_t kStdFilterCount = 28;  // 11-bit filter elements, 1 word each (44.3.11)
constexpr uint32_t kExtFilterCount = 8;   // 29-bit filter elements, 2 words each (44.3.12)
constexpr uint32_t kRxFifoElements = 3;   // per RX FIFO, 18 words each (44.3.8: 2 header + 64 data bytes)
constexpr uint32_t kTxEventElements = 3;  // 2 words each (44.3.10)
constexpr uint32_t kTxBuffers = 3;        // 18 words each (44.3.9)
constexpr uint32_t kStdFilterWords = 1;
constexpr uint32_t kExtFilterWords = 2;
constexpr uint32_t kRxElementWords = 18;
constexpr uint32_t kTxEventWords = 2;
constexpr uint32_t kTxElementWords = 18;
constexpr uint32_t kFlssa = 0;                                            // 0x000
constexpr uint32_t kFlesa = kFlssa + kStdFilterCount * kStdFilterWords;  // 0x070
constexpr uint32_t kRf0sa = kFlesa + kExtFilterCount * kExtFilterWords;  // 0x0B0
constexpr uint32_t kRf1sa = kRf0sa + kRxFifoElements * kRxElementWords;  // 0x188
constexpr uint32_t kTefsa = kRf1sa + kRxFifoElements * kRxElementWords;  // 0x260
constexpr uint32_t kTbsa = kTefsa + kTxEventElements * kTxEventWords;    // 0x278
constexpr uint32_t kWords = kTbsa + kTxBuffers * kTxElementWords;        // 212
constexpr uint32_t kInstanceStrideBytes = 0x350;  // FDCANn RAM = SRAMCAN_BASE + (n-1) * 0x350
static_assert(kWords == 212 && kWords * 4 == kInstanceStrideBytes, "RM0440 44.3.6: 212 words, 0x350 bytes");

// Standard filter element (44.3.11, table 417/418).
constexpr uint32_t kSftPos = 30;        // SFT[1:0]: 0 range, 1 dual id, 2 classic mask, 3 off
constexpr uint32_t kSfecPos = 27;       // SFEC[2:0]: 1 = store in RX FIFO 0
constexpr uint32_t kSfid1Pos = 16;      // SFID1[10:0]
constexpr uint32_t kSftDualId = 1u;
constexpr uint32_t kSfecFifo0 = 1u;
// RX element (44.3.8) / TX element (44.3.9): word 0 and word 1.
constexpr uint32_t kXtd = 1u << 30;
constexpr uint32_t kRtr = 1u << 29;
constexpr uint32_t kStdIdPos = 18;      // a standard id is stored in ID[28:18]
constexpr uint32_t kDlcPos = 16;        // DLC[3:0] in word 1, bits 19:16
}  // namespace ram

// ---- nominal bit timing (RM0440 44.3.3 and 44.4.7) ----
// bit time = (1 + tseg1 + tseg2) tq, tq = prescaler / f_kernel; sample point
// at (1 + tseg1) / (1 + tseg1 + tseg2).
struct BitTiming {
  uint16_t prescaler = 0;  // 1..512 (NBRP + 1)
  uint16_t tseg1_tq = 0;   // PROP_SEG + PHASE_SEG1, 1..256 (NTSEG1 + 1)
  uint8_t tseg2_tq = 0;    // PHASE_SEG2, 1..128 (NTSEG2 + 1)
  uint8_t sjw_tq = 0;      // 1..tseg2 (NSJW + 1)

  constexpr uint32_t tq_per_bit() const { return 1u + tseg1_tq + tseg2_tq; }
  constexpr uint32_t sample_point_permille() const {
    return tq_per_bit() == 0 ? 0 : 1000u * (1u + tseg1_tq) / tq_per_bit();
  }
  // The NBTP value (44.4.7: each field is written as value - 1).
  constexpr uint32_t nbtp() const {
    return ((static_cast<uint32_t>(sjw_tq) - 1u) << reg::kNbtpNsjwPos) |
           ((static_cast<uint32_t>(prescaler) - 1u) << reg::kNbtpNbrpPos) |
           ((static_cast<uint32_t>(tseg1_tq) - 1u) << reg::kNbtpNtseg1Pos) |
           ((static_cast<uint32_t>(tseg2_tq) - 1u) << reg::kNbtpNtseg2Pos);
  }
};

// Search bounds (choices, not RM limits): 8..25 tq per bit (at least 8 for
// resynchronisation resolution), sample point in [80 %, 87.5 %], as late as
// the clock allows, SJW = min(tseg2, 4) (44.3.3: "programmable between one
// and four time quanta"; ISO 11898-1: SJW <= PHASE_SEG2). CiA's CANopen bit
// timing table (CiA 301, reproduced in the CANopen devices' manuals, e.g.
// Beckhoff EL6751 "CANopen baud rate and bit timing") recommends 87.5 % up to
// 500 kbit/s but 80 % at 800 kbit/s and 75 % at 1 Mbit/s; at 1 Mbit/s this
// search gives 82.4 % (170 MHz) or 87.5 % (80 MHz), later than CiA's figure:
// fine on a short bench bus, to be revisited for a long one.
constexpr uint32_t kMinTqPerBit = 8;
constexpr uint32_t kMaxTqPerBit = 25;
constexpr uint32_t kMinSamplePointPermille = 800;
constexpr uint32_t kMaxSamplePointPermille = 875;
constexpr uint32_t kMaxSjwTq = 4;
// The lowest rate accepted at all; whether a clock reaches it is
// compute_bit_timing's answer: at most 512 x 25 kernel clocks per bit, i.e.
// >= 13.3 kbit/s at 170 MHz and 12.5 kbit/s at 160 MHz, so there CiA's
// 10 kbit/s is refused and 20 kbit/s is the lowest CiA rate (80 MHz: 10 kbit/s).
constexpr uint32_t kMinBitrate = 10000;
constexpr uint32_t kMaxBitrate = 1000000;   // classic CAN

// Exact timing for `bitrate` from `kernel_hz`: the sample point closest to
// 87.5 % from below, ties to more tq per bit. False (and `out` untouched)
// when no prescaler/tq combination in the bounds gives the rate exactly.
constexpr bool compute_bit_timing(uint32_t kernel_hz, uint32_t bitrate, BitTiming& out) {
  if (bitrate < kMinBitrate || bitrate > kMaxBitrate || kernel_hz == 0) return false;
  bool found = false;
  BitTiming best;
  uint32_t best_sp = 0, best_n = 1;  // best sample point as best_sp / best_n
  for (uint32_t n = kMaxTqPerBit; n >= kMinTqPerBit; --n) {
    const uint32_t per_bit = bitrate * n;  // <= 1e6 * 25: no overflow
    if (kernel_hz % per_bit != 0) continue;
    const uint32_t brp = kernel_hz / per_bit;
    if (brp < 1 || brp > 512) continue;
    const uint32_t sp = n * kMaxSamplePointPermille / 1000u;  // 1 + tseg1, floor: <= 87.5 %
    if (sp * 1000u < n * kMinSamplePointPermille) continue;
    if (found && sp * best_n <= best_sp * n) continue;  // not strictly better
    const uint32_t tseg2 = n - sp;
    if (tseg2 < 1 || sp < 2) continue;
    best.prescaler = static_cast<uint16_t>(brp);
    best.tseg1_tq = static_cast<uint16_t>(sp - 1u);
    best.tseg2_tq = static_cast<uint8_t>(tseg2);
    best.sjw_tq = static_cast<uint8_t>(tseg2 < kMaxSjwTq ? tseg2 : kMaxSjwTq);
    best_sp = sp;
    best_n = n;
    found = true;
  }
  if (found) out = best;
  return found;
}

// ---- acceptance filter list ----
// 11-bit ids to accept into RX FIFO 0; everything else is rejected in
// RXGFC (ANFS = reject). Two ids per dual-id filter element: up to 56.
constexpr uint32_t kMaxStdIds = ram::kStdFilterCount * 2;
struct StdIdList {
  uint16_t id[kMaxStdIds] = {};
  uint8_t count = 0;
  constexpr bool add(uint32_t v) {
    if (count >= kMaxStdIds || v > kCanStdIdMask) return false;
    id[count++] = static_cast<uint16_t>(v);
    return true;
  }
};
// The filter element for ids a and b (SFT = 01 dual id, SFEC = 001 store in
// RX FIFO 0, 44.3.11). For one id, a == b (44.3.6 "Filter for dedicated IDs").
constexpr uint32_t std_filter_dual(uint32_t a, uint32_t b) {
  return (ram::kSftDualId << ram::kSftPos) | (ram::kSfecFifo0 << ram::kSfecPos) |
         ((a & kCanStdIdMask) << ram::kSfid1Pos) | (b & kCanStdIdMask);
}

// ---- the port ----
enum class FdcanStatus : uint8_t {
  kOk = 0,
  kBitTimingInexact = 1,  // no exact bit timing for this kernel clock and bit rate (see compute_bit_timing)
  kTimeout = 2,           // CCCR.INIT or CSA did not read back within kPollLimit reads
  kBadFilterList = 3,     // no ids, or more than kMaxStdIds
  kConfigRejected = 4,    // CCE or a protected register (NBTP, RXGFC, TXBC) did not read back what was written
};
const char* to_string(FdcanStatus s);

struct FdcanConfig {
  uint32_t kernel_clock_hz = 0;  // fdcan_ker_ck after CKDIV (RM0440 44.4.37)
  uint32_t bitrate = 1000000;    // bit/s
  StdIdList accept;              // the only 11-bit ids stored; e.g. accept_list(task::rx_ids()) (accept_list.hpp)
};

// Error frames pushed into the ring when PSR's state bits change (IR.EW/EP/BO):
// flags = kCanFlagError, id = PSR & (BO | EW | EP) at that moment, data[0] =
// TEC, data[1] = REC (ECR), data[2] = PSR.LEC of that read, dlc = 3. The
// control task reacts to any error frame by reading bus_state().
constexpr uint32_t kErrorFrameStateMask = reg::kPsrBo | reg::kPsrEw | reg::kPsrEp;

// RX ring depth: 32 frames = 5 cycles of the control task's 6 frames per
// 1 ms cycle (2 TPDO1, heartbeats, EMCY), against 3 in the hardware FIFO.
constexpr size_t kRxRingDepth = 32;
// Bounded polls of CCCR during init(): the clock-domain crossing delay of
// 44.4.6 ("there can be a delay until the value written to INIT can be read
// back") is a few kernel clocks; 100 000 reads is milliseconds at 170 MHz.
constexpr uint32_t kPollLimit = 100000;

// ---- register access ----
// The driver reaches its registers only through an Io type with
//   uint32_t read(FdcanReg) const;  void write(FdcanReg, uint32_t) const;
// On the MCU that is FdcanMmio (one volatile load or store, inlined); the
// host tests pass a behavioural model of the peripheral instead
// (tests/unit/fdcan_model.hpp), which sees every access in order.
using FdcanReg = volatile uint32_t FdcanRegisters::*;
struct FdcanMmio {
  FdcanMmio(FdcanRegisters& r) : regs(&r) {}  // implicit: FdcanPort port{regs, ram}
  uint32_t read(FdcanReg m) const { return regs->*m; }
  void write(FdcanReg m, uint32_t v) const { regs->*m = v; }
  FdcanRegisters* regs;
};

template <class Io>
class BasicFdcanPort {
 public:
  BasicFdcanPort(Io io, volatile uint32_t* message_ram) : io_(io), ram_(message_ram) {}
  BasicFdcanPort(const BasicFdcanPort&) = delete;
  BasicFdcanPort& operator=(const BasicFdcanPort&) = delete;

  // RM0440 44.3.4 "Software initialization": interrupt line 0 off (ILE = 0)
  // and the ring emptied (a re-init starts clean), leave sleep (CSR = 0, CSA
  // reads 0), INIT = 1 and read back, CCE = 1 and read back, classic CAN with
  // automatic retransmission and restricted operation left (ASM = 0), NBTP,
  // message RAM cleared, filters, RXGFC, TX FIFO mode, each protected
  // register read back (kConfigRejected if one differs), RX FIFO 0 / bus
  // state / message RAM failure interrupts on line 0, then INIT = 0 (read
  // back) to join the bus. On any failure the controller stays in INIT (off
  // the bus): when the final INIT = 0 does not read back in time, INIT = 1 is
  // written again before kTimeout is returned.
  FdcanStatus init(const FdcanConfig& cfg);

  // CanPort (hal/can.hpp). send(): kNotOpen before init, kInvalidFrame for
  // an invalid or error frame, kBusOff while bus-off (the state the
  // interrupt last read) or while CCCR.INIT is set, which the controller
  // does itself on bus-off, kError in restricted operation (a message RAM
  // access failure set CCCR.ASM: the controller sends nothing; recovery is
  // init() again, which clears ASM), kWouldBlock when the 3-element TX FIFO
  // is full (TXFQS.TFQF) or the buffer at the put index still has a request
  // pending (TXBRP/TXBAR: the put index has not caught up with the last add
  // request yet). Nothing is written unless it returns kOk. Never reads PSR.
  CanStatus send(const CanFrame& f);
  CanStatus receive(CanFrame& f) { return rx_.pop(f) ? CanStatus::kOk : CanStatus::kWouldBlock; }
  // The bus state of the last PSR read (poll_status()); the state-change
  // interrupts (IR.EW/EP/BO) make the handler read it on every change.
  BusState bus_state() const { return static_cast<BusState>(state_.load(std::memory_order_relaxed)); }

  // Reads PSR once (its read clears LEC, DLEC and the FD flags) and keeps
  // what it says: the bus state and, when LEC names an error, that error
  // code (last_error_code()). The handler calls it on a state change; an
  // application that watches a bus-off recovery or error counters may call
  // it once per cycle. Returns the PSR value read.
  uint32_t poll_status();
  // PSR.LEC of the last read that saw an error (1 stuff, 2 form, 3 ack,
  // 4 bit1, 5 bit0, 6 CRC; 0 = none seen since init).
  uint8_t last_error_code() const { return last_lec_.load(std::memory_order_relaxed); }
  // A message RAM access failure (IR.MRAF) or CCCR.ASM was seen since init.
  bool restricted() const { return restricted_.load(std::memory_order_relaxed); }

  // The interrupt handler of line 0 (FDCANx_IT0_IRQHandler calls it): clears
  // the flags it handles, copies every element of RX FIFO 0 into the ring,
  // acknowledges them (RXF0A), notes a message RAM access failure
  // (restricted()), and on a bus state change reads PSR once and queues an
  // error frame. Runs in bounded time (at most 3 elements).
  void on_interrupt();

  // Bus-off recovery as RM0440 44.4.13 documents it: on bus-off the
  // controller sets CCCR.INIT itself; once software clears INIT it waits for
  // 129 occurrences of 11 recessive bits and resumes with the error counters
  // reset. Setting INIT changes no configuration and keeps every pending
  // request (44.3.4), so first CCE = 1, which resets TXBRP and TXFQS: frames
  // queued before the bus-off never leave after it. Returns true when it
  // flushed and cleared INIT (bus-off and INIT set, CCE and the INIT clear
  // read back), false otherwise (not bus-off, recovery already running, or
  // the controller did not follow: INIT stays set; init() again is the way
  // out). Never called by the driver itself: the task decides (it latches a
  // fault first).
  bool start_bus_off_recovery();

  // Frames lost: ring full (the task did not drain it), counted per frame,
  // and hardware RX FIFO 0 full (IR.RF0L, the ISR was late), counted per
  // RF0L interrupt: the flag says "at least one frame was lost since it was
  // cleared", so rx_fifo_lost() is a lower bound on the frames lost there.
  // Both should be latched as faults.
  uint32_t rx_overflows() const { return rx_.overflow_count(); }
  uint32_t rx_fifo_lost() const { return fifo_lost_.load(std::memory_order_relaxed); }
  // hal/can.hpp's optional rx_lost(): both kinds, what the control task
  // watches (TaskFault::kFramesLost); a lower bound, as rx_fifo_lost().
  uint32_t rx_lost() const { return rx_overflows() + rx_fifo_lost(); }
  const BitTiming& bit_timing() const { return timing_; }
  bool started() const { return started_; }

  static constexpr BusState bus_state_from_psr(uint32_t psr) {
    if (psr & reg::kPsrBo) return BusState::kBusOff;
    if (psr & reg::kPsrEp) return BusState::kErrorPassive;
    if (psr & reg::kPsrEw) return BusState::kErrorWarning;
    return BusState::kErrorActive;
  }

 private:
  bool wait_cccr(uint32_t mask, uint32_t value) const;
  void read_rx_element(uint32_t index, CanFrame& f) const;
  FdcanStatus configure(const FdcanConfig& cfg, const BitTiming& t);

  uint32_t rd(FdcanReg m) const { return io_.read(m); }
  void wr(FdcanReg m, uint32_t v) const { io_.write(m, v); }

  Io io_;
  volatile uint32_t* ram_;
  SpscRing<kRxRingDepth> rx_;
  std::atomic<uint32_t> fifo_lost_{0};  // written by the ISR only
  std::atomic<uint8_t> state_{static_cast<uint8_t>(BusState::kErrorActive)};
  std::atomic<uint8_t> last_lec_{0};
  std::atomic<bool> restricted_{false};
  BitTiming timing_;
  bool started_ = false;
};

// The port on the MCU's registers (instantiated once, in fdcan.cpp).
using FdcanPort = BasicFdcanPort<FdcanMmio>;
extern template class BasicFdcanPort<FdcanMmio>;

}  // namespace ftsmc::hal::stm32g4

#include "ftsmc/hal/stm32g4/fdcan_port_impl.hpp"
