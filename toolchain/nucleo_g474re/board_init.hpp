// NUCLEO-G474RE start-up: clock tree to 170 MHz from the board's HSE crystal,
// FDCAN1 clock and pins, its NVIC line. Written against an Io type with
//   uint32_t read(uintptr_t address);  void write(uintptr_t address, uint32_t value);
// so that the same code runs on the part (BoardMmio: one volatile access)
// and on the host against a register model that checks what it writes
// (tests/mcu/nucleo_board_test.cpp). UNTESTED ON SILICON (docs/mcu.md).
//
// Sources: RM0440 rev. 8 (STM32G4 reference manual) for registers and
// formulas; ST's CMSIS stm32g474xx.h for base addresses and IRQ numbers;
// UM2505 (STM32G4 Nucleo-64 boards) for the 24 MHz HSE crystal X3.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ftsmc/hal/stm32g4/accept_list.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace ftsmc::nucleo_g474re {

// ---- memory map (RM0440 2.2.2; stm32g474xx.h: APB1PERIPH_BASE 0x40000000,
// AHB1PERIPH_BASE 0x40020000, AHB2PERIPH_BASE 0x48000000) ----
constexpr uintptr_t kPwrBase = 0x40007000u;      // APB1 + 0x7000
constexpr uintptr_t kRccBase = 0x40021000u;      // AHB1 + 0x1000
constexpr uintptr_t kFlashRBase = 0x40022000u;   // AHB1 + 0x2000 (flash interface registers)
constexpr uintptr_t kGpioaBase = 0x48000000u;    // AHB2 + 0x0000
constexpr uintptr_t kFdcan1Base = 0x40006400u;   // APB1 + 0x6400
constexpr uintptr_t kSramcanBase = 0x4000A400u;  // APB1 + 0xA400 (FDCAN1's message RAM first)
constexpr uintptr_t kNvicIser0 = 0xE000E100u;    // ARMv7-M ARM B3.4.4, NVIC_ISER0
constexpr uintptr_t kSystCsr = 0xE000E010u;      // ARMv7-M ARM B3.3.2 (SysTick)
constexpr uintptr_t kSystRvr = 0xE000E014u;
constexpr uintptr_t kSystCvr = 0xE000E018u;

// ---- registers (address = base + offset, RM0440 section named) ----
namespace reg {
constexpr uintptr_t kRccCr = kRccBase + 0x00u;        // 7.4.1 RCC_CR
constexpr uintptr_t kRccCfgr = kRccBase + 0x08u;      // 7.4.3 RCC_CFGR
constexpr uintptr_t kRccPllcfgr = kRccBase + 0x0Cu;   // 7.4.4 RCC_PLLCFGR
constexpr uintptr_t kRccAhb2enr = kRccBase + 0x4Cu;   // 7.4.15 RCC_AHB2ENR
constexpr uintptr_t kRccApb1enr1 = kRccBase + 0x58u;  // 7.4.17 RCC_APB1ENR1
constexpr uintptr_t kRccCcipr = kRccBase + 0x88u;     // 7.4.26 RCC_CCIPR
constexpr uintptr_t kPwrCr5 = kPwrBase + 0x80u;       // 6.4 PWR_CR5
constexpr uintptr_t kPwrSr2 = kPwrBase + 0x14u;       // 6.4 PWR_SR2
constexpr uintptr_t kFlashAcr = kFlashRBase + 0x00u;  // 3.7.1 FLASH_ACR
constexpr uintptr_t kGpioaModer = kGpioaBase + 0x00u; // 9.4.1 GPIOx_MODER
constexpr uintptr_t kGpioaOspeedr = kGpioaBase + 0x08u; // 9.4.3 GPIOx_OSPEEDR
constexpr uintptr_t kGpioaAfrh = kGpioaBase + 0x24u;  // 9.4.10 GPIOx_AFRH
}  // namespace reg

