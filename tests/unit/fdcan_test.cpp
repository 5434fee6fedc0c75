// STM32G4 FDCAN driver (hal/stm32g4) against a register block and a message
// RAM in ordinary memory. Expected values are derived here from RM0440
// chapter 44 (formulas and element layouts, sections cited), and
// the driver's constants are compared with an independent oracle: ST's
// CMSIS device header and HAL, transcribed below (facts, not code).
#include "ftsmc/hal/stm32g4/fdcan.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <set>

#include "ftsmc/canopen/cia301.hpp"
#include "ftsmc/canopen/cia402.hpp"
#include "ftsmc/canopen/pdo_map.hpp"
#include "ftsmc/hal/stm32g4/accept_list.hpp"
#include "ftsmc/task/rx_ids.hpp"
#include "fdcan_model.hpp"
#include "fdcan_oracle.hpp"

namespace {

using namespace ftsmc::hal;
using namespace ftsmc::hal::stm32g4;
namespace cmsis = fdcan_oracle::cmsis;
using fdcan_oracle::Dest;
using fdcan_oracle::filter_std;

#define EXPECT_SAME_OFFSET(reg) \
  EXPECT_EQ(offsetof(FdcanRegisters, reg), offsetof(cmsis::FDCAN_GlobalTypeDef, reg)) << #reg

TEST(FdcanOracle, RegisterOffsetsEqualTheCmsisStructure) {
  EXPECT_SAME_OFFSET(CREL);
  EXPECT_SAME_OFFSET(ENDN);
  EXPECT_SAME_OFFSET(DBTP);
  EXPECT_SAME_OFFSET(TEST);
  EXPECT_SAME_OFFSET(RWD);
  EXPECT_SAME_OFFSET(CCCR);
  EXPECT_SAME_OFFSET(NBTP);
  EXPECT_SAME_OFFSET(TSCC);
  EXPECT_SAME_OFFSET(TSCV);
  EXPECT_SAME_OFFSET(TOCC);
  EXPECT_SAME_OFFSET(TOCV);
  EXPECT_SAME_OFFSET(ECR);
  EXPECT_SAME_OFFSET(PSR);
  EXPECT_SAME_OFFSET(TDCR);
  EXPECT_SAME_OFFSET(IR);
  EXPECT_SAME_OFFSET(IE);
  EXPECT_SAME_OFFSET(ILS);
  EXPECT_SAME_OFFSET(ILE);
  EXPECT_SAME_OFFSET(RXGFC);
  EXPECT_SAME_OFFSET(XIDAM);
  EXPECT_SAME_OFFSET(HPMS);
  EXPECT_SAME_OFFSET(RXF0S);
  EXPECT_SAME_OFFSET(RXF0A);
  EXPECT_SAME_OFFSET(RXF1S);
  EXPECT_SAME_OFFSET(RXF1A);
  EXPECT_SAME_OFFSET(TXBC);
  EXPECT_SAME_OFFSET(TXFQS);
  EXPECT_SAME_OFFSET(TXBRP);
  EXPECT_SAME_OFFSET(TXBAR);
  EXPECT_SAME_OFFSET(TXBCR);
  EXPECT_SAME_OFFSET(TXBTO);
  EXPECT_SAME_OFFSET(TXBCF);
  EXPECT_SAME_OFFSET(TXBTIE);
  EXPECT_SAME_OFFSET(TXBCIE);
  EXPECT_SAME_OFFSET(TXEFS);
  EXPECT_SAME_OFFSET(TXEFA);
  EXPECT_EQ(sizeof(FdcanRegisters), sizeof(cmsis::FDCAN_GlobalTypeDef));
}

TEST(FdcanOracle, BitPositionsEqualTheCmsisDefines) {
  using namespace cmsis;
  EXPECT_EQ(reg::kCccrInit, 1u << FDCAN_CCCR_INIT_Pos);
  EXPECT_EQ(reg::kCccrCce, 1u << FDCAN_CCCR_CCE_Pos);
  EXPECT_EQ(reg::kCccrAsm, 1u << FDCAN_CCCR_ASM_Pos);
  EXPECT_EQ(reg::kCccrCsa, 1u << FDCAN_CCCR_CSA_Pos);
  EXPECT_EQ(reg::kCccrCsr, 1u << FDCAN_CCCR_CSR_Pos);
  EXPECT_EQ(reg::kCccrMon, 1u << FDCAN_CCCR_MON_Pos);
  EXPECT_EQ(reg::kCccrDar, 1u << FDCAN_CCCR_DAR_Pos);
  EXPECT_EQ(reg::kCccrTest, 1u << FDCAN_CCCR_TEST_Pos);
  EXPECT_EQ(reg::kCccrFdoe, 1u << FDCAN_CCCR_FDOE_Pos);
  EXPECT_EQ(reg::kCccrBrse, 1u << FDCAN_CCCR_BRSE_Pos);
  EXPECT_EQ(reg::kNbtpNtseg2Pos, FDCAN_NBTP_NTSEG2_Pos);
  EXPECT_EQ(reg::kNbtpNtseg1Pos, FDCAN_NBTP_NTSEG1_Pos);
  EXPECT_EQ(reg::kNbtpNbrpPos, FDCAN_NBTP_NBRP_Pos);
  EXPECT_EQ(reg::kNbtpNsjwPos, FDCAN_NBTP_NSJW_Pos);
  EXPECT_EQ(reg::kNbtpNtseg2Mask << reg::kNbtpNtseg2Pos, FDCAN_NBTP_NTSEG2_Msk);
  EXPECT_EQ(reg::kNbtpNtseg1Mask << reg::kNbtpNtseg1Pos, FDCAN_NBTP_NTSEG1_Msk);
  EXPECT_EQ(reg::kNbtpNbrpMask << reg::kNbtpNbrpPos, FDCAN_NBTP_NBRP_Msk);
  EXPECT_EQ(reg::kNbtpNsjwMask << reg::kNbtpNsjwPos, FDCAN_NBTP_NSJW_Msk);
  EXPECT_EQ(reg::kEcrTecPos, FDCAN_ECR_TEC_Pos);
  EXPECT_EQ(reg::kEcrRecPos, FDCAN_ECR_REC_Pos);
  EXPECT_EQ(reg::kPsrEp, 1u << FDCAN_PSR_EP_Pos);
  EXPECT_EQ(reg::kPsrEw, 1u << FDCAN_PSR_EW_Pos);
  EXPECT_EQ(reg::kPsrBo, 1u << FDCAN_PSR_BO_Pos);
  EXPECT_EQ(reg::kIrRf0n, 1u << FDCAN_IR_RF0N_Pos);
  EXPECT_EQ(reg::kIrRf0f, 1u << FDCAN_IR_RF0F_Pos);
  EXPECT_EQ(reg::kIrRf0l, 1u << FDCAN_IR_RF0L_Pos);
  EXPECT_EQ(reg::kIrEp, 1u << FDCAN_IR_EP_Pos);
  EXPECT_EQ(reg::kIrEw, 1u << FDCAN_IR_EW_Pos);
  EXPECT_EQ(reg::kIrBo, 1u << FDCAN_IR_BO_Pos);
  EXPECT_EQ(reg::kIrMraf, 1u << FDCAN_IR_MRAF_Pos);
  EXPECT_EQ(reg::kIrMraf, 1u << FDCAN_IE_MRAFE_Pos);
  EXPECT_EQ(reg::kPsrLecMask, FDCAN_PSR_LEC_Msk);
  EXPECT_EQ(reg::kIrAll, (1u << (FDCAN_IR_ARA_Pos + 1)) - 1u);
  // IE uses IR's positions (the driver writes IE with the kIr* constants).
  EXPECT_EQ(reg::kIrRf0n, 1u << FDCAN_IE_RF0NE_Pos);
  EXPECT_EQ(reg::kIrRf0l, 1u << FDCAN_IE_RF0LE_Pos);
  EXPECT_EQ(reg::kIrEp, 1u << FDCAN_IE_EPE_Pos);
  EXPECT_EQ(reg::kIrEw, 1u << FDCAN_IE_EWE_Pos);
  EXPECT_EQ(reg::kIrBo, 1u << FDCAN_IE_BOE_Pos);
  EXPECT_EQ(reg::kIleEint0, 1u << FDCAN_ILE_EINT0_Pos);
  EXPECT_EQ(reg::kRxgfcRrfe, 1u << FDCAN_RXGFC_RRFE_Pos);
  EXPECT_EQ(reg::kRxgfcRrfs, 1u << FDCAN_RXGFC_RRFS_Pos);
  EXPECT_EQ(reg::kRxgfcAnfePos, FDCAN_RXGFC_ANFE_Pos);
  EXPECT_EQ(reg::kRxgfcAnfsPos, FDCAN_RXGFC_ANFS_Pos);
  EXPECT_EQ(reg::kRxgfcF0om, 1u << FDCAN_RXGFC_F0OM_Pos);
  EXPECT_EQ(reg::kRxgfcLssPos, FDCAN_RXGFC_LSS_Pos);
  EXPECT_EQ(reg::kRxgfcLsePos, FDCAN_RXGFC_LSE_Pos);
  EXPECT_EQ(reg::kRxf0sFlMask, FDCAN_RXF0S_F0FL_Msk);
  EXPECT_EQ(reg::kRxf0sGiPos, FDCAN_RXF0S_F0GI_Pos);
  EXPECT_EQ(reg::kRxf0sGiMask << reg::kRxf0sGiPos, FDCAN_RXF0S_F0GI_Msk);
  EXPECT_EQ(reg::kTxbcTfqm, 1u << FDCAN_TXBC_TFQM_Pos);
  EXPECT_EQ(reg::kTxfqsTfqpiPos, FDCAN_TXFQS_TFQPI_Pos);
  EXPECT_EQ(reg::kTxfqsTfqpiMask << reg::kTxfqsTfqpiPos, FDCAN_TXFQS_TFQPI_Msk);
  EXPECT_EQ(reg::kTxfqsTfqf, 1u << FDCAN_TXFQS_TFQF_Pos);
}

TEST(FdcanOracle, MessageRamLayoutEqualsTheStHalLayout) {
  using namespace cmsis;
  EXPECT_EQ(ram::kFlssa * 4, SRAMCAN_FLSSA);
  EXPECT_EQ(ram::kFlesa * 4, SRAMCAN_FLESA);
  EXPECT_EQ(ram::kRf0sa * 4, SRAMCAN_RF0SA);
  EXPECT_EQ(ram::kRf1sa * 4, SRAMCAN_RF1SA);
  EXPECT_EQ(ram::kTefsa * 4, SRAMCAN_TEFSA);
  EXPECT_EQ(ram::kTbsa * 4, SRAMCAN_TFQSA);
  EXPECT_EQ(ram::kWords * 4, SRAMCAN_SIZE);
  EXPECT_EQ(ram::kInstanceStrideBytes, SRAMCAN_SIZE);
  EXPECT_EQ(ram::kStdFilterWords * 4, SRAMCAN_FLS_SIZE);
  EXPECT_EQ(ram::kExtFilterWords * 4, SRAMCAN_FLE_SIZE);
  EXPECT_EQ(ram::kRxElementWords * 4, SRAMCAN_RF0_SIZE);
  EXPECT_EQ(ram::kTxEventWords * 4, SRAMCAN_TEF_SIZE);
  EXPECT_EQ(ram::kTxElementWords * 4, SRAMCAN_TFQ_SIZE);
  EXPECT_EQ(ram::kStdFilterCount, SRAMCAN_FLS_NBR);
  EXPECT_EQ(ram::kExtFilterCount, SRAMCAN_FLE_NBR);
  EXPECT_EQ(ram::kRxFifoElements, SRAMCAN_RF0_NBR);
  EXPECT_EQ(ram::kTxEventElements, SRAMCAN_TEF_NBR);
  EXPECT_EQ(ram::kTxBuffers, SRAMCAN_TFQ_NBR);
  // RM0440 44.3.6: 212 words; FDCAN2 starts at 0x350.
  EXPECT_EQ(ram::kWords, 212u);
}

// ===================================================================
// The driver against the behavioural model of the peripheral
// (fdcan_model.hpp: registers at their reset values, RM0440 44.4.38, with
// their documented side effects) and a message RAM with guard words on both
// sides. `regs` is the model's register file: a test that assigns to it sets
// hardware state directly, as the peripheral would have.
// ===================================================================
constexpr uint32_t kGuard = 16;
constexpr uint32_t kGuardValue = 0xDEADBEEFu;
constexpr uint32_t kJunk = 0xA5A5A5A5u;

using ModelPort = BasicFdcanPort<fdcan_model::ModelIo>;

struct FakeFdcan : ::testing::Test {
  uint32_t mem[kGuard + ram::kWords + kGuard];
  volatile uint32_t* ram = mem + kGuard;
  fdcan_model::Model model{mem + kGuard};
  FdcanRegisters& regs = model.regs;
  ModelPort port{fdcan_model::ModelIo{&model}, mem + kGuard};

