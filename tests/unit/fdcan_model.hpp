// A behavioural model of one STM32G4 FDCAN instance for host tests, written
// from RM0440 chapter 44 (the Bosch M_CAN core it documents), not from the
// driver. The driver reaches it through ModelIo (the Io of BasicFdcanPort):
// every register access goes through read()/write(), in program order, so
// the model can give registers the behaviour plain memory lacks:
//
//  - INIT crosses into the CAN kernel clock domain: a written INIT value reads
//    back only after kInitSyncAccesses further register accesses (44.4.6:
//    "there can be a delay until the value written to INIT can be read back");
//    writing INIT again before it read back is counted as a violation.
//  - CCE is writable only while INIT reads 1 and is cleared with INIT (44.3.4).
//    Setting CCE resets HPMS, RXF0S, RXF1S, TXFQS, TXBRP, TXBTO, TXBCF and
//    TXEFS (44.3.4 "Software initialization").
//  - Protected registers (NBTP, DBTP, TEST, RWD, TSCC, TOCC, TDCR, RXGFC,
//    XIDAM, TXBC and CCCR's configuration bits) ignore writes unless INIT and
//    CCE are both 1; ASM can be cleared at any time (44.4.6).
//  - IR is write-1-to-clear (44.4.15); read-only registers ignore writes.
//  - PSR reads reset LEC and DLEC to 7 ("no change") and clear PXE, REDL,
//    RBRS and RESI (44.4.13).
//  - TX FIFO mode (44.3.6 "Tx FIFO"): an add request (TXBAR) for the buffer at
//    the put index sets its TXBRP bit and advances the put index; a request
//    for a buffer already pending is ignored (44.4.29). The FIFO drains one
//    frame at a time at the bit rate NBTP gives with the kernel clock
//    (44.3.3), after the 11 recessive bits a node waits for when INIT is
//    cleared; a sent frame clears its TXBRP bit, sets TXBTO, advances the get
//    index and appears on the modelled bus (sent()).
//  - RX FIFO 0 (44.3.6 "Rx FIFOs", 44.4.22-23): an accepted frame (RM0440's
//    filter path, fdcan_oracle::filter_std) is stored at the put index; full
//    and blocking (F0OM = 0): dropped, RXF0S.RF0L and IR.RF0L set; full and
//    overwrite (F0OM = 1): the oldest element is overwritten. RXF0A advances
//    the get index past the acknowledged element.
//  - Bus-off (44.4.13): BO set, INIT set by hardware, pending requests kept;
//    once software clears INIT the node counts 129 sequences of 11 recessive
//    bits, then resumes error-active with the error counters reset.
//  - A message RAM access failure sets IR.MRAF and CCCR.ASM (44.4.15, 44.3.4
//    "Restricted operation mode"): a node in restricted operation sends no
//    data frames; its requests stay pending.
//
// Simplifications (stated, not hidden): a frame on the bus takes its
// unstuffed length (a lower bound: stuff bits add up to 20 %); frames from
// other nodes arrive whole at deliver() and never collide with ours; no Tx
// scan delay (TXBAR reads 0 after the write that set it unless a test
// pokes it); no timestamps, TX events, RX FIFO 1, CAN FD.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "fdcan_oracle.hpp"
#include "ftsmc/hal/can.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace fdcan_model {

using ftsmc::hal::CanFrame;
using ftsmc::hal::stm32g4::FdcanReg;
using ftsmc::hal::stm32g4::FdcanRegisters;