namespace bit {
// RCC_CR (7.4.1)
constexpr uint32_t kHseOn = 1u << 16, kHseRdy = 1u << 17, kHseByp = 1u << 18;
constexpr uint32_t kPllOn = 1u << 24, kPllRdy = 1u << 25;
// RCC_CFGR (7.4.3): SW[1:0], SWS[3:2] (3 = PLL), HPRE[7:4] (0xxx /1, 1000 /2),
// PPRE1[10:8], PPRE2[13:11] (0xx = /1)
constexpr uint32_t kSwMask = 0x3u, kSwPll = 0x3u;
constexpr uint32_t kSwsMask = 0x3u << 2, kSwsPll = 0x3u << 2;
constexpr uint32_t kHprePos = 4, kHpreMask = 0xFu << 4, kHpreDiv2 = 0x8u << 4;
constexpr uint32_t kPpre1Mask = 0x7u << 8, kPpre2Mask = 0x7u << 11;
// RCC_PLLCFGR (7.4.4): PLLSRC[1:0] (3 = HSE), PLLM[7:4] = M - 1, PLLN[14:8] = N,
// PLLPEN 16, PLLQEN 20, PLLREN 24, PLLR[26:25] = R / 2 - 1
constexpr uint32_t kPllSrcHse = 0x3u;
constexpr uint32_t kPllmPos = 4, kPllnPos = 8, kPllRen = 1u << 24, kPllrPos = 25;
// RCC_AHB2ENR (7.4.15) GPIOAEN; RCC_APB1ENR1 (7.4.17) FDCANEN, PWREN
constexpr uint32_t kGpioaEn = 1u << 0;
constexpr uint32_t kFdcanEn = 1u << 25, kPwrEn = 1u << 28;
// RCC_CCIPR (7.4.26): FDCANSEL[25:24]: 00 HSE, 01 PLL "Q", 10 PCLK1
constexpr uint32_t kFdcanSelPos = 24, kFdcanSelMask = 0x3u << 24, kFdcanSelHse = 0x0u;
// PWR_CR5 (6.4): R1MODE = 0 selects range 1 boost mode (reset value 1)
constexpr uint32_t kR1Mode = 1u << 8;
// PWR_SR2 (6.4): VOSF = 1 while the regulator is changing level
constexpr uint32_t kVosf = 1u << 10;
// FLASH_ACR (3.7.1): LATENCY[3:0], PRFTEN 8, ICEN 9, DCEN 10
constexpr uint32_t kLatencyMask = 0xFu, kPrften = 1u << 8, kIcen = 1u << 9, kDcen = 1u << 10;
}  // namespace bit

// ---- the clock plan (one table; the host test checks it against RM0440) ----
// UM2505 "HSE clock (high-speed external clock)": the Nucleo-64 G4 boards
// carry a 24 MHz crystal (X3) on PF0-OSC_IN / PF1-OSC_OUT.
constexpr uint32_t kHseHz = 24000000u;
// RM0440 7.2 "PLL": f_VCO = f_in * N / M, f_PLLR = f_VCO / R; the PLL input
// after M must lie in 2.66..16 MHz, f_VCO in 96..344 MHz, f_PLLR <= 170 MHz.
// 24 MHz / 6 = 4 MHz, x 85 = 340 MHz, / 2 = 170 MHz.
constexpr uint32_t kPllM = 6, kPllN = 85, kPllR = 2;
constexpr uint32_t kSysclkHz = kHseHz / kPllM * kPllN / kPllR;
static_assert(kSysclkHz == 170000000u, "SYSCLK 170 MHz");
// HCLK = PCLK1 = PCLK2 = SYSCLK (AHB and APB prescalers 1).
constexpr uint32_t kHclkHz = kSysclkHz;
// RM0440 3.3.3 table "Number of wait states according to CPU clock (HCLK)
// frequency", range 1 boost mode: 34 MHz per wait state step, 4 WS up to 170 MHz.
constexpr uint32_t kFlashLatencyWs = (kHclkHz - 1u) / 34000000u;
static_assert(kFlashLatencyWs == 4u, "170 MHz in range 1 boost: 4 wait states");
// FDCAN kernel clock: the HSE crystal itself (FDCANSEL = HSE). A crystal
// (tens of ppm) is inside CAN's oscillator tolerance; HSI16's +-1 % is not.
constexpr uint32_t kFdcanKernelHz = kHseHz;
constexpr uint32_t kCanBitrate = 1000000u;

