# Cortex-M4 with the single-precision FPv4 unit, hard-float ABI.
set(FTSMC_MCU_CPU_FLAGS "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)