// Bit positions from RM0440 44.4 (independent of the driver's reg:: names).
namespace bit {
constexpr uint32_t kInit = 1u << 0, kCce = 1u << 1, kAsm = 1u << 2, kCsa = 1u << 3, kCsr = 1u << 4;
// CCCR bits writable only while INIT and CCE (MON, DAR, TEST, FDOE, BRSE,
// PXHD, EFBI, TXP, NISO) and ASM, whose set is protected.
constexpr uint32_t kCccrProtected = (1u << 5) | (1u << 6) | (1u << 7) | (1u << 8) | (1u << 9) | (1u << 12) |
                                    (1u << 13) | (1u << 14) | (1u << 15);
constexpr uint32_t kPsrLecMask = 0x7u, kPsrDlecMask = 0x7u << 8;
constexpr uint32_t kPsrEp = 1u << 5, kPsrEw = 1u << 6, kPsrBo = 1u << 7;
constexpr uint32_t kPsrReadClear = (1u << 11) | (1u << 12) | (1u << 13) | (1u << 14);  // RESI RBRS REDL PXE
constexpr uint32_t kIrRf0n = 1u << 0, kIrRf0f = 1u << 1, kIrRf0l = 1u << 2, kIrMraf = 1u << 14;
constexpr uint32_t kIrEp = 1u << 17, kIrEw = 1u << 18, kIrBo = 1u << 19;
constexpr uint32_t kRxf0sF0f = 1u << 24, kRxf0sRf0l = 1u << 25;
constexpr uint32_t kTxfqsTfqf = 1u << 21;
constexpr uint32_t kRxgfcF0om = 1u << 9;
}  // namespace bit

// Reset values (RM0440 44.4.38).
constexpr uint32_t kResetCccr = 0x00000001u, kResetNbtp = 0x06000A03u, kResetPsr = 0x00000707u,
                   kResetTxfqs = 0x00000003u;
constexpr uint32_t kInitSyncAccesses = 4;     // register accesses until a written INIT reads back
constexpr uint32_t kBusIdleBits = 11;         // 44.3.4: 11 recessive bits before joining
constexpr uint32_t kRecoverySequences = 129;  // 44.4.13: 129 x 11 recessive bits after bus-off
constexpr uint32_t kFifo = 3;                 // TX buffers, RX FIFO 0 elements (44.3.6)

struct Model {
  FdcanRegisters regs{};
  volatile uint32_t* ram;  // the instance's 212 words
  uint32_t kernel_hz = 170000000;

  // Fault injection.
  uint32_t init_sync_accesses = kInitSyncAccesses;  // latency of the next INIT write
  bool cce_stuck = false;                           // CCE writes do not take effect
  FdcanReg drop_writes_to = nullptr;                // this register ignores every write

  // What the driver did (read by tests).
  uint32_t psr_reads = 0;
  uint32_t init_rewritten_before_readback = 0;
  uint32_t protected_writes_ignored = 0;
  uint32_t add_requests = 0, add_requests_ignored = 0, add_requests_off_put_index = 0;
  uint32_t max_add_requests_between_bits = 0;
  uint32_t rx_accepted = 0, rx_rejected = 0, rx_dropped = 0, rx_overwritten = 0;
  std::vector<std::pair<FdcanReg, uint32_t>> writes;  // every register write, in order

  explicit Model(volatile uint32_t* message_ram) : ram(message_ram) {
    regs.CREL = 0x32141218u;
    regs.ENDN = 0x87654321u;
    regs.DBTP = 0x00000A33u;
    regs.CCCR = kResetCccr;
    regs.NBTP = kResetNbtp;
    regs.TOCC = 0xFFFF0000u;
    regs.TOCV = 0x0000FFFFu;
    regs.PSR = kResetPsr;
    regs.XIDAM = 0x1FFFFFFFu;
    regs.TXFQS = kResetTxfqs;
  }

  // ---- the driver's side ----
  uint32_t read(FdcanReg m) {
    tick_access();
    if (m == &FdcanRegisters::PSR) {
      const uint32_t v = regs.PSR;
      ++psr_reads;
      regs.PSR = (v & ~(bit::kPsrLecMask | bit::kPsrDlecMask | bit::kPsrReadClear)) | 0x7u | (0x7u << 8);
      return v;
    }
    if (m == &FdcanRegisters::ECR) {
      const uint32_t v = regs.ECR;
      regs.ECR = v & ~(0xFFu << 16);  // CEL clears on read
      return v;
    }
    return regs.*m;
  }