  FakeFdcan() {
    for (uint32_t i = 0; i < kGuard; ++i) mem[i] = mem[kGuard + ram::kWords + i] = kGuardValue;
    for (uint32_t i = 0; i < ram::kWords; ++i) ram[i] = kJunk;  // the RAM is not initialised by reset
  }
  void TearDown() override {
    for (uint32_t i = 0; i < kGuard; ++i) {
      EXPECT_EQ(mem[i], kGuardValue) << "write below the message RAM";
      EXPECT_EQ(mem[kGuard + ram::kWords + i], kGuardValue) << "write past the message RAM";
    }
  }
  // An interrupt with the IR flags `flags` set. IR is write-1-to-clear
  // (44.4.15): the handler must have cleared every flag it was raised for.
  void irq(uint32_t flags) {
    regs.IR = flags;
    port.on_interrupt();
    EXPECT_EQ(regs.IR, 0u) << "IR flags not cleared by writing 1";
    regs.IR = 0;
  }
  FdcanConfig config(uint32_t clk, uint32_t rate) {
    FdcanConfig c;
    c.kernel_clock_hz = clk;
    c.bitrate = rate;
    const uint8_t nodes[2] = {1, 2};
    c.accept = accept_list(ftsmc::task::rx_ids(nodes));
    return c;
  }
};

// ---- bit timing (RM0440 44.3.3, 44.4.7) ----
struct Decoded {
  uint32_t brp, tseg1, tseg2, sjw;
};
Decoded decode_nbtp(uint32_t v) {  // field = programmed + 1 (44.4.7)
  using namespace cmsis;
  return {((v & FDCAN_NBTP_NBRP_Msk) >> FDCAN_NBTP_NBRP_Pos) + 1,
          ((v & FDCAN_NBTP_NTSEG1_Msk) >> FDCAN_NBTP_NTSEG1_Pos) + 1,
          ((v & FDCAN_NBTP_NTSEG2_Msk) >> FDCAN_NBTP_NTSEG2_Pos) + 1,
          ((v & FDCAN_NBTP_NSJW_Msk) >> FDCAN_NBTP_NSJW_Pos) + 1};
}

// The best exact timing by brute force over every prescaler and segment
// split (independent of compute_bit_timing): largest sample point <= 87.5 %,
// >= 80 %, 8..25 tq per bit; returns the sample point as num/den.
bool best_sample_point(uint64_t clk, uint64_t rate, uint32_t& num, uint32_t& den) {
  bool any = false;
  for (uint32_t brp = 1; brp <= 512; ++brp) {
    for (uint32_t n = 8; n <= 25; ++n) {
      if (clk != rate * brp * n) continue;
      for (uint32_t t1 = 1; t1 + 2 <= n; ++t1) {
        const uint32_t s = 1 + t1;
        if (s * 1000 > 875 * n || s * 1000 < 800 * n) continue;
        if (!any || s * den > num * n) {
          num = s;
          den = n;
          any = true;
        }
      }
    }
  }
  return any;
}

struct TimingCase {
  uint32_t clk, rate, brp, tseg1, tseg2, sjw;
};
// Hand-derived with the 44.3.3 formula bit = (1 + tseg1 + tseg2) tq,
// tq = brp / clk, sample point (1 + tseg1) / bit:
//  170 MHz / 1 Mbit/s = 170 = n * brp, n in {10, 17}: n = 17, 14/17 = 82.4 %
//  170 MHz / 500 kbit/s = 340: n = 20, brp 17, 17/20 = 85 %
//   80 MHz / 1 Mbit/s  =  80: n = 16 (ties with 8 at 87.5 %, more tq), brp 5
//   80 MHz / 500 kbit/s = 160: n = 16, brp 10, 87.5 %
// SJW = min(tseg2, 4).
constexpr TimingCase kTimingCases[] = {
    {170000000, 1000000, 10, 13, 3, 3},
    {170000000, 500000, 17, 16, 3, 3},
    {80000000, 1000000, 5, 13, 2, 2},
    {80000000, 500000, 10, 13, 2, 2},
};

TEST_F(FakeFdcan, NominalBitTimingGivesTheRateExactlyWithTheBestSamplePoint) {
  for (const TimingCase& c : kTimingCases) {
    regs.CCCR = 1;
    ASSERT_EQ(port.init(config(c.clk, c.rate)), FdcanStatus::kOk) << c.clk << " " << c.rate;
    const Decoded d = decode_nbtp(regs.NBTP);
    EXPECT_EQ(d.brp, c.brp) << c.clk << " " << c.rate;
    EXPECT_EQ(d.tseg1, c.tseg1);
    EXPECT_EQ(d.tseg2, c.tseg2);
    EXPECT_EQ(d.sjw, c.sjw);
    const uint32_t n = 1 + d.tseg1 + d.tseg2;
    // bit rate = clk / (brp * n), exactly
    EXPECT_EQ(static_cast<uint64_t>(c.rate) * d.brp * n, c.clk);
    // sample point in [80 %, 87.5 %] and the best the clock allows
    EXPECT_GE((1 + d.tseg1) * 1000, 800 * n);
    EXPECT_LE((1 + d.tseg1) * 1000, 875 * n);
    uint32_t num = 0, den = 1;
    ASSERT_TRUE(best_sample_point(c.clk, c.rate, num, den));
    EXPECT_EQ(static_cast<uint64_t>(1 + d.tseg1) * den, static_cast<uint64_t>(num) * n);
    EXPECT_LE(d.sjw, d.tseg2);  // ISO 11898-1: SJW <= PHASE_SEG2
  }
}

TEST_F(FakeFdcan, AClockThatCannotMakeTheRateExactlyIsRefusedAndTheBusIsNotJoined) {
  // 7 MHz / 1 Mbit/s: 7 tq per bit < 8. 170 MHz / 800 kbit/s: 212.5 clocks
  // per bit. 24 MHz / 1 Mbit/s works (24 tq), as a control.
  for (auto [clk, rate] : {std::pair<uint32_t, uint32_t>{7000000, 1000000}, {170000000, 800000},
                           {170000000, 2000000}, {0, 500000}}) {
    uint32_t num = 0, den = 1;
    EXPECT_FALSE(best_sample_point(clk, rate, num, den) && rate <= 1000000 && clk > 0);
    EXPECT_EQ(port.init(config(clk, rate)), FdcanStatus::kBitTimingInexact) << clk << " " << rate;
    EXPECT_EQ(regs.NBTP, 0x06000A03u);       // untouched
    EXPECT_EQ(regs.CCCR & reg::kCccrInit, 1u);  // still off the bus
    CanFrame f;
    f.id = 0x201;
    EXPECT_EQ(port.send(f), CanStatus::kNotOpen);
  }
  EXPECT_EQ(port.init(config(24000000, 1000000)), FdcanStatus::kOk);
  EXPECT_EQ(port.bit_timing().tq_per_bit(), 24u);
}

// ---- init: CCCR, RXGFC, TXBC, interrupts (RM0440 44.3.4, 44.4.6, 44.4.16-19, 44.4.26) ----
TEST_F(FakeFdcan, InitLeavesAClassicCanControllerOnTheBusWithFifo0InterruptsOnLine0) {
  regs.CCCR = 1u | (1u << cmsis::FDCAN_CCCR_FDOE_Pos) | (1u << cmsis::FDCAN_CCCR_DAR_Pos) |
              (1u << cmsis::FDCAN_CCCR_MON_Pos);  // leftovers from a bootloader
  regs.TXBC = 1u << cmsis::FDCAN_TXBC_TFQM_Pos;
  regs.IR = 0x00FFFFFFu;  // stale flags
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  EXPECT_TRUE(port.started());
  const uint32_t cccr = regs.CCCR;
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_INIT_Pos), 0u);  // normal operation
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_FDOE_Pos), 0u);  // classic CAN
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_BRSE_Pos), 0u);
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_DAR_Pos), 0u);   // automatic retransmission
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_MON_Pos), 0u);
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_TEST_Pos), 0u);
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_ASM_Pos), 0u);
  EXPECT_EQ(cccr & (1u << cmsis::FDCAN_CCCR_CSR_Pos), 0u);
  EXPECT_EQ(regs.TXBC & (1u << cmsis::FDCAN_TXBC_TFQM_Pos), 0u);  // TX FIFO, not queue
  const uint32_t g = regs.RXGFC;
  EXPECT_EQ((g & cmsis::FDCAN_RXGFC_LSS_Msk) >> cmsis::FDCAN_RXGFC_LSS_Pos, 5u);  // 10 ids, 2 per element
  EXPECT_EQ((g & cmsis::FDCAN_RXGFC_LSE_Msk) >> cmsis::FDCAN_RXGFC_LSE_Pos, 0u);
  EXPECT_EQ((g & cmsis::FDCAN_RXGFC_ANFS_Msk) >> cmsis::FDCAN_RXGFC_ANFS_Pos, 2u);  // reject
  EXPECT_EQ((g & cmsis::FDCAN_RXGFC_ANFE_Msk) >> cmsis::FDCAN_RXGFC_ANFE_Pos, 2u);  // reject
  EXPECT_NE(g & (1u << cmsis::FDCAN_RXGFC_RRFS_Pos), 0u);
  EXPECT_NE(g & (1u << cmsis::FDCAN_RXGFC_RRFE_Pos), 0u);
  EXPECT_EQ(g & (1u << cmsis::FDCAN_RXGFC_F0OM_Pos), 0u);  // blocking: losses are flagged
  EXPECT_NE(regs.IE & (1u << cmsis::FDCAN_IE_RF0NE_Pos), 0u);
  EXPECT_NE(regs.IE & (1u << cmsis::FDCAN_IE_RF0LE_Pos), 0u);
  EXPECT_NE(regs.IE & (1u << cmsis::FDCAN_IE_BOE_Pos), 0u);
  EXPECT_EQ(regs.IR, 0u);  // every flag of bits 23:0 written 1 = cleared
  EXPECT_EQ(regs.ILS, 0u);  // everything on line 0
  EXPECT_EQ(regs.ILE, 1u << cmsis::FDCAN_ILE_EINT0_Pos);
  // The message RAM is cleared except the 5 filter elements.
  for (uint32_t i = 5; i < ram::kWords; ++i) ASSERT_EQ(ram[i], 0u) << "word " << i;
}

