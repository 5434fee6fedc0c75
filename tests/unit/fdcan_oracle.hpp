// Test-only facts and models for the STM32G4 FDCAN tests: values
// transcribed from ST's CMSIS header and HAL (the oracle), and RM0440's
// standard-id filter path as a function. Shared by fdcan_test.cpp and
// fdcan_control_task_test.cpp.
#pragma once

#include <cstdint>

#include "ftsmc/hal/stm32g4/fdcan.hpp"

namespace fdcan_oracle {

// ===================================================================
// Oracle, transcribed from ST sources (register facts only):
//   repository STMicroelectronics/x-cube-tcpp,
//   Drivers/CMSIS/Device/ST/STM32G4xx/Include/stm32g474xx.h,
//   commit 8fa2a090c8b8613809ea046012bb805978316dbc:
//   FDCAN_GlobalTypeDef field order and the FDCAN_*_Pos / _Msk defines;
//   repository STMicroelectronics/STM32CubeG4,
//   Drivers/STM32G4xx_HAL_Driver/Src/stm32g4xx_hal_fdcan.c,
//   commit c4132af65fe74ddd7f54aced85a0f4acce736405:
//   the SRAMCAN_* message RAM layout (the CMSIS header has no such defines).
// ===================================================================
namespace cmsis {
struct FDCAN_GlobalTypeDef {  // field order as in stm32g474xx.h
  uint32_t CREL, ENDN, RESERVED1, DBTP, TEST, RWD, CCCR, NBTP, TSCC, TSCV, TOCC, TOCV;
  uint32_t RESERVED2[4];
  uint32_t ECR, PSR, TDCR, RESERVED3, IR, IE, ILS, ILE;
  uint32_t RESERVED4[8];
  uint32_t RXGFC, XIDAM, HPMS, RESERVED5, RXF0S, RXF0A, RXF1S, RXF1A;
  uint32_t RESERVED6[8];
  uint32_t TXBC, TXFQS, TXBRP, TXBAR, TXBCR, TXBTO, TXBCF, TXBTIE, TXBCIE, TXEFS, TXEFA;
};
constexpr uint32_t FDCAN_CCCR_INIT_Pos = 0, FDCAN_CCCR_CCE_Pos = 1, FDCAN_CCCR_ASM_Pos = 2,
                   FDCAN_CCCR_CSA_Pos = 3, FDCAN_CCCR_CSR_Pos = 4, FDCAN_CCCR_MON_Pos = 5,
                   FDCAN_CCCR_DAR_Pos = 6, FDCAN_CCCR_TEST_Pos = 7, FDCAN_CCCR_FDOE_Pos = 8,
                   FDCAN_CCCR_BRSE_Pos = 9;
constexpr uint32_t FDCAN_NBTP_NTSEG2_Pos = 0, FDCAN_NBTP_NTSEG2_Msk = 0x7FUL << 0;
constexpr uint32_t FDCAN_NBTP_NTSEG1_Pos = 8, FDCAN_NBTP_NTSEG1_Msk = 0xFFUL << 8;
constexpr uint32_t FDCAN_NBTP_NBRP_Pos = 16, FDCAN_NBTP_NBRP_Msk = 0x1FFUL << 16;
constexpr uint32_t FDCAN_NBTP_NSJW_Pos = 25, FDCAN_NBTP_NSJW_Msk = 0x7FUL << 25;
constexpr uint32_t FDCAN_ECR_TEC_Pos = 0, FDCAN_ECR_REC_Pos = 8;
constexpr uint32_t FDCAN_PSR_LEC_Msk = 0x7UL << 0;
constexpr uint32_t FDCAN_PSR_EP_Pos = 5, FDCAN_PSR_EW_Pos = 6, FDCAN_PSR_BO_Pos = 7;
constexpr uint32_t FDCAN_IR_RF0N_Pos = 0, FDCAN_IR_RF0F_Pos = 1, FDCAN_IR_RF0L_Pos = 2,
                   FDCAN_IR_MRAF_Pos = 14, FDCAN_IR_EP_Pos = 17, FDCAN_IR_EW_Pos = 18, FDCAN_IR_BO_Pos = 19,
                   FDCAN_IR_ARA_Pos = 23;
constexpr uint32_t FDCAN_IE_RF0NE_Pos = 0, FDCAN_IE_RF0LE_Pos = 2, FDCAN_IE_MRAFE_Pos = 14, FDCAN_IE_EPE_Pos = 17,
                   FDCAN_IE_EWE_Pos = 18, FDCAN_IE_BOE_Pos = 19;
constexpr uint32_t FDCAN_ILE_EINT0_Pos = 0;
constexpr uint32_t FDCAN_RXGFC_RRFE_Pos = 0, FDCAN_RXGFC_RRFS_Pos = 1, FDCAN_RXGFC_ANFE_Pos = 2,
                   FDCAN_RXGFC_ANFE_Msk = 0x3UL << 2, FDCAN_RXGFC_ANFS_Pos = 4,
                   FDCAN_RXGFC_ANFS_Msk = 0x3UL << 4, FDCAN_RXGFC_F0OM_Pos = 9,
                   FDCAN_RXGFC_LSS_Pos = 16, FDCAN_RXGFC_LSS_Msk = 0x1FUL << 16,
                   FDCAN_RXGFC_LSE_Pos = 24, FDCAN_RXGFC_LSE_Msk = 0xFUL << 24;
constexpr uint32_t FDCAN_RXF0S_F0FL_Msk = 0xFUL << 0, FDCAN_RXF0S_F0GI_Pos = 8,
                   FDCAN_RXF0S_F0GI_Msk = 0x3UL << 8;
constexpr uint32_t FDCAN_RXF0A_F0AI_Msk = 0x7UL;
constexpr uint32_t FDCAN_TXBC_TFQM_Pos = 24;
constexpr uint32_t FDCAN_TXFQS_TFFL_Pos = 0, FDCAN_TXFQS_TFQPI_Pos = 16,
                   FDCAN_TXFQS_TFQPI_Msk = 0x3UL << 16, FDCAN_TXFQS_TFQF_Pos = 21;
// stm32g4xx_hal_fdcan.c
constexpr uint32_t SRAMCAN_FLS_NBR = 28, SRAMCAN_FLE_NBR = 8, SRAMCAN_RF0_NBR = 3, SRAMCAN_RF1_NBR = 3,
                   SRAMCAN_TEF_NBR = 3, SRAMCAN_TFQ_NBR = 3;
constexpr uint32_t SRAMCAN_FLS_SIZE = 1 * 4, SRAMCAN_FLE_SIZE = 2 * 4, SRAMCAN_RF0_SIZE = 18 * 4,
                   SRAMCAN_RF1_SIZE = 18 * 4, SRAMCAN_TEF_SIZE = 2 * 4, SRAMCAN_TFQ_SIZE = 18 * 4;
constexpr uint32_t SRAMCAN_FLSSA = 0;
constexpr uint32_t SRAMCAN_FLESA = SRAMCAN_FLSSA + SRAMCAN_FLS_NBR * SRAMCAN_FLS_SIZE;
constexpr uint32_t SRAMCAN_RF0SA = SRAMCAN_FLESA + SRAMCAN_FLE_NBR * SRAMCAN_FLE_SIZE;
constexpr uint32_t SRAMCAN_RF1SA = SRAMCAN_RF0SA + SRAMCAN_RF0_NBR * SRAMCAN_RF0_SIZE;
constexpr uint32_t SRAMCAN_TEFSA = SRAMCAN_RF1SA + SRAMCAN_RF1_NBR * SRAMCAN_RF1_SIZE;
constexpr uint32_t SRAMCAN_TFQSA = SRAMCAN_TEFSA + SRAMCAN_TEF_NBR * SRAMCAN_TEF_SIZE;
constexpr uint32_t SRAMCAN_SIZE = SRAMCAN_TFQSA + SRAMCAN_TFQ_NBR * SRAMCAN_TFQ_SIZE;
}  // namespace cmsis


// RM0440 figure 671 / 44.3.6: the standard filter path, as a model: remote
// frames rejected when RRFS; list elements #0..LSS-1 in order, first match
// wins; SFEC 001 stores in FIFO 0, 011 rejects, 000 or SFT 11 is disabled;
// no match: ANFS (00 FIFO 0, 01 FIFO 1, 1x reject).
enum class Dest { kFifo0, kFifo1, kReject };
inline Dest filter_std(const ftsmc::hal::stm32g4::FdcanRegisters& r, const volatile uint32_t* ram_words, uint32_t id, bool rtr) {
  const uint32_t g = r.RXGFC;
  if (rtr && (g & (1u << cmsis::FDCAN_RXGFC_RRFS_Pos))) return Dest::kReject;
  const uint32_t lss = (g & cmsis::FDCAN_RXGFC_LSS_Msk) >> cmsis::FDCAN_RXGFC_LSS_Pos;
  for (uint32_t k = 0; k < lss && k < 28; ++k) {
    const uint32_t s0 = ram_words[cmsis::SRAMCAN_FLSSA / 4 + k];
    const uint32_t sft = s0 >> 30, sfec = (s0 >> 27) & 7u, id1 = (s0 >> 16) & 0x7FFu, id2 = s0 & 0x7FFu;
    if (sfec == 0 || sft == 3) continue;
    bool match = false;
    if (sft == 0) match = id1 <= id && id <= id2;
    if (sft == 1) match = id == id1 || id == id2;
    if (sft == 2) match = (id & id2) == (id1 & id2);
    if (!match) continue;
    if (sfec == 1 || sfec == 5) return Dest::kFifo0;
    if (sfec == 2 || sfec == 6) return Dest::kFifo1;
    if (sfec == 3) return Dest::kReject;
    continue;  // 100: priority only, not stored here
  }
  const uint32_t anfs = (g & cmsis::FDCAN_RXGFC_ANFS_Msk) >> cmsis::FDCAN_RXGFC_ANFS_Pos;
  return anfs == 0 ? Dest::kFifo0 : anfs == 1 ? Dest::kFifo1 : Dest::kReject;
}

}  // namespace fdcan_oracle