  void write(FdcanReg m, uint32_t v) {
    tick_access();
    writes.emplace_back(m, v);
    if (m == drop_writes_to) return;
    const bool init = regs.CCCR & bit::kInit;
    const bool cce = regs.CCCR & bit::kCce;
    if (m == &FdcanRegisters::CCCR) return write_cccr(v);
    if (m == &FdcanRegisters::IR) {
      regs.IR = regs.IR & ~v;
      return;
    }
    if (m == &FdcanRegisters::IE || m == &FdcanRegisters::ILS || m == &FdcanRegisters::ILE ||
        m == &FdcanRegisters::TXBTIE || m == &FdcanRegisters::TXBCIE || m == &FdcanRegisters::RXF1A ||
        m == &FdcanRegisters::TXEFA || m == &FdcanRegisters::TXBCR) {
      regs.*m = v;
      return;
    }
    if (m == &FdcanRegisters::NBTP || m == &FdcanRegisters::DBTP || m == &FdcanRegisters::TEST ||
        m == &FdcanRegisters::RWD || m == &FdcanRegisters::TSCC || m == &FdcanRegisters::TOCC ||
        m == &FdcanRegisters::TDCR || m == &FdcanRegisters::RXGFC || m == &FdcanRegisters::XIDAM ||
        m == &FdcanRegisters::TXBC) {
      if (init && cce) {
        regs.*m = v;
      } else {
        ++protected_writes_ignored;
      }
      return;
    }
    if (m == &FdcanRegisters::RXF0A) return write_rxf0a(v);
    if (m == &FdcanRegisters::TXBAR) return write_txbar(v);
    // CREL, ENDN, TSCV, TOCV, ECR, PSR, HPMS, RXF0S, RXF1S, TXFQS, TXBRP,
    // TXBTO, TXBCF, TXEFS: read-only, the write has no effect.
  }

  // ---- the rest of the world ----
  // The CAN bus runs for `us` microseconds (bit time from NBTP and kernel_hz).
  void advance_us(uint64_t us) {
    tick_ns_ += us * 1000u;
    const uint64_t bit_ns = bit_time_ns();
    while (tick_ns_ >= bit_ns) {
      tick_ns_ -= bit_ns;
      run_bit();
    }
    adds_since_bit_ = 0;
  }
  // Lets every pending INIT synchronisation finish (time passes).
  void settle() {
    while (init_pending_) tick_access();
  }
  // A frame from another node, received whole.
  void deliver(const CanFrame& f) {
    if (!on_bus() || (regs.CCCR & bit::kCsa)) return;
    if (!accepted(f)) {
      ++rx_rejected;
      return;
    }
    ++rx_accepted;
    uint32_t s = regs.RXF0S;
    uint32_t fill = s & 0xFu, gi = (s >> 8) & 3u, pi = (s >> 16) & 3u;
    if (fill >= kFifo) {
      if ((regs.RXGFC & bit::kRxgfcF0om) == 0) {  // blocking: the new frame is lost
        ++rx_dropped;
        regs.RXF0S = s | bit::kRxf0sRf0l;
        regs.IR |= bit::kIrRf0l;
        return;
      }
      ++rx_overwritten;  // overwrite: the oldest goes, get index moves on
      gi = (gi + 1) % kFifo;
      fill = kFifo - 1;
    }
    store_rx_element(pi, f);
    pi = (pi + 1) % kFifo;
    ++fill;
    s = (s & bit::kRxf0sRf0l) | fill | (gi << 8) | (pi << 16) | (fill == kFifo ? bit::kRxf0sF0f : 0u);
    regs.RXF0S = s;
    regs.IR |= bit::kIrRf0n | (fill == kFifo ? bit::kIrRf0f : 0u);
  }
  // The transmit error counter passed 255 (44.4.13): bus-off.
  void bus_off() {
    regs.PSR = (regs.PSR & ~(bit::kPsrLecMask)) | bit::kPsrBo | bit::kPsrEp | bit::kPsrEw | 0x3u;  // LEC 3: ack error
    regs.ECR = (regs.ECR & ~0xFFu) | 0xF8u;
    regs.CCCR |= bit::kInit;  // set by hardware, at once
    regs.IR |= bit::kIrBo | bit::kIrEp | bit::kIrEw;
    in_flight_bits_ = 0;
    recovery_ = true;
    recovery_seq_ = 0;
    idle_run_ = 0;
  }
  // An error counter crossed 96 (warning) or 128 (passive) with `lec` the
  // last error code (44.4.13: 1 stuff, 2 form, 3 ack, 4 bit1, 5 bit0, 6 CRC).
  void error_state(bool warning, bool passive, uint32_t lec) {
    const uint32_t old = regs.PSR;
    uint32_t p = (old & ~(bit::kPsrEw | bit::kPsrEp | bit::kPsrLecMask)) | (lec & 7u);
    if (warning) p |= bit::kPsrEw;
    if (passive) p |= bit::kPsrEp;
    regs.PSR = p;
    if ((old ^ p) & bit::kPsrEw) regs.IR |= bit::kIrEw;
    if ((old ^ p) & bit::kPsrEp) regs.IR |= bit::kIrEp;
  }
  // The Tx handler could not read the message RAM in time (44.4.15 MRAF):
  // the FDCAN enters restricted operation by itself.
  void message_ram_access_failure() {
    regs.IR |= bit::kIrMraf;
    regs.CCCR |= bit::kAsm;
  }