// ---- acceptance filters (RM0440 44.3.6 "Acceptance filter", 44.3.11) ----
// The ids the control task receives for drives 1 and 2, written out from
// CiA 301's predefined connection set (not from the firmware's constants).
const std::set<uint32_t> kTaskIds = {0x181, 0x182, 0x581, 0x582, 0x701, 0x702, 0x081, 0x082,
                                     0x281, 0x282};

TEST_F(FakeFdcan, FiltersStoreExactlyTheTaskIdsInFifo0AndRejectEveryOtherId) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  // The elements as RM0440 table 417 lays them out: SFT[31:30] = 01 dual
  // id, SFEC[29:27] = 001 FIFO 0, SFID1[26:16], SFID2[10:0].
  auto dual = [](uint32_t a, uint32_t b) { return (1u << 30) | (1u << 27) | (a << 16) | b; };
  // Per node: TPDO1, SDO response, heartbeat, EMCY, TPDO2, two ids per element.
  EXPECT_EQ(ram[0], dual(0x181, 0x581));
  EXPECT_EQ(ram[1], dual(0x701, 0x081));
  EXPECT_EQ(ram[2], dual(0x281, 0x182));
  EXPECT_EQ(ram[3], dual(0x582, 0x702));
  EXPECT_EQ(ram[4], dual(0x082, 0x282));
  for (uint32_t k = 5; k < 28; ++k) EXPECT_EQ(ram[k], 0u) << k;  // disabled (SFEC = 000)
  for (uint32_t id = 0; id <= 0x7FF; ++id) {
    const Dest d = filter_std(regs, ram, id, false);
    EXPECT_EQ(d == Dest::kFifo0, kTaskIds.count(id) == 1) << std::hex << id;
    EXPECT_NE(d, Dest::kFifo1);
    EXPECT_EQ(filter_std(regs, ram, id, true), Dest::kReject);  // remote frames
  }
  EXPECT_EQ(filter_std(regs, ram, 0x080, false), Dest::kReject);  // SYNC: sent, not received
  EXPECT_EQ(filter_std(regs, ram, 0x201, false), Dest::kReject);  // own RPDO1
  EXPECT_EQ(filter_std(regs, ram, 0x183, false), Dest::kReject);  // a third drive
}

