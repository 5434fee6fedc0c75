# Flags shared by every MCU build; included by cpu/<cpu>.cmake after it has
# set FTSMC_MCU_CPU_FLAGS.
#
# -ffp-contract: GCC contracts a*b+c into a fused vfma.f32 by default
# (C++ is not affected by the ISO-C exception). "off" keeps every rounding
# step the same as on x86-64 (which has no FMA at the baseline ISA), so that
# the target run can be compared with the host run of the same code
# (docs/mcu.md, "Host vs target"). Set FTSMC_MCU_FP_CONTRACT=fast to measure
# the effect.
if(NOT DEFINED FTSMC_MCU_FP_CONTRACT)
  set(FTSMC_MCU_FP_CONTRACT off)
endif()
set(_ftsmc_common
  "${FTSMC_MCU_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-math-errno -ffp-contract=${FTSMC_MCU_FP_CONTRACT} -Wdouble-promotion -Werror -fstack-usage")
set(CMAKE_C_FLAGS_INIT "${_ftsmc_common}")
# FTSMC_OD_NAMES=0: the object dictionaries' EDS text (names, units) is
# not compiled into the images; the host's tools print it from the same
# table (canopen/od.hpp, od::Text).
set(CMAKE_CXX_FLAGS_INIT
  "${_ftsmc_common} -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit -fcallgraph-info=su -DFTSMC_OD_NAMES=0")
set(CMAKE_ASM_FLAGS_INIT "${FTSMC_MCU_CPU_FLAGS}")
# CMake appends its own "-O3 -DNDEBUG" to *_FLAGS_RELEASE_INIT, so the
# release flags are seeded as cache entries instead.
set(CMAKE_C_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "MCU release flags")
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "MCU release flags")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${FTSMC_MCU_CPU_FLAGS} -Wl,--gc-sections")
unset(_ftsmc_common)
