// The NUCLEO-G474RE start-up (toolchain/nucleo_g474re/board_init.hpp) run on
// the host against a model of the registers it touches, with the expected
// values computed here from RM0440's formulas and tables (transcribed in
// this file, not taken from the board header): the PLL output, the flash
// wait states, the order of the steps, FDCAN1's clock and pins, the NVIC
// line, and the FDCAN driver's bit timing at the board's kernel clock
// against the FDCAN behavioural model (tests/unit/fdcan_model.hpp).
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <vector>

#include "board_init.hpp"
#include "fdcan_model.hpp"

namespace {

// ---- transcribed facts (independent of board_init.hpp) ----
constexpr double kBoardHseHz = 24e6;        // UM2505: X3, 24 MHz crystal
constexpr double kTargetSysclkHz = 170e6;   // the part's maximum (range 1 boost)
// RM0440 7.2 "PLL": input after M in [2.66, 16] MHz, VCO in [96, 344] MHz, N in [8, 127].
constexpr double kPllInMinHz = 2.66e6, kPllInMaxHz = 16e6, kVcoMinHz = 96e6, kVcoMaxHz = 344e6;
// RM0440 3.3.3, wait states vs HCLK in range 1 boost mode: upper bound (MHz) of 0..4 WS.
constexpr double kBoostWsUpperMHz[] = {34, 68, 102, 136, 170};
// Addresses (stm32g474xx.h bases + RM0440 offsets).
constexpr uintptr_t RCC = 0x40021000u, PWR = 0x40007000u, FLASH_R = 0x40022000u, GPIOA = 0x48000000u;
constexpr uintptr_t RCC_CR = RCC + 0x00, RCC_CFGR = RCC + 0x08, RCC_PLLCFGR = RCC + 0x0C, RCC_AHB2ENR = RCC + 0x4C,
                    RCC_APB1ENR1 = RCC + 0x58, RCC_CCIPR = RCC + 0x88, PWR_SR2 = PWR + 0x14, PWR_CR5 = PWR + 0x80,
                    FLASH_ACR = FLASH_R + 0x00, GPIOA_MODER = GPIOA + 0x00, GPIOA_OSPEEDR = GPIOA + 0x08, GPIOA_AFRH = GPIOA + 0x24,
                    NVIC_ISER0 = 0xE000E100u;
constexpr int kFdcan1It0Irqn = 21;  // stm32g474xx.h IRQn_Type

// A model of the registers the start-up touches, from RM0440:
//  - a peripheral's registers ignore writes while its RCC enable is off
//    (PWR: APB1ENR1.PWREN bit 28; GPIOA: AHB2ENR.GPIOAEN bit 0);
//  - RCC_CR: HSERDY follows HSEON, PLLRDY follows PLLON (if HSE is ready and
//    the PLL source is HSE), each after kLatency reads of RCC_CR;
//  - RCC_PLLCFGR is ignored while PLLON (7.4.4), counted as a violation;
//  - RCC_CFGR.SWS follows SW after kLatency reads; switching to the PLL is
//    refused while PLLRDY is 0; the state at the switch is kept for the tests;
//  - PWR_SR2.VOSF reads 1 for kLatency reads after R1MODE changes;
//  - reset values: RCC_CR 0x63 (HSI16 on and ready), CFGR 0x5 (HSI16),
//    PLLCFGR 0x1000, PWR_CR5 0x100 (R1MODE = 1), FLASH_ACR 0x600,
//    GPIOA_MODER 0xABFFFFFF and GPIOA_OSPEEDR 0x0C000000 (9.4.1, 9.4.3: port A).
struct Regs {
  static constexpr int kLatency = 3;
  std::map<uintptr_t, uint32_t> r = {{RCC_CR, 0x63u}, {RCC_CFGR, 0x5u}, {RCC_PLLCFGR, 0x1000u},
                                     {PWR_CR5, 0x100u}, {FLASH_ACR, 0x600u}, {GPIOA_MODER, 0xABFFFFFFu},
                                     {GPIOA_OSPEEDR, 0x0C000000u}};
  bool hse_works = true;
  int hse_count = -1, pll_count = -1, sws_count = -1, vosf_count = 0;
  uint32_t pllcfgr_writes_while_on = 0, writes_ignored = 0;
  struct AtSwitch {
    bool seen = false;
    uint32_t acr = 0, cr5 = 0, cfgr = 0;
  } at_switch;
  uint64_t accesses = 0, access_at_pll_sws = 0, access_at_hpre_div1 = 0;
  std::vector<std::pair<uintptr_t, uint32_t>> writes;