TEST(FdcanFilterIds, TheListComesFromTheNodeIdsAndRefusesInvalidNodes) {
  const uint8_t nodes[2] = {1, 2};
  const StdIdList l = accept_list(ftsmc::task::rx_ids(nodes));
  ASSERT_EQ(l.count, 10u);
  EXPECT_EQ(std::set<uint32_t>(l.id, l.id + l.count), kTaskIds);
  const uint8_t other[2] = {5, 127};
  const StdIdList m = accept_list(ftsmc::task::rx_ids(other));
  EXPECT_EQ(std::set<uint32_t>(m.id, m.id + m.count),
            (std::set<uint32_t>{0x185, 0x1FF, 0x585, 0x5FF, 0x705, 0x77F, 0x085, 0x0FF, 0x285, 0x2FF}));
  const uint8_t bad0[2] = {0, 2}, bad128[2] = {1, 128};
  EXPECT_EQ(accept_list(ftsmc::task::rx_ids(bad0)).count, 0u);
  EXPECT_EQ(accept_list(ftsmc::task::rx_ids(bad128)).count, 0u);
  static constexpr uint8_t kNodes[2] = {1, 2};
  static_assert(accept_list(ftsmc::task::rx_ids(kNodes)).count == 10, "usable at compile time");
}

TEST_F(FakeFdcan, AnEmptyOrOverlongFilterListIsRefused) {
  FdcanConfig c = config(170000000, 1000000);
  c.accept = StdIdList{};
  EXPECT_EQ(port.init(c), FdcanStatus::kBadFilterList);
  EXPECT_EQ(regs.CCCR & reg::kCccrInit, 1u);
  StdIdList full;
  for (uint32_t i = 0; i < kMaxStdIds; ++i) ASSERT_TRUE(full.add(0x100 + i));
  EXPECT_FALSE(full.add(0x7FF));  // 57th
  EXPECT_FALSE(StdIdList{}.add(0x800));  // not an 11-bit id
  c.accept = full;
  ASSERT_EQ(port.init(c), FdcanStatus::kOk);  // 56 ids fill all 28 elements
  EXPECT_EQ((regs.RXGFC & cmsis::FDCAN_RXGFC_LSS_Msk) >> cmsis::FDCAN_RXGFC_LSS_Pos, 28u);
  EXPECT_EQ(ram[27], (1u << 30) | (1u << 27) | (0x136u << 16) | 0x137u);
}