// FDCAN1 on the board: PA11 = FDCAN1_RX, PA12 = FDCAN1_TX, alternate function
// 9 (STM32G474 datasheet DS12288, "Alternate function" table, port A AF9).
// The NUCLEO has no CAN transceiver: the user wires one to these pins.
constexpr uint32_t kCanRxPin = 11, kCanTxPin = 12, kCanAf = 9;
// stm32g474xx.h IRQn_Type: FDCAN1_IT0_IRQn = 21.
constexpr uint32_t kFdcan1It0Irqn = 21;
// SysTick at 1 kHz from HCLK (CLKSOURCE = processor clock).
constexpr uint32_t kSysTickHz = 1000u;
constexpr uint32_t kSysTickReload = kHclkHz / kSysTickHz - 1u;
static_assert(kSysTickReload <= 0xFFFFFFu, "SysTick reload is 24 bits");

// Bounded polls: 1 000 000 reads is several ms even at 170 MHz; HSE start-up
// takes up to 2 ms (datasheet tSU(HSE)), PLL lock about 40 us.
constexpr uint32_t kPollLimit = 1000000u;
// RM0440 7.2 "System clock (SYSCLK) selection" (switching to a SYSCLK
// above 80 MHz): switch with the AHB prescaler at /2 and keep
// it for at least 1 us before /1. 1 us = 170 cycles at 170 MHz; a register
// read takes at least one, so 200 reads of RCC_CFGR cover it.
constexpr uint32_t kHpreDiv2HoldReads = 200u;

// Numbered status of the start-up; the image keeps it in g_ftsmc_board_status.
enum class BoardStatus : uint8_t {
  kOk = 0,
  kHseTimeout = 1,        // HSERDY never set: no crystal, or solder bridges changed
  kPllTimeout = 2,        // PLLRDY never set
  kVoltageTimeout = 3,    // PWR_SR2.VOSF never cleared after entering boost mode
  kFlashLatency = 4,      // FLASH_ACR.LATENCY did not read back the value written
  kSwitchTimeout = 5,     // RCC_CFGR.SWS never showed the PLL
  kFdcanInit = 6,         // the FDCAN driver's init() failed (see fdcan_status)
};

// One volatile access per call: the part's Io.
struct BoardMmio {
  uint32_t read(uintptr_t a) const { return *reinterpret_cast<volatile uint32_t*>(a); }
  void write(uintptr_t a, uint32_t v) const { *reinterpret_cast<volatile uint32_t*>(a) = v; }
};

namespace detail {
template <class Io>
bool poll(Io& io, uintptr_t a, uint32_t mask, uint32_t want) {
  for (uint32_t i = 0; i < kPollLimit; ++i) {
    if ((io.read(a) & mask) == want) return true;
  }
  return false;
}
template <class Io>
void set_bits(Io& io, uintptr_t a, uint32_t clear, uint32_t set) {
  io.write(a, (io.read(a) & ~clear) | set);
}
}  // namespace detail

// The PLLCFGR value of the plan: HSE source, M, N, R output enabled (P and Q off).
constexpr uint32_t pllcfgr_value() {
  return bit::kPllSrcHse | ((kPllM - 1u) << bit::kPllmPos) | (kPllN << bit::kPllnPos) | bit::kPllRen |
         ((kPllR / 2u - 1u) << bit::kPllrPos);
}