  // Interrupt line 0 (44.4.17 groups, 44.4.18 EINT0).
  bool line0() const {
    const uint32_t active = regs.IR & regs.IE;
    if ((regs.ILE & 1u) == 0 || active == 0) return false;
    uint32_t on0 = 0;
    const uint32_t groups[7] = {0x7u, 0x38u, 0x1C0u, 0x1E00u, 0xE000u, 0x30000u, 0xFC0000u};
    for (int g = 0; g < 7; ++g) {
      if ((regs.ILS & (1u << g)) == 0) on0 |= groups[g];
    }
    return (active & on0) != 0;
  }
  // Runs the handler while line 0 is asserted (at most `limit` times).
  template <class Port>
  uint32_t service(Port& port, uint32_t limit = 8) {
    uint32_t n = 0;
    while (line0() && n < limit) {
      port.on_interrupt();
      ++n;
    }
    return n;
  }

  bool on_bus() const { return (regs.CCCR & bit::kInit) == 0 && !init_pending_clear(); }
  bool recovering() const { return recovery_; }
  const std::vector<CanFrame>& sent() const { return sent_; }
  std::vector<CanFrame> take_sent() {
    std::vector<CanFrame> v;
    v.swap(sent_);
    return v;
  }
  uint64_t bit_time_ns() const {
    const uint32_t n = regs.NBTP;
    const uint64_t brp = ((n >> 16) & 0x1FFu) + 1, tseg1 = ((n >> 8) & 0xFFu) + 1, tseg2 = (n & 0x7Fu) + 1;
    const uint64_t ticks = brp * (1 + tseg1 + tseg2);
    return ticks * 1000000000ull / kernel_hz;  // exact for the rates the driver accepts at 170/80 MHz
  }
  // Unstuffed frame length including the 3-bit intermission (ISO 11898-1).
  static uint32_t frame_bits(const CanFrame& f) {
    const uint32_t data = f.rtr() ? 0u : 8u * f.dlc;
    return (f.extended() ? 67u : 47u) + data;
  }

 private:
  bool init_pending_ = false;
  bool init_target_ = true;
  uint32_t init_left_ = 0;
  uint64_t tick_ns_ = 0;
  uint32_t join_left_ = 0;        // recessive bits still to see before joining
  uint32_t in_flight_bits_ = 0;   // bits of the frame on the wire still to send
  uint32_t in_flight_buf_ = 0;
  bool recovery_ = false;
  uint32_t recovery_seq_ = 0, idle_run_ = 0;
  uint32_t adds_since_bit_ = 0;
  std::vector<CanFrame> sent_;

  bool init_pending_clear() const { return init_pending_ && !init_target_; }

  void tick_access() {
    if (!init_pending_) return;
    if (init_left_ > 0) --init_left_;
    if (init_left_ == 0) apply_init(init_target_);
  }

  void apply_init(bool set) {
    init_pending_ = false;
    const bool was = regs.CCCR & bit::kInit;
    if (set) {
      regs.CCCR |= bit::kInit;
      in_flight_bits_ = 0;  // transfer stops; the request stays pending
    } else {
      regs.CCCR &= ~(bit::kInit | bit::kCce);  // CCE is cleared with INIT
      if (was) {
        join_left_ = kBusIdleBits;
        idle_run_ = 0;
      }
    }
  }