// ---- TX (RM0440 44.3.6 "Tx FIFO", 44.3.9 table 413, 44.4.27, 44.4.29) ----
TEST_F(FakeFdcan, ACia402Rpdo1IsWrittenAsATxElementAtThePutIndexAndRequested) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  // Put index 2, one buffer free (TFFL = 1): buffers 0 and 1 pending.
  regs.TXFQS = (2u << cmsis::FDCAN_TXFQS_TFQPI_Pos) | (1u << cmsis::FDCAN_TXFQS_TFFL_Pos);
  regs.TXBRP = 0x3u;
  // RPDO1 of drive 1 (ftsmc's mapping, pdo_map.hpp): 0x201, 4 bytes,
  // [0x6071 target torque int16 LE, 0x6040 controlword u16 LE].
  const CanFrame f = ftsmc::canopen::encode_rpdo1(1, {-300, ftsmc::canopen::kCwEnableOperation});
  ASSERT_EQ(port.send(f), CanStatus::kOk);
  const volatile uint32_t* t = ram + cmsis::SRAMCAN_TFQSA / 4 + 2 * 18;  // TBSA + 18 words x put index
  EXPECT_EQ(t[0], 0x201u << 18);   // T0: XTD = 0, RTR = 0, ID[28:18] = standard id
  EXPECT_EQ(t[1], 4u << 16);       // T1: DLC[19:16] = 4, FDF = BRS = EFC = 0, MM = 0
  // -300 = 0xFED4 -> D4 FE, controlword 0x000F -> 0F 00; T2 = DB3..DB0
  EXPECT_EQ(t[2], 0x000FFED4u);
  EXPECT_EQ(t[3], 0u);
  EXPECT_EQ(regs.TXBRP, 0x7u);  // add request for buffer 2 taken: pending
  EXPECT_EQ(model.add_requests, 1u);
  EXPECT_EQ(model.add_requests_off_put_index, 0u);
  // Buffers 0 and 1 untouched (still cleared by init).
  for (uint32_t i = 0; i < 2 * 18; ++i) EXPECT_EQ(ram[ram::kTbsa + i], 0u);
}

TEST_F(FakeFdcan, ExtendedAndRemoteFramesSetXtdAndRtr) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  CanFrame f;
  f.id = 0x1ABCDEF1u;
  f.flags = kCanFlagExtended | kCanFlagRtr;
  f.dlc = 0;
  ASSERT_EQ(port.send(f), CanStatus::kOk);
  const volatile uint32_t* t = ram + cmsis::SRAMCAN_TFQSA / 4;
  EXPECT_EQ(t[0], (1u << 30) | (1u << 29) | 0x1ABCDEF1u);  // XTD bit 30, RTR bit 29, ID[28:0]
  EXPECT_EQ(regs.TXBRP, 1u);
}

TEST_F(FakeFdcan, AFullTxFifoWouldBlockAndTouchesNothing) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  regs.TXFQS = 1u << cmsis::FDCAN_TXFQS_TFQF_Pos;  // full, free level 0
  regs.TXBRP = 0x7u;
  const CanFrame f = ftsmc::canopen::encode_rpdo1(1, {1, 2});
  EXPECT_EQ(port.send(f), CanStatus::kWouldBlock);
  EXPECT_EQ(model.add_requests, 0u);
  for (uint32_t i = 0; i < 3 * 18; ++i) EXPECT_EQ(ram[ram::kTbsa + i], 0u);
}