// RCC/PWR/FLASH from reset (HSI16, range 1 normal, 0 WS) to 170 MHz on the
// PLL from HSE, in the order RM0440 requires: boost mode before the faster
// clock (6.1 "Dynamic voltage scaling management"), wait states before the switch (3.3.3), the PLL configured
// while off (7.4.4: "to be written only when the PLL is disabled").
template <class Io>
BoardStatus init_clocks(Io& io) {
  using namespace detail;
  set_bits(io, reg::kRccApb1enr1, 0u, bit::kPwrEn);
  (void)io.read(reg::kRccApb1enr1);  // the enable takes effect before PWR is touched
  set_bits(io, reg::kPwrCr5, bit::kR1Mode, 0u);
  if (!poll(io, reg::kPwrSr2, bit::kVosf, 0u)) return BoardStatus::kVoltageTimeout;

  set_bits(io, reg::kRccCr, bit::kHseByp, bit::kHseOn);  // a crystal, not an external clock
  if (!poll(io, reg::kRccCr, bit::kHseRdy, bit::kHseRdy)) return BoardStatus::kHseTimeout;

  io.write(reg::kRccPllcfgr, pllcfgr_value());
  set_bits(io, reg::kRccCr, 0u, bit::kPllOn);
  if (!poll(io, reg::kRccCr, bit::kPllRdy, bit::kPllRdy)) return BoardStatus::kPllTimeout;

  set_bits(io, reg::kFlashAcr, bit::kLatencyMask, kFlashLatencyWs | bit::kPrften | bit::kIcen | bit::kDcen);
  if ((io.read(reg::kFlashAcr) & bit::kLatencyMask) != kFlashLatencyWs) return BoardStatus::kFlashLatency;

  set_bits(io, reg::kRccCfgr, bit::kHpreMask | bit::kPpre1Mask | bit::kPpre2Mask | bit::kSwMask,
           bit::kHpreDiv2 | bit::kSwPll);
  if (!poll(io, reg::kRccCfgr, bit::kSwsMask, bit::kSwsPll)) return BoardStatus::kSwitchTimeout;
  for (uint32_t i = 0; i < kHpreDiv2HoldReads; ++i) (void)io.read(reg::kRccCfgr);
  set_bits(io, reg::kRccCfgr, bit::kHpreMask, 0u);
  return BoardStatus::kOk;
}

// FDCAN1: kernel clock from HSE, bus clock on, PA11/PA12 in AF9.
template <class Io>
void init_fdcan_clock_and_pins(Io& io) {
  using namespace detail;
  set_bits(io, reg::kRccCcipr, bit::kFdcanSelMask, bit::kFdcanSelHse << bit::kFdcanSelPos);
  set_bits(io, reg::kRccApb1enr1, 0u, bit::kFdcanEn);
  set_bits(io, reg::kRccAhb2enr, 0u, bit::kGpioaEn);
  (void)io.read(reg::kRccAhb2enr);  // the enable takes effect before GPIOA is touched
  // AFRH: 4 bits per pin from pin 8 (9.4.10); MODER: 2 bits per pin, 10 = AF (9.4.1).
  set_bits(io, reg::kGpioaAfrh, (0xFu << ((kCanRxPin - 8u) * 4u)) | (0xFu << ((kCanTxPin - 8u) * 4u)),
           (kCanAf << ((kCanRxPin - 8u) * 4u)) | (kCanAf << ((kCanTxPin - 8u) * 4u)));
  // OSPEEDR: 2 bits per pin, 10 = high speed (9.4.3), as ST's examples set CAN pins.
  set_bits(io, reg::kGpioaOspeedr, (0x3u << (kCanRxPin * 2u)) | (0x3u << (kCanTxPin * 2u)),
           (0x2u << (kCanRxPin * 2u)) | (0x2u << (kCanTxPin * 2u)));
  set_bits(io, reg::kGpioaModer, (0x3u << (kCanRxPin * 2u)) | (0x3u << (kCanTxPin * 2u)),
           (0x2u << (kCanRxPin * 2u)) | (0x2u << (kCanTxPin * 2u)));
}

// The driver's configuration for this board: one source for the kernel clock.
template <size_t N>
ftsmc::hal::stm32g4::FdcanConfig fdcan_config(const uint8_t (&node_id)[N]) {
  ftsmc::hal::stm32g4::FdcanConfig c;
  c.kernel_clock_hz = kFdcanKernelHz;
  c.bitrate = kCanBitrate;
  c.accept = ftsmc::hal::stm32g4::accept_list(ftsmc::task::rx_ids(node_id));
  return c;
}

// FDCAN1 interrupt line 0 in the NVIC (ISER is write-1-to-set).
template <class Io>
void enable_fdcan_irq(Io& io) {
  io.write(kNvicIser0 + 4u * (kFdcan1It0Irqn / 32u), 1u << (kFdcan1It0Irqn % 32u));
}

}  // namespace ftsmc::nucleo_g474re