  void write_cccr(uint32_t v) {
    const uint32_t old = regs.CCCR;
    const bool init = old & bit::kInit, cce = old & bit::kCce;
    uint32_t n = old;
    // CSR: clock stop request; CSA follows at once (no pending transfer).
    n = (v & bit::kCsr) ? (n | bit::kCsr | bit::kCsa) : (n & ~(bit::kCsr | bit::kCsa));
    // Configuration bits and ASM set: only with INIT and CCE; ASM clear always.
    if (init && cce) {
      n = (n & ~(bit::kCccrProtected | bit::kAsm)) | (v & (bit::kCccrProtected | bit::kAsm));
    } else {
      if ((v ^ old) & bit::kCccrProtected) ++protected_writes_ignored;
      if ((v & bit::kAsm) == 0) n &= ~bit::kAsm;
    }
    // CCE: only while INIT reads 1.
    if (init && !cce_stuck) n = (v & bit::kCce) ? (n | bit::kCce) : (n & ~bit::kCce);
    regs.CCCR = n;
    if (!cce && (n & bit::kCce)) reset_on_cce();
    // INIT: crosses the clock domain. A write while the previous value has
    // not read back yet is the misuse 44.4.6 warns of: counted, and the
    // newest value wins.
    const bool want = v & bit::kInit;
    if (init_pending_) {
      ++init_rewritten_before_readback;
    } else if (want == init) {
      return;
    }
    init_pending_ = true;
    init_target_ = want;
    init_left_ = init_sync_accesses;
    init_sync_accesses = kInitSyncAccesses;
    if (init_left_ == 0) apply_init(want);
  }

  void reset_on_cce() {
    regs.HPMS = 0;
    regs.RXF0S = 0;
    regs.RXF1S = 0;
    regs.TXFQS = kResetTxfqs;
    regs.TXBRP = 0;
    regs.TXBTO = 0;
    regs.TXBCF = 0;
    regs.TXEFS = 0;
    in_flight_bits_ = 0;
  }

  void write_rxf0a(uint32_t v) {
    regs.RXF0A = v;
    const uint32_t s = regs.RXF0S;
    const uint32_t fill = s & 0xFu, gi = (s >> 8) & 3u, pi = (s >> 16) & 3u;
    const uint32_t ai = v & 7u;
    if (fill == 0 || ai >= kFifo) return;
    const uint32_t n = (ai + kFifo - gi) % kFifo + 1;  // elements acknowledged
    if (n > fill) return;                              // beyond the fill level: no effect
    const uint32_t f = fill - n;
    regs.RXF0S = (s & bit::kRxf0sRf0l) | f | (((ai + 1) % kFifo) << 8) | (pi << 16);
  }

  void write_txbar(uint32_t v) {
    regs.TXBAR = 0;  // no Tx scan running: taken at once
    for (uint32_t b = 0; b < kFifo; ++b) {
      if ((v & (1u << b)) == 0) continue;
      ++add_requests;
      if (regs.TXBRP & (1u << b)) {
        ++add_requests_ignored;
        continue;
      }
      const uint32_t q = regs.TXFQS;
      const uint32_t free = q & 7u, get = (q >> 8) & 3u, put = (q >> 16) & 3u;
      if (b != put || free == 0) ++add_requests_off_put_index;
      regs.TXBRP |= 1u << b;
      const uint32_t nput = (put + 1) % kFifo, nfree = free > 0 ? free - 1 : 0;
      regs.TXFQS = nfree | (get << 8) | (nput << 16) | (nfree == 0 ? bit::kTxfqsTfqf : 0u);
      ++adds_since_bit_;
      if (adds_since_bit_ > max_add_requests_between_bits) max_add_requests_between_bits = adds_since_bit_;
    }
  }