TEST_F(FakeFdcan, ABufferWhoseRequestIsStillPendingIsNeverOverwritten) {
  // TXFQS can lag an add request (RM0440 44.4.27); an add request for a
  // pending buffer is ignored (44.4.29). The driver must not write it.
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  const CanFrame f = ftsmc::canopen::encode_rpdo1(2, {5, 6});
  regs.TXFQS = (1u << cmsis::FDCAN_TXFQS_TFQPI_Pos) | 2u;  // put index 1, 2 free
  regs.TXBRP = 1u << 1;  // buffer 1 still pending
  regs.TXBAR = 0;
  EXPECT_EQ(port.send(f), CanStatus::kWouldBlock);
  regs.TXBRP = 0;
  regs.TXBAR = 1u << 1;  // add request not yet taken by the Tx scan
  EXPECT_EQ(port.send(f), CanStatus::kWouldBlock);
  EXPECT_EQ(regs.TXBAR, 1u << 1);
  for (uint32_t i = 0; i < 3 * 18; ++i) EXPECT_EQ(ram[ram::kTbsa + i], 0u);
  regs.TXBAR = 0;  // the scan took it and the put index moved on
  regs.TXBRP = 1u << 1;
  regs.TXFQS = (2u << cmsis::FDCAN_TXFQS_TFQPI_Pos) | 1u;
  EXPECT_EQ(port.send(f), CanStatus::kOk);
  EXPECT_EQ(regs.TXBRP, (1u << 1) | (1u << 2));
  EXPECT_EQ(model.add_requests_ignored, 0u);
  EXPECT_EQ(ram[ram::kTbsa + 2 * 18], 0x202u << 18);
}

TEST_F(FakeFdcan, SendRefusesBeforeInitInvalidFramesAndBusOff) {
  const CanFrame ok = ftsmc::canopen::encode_rpdo1(1, {1, 2});
  EXPECT_EQ(port.send(ok), CanStatus::kNotOpen);
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  regs.TXBAR = 0;
  CanFrame bad = ok;
  bad.dlc = 9;
  EXPECT_EQ(port.send(bad), CanStatus::kInvalidFrame);
  bad = ok;
  bad.id = 0x800;  // 12 bits without the extended flag
  EXPECT_EQ(port.send(bad), CanStatus::kInvalidFrame);
  bad = ok;
  bad.flags = kCanFlagError;
  EXPECT_EQ(port.send(bad), CanStatus::kInvalidFrame);
  model.bus_off();
  model.service(port);
  EXPECT_EQ(port.send(ok), CanStatus::kBusOff);
  EXPECT_EQ(model.add_requests, 0u);
  for (uint32_t i = 0; i < 3 * 18; ++i) EXPECT_EQ(ram[ram::kTbsa + i], 0u);
}

// ---- RX FIFO 0 in the interrupt (RM0440 44.3.7, 44.3.8 table 411, 44.4.22-23) ----
void put_rx_element(volatile uint32_t* ram_words, uint32_t index, uint32_t r0, uint32_t r1, uint32_t r2,
                    uint32_t r3) {
  volatile uint32_t* e = ram_words + cmsis::SRAMCAN_RF0SA / 4 + index * 18;  // RF0SA + 18 words x index
  e[0] = r0;
  e[1] = r1;
  e[2] = r2;
  e[3] = r3;
}
uint32_t rxf0s(uint32_t fill, uint32_t get) { return fill | (get << cmsis::FDCAN_RXF0S_F0GI_Pos); }

TEST_F(FakeFdcan, TheIsrCopiesTheElementAtTheGetIndexIntoTheRingAndAcknowledgesIt) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  // TPDO1 of drive 1: 0x181, DLC 8; R1 also carries a timestamp (15:0),
  // FIDX (30:24) and ANMF, which the frame does not keep.
  put_rx_element(ram, 1, 0x181u << 18, (8u << 16) | (3u << 24) | 0x1234u, 0x44332211u, 0x88776655u);
  regs.RXF0S = rxf0s(1, 1);
  regs.RXF0A = 7;
  CanFrame f;
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
  irq(1u << cmsis::FDCAN_IR_RF0N_Pos);
  EXPECT_EQ(regs.RXF0A & cmsis::FDCAN_RXF0A_F0AI_Msk, 1u);  // the get index just read
  ASSERT_EQ(port.receive(f), CanStatus::kOk);
  EXPECT_EQ(f.id, 0x181u);
  EXPECT_EQ(f.flags, 0u);
  EXPECT_EQ(f.dlc, 8u);
  const uint8_t expect[8] = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(f.data[i], expect[i]) << i;
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
}

TEST_F(FakeFdcan, TheIsrReadsEveryFilledElementAcrossTheFifoWrapInOrder) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  put_rx_element(ram, 2, 0x701u << 18, 1u << 16, 0x05, 0);                   // heartbeat, operational
  put_rx_element(ram, 0, (1u << 30) | 0x12345u, 2u << 16, 0xBBAA, 0);         // extended id
  put_rx_element(ram, 1, (0x082u << 18) | (1u << 31), 15u << 16, 0x04030201u, 0x08070605u);  // ESI, DLC 15
  regs.RXF0S = rxf0s(3, 2);
  irq(1u << cmsis::FDCAN_IR_RF0N_Pos);
  EXPECT_EQ(regs.RXF0A, 1u);  // the last element read: 2, 0, 1
  CanFrame f;
  ASSERT_EQ(port.receive(f), CanStatus::kOk);
  EXPECT_EQ(f.id, 0x701u);
  EXPECT_EQ(f.dlc, 1u);
  EXPECT_EQ(f.data[0], 0x05);
  ASSERT_EQ(port.receive(f), CanStatus::kOk);
  EXPECT_EQ(f.id, 0x12345u);
  EXPECT_EQ(f.flags, kCanFlagExtended);
  EXPECT_EQ(f.dlc, 2u);
  EXPECT_EQ(f.data[1], 0xBB);
  ASSERT_EQ(port.receive(f), CanStatus::kOk);
  EXPECT_EQ(f.id, 0x082u);
  EXPECT_EQ(f.dlc, 8u);  // classic DLC 9..15 means 8 bytes (44.3.8 table 412)
  EXPECT_EQ(f.data[7], 0x08);
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
}

TEST_F(FakeFdcan, AnEmptyFifoIsNotAcknowledgedAndALostMessageIsCounted) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  regs.RXF0S = rxf0s(0, 2);
  regs.RXF0A = 7;
  irq(1u << cmsis::FDCAN_IR_RF0L_Pos);
  EXPECT_EQ(regs.RXF0A, 7u);
  EXPECT_EQ(port.rx_fifo_lost(), 1u);
  CanFrame f;
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
}

TEST_F(FakeFdcan, ARingOverflowIsCountedAndTheOldestFramesKept) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  uint32_t seq = 0;
  for (int n = 0; n < 11; ++n) {  // 33 frames into a 32-frame ring
    for (uint32_t k = 0; k < 3; ++k) put_rx_element(ram, k, 0x181u << 18, 1u << 16, seq++, 0);
    regs.RXF0S = rxf0s(3, 0);
    irq((1u << cmsis::FDCAN_IR_RF0N_Pos) | (1u << cmsis::FDCAN_IR_RF0F_Pos));
  }
  EXPECT_EQ(port.rx_overflows(), 1u);
  CanFrame f;
  for (uint32_t k = 0; k < kRxRingDepth; ++k) {
    ASSERT_EQ(port.receive(f), CanStatus::kOk);
    EXPECT_EQ(f.data[0], static_cast<uint8_t>(k));
  }
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
}

