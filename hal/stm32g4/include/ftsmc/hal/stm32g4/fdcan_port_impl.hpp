// Definitions of BasicFdcanPort (declared in fdcan.hpp, which includes
// this file at its end): a template, so that the host tests can run the very
// same code against a behavioural model of the peripheral. The MCU build
// instantiates it once for FdcanMmio (fdcan.cpp).
#pragma once

#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace ftsmc::hal::stm32g4 {

template <class Io>
bool BasicFdcanPort<Io>::wait_cccr(uint32_t mask, uint32_t value) const {
  for (uint32_t i = 0; i < kPollLimit; ++i) {
    if ((rd(&FdcanRegisters::CCCR) & mask) == value) return true;
  }
  return false;
}

template <class Io>
FdcanStatus BasicFdcanPort<Io>::init(const FdcanConfig& cfg) {
  started_ = false;
  BitTiming t;
  if (!compute_bit_timing(cfg.kernel_clock_hz, cfg.bitrate, t)) return FdcanStatus::kBitTimingInexact;
  if (cfg.accept.count == 0 || cfg.accept.count > kMaxStdIds) return FdcanStatus::kBadFilterList;

  // A re-init: no interrupt while the controller and the ring are reset
  // (44.4.18 EINT0), then the ring emptied from this side (the consumer's).
  wr(&FdcanRegisters::ILE, 0);
  CanFrame stale;
  while (rx_.pop(stale)) {
  }
  restricted_.store(false, std::memory_order_relaxed);
  last_lec_.store(0, std::memory_order_relaxed);

  // 44.3.4 "Power-down exit": clear CSR, wait until CSA reads 0.
  wr(&FdcanRegisters::CCCR, rd(&FdcanRegisters::CCCR) & ~reg::kCccrCsr);
  if (!wait_cccr(reg::kCccrCsa, 0)) return FdcanStatus::kTimeout;
  // 44.3.4 "Software initialization": INIT = 1, read back before the next
  // write to INIT (44.4.6 note), then CCE = 1 (only while INIT is set).
  wr(&FdcanRegisters::CCCR, rd(&FdcanRegisters::CCCR) | reg::kCccrInit);
  if (!wait_cccr(reg::kCccrInit, reg::kCccrInit)) return FdcanStatus::kTimeout;
  const FdcanStatus c = configure(cfg, t);
  if (c != FdcanStatus::kOk) return c;  // INIT still set: off the bus

  timing_ = t;
  state_.store(static_cast<uint8_t>(BusState::kErrorActive), std::memory_order_relaxed);
  // Leave initialisation: the controller waits for 11 recessive bits and
  // joins the bus; CCE is cleared by hardware with INIT (44.3.4).
  wr(&FdcanRegisters::CCCR, rd(&FdcanRegisters::CCCR) & ~reg::kCccrInit);
  if (!wait_cccr(reg::kCccrInit, 0)) {
    // INIT = 0 did not read back but may still take effect: write INIT = 1
    // so that the last value written keeps the node off the bus.
    wr(&FdcanRegisters::CCCR, reg::kCccrInit);
    (void)wait_cccr(reg::kCccrInit, reg::kCccrInit);
    return FdcanStatus::kTimeout;
  }
  started_ = true;
  return FdcanStatus::kOk;
}