  uint32_t& at(uintptr_t a) { return r[a]; }

  uint32_t read(uintptr_t a) {
    ++accesses;
    if (a == RCC_CR) {
      uint32_t& cr = at(RCC_CR);
      if ((cr & (1u << 16)) && hse_works && hse_count >= 0 && --hse_count < 0) cr |= 1u << 17;
      if ((cr & (1u << 24)) && pll_count >= 0 && --pll_count < 0) cr |= 1u << 25;
    }
    if (a == RCC_CFGR && sws_count >= 0 && --sws_count < 0) {
      uint32_t& c = at(RCC_CFGR);
      c = (c & ~0xCu) | ((c & 3u) << 2);
      if ((c & 0xCu) == 0xCu) access_at_pll_sws = accesses;
    }
    if (a == PWR_SR2) {
      uint32_t& s = at(PWR_SR2);
      if (vosf_count > 0 && --vosf_count == 0) s &= ~(1u << 10);
    }
    return at(a);
  }

  void write(uintptr_t a, uint32_t v) {
    ++accesses;
    writes.emplace_back(a, v);
    if ((a & ~0xFFFu) == PWR && !(at(RCC_APB1ENR1) & (1u << 28))) { ++writes_ignored; return; }
    if ((a & ~0x3FFu) == GPIOA && !(at(RCC_AHB2ENR) & 1u)) { ++writes_ignored; return; }
    const uint32_t old = at(a);
    if (a == RCC_CR) {
      uint32_t nv = (v & ~((1u << 17) | (1u << 25))) | (old & ((1u << 17) | (1u << 25)));
      if (!(v & (1u << 16))) nv &= ~(1u << 17);
      if (!(v & (1u << 24))) nv &= ~(1u << 25);
      if ((v & (1u << 16)) && !(old & (1u << 16))) hse_count = kLatency;
      const bool pll_ok = (old & (1u << 17)) && (at(RCC_PLLCFGR) & 3u) == 3u;
      if ((v & (1u << 24)) && !(old & (1u << 24)) && pll_ok) pll_count = kLatency;
      at(a) = nv;
      return;
    }
    if (a == RCC_PLLCFGR && (at(RCC_CR) & (1u << 24))) { ++pllcfgr_writes_while_on; return; }
    if (a == RCC_CFGR) {
      uint32_t nv = (v & ~0xCu) | (old & 0xCu);
      if ((v & 3u) == 3u && !(at(RCC_CR) & (1u << 25))) nv = (nv & ~3u) | (old & 3u);  // no PLL: refused
      if ((nv & 3u) != (old & 3u)) {
        sws_count = kLatency;
        if ((nv & 3u) == 3u) at_switch = {true, at(FLASH_ACR), at(PWR_CR5), nv};
      }
      if (((old >> 4) & 0xFu) == 0x8u && ((nv >> 4) & 0x8u) == 0u) access_at_hpre_div1 = accesses;
      at(a) = nv;
      return;
    }
    if (a == PWR_CR5 && ((v ^ old) & (1u << 8))) {
      at(PWR_SR2) |= 1u << 10;
      vosf_count = kLatency;
    }
    at(a) = v;
  }
};

struct StartupRun {
  Regs regs;
  ftsmc::nucleo_g474re::BoardStatus status;
  explicit StartupRun(bool hse_works = true) {
    regs.hse_works = hse_works;
    status = ftsmc::nucleo_g474re::init_clocks(regs);
    if (status == ftsmc::nucleo_g474re::BoardStatus::kOk) ftsmc::nucleo_g474re::init_fdcan_clock_and_pins(regs);
  }
};

TEST(NucleoG474reStartup, ClockTreeRunsAt170MHzFromTheHseCrystalByRm0440sPllFormula) {
  StartupRun run;
  ASSERT_EQ(run.status, ftsmc::nucleo_g474re::BoardStatus::kOk);
  Regs& r = run.regs;
  const uint32_t cr = r.at(RCC_CR), pll = r.at(RCC_PLLCFGR), cfgr = r.at(RCC_CFGR);
  EXPECT_TRUE(cr & (1u << 16)) << "HSEON";
  EXPECT_FALSE(cr & (1u << 18)) << "HSEBYP: the board has a crystal, not an external clock";
  EXPECT_TRUE(cr & (1u << 25)) << "PLLRDY";
  EXPECT_EQ(pll & 3u, 3u) << "PLLSRC = HSE";
  EXPECT_TRUE(pll & (1u << 24)) << "PLLREN";
  const double m = ((pll >> 4) & 0xFu) + 1, n = (pll >> 8) & 0x7Fu, rdiv = 2.0 * (((pll >> 25) & 3u) + 1);
  const double f_in = kBoardHseHz / m, vco = f_in * n, sysclk = vco / rdiv;
  EXPECT_GE(n, 8);
  EXPECT_LE(n, 127);
  EXPECT_GE(f_in, kPllInMinHz);
  EXPECT_LE(f_in, kPllInMaxHz);
  EXPECT_GE(vco, kVcoMinHz);
  EXPECT_LE(vco, kVcoMaxHz);
  EXPECT_EQ(sysclk, kTargetSysclkHz);  // exact: integer ratios of 24 MHz
  EXPECT_EQ(cfgr & 0xFu, 0xFu) << "SW = SWS = PLL";
  EXPECT_EQ((cfgr >> 4) & 0x8u, 0u) << "HPRE /1 at the end";
  EXPECT_EQ((cfgr >> 8) & 0x3Fu, 0u) << "PPRE1, PPRE2 /1";
  EXPECT_EQ(r.pllcfgr_writes_while_on, 0u);
  EXPECT_EQ(r.writes_ignored, 0u) << "a register written with its peripheral clock off";
  // The SysTick reload of the image at 1 kHz from HCLK.
  EXPECT_EQ(ftsmc::nucleo_g474re::kSysTickReload + 1u, static_cast<uint32_t>(sysclk / 1000.0));
}

TEST(NucleoG474reStartup, FlashWaitStatesAndBoostModeAreSetBeforeTheSwitchToThePll) {
  StartupRun run;
  ASSERT_EQ(run.status, ftsmc::nucleo_g474re::BoardStatus::kOk);
  uint32_t ws = 0;
  while (kBoostWsUpperMHz[ws] * 1e6 < kTargetSysclkHz) ++ws;
  ASSERT_TRUE(run.regs.at_switch.seen);
  EXPECT_EQ(run.regs.at_switch.acr & 0xFu, ws) << "LATENCY when SW selected the PLL";
  EXPECT_EQ(run.regs.at(FLASH_ACR) & 0xFu, ws);
  EXPECT_EQ(run.regs.at_switch.cr5 & (1u << 8), 0u) << "R1MODE = 0 (boost) before the switch";
  EXPECT_EQ(run.regs.at(PWR_CR5) & (1u << 8), 0u);
}

TEST(NucleoG474reStartup, TheAhbPrescalerHoldsDivideByTwoForOneMicrosecondAfterTheSwitch) {
  StartupRun run;
  ASSERT_EQ(run.status, ftsmc::nucleo_g474re::BoardStatus::kOk);
  EXPECT_EQ((run.regs.at_switch.cfgr >> 4) & 0xFu, 0x8u) << "HPRE = /2 in the write that selects the PLL";
  ASSERT_GT(run.regs.access_at_hpre_div1, run.regs.access_at_pll_sws);
  // 1 us at SYSCLK = 170 MHz is 170 cycles; a register access takes at
  // least one, so at least 170 accesses between SWS = PLL and HPRE = /1.
  EXPECT_GE(run.regs.access_at_hpre_div1 - run.regs.access_at_pll_sws, 170u);
}

TEST(NucleoG474reStartup, Fdcan1TakesItsKernelClockFromHseAndItsPinsPa11Pa12InAf9) {
  StartupRun run;
  ASSERT_EQ(run.status, ftsmc::nucleo_g474re::BoardStatus::kOk);
  Regs& r = run.regs;
  EXPECT_EQ((r.at(RCC_CCIPR) >> 24) & 3u, 0u) << "FDCANSEL = 00: HSE";
  EXPECT_TRUE(r.at(RCC_APB1ENR1) & (1u << 25)) << "FDCANEN";
  EXPECT_TRUE(r.at(RCC_AHB2ENR) & 1u) << "GPIOAEN";
  const uint32_t moder = r.at(GPIOA_MODER), afrh = r.at(GPIOA_AFRH);
  EXPECT_EQ((moder >> 22) & 3u, 2u) << "PA11 alternate function";
  EXPECT_EQ((moder >> 24) & 3u, 2u) << "PA12 alternate function";
  EXPECT_EQ(moder & ~(0xFu << 22), 0xABFFFFFFu & ~(0xFu << 22)) << "other pins left at reset (PA13/PA14: SWD)";
  const uint32_t ospeedr = r.at(GPIOA_OSPEEDR);
  EXPECT_EQ((ospeedr >> 22) & 3u, 2u) << "PA11 high speed";
  EXPECT_EQ((ospeedr >> 24) & 3u, 2u) << "PA12 high speed";
  EXPECT_EQ(ospeedr & ~(0xFu << 22), 0x0C000000u) << "other pins' speed left at reset";
  EXPECT_EQ((afrh >> 12) & 0xFu, 9u) << "PA11 AF9 = FDCAN1_RX";
  EXPECT_EQ((afrh >> 16) & 0xFu, 9u) << "PA12 AF9 = FDCAN1_TX";
  EXPECT_EQ(afrh & ~(0xFFu << 12), 0u);
  EXPECT_EQ(ftsmc::nucleo_g474re::kFdcanKernelHz, static_cast<uint32_t>(kBoardHseHz));
  EXPECT_EQ(r.writes_ignored, 0u);
}

TEST(NucleoG474reStartup, TheFdcanDriverAtTheBoardsKernelClockProgramsOneMegabitExactly) {
  uint32_t mem[ftsmc::hal::stm32g4::ram::kWords] = {};
  fdcan_model::Model model{mem};
  model.kernel_hz = static_cast<uint32_t>(kBoardHseHz);
  ftsmc::hal::stm32g4::BasicFdcanPort<fdcan_model::ModelIo> port{fdcan_model::ModelIo{&model}, mem};
  const uint8_t nodes[2] = {1, 2};
  ASSERT_EQ(port.init(ftsmc::nucleo_g474re::fdcan_config(nodes)), ftsmc::hal::stm32g4::FdcanStatus::kOk);
  const uint32_t nbtp = model.regs.NBTP;  // RM0440 44.4.7: fields hold value - 1
  const uint32_t brp = ((nbtp >> 16) & 0x1FFu) + 1, tseg1 = ((nbtp >> 8) & 0xFFu) + 1, tseg2 = (nbtp & 0x7Fu) + 1;
  const uint32_t tq_per_bit = 1 + tseg1 + tseg2;
  EXPECT_EQ(kBoardHseHz / (brp * tq_per_bit), 1e6);
  EXPECT_EQ(model.protected_writes_ignored, 0u);
  // The modelled bus sends at that rate: a 0-byte frame is 47 unstuffed bits
  // (with intermission) after at most 11 idle bits: done between 47 and 58 us
  // at 1 Mbit/s. Not sent after 40 us (it would be at >= 1.2 Mbit/s, e.g. the
  // 16-tq reset NBTP: 1.5 Mbit/s here); sent by 80 us (it would not be at
  // <= 725 kbit/s, e.g. 500 kbit/s).
  ftsmc::hal::CanFrame f{};
  f.id = 0x80;
  f.dlc = 0;
  ASSERT_EQ(port.send(f), ftsmc::hal::CanStatus::kOk);
  model.advance_us(40);
  EXPECT_EQ(model.sent().size(), 0u);
  model.advance_us(40);
  EXPECT_EQ(model.sent().size(), 1u);
}

TEST(NucleoG474reStartup, ACrystalThatNeverStartsLeavesTheClockOnHsi16AndSaysSo) {
  StartupRun run(/*hse_works=*/false);
  EXPECT_EQ(run.status, ftsmc::nucleo_g474re::BoardStatus::kHseTimeout);
  EXPECT_EQ(run.regs.at(RCC_CFGR) & 0xFu, 0x5u) << "SW = SWS = HSI16";
  EXPECT_FALSE(run.regs.at(RCC_CR) & (1u << 24)) << "PLL never turned on";
  EXPECT_EQ(run.regs.at(FLASH_ACR) & 0xFu, 0u);
}

TEST(NucleoG474reStartup, FdcanInterruptLine0IsEnabledInTheNvicAsIrq21) {
  Regs r;
  ftsmc::nucleo_g474re::enable_fdcan_irq(r);
  ASSERT_EQ(r.writes.size(), 1u);
  EXPECT_EQ(r.writes[0].first, NVIC_ISER0 + 4u * (kFdcan1It0Irqn / 32));
  EXPECT_EQ(r.writes[0].second, 1u << (kFdcan1It0Irqn % 32));
}

}  // namespace