// ---- bus state (RM0440 44.4.13 PSR: EW bit 6, EP bit 5, BO bit 7) ----
TEST(FdcanBusState, PsrBitsMapToTheIsoFaultConfinementStates) {
  using cmsis::FDCAN_PSR_BO_Pos, cmsis::FDCAN_PSR_EP_Pos, cmsis::FDCAN_PSR_EW_Pos;
  for (uint32_t bits = 0; bits < 8; ++bits) {
    const bool ew = bits & 1, ep = bits & 2, bo = bits & 4;
    // Other PSR fields (LEC = DLEC = 7 at reset, ACT, TDCV) must not matter.
    const uint32_t psr = 0x007F0707u | (ew ? 1u << FDCAN_PSR_EW_Pos : 0) | (ep ? 1u << FDCAN_PSR_EP_Pos : 0) |
                         (bo ? 1u << FDCAN_PSR_BO_Pos : 0) | (3u << 3);
    const BusState expect = bo ? BusState::kBusOff
                            : ep ? BusState::kErrorPassive
                            : ew ? BusState::kErrorWarning
                                 : BusState::kErrorActive;
    EXPECT_EQ(FdcanPort::bus_state_from_psr(psr), expect) << bits;
  }
}

TEST_F(FakeFdcan, AStateChangeInterruptUpdatesTheBusStateAndQueuesAnErrorFrame) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  EXPECT_EQ(port.bus_state(), BusState::kErrorActive);  // PSR reset value 0x707
  model.error_state(true, false, 1);  // REC or TEC >= 96 after a stuff error
  model.service(port);
  EXPECT_EQ(port.bus_state(), BusState::kErrorWarning);
  regs.ECR = 0x10u << cmsis::FDCAN_ECR_REC_Pos;
  model.bus_off();  // TEC 0xF8 as the model leaves it, REC 0x10
  model.service(port);
  EXPECT_EQ(port.bus_state(), BusState::kBusOff);
  CanFrame f;
  ASSERT_EQ(port.receive(f), CanStatus::kOk);
  EXPECT_TRUE(f.error());
  EXPECT_EQ(f.id, 0x40u);  // EW
  ASSERT_EQ(port.receive(f), CanStatus::kOk);
  EXPECT_TRUE(f.error());
  EXPECT_EQ(f.id, 0xE0u);  // BO | EW | EP
  EXPECT_EQ(f.data[0], 0xF8);  // TEC
  EXPECT_EQ(f.data[1], 0x10);  // REC
}

// ---- bus-off recovery (RM0440 44.4.13: clearing INIT starts 129 x 11 recessive bits) ----
TEST_F(FakeFdcan, BusOffRecoveryStartsOnlyWhenBusOffAndEndsAfter129TimesElevenRecessiveBits) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  const uint32_t cccr = regs.CCCR;
  EXPECT_FALSE(port.start_bus_off_recovery());  // not bus-off: nothing to do
  EXPECT_EQ(regs.CCCR, cccr);
  model.bus_off();
  model.service(port);
  EXPECT_TRUE(port.start_bus_off_recovery());
  model.settle();
  EXPECT_EQ(regs.CCCR & reg::kCccrInit, 0u);
  EXPECT_FALSE(port.start_bus_off_recovery());  // running: not started twice
  // 1 Mbit/s from 170 MHz is exactly 1 us per bit: 129 x 11 = 1419 bits.
  model.advance_us(1418);
  model.service(port);
  EXPECT_TRUE(model.recovering());
  EXPECT_EQ(port.bus_state(), BusState::kBusOff);
  model.advance_us(1);
  EXPECT_FALSE(model.recovering());
  model.service(port);
  EXPECT_EQ(port.bus_state(), BusState::kErrorActive);
}

// ===================================================================
// Behaviour only silicon shows (the model's side effects): each test fails
// for a driver that ignores the behaviour it names.
// ===================================================================
CanFrame rpdo(uint8_t node, int16_t torque) {
  return ftsmc::canopen::encode_rpdo1(node, {torque, ftsmc::canopen::kCwEnableOperation});
}

TEST_F(FakeFdcan, FramesQueuedBeforeABusOffNeverLeaveAfterTheRecovery) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  // Three frames in the TX FIFO; the bus goes off before any of them left.
  ASSERT_EQ(port.send(rpdo(1, 11)), CanStatus::kOk);
  ASSERT_EQ(port.send(rpdo(2, 22)), CanStatus::kOk);
  ASSERT_EQ(port.send(ftsmc::canopen::encode_sync()), CanStatus::kOk);
  model.bus_off();
  model.service(port);
  ASSERT_TRUE(port.start_bus_off_recovery());
  model.settle();
  // Recovery (1419 bits at 1 us each) and then 1000 bits of idle bus: room
  // for 9 frames of 111 bits, so any stale request would have left.
  model.advance_us(129 * 11 + 1000);
  ASSERT_FALSE(model.recovering());
  EXPECT_TRUE(model.sent().empty()) << model.sent().size() << " stale frame(s) sent after recovery";
  // The FIFO works afterwards: a new frame leaves, alone.
  model.service(port);
  ASSERT_EQ(port.send(rpdo(1, 33)), CanStatus::kOk);
  model.advance_us(200);
  ASSERT_EQ(model.sent().size(), 1u);
  EXPECT_EQ(model.sent()[0].id, 0x201u);
  EXPECT_EQ(model.sent()[0].data[0], 33);
}

TEST_F(FakeFdcan, AnInitThatTimesOutOnTheLastStepLeavesTheControllerOffTheBus) {
  // The reset CCCR already reads INIT = 1, so the first INIT change init()
  // makes is the final INIT = 0; it does not read back within kPollLimit.
  model.init_sync_accesses = 4 * kPollLimit;
  EXPECT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kTimeout);
  model.settle();  // time passes: the last INIT value written takes effect
  EXPECT_NE(regs.CCCR & reg::kCccrInit, 0u);
  EXPECT_FALSE(model.on_bus());
  EXPECT_EQ(port.send(rpdo(1, 1)), CanStatus::kNotOpen);
}

