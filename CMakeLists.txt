cmake_minimum_required(VERSION 3.25)
project(ftsmc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FTSMC_BUILD_TESTS "Build the host tests (GoogleTest) and benchmarks" ON)
option(FTSMC_SANITIZE "Build host code with AddressSanitizer and UBSan" OFF)

if(FTSMC_SANITIZE)
  # vptr checking needs RTTI, which the firmware is built without (-fno-rtti).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The firmware's rules: no exceptions, no RTTI, float only.
# -Wdouble-promotion catches float->double promotion, -Wfloat-conversion a
# silent narrowing; -Werror makes both fatal.
add_library(ftsmc_firmware_flags INTERFACE)
add_library(ftsmc::firmware_flags ALIAS ftsmc_firmware_flags)
target_compile_options(ftsmc_firmware_flags INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti>
  -Wall -Wextra -Wpedantic -Wshadow -Wdouble-promotion -Wfloat-conversion -Werror)

add_subdirectory(firmware)
add_subdirectory(hal)

if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(host_sim)
  if(FTSMC_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
else()
  add_subdirectory(toolchain)
endif()