// Everything written while INIT and CCE are set; each protected write read
// back, since a write without CCE in effect is silently ignored (44.4.7,
// 44.4.19, 44.4.26: NBTP would keep its reset timing).
template <class Io>
FdcanStatus BasicFdcanPort<Io>::configure(const FdcanConfig& cfg, const BitTiming& t) {
  // Classic CAN (FDOE = BRSE = 0), automatic retransmission (DAR = 0), no
  // test/monitor/restricted mode (ASM = 0), no transmit pause: only INIT and
  // CCE set. CCE first, then the configuration bits once CCE is in effect.
  wr(&FdcanRegisters::CCCR, rd(&FdcanRegisters::CCCR) | reg::kCccrCce);
  if ((rd(&FdcanRegisters::CCCR) & reg::kCccrCce) == 0) return FdcanStatus::kConfigRejected;
  wr(&FdcanRegisters::CCCR, reg::kCccrInit | reg::kCccrCce);

  const uint32_t nbtp = t.nbtp();
  wr(&FdcanRegisters::NBTP, nbtp);

  // Message RAM: the FDCAN does not initialise it; clear the instance's 212
  // words so that unused filter elements read as disabled (SFEC = 000).
  for (uint32_t i = 0; i < ram::kWords; ++i) ram_[i] = 0;
  uint32_t elements = 0;
  for (uint32_t k = 0; k < cfg.accept.count; k += 2) {
    const uint32_t a = cfg.accept.id[k];
    const uint32_t b = (k + 1 < cfg.accept.count) ? cfg.accept.id[k + 1] : a;
    ram_[ram::kFlssa + elements * ram::kStdFilterWords] = std_filter_dual(a, b);
    ++elements;
  }
  // 44.4.19: LSS = elements, LSE = 0 (no 29-bit filter: the task uses none),
  // non-matching standard and extended frames rejected, remote frames
  // rejected (CANopen here uses none), FIFO 0 blocking (F0OM = 0: a full
  // FIFO drops the new frame and sets RF0L, which is counted).
  const uint32_t rxgfc = (elements << reg::kRxgfcLssPos) | (0u << reg::kRxgfcLsePos) |
                         (reg::kAnfReject << reg::kRxgfcAnfsPos) | (reg::kAnfReject << reg::kRxgfcAnfePos) |
                         reg::kRxgfcRrfs | reg::kRxgfcRrfe;
  wr(&FdcanRegisters::RXGFC, rxgfc);
  const uint32_t txbc = 0;  // TFQM = 0: TX FIFO, frames leave in the order sent (44.3.6 "Tx FIFO")
  wr(&FdcanRegisters::TXBC, txbc);
  if (rd(&FdcanRegisters::NBTP) != nbtp || rd(&FdcanRegisters::RXGFC) != rxgfc ||
      rd(&FdcanRegisters::TXBC) != txbc ||
      (rd(&FdcanRegisters::CCCR) & ~reg::kCccrCsa) != (reg::kCccrInit | reg::kCccrCce)) {
    return FdcanStatus::kConfigRejected;
  }

  // Interrupts, all on line 0 (ILS = 0): RX FIFO 0 new message and message
  // lost, error warning / passive / bus-off changes, message RAM access
  // failure.
  wr(&FdcanRegisters::IR, reg::kIrAll);  // clear stale flags (write 1 to clear, 44.4.15)
  wr(&FdcanRegisters::IE, reg::kIrRf0n | reg::kIrRf0l | reg::kIrEp | reg::kIrEw | reg::kIrBo | reg::kIrMraf);
  wr(&FdcanRegisters::ILS, 0);
  wr(&FdcanRegisters::ILE, reg::kIleEint0);
  return FdcanStatus::kOk;
}

template <class Io>
CanStatus BasicFdcanPort<Io>::send(const CanFrame& f) {
  if (!started_) return CanStatus::kNotOpen;
  if (!frame_is_valid(f) || f.error()) return CanStatus::kInvalidFrame;
  if (bus_state() == BusState::kBusOff) return CanStatus::kBusOff;
  const uint32_t cccr = rd(&FdcanRegisters::CCCR);  // no read side effects
  if (restricted() || (cccr & reg::kCccrAsm)) {
    restricted_.store(true, std::memory_order_relaxed);
    return CanStatus::kError;
  }
  if (cccr & reg::kCccrInit) return CanStatus::kBusOff;  // set by the controller: off the bus
  const uint32_t fqs = rd(&FdcanRegisters::TXFQS);
  if (fqs & reg::kTxfqsTfqf) return CanStatus::kWouldBlock;  // 3 frames pending
  const uint32_t put = (fqs >> reg::kTxfqsTfqpiPos) & reg::kTxfqsTfqpiMask;
  if (put >= ram::kTxBuffers) return CanStatus::kError;  // not a value the RM allows
  // Never overwrite a buffer whose request is still pending: TXFQS can lag
  // an add request (44.4.27: "the effect of add/cancellation requests can be
  // delayed due to a running Tx scan"), and an add request for a pending
  // buffer is ignored (44.4.29), so the frame in it would be corrupted and
  // the new one lost. Retry later instead.
  const uint32_t pending = rd(&FdcanRegisters::TXBRP) | rd(&FdcanRegisters::TXBAR);
  if (pending & (1u << put)) return CanStatus::kWouldBlock;
  // TX buffer element (44.3.9, table 413): T0 id/XTD/RTR, T1 DLC (FDF = BRS
  // = EFC = 0, MM = 0), T2/T3 data bytes 0..7 little-endian.
  volatile uint32_t* e = ram_ + ram::kTbsa + put * ram::kTxElementWords;
  uint32_t t0 = f.extended() ? (ram::kXtd | (f.id & kCanExtIdMask)) : ((f.id & kCanStdIdMask) << ram::kStdIdPos);
  if (f.rtr()) t0 |= ram::kRtr;
  e[0] = t0;
  e[1] = static_cast<uint32_t>(f.dlc) << ram::kDlcPos;
  e[2] = static_cast<uint32_t>(f.data[0]) | (static_cast<uint32_t>(f.data[1]) << 8) |
         (static_cast<uint32_t>(f.data[2]) << 16) | (static_cast<uint32_t>(f.data[3]) << 24);
  e[3] = static_cast<uint32_t>(f.data[4]) | (static_cast<uint32_t>(f.data[5]) << 8) |
         (static_cast<uint32_t>(f.data[6]) << 16) | (static_cast<uint32_t>(f.data[7]) << 24);
  // 44.3.6 "Tx FIFO": request the buffer at the put index.
  wr(&FdcanRegisters::TXBAR, 1u << put);
  return CanStatus::kOk;
}

