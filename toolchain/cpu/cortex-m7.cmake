# Cortex-M7 with the single-precision FPv5 unit (fpv5-sp-d16), hard-float
# ABI. Double precision stays in software on this variant, exactly as on the
# M4F: the image checks forbid __aeabi_d* on both.
set(FTSMC_MCU_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-sp-d16 -mfloat-abi=hard")
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)