TEST_F(FakeFdcan, AMessageRamAccessFailureMakesSendFailInsteadOfGoingSilent) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  model.message_ram_access_failure();  // IR.MRAF and CCCR.ASM, set by the peripheral
  EXPECT_TRUE(model.line0()) << "MRAF does not raise interrupt line 0";
  model.service(port);
  EXPECT_EQ(port.send(rpdo(1, 1)), CanStatus::kError);
  EXPECT_EQ(model.add_requests, 0u);
  EXPECT_TRUE(port.restricted());
  // The documented recovery: init() again leaves restricted operation.
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  EXPECT_EQ(regs.CCCR & reg::kCccrAsm, 0u);
  EXPECT_FALSE(port.restricted());
  ASSERT_EQ(port.send(rpdo(1, 7)), CanStatus::kOk);
  model.advance_us(200);  // 11 bits to join + 111 bits of frame at 1 us
  ASSERT_EQ(model.sent().size(), 1u);
  EXPECT_EQ(model.sent()[0].data[0], 7);
}

TEST_F(FakeFdcan, RestrictedOperationSeenInCccrAloneAlsoStopsSend) {
  // ASM set without the interrupt having run yet (the handler is late).
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  regs.CCCR = regs.CCCR | reg::kCccrAsm;
  EXPECT_EQ(port.send(rpdo(1, 1)), CanStatus::kError);
  EXPECT_EQ(model.add_requests, 0u);
}

TEST_F(FakeFdcan, AConfigurationTheControllerDidNotTakeFailsInitAndStaysOffTheBus) {
  model.cce_stuck = true;  // CCE never sets: every protected write is ignored
  EXPECT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kConfigRejected);
  model.settle();
  EXPECT_EQ(regs.NBTP, fdcan_model::kResetNbtp);  // the reset timing: 16 tq at 170 MHz
  EXPECT_FALSE(model.on_bus());
  EXPECT_EQ(port.send(rpdo(1, 1)), CanStatus::kNotOpen);
}

TEST_F(FakeFdcan, EachProtectedRegisterThatDoesNotReadBackFailsInit) {
  // CCE reads back set, but one register keeps its value (a write lost in
  // the clock-domain crossing, or a register the controller protects).
  for (FdcanReg m : {&FdcanRegisters::NBTP, &FdcanRegisters::RXGFC, &FdcanRegisters::TXBC}) {
    fdcan_model::Model hw{ram};
    ModelPort p{fdcan_model::ModelIo{&hw}, ram};
    hw.drop_writes_to = m;
    hw.regs.TXBC = 1u << cmsis::FDCAN_TXBC_TFQM_Pos;  // a value init() must change (TXBC = 0)
    EXPECT_EQ(p.init(config(170000000, 1000000)), FdcanStatus::kConfigRejected);
    hw.settle();
    EXPECT_FALSE(hw.on_bus());
  }
}

TEST_F(FakeFdcan, SendAndBusStateLeavePsrUnreadSoTheLastErrorCodeReachesTheErrorFrame) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  const uint32_t reads = model.psr_reads;
  regs.PSR = (regs.PSR & ~0x7u) | 5u;  // LEC 5: bit0 error, seen by the protocol unit
  ASSERT_EQ(port.send(rpdo(1, 1)), CanStatus::kOk);
  ASSERT_EQ(port.send(rpdo(2, 2)), CanStatus::kOk);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(port.bus_state(), BusState::kErrorActive);
  EXPECT_EQ(model.psr_reads, reads) << "PSR read outside the interrupt: LEC reset to 7";
  model.error_state(true, false, 5);
  model.service(port);
  EXPECT_EQ(model.psr_reads, reads + 1);  // once, in the handler
  EXPECT_EQ(port.bus_state(), BusState::kErrorWarning);
  CanFrame e;
  ASSERT_EQ(port.receive(e), CanStatus::kOk);
  ASSERT_TRUE(e.error());
  EXPECT_EQ(e.dlc, 3u);
  EXPECT_EQ(e.data[2], 5u);  // LEC at the state change
  EXPECT_EQ(port.last_error_code(), 5u);
  // A later read that finds "no change" (7) keeps the last error code.
  EXPECT_EQ(port.poll_status() & 0x7u, 7u);
  EXPECT_EQ(port.last_error_code(), 5u);
}

TEST_F(FakeFdcan, AReInitTurnsTheInterruptLineOffFirstAndStartsWithAnEmptyRing) {
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  model.settle();
  put_rx_element(ram, 0, 0x181u << 18, 1u << 16, 0x11, 0);
  regs.RXF0S = rxf0s(1, 0);
  irq(1u << cmsis::FDCAN_IR_RF0N_Pos);  // one frame waiting in the ring
  model.writes.clear();
  ASSERT_EQ(port.init(config(170000000, 1000000)), FdcanStatus::kOk);
  ASSERT_FALSE(model.writes.empty());
  EXPECT_TRUE(model.writes[0].first == &FdcanRegisters::ILE && model.writes[0].second == 0u)
      << "first write of a re-init is not ILE = 0";
  EXPECT_EQ(regs.ILE, reg::kIleEint0);  // on again at the end
  CanFrame f;
  EXPECT_EQ(port.receive(f), CanStatus::kWouldBlock);
  EXPECT_EQ(model.init_rewritten_before_readback, 0u);  // every INIT write read back first
}

TEST(FdcanBitTiming, TheLowestRateAClockReachesIsBoundedBy512TimesTwentyFiveClocks) {
  // 512 x 25 = 12800 kernel clocks per bit at most: 170 MHz / 12800 =
  // 13.3 kbit/s and 160 MHz / 12800 = 12.5 kbit/s, so CiA's 10 kbit/s is
  // out of reach there and 20 kbit/s (8500 = 500 x 17, 8000 = 500 x 16) is
  // not; 80 MHz reaches 10 kbit/s (8000 = 500 x 16).
  BitTiming t;
  EXPECT_FALSE(compute_bit_timing(170000000, 10000, t));
  EXPECT_FALSE(compute_bit_timing(160000000, 10000, t));
  EXPECT_TRUE(compute_bit_timing(170000000, 20000, t));
  EXPECT_TRUE(compute_bit_timing(160000000, 20000, t));
  EXPECT_TRUE(compute_bit_timing(80000000, 10000, t));
  EXPECT_EQ(t.prescaler, 500u);
  EXPECT_EQ(t.tq_per_bit(), 16u);
}

static_assert(is_can_port_v<FdcanPort>, "the driver meets the CanPort contract");

}  // namespace