template <class Io>
uint32_t BasicFdcanPort<Io>::poll_status() {
  const uint32_t psr = rd(&FdcanRegisters::PSR);
  state_.store(static_cast<uint8_t>(bus_state_from_psr(psr)), std::memory_order_relaxed);
  const uint32_t lec = psr & reg::kPsrLecMask;
  if (lec != reg::kPsrLecNoError && lec != reg::kPsrLecNoChange) {
    last_lec_.store(static_cast<uint8_t>(lec), std::memory_order_relaxed);
  }
  return psr;
}

template <class Io>
void BasicFdcanPort<Io>::read_rx_element(uint32_t index, CanFrame& f) const {
  // RX FIFO element (44.3.8, tables 411/412).
  const volatile uint32_t* e = ram_ + ram::kRf0sa + index * ram::kRxElementWords;
  const uint32_t r0 = e[0];
  const uint32_t r1 = e[1];
  const uint32_t d0 = e[2];
  const uint32_t d1 = e[3];
  f.flags = 0;
  if (r0 & ram::kXtd) {
    f.flags |= kCanFlagExtended;
    f.id = r0 & kCanExtIdMask;
  } else {
    f.id = (r0 >> ram::kStdIdPos) & kCanStdIdMask;
  }
  if (r0 & ram::kRtr) f.flags |= kCanFlagRtr;
  const uint32_t dlc = (r1 >> ram::kDlcPos) & 0xFu;
  f.dlc = static_cast<uint8_t>(dlc > kCanMaxDlc ? kCanMaxDlc : dlc);  // classic DLC 9..15 = 8 bytes
  for (uint32_t i = 0; i < 4; ++i) {
    f.data[i] = static_cast<uint8_t>(d0 >> (8 * i));
    f.data[4 + i] = static_cast<uint8_t>(d1 >> (8 * i));
  }
}

template <class Io>
void BasicFdcanPort<Io>::on_interrupt() {
  const uint32_t ir = rd(&FdcanRegisters::IR);
  // Clear first: a frame stored after this sets RF0N again and re-enters.
  wr(&FdcanRegisters::IR,
     ir & (reg::kIrRf0n | reg::kIrRf0f | reg::kIrRf0l | reg::kIrEp | reg::kIrEw | reg::kIrBo | reg::kIrMraf));
  if (ir & reg::kIrMraf) restricted_.store(true, std::memory_order_relaxed);
  if (ir & reg::kIrRf0l) fifo_lost_.store(fifo_lost_.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);

  // 44.3.6 "Rx FIFOs" / 44.3.7: read fill level and get index, read the
  // elements from the get index on, acknowledge once with the last index.
  const uint32_t s = rd(&FdcanRegisters::RXF0S);
  uint32_t fill = s & reg::kRxf0sFlMask;
  if (fill > ram::kRxFifoElements) fill = ram::kRxFifoElements;
  const uint32_t gi = (s >> reg::kRxf0sGiPos) & reg::kRxf0sGiMask;
  if (fill > 0 && gi < ram::kRxFifoElements) {
    uint32_t idx = gi;
    for (uint32_t k = 0; k < fill; ++k) {
      CanFrame f;
      read_rx_element(idx, f);
      rx_.push(f);  // full ring: dropped and counted (spsc_ring.hpp)
      if (k + 1 < fill) idx = (idx + 1 == ram::kRxFifoElements) ? 0 : idx + 1;
    }
    wr(&FdcanRegisters::RXF0A, idx);  // get index := idx + 1 (44.4.23)
  }

  if (ir & (reg::kIrEp | reg::kIrEw | reg::kIrBo)) {
    const uint32_t psr = poll_status();
    const uint32_t ecr = rd(&FdcanRegisters::ECR);
    CanFrame e;
    e.flags = kCanFlagError;
    e.id = psr & kErrorFrameStateMask;
    e.dlc = 3;
    e.data[2] = static_cast<uint8_t>(psr & reg::kPsrLecMask);
    e.data[0] = static_cast<uint8_t>(ecr >> reg::kEcrTecPos);
    e.data[1] = static_cast<uint8_t>((ecr >> reg::kEcrRecPos) & 0x7Fu);
    rx_.push(e);
  }
}

template <class Io>
bool BasicFdcanPort<Io>::start_bus_off_recovery() {
  if (bus_state() != BusState::kBusOff) return false;
  const uint32_t cccr = rd(&FdcanRegisters::CCCR);
  if ((cccr & reg::kCccrInit) == 0) return false;  // recovery sequence already running
  // Flush: CCE = 1 resets TXBRP and TXFQS (44.3.4), so the requests queued
  // before the bus-off are gone; the TX FIFO restarts at put index 0.
  wr(&FdcanRegisters::CCCR, reg::kCccrInit | reg::kCccrCce);
  if ((rd(&FdcanRegisters::CCCR) & reg::kCccrCce) == 0) return false;
  wr(&FdcanRegisters::CCCR, 0);  // INIT = 0; CCE follows INIT in hardware (44.3.4)
  return wait_cccr(reg::kCccrInit, 0);
}

}  // namespace ftsmc::hal::stm32g4