  bool accepted(const CanFrame& f) const {
    if (f.extended()) {
      const uint32_t lse = (regs.RXGFC >> 24) & 0xFu;
      const uint32_t anfe = (regs.RXGFC >> 2) & 3u;
      if (f.rtr() && (regs.RXGFC & 1u)) return false;
      return lse == 0 && anfe == 0;  // no extended filter modelled: ANFE decides
    }
    return fdcan_oracle::filter_std(regs, ram, f.id, f.rtr()) == fdcan_oracle::Dest::kFifo0;
  }

  void store_rx_element(uint32_t index, const CanFrame& f) {
    volatile uint32_t* e = ram + fdcan_oracle::cmsis::SRAMCAN_RF0SA / 4 + index * 18;  // 44.3.8
    e[0] = f.extended() ? ((1u << 30) | (f.id & 0x1FFFFFFFu)) : ((f.id & 0x7FFu) << 18);
    if (f.rtr()) e[0] = e[0] | (1u << 29);
    e[1] = static_cast<uint32_t>(f.dlc) << 16;
    e[2] = f.data[0] | (f.data[1] << 8) | (f.data[2] << 16) | (static_cast<uint32_t>(f.data[3]) << 24);
    e[3] = f.data[4] | (f.data[5] << 8) | (f.data[6] << 16) | (static_cast<uint32_t>(f.data[7]) << 24);
  }

  CanFrame tx_element(uint32_t b) const {
    const volatile uint32_t* t = ram + fdcan_oracle::cmsis::SRAMCAN_TFQSA / 4 + b * 18;  // 44.3.9
    CanFrame f;
    const uint32_t t0 = t[0];
    if (t0 & (1u << 30)) {
      f.flags |= ftsmc::hal::kCanFlagExtended;
      f.id = t0 & 0x1FFFFFFFu;
    } else {
      f.id = (t0 >> 18) & 0x7FFu;
    }
    if (t0 & (1u << 29)) f.flags |= ftsmc::hal::kCanFlagRtr;
    const uint32_t dlc = (t[1] >> 16) & 0xFu;
    f.dlc = static_cast<uint8_t>(dlc > 8 ? 8 : dlc);
    const uint32_t d0 = t[2], d1 = t[3];
    for (int i = 0; i < 4; ++i) {
      f.data[i] = static_cast<uint8_t>(d0 >> (8 * i));
      f.data[4 + i] = static_cast<uint8_t>(d1 >> (8 * i));
    }
    return f;
  }

  // One nominal bit time of the bus.
  void run_bit() {
    if (!on_bus()) return;
    if (in_flight_bits_ > 0) {
      if (--in_flight_bits_ == 0) finish_tx();
      return;
    }
    ++idle_run_;  // bus idle: recessive
    if (recovery_) {
      if (idle_run_ < kRecoverySequences * kBusIdleBits) return;
      recovery_ = false;
      join_left_ = 0;
      regs.PSR &= ~(bit::kPsrBo | bit::kPsrEp | bit::kPsrEw);
      regs.ECR = 0;
      regs.IR |= bit::kIrBo | bit::kIrEp | bit::kIrEw;
      return;
    }
    if (join_left_ > 0) {  // integrating: 11 recessive bits first
      --join_left_;
      return;
    }
    if (regs.CCCR & bit::kAsm) return;  // restricted operation: no data frames
    const uint32_t q = regs.TXFQS;
    const uint32_t get = (q >> 8) & 3u;
    if ((regs.TXBRP & (1u << get)) == 0) return;
    in_flight_buf_ = get;
    in_flight_bits_ = frame_bits(tx_element(get));
  }

  void finish_tx() {
    const uint32_t b = in_flight_buf_;
    sent_.push_back(tx_element(b));
    regs.TXBRP &= ~(1u << b);
    regs.TXBTO |= 1u << b;
    const uint32_t q = regs.TXFQS;
    const uint32_t free = (q & 7u) + 1, put = (q >> 16) & 3u, get = (((q >> 8) & 3u) + 1) % kFifo;
    regs.TXFQS = free | (get << 8) | (put << 16);
    idle_run_ = 0;
  }
};

// The Io a BasicFdcanPort uses to reach the model.
struct ModelIo {
  Model* m;
  uint32_t read(FdcanReg r) const { return m->read(r); }
  void write(FdcanReg r, uint32_t v) const { m->write(r, v); }
};

}  // namespace fdcan_model
