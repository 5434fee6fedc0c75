# Cross toolchain for bare-metal Arm (Debian's gcc-arm-none-eabi). This file
# only names the compilers and the target system; the CPU and release flags
# live in cpu/<FTSMC_MCU_CPU>.cmake, chosen by a cache variable that the
# presets set (cortex-m4f, cortex-m7):
#
#   cmake -S . -B build/cortex-m4f -G Ninja \
#     -DCMAKE_TOOLCHAIN_FILE=toolchain/arm-none-eabi.cmake -DFTSMC_MCU_CPU=cortex-m4f
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy)
set(CMAKE_SIZE arm-none-eabi-size)

# No startup code or linker script is known at configure time: the compiler
# checks build a static library instead of linking an executable.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The CPU flag file named by the preset. Forwarded to try_compile so that the
# compiler checks see the same -mcpu/-mfpu/-mfloat-abi as the build.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES FTSMC_MCU_CPU FTSMC_MCU_FP_CONTRACT)
if(FTSMC_MCU_CPU)
  include(${CMAKE_CURRENT_LIST_DIR}/cpu/${FTSMC_MCU_CPU}.cmake)
endif()
