# MCU-only part of the build (added by the top-level CMakeLists.txt when
# CMAKE_CROSSCOMPILING). The board-neutral library is ftsmc::law /
# ftsmc::firmware from firmware/ (CPU flags from cpu/<FTSMC_MCU_CPU>.cmake);
# everything here is the QEMU mps2-an386 (Cortex-M4F) / mps2-an500
# (Cortex-M7) test image: startup, semihosting, the paper's scenario.
set(FTSMC_MCU_CPU "" CACHE STRING "CPU flag file under toolchain/cpu (cortex-m4f, cortex-m7)")
option(FTSMC_MCU_IMAGES "Build the QEMU test images (startup + semihosting)" ON)

# Installable board-neutral library: headers + libftsmc_law.a, no startup,
# no semihosting (docs/mcu.md, "Linking the library into your project").
include(GNUInstallDirs)
install(TARGETS ftsmc_law ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/firmware/include/ftsmc
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
# ftsmc::firmware (law + CANopen + control task) once it is a static library;
# its headers include the hal/ interfaces, installed alongside.
get_target_property(_fw_type ftsmc_firmware TYPE)
if(_fw_type STREQUAL "STATIC_LIBRARY")
  install(TARGETS ftsmc_firmware ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/hal/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()

# The STM32G4 FDCAN driver (docs/fdcan.md) and its headers.
install(TARGETS ftsmc_fdcan ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/hal/stm32g4/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

if(NOT FTSMC_MCU_IMAGES)
  return()
endif()

set(_target_dir ${CMAKE_CURRENT_SOURCE_DIR}/target)
set(_ld ${_target_dir}/mps2_an386.ld)

# Startup and semihosting: only in the images, never in the library.
add_library(ftsmc_mcu_runtime STATIC ${_target_dir}/startup.cpp ${_target_dir}/semihost.cpp)
target_include_directories(ftsmc_mcu_runtime PUBLIC ${_target_dir})
target_link_libraries(ftsmc_mcu_runtime PRIVATE ftsmc::firmware_flags)

include(${PROJECT_SOURCE_DIR}/host_sim/plant/float_plant.cmake)
add_library(ftsmc_mcu_scenario STATIC ${_target_dir}/scenario.cpp)
target_include_directories(ftsmc_mcu_scenario PUBLIC ${_target_dir})
target_link_libraries(ftsmc_mcu_scenario PUBLIC ftsmc::firmware ftsmc::float_plant PRIVATE ftsmc::firmware_flags)

function(ftsmc_mcu_image name)
  cmake_parse_arguments(A "" "" "SOURCES;LIBS;DEFINES" ${ARGN})
  add_executable(${name} ${A_SOURCES})
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${_ld})
  target_compile_definitions(${name} PRIVATE ${A_DEFINES})
  # -nostartfiles: our Reset_Handler, not crt0. nano.specs: newlib-nano's
  # libc (memcpy, strlen); no nosys/rdimon: there is no syscall layer, so an
  # accidental malloc or printf fails to link (_sbrk, _write undefined).
  target_link_options(${name} PRIVATE -nostartfiles --specs=nano.specs -T${_ld}
    -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map -Wl,--print-memory-usage)
  target_link_libraries(${name} PRIVATE ${A_LIBS} ftsmc_mcu_runtime ftsmc::firmware_flags m)
endfunction()

ftsmc_mcu_image(ftsmc-mcu-image SOURCES ${_target_dir}/main.cpp LIBS ftsmc_mcu_scenario)
ftsmc_mcu_image(ftsmc-mcu-exit-probe SOURCES ${_target_dir}/exit_probe.cpp
  DEFINES FTSMC_EXIT_PROBE_CODE=3)
ftsmc_mcu_image(ftsmc-mcu-bench SOURCES ${_target_dir}/bench.cpp LIBS ftsmc_mcu_scenario
  DEFINES FTSMC_BENCH_FULL_RUN=1)
ftsmc_mcu_image(ftsmc-mcu-bench-trace SOURCES ${_target_dir}/bench.cpp LIBS ftsmc_mcu_scenario
  DEFINES FTSMC_BENCH_FULL_RUN=0)
# The motion core's per-cycle cost and the admission check's (toolchain/bench-motion.sh).
ftsmc_mcu_image(ftsmc-mcu-motion-bench SOURCES ${_target_dir}/motion_bench.cpp LIBS ftsmc_mcu_scenario)

# The whole firmware on the target: ControlTask + CANopen + law against the
# on-target drive model (task_scenario.hpp), SysTick as its clock.
add_library(ftsmc_mcu_task_scenario STATIC ${_target_dir}/task_scenario.cpp)
target_include_directories(ftsmc_mcu_task_scenario PUBLIC ${_target_dir})
target_link_libraries(ftsmc_mcu_task_scenario PUBLIC ftsmc::firmware ftsmc_mcu_scenario PRIVATE ftsmc::firmware_flags)
ftsmc_mcu_image(ftsmc-mcu-task-image SOURCES ${_target_dir}/task_main.cpp LIBS ftsmc_mcu_task_scenario)

# The same with service mode (ControlTask<..., kService = true>): the
# master's scripted SDO commands over the same bus (service_scenario.hpp).
add_library(ftsmc_mcu_service_scenario STATIC ${_target_dir}/service_scenario.cpp)
target_include_directories(ftsmc_mcu_service_scenario PUBLIC ${_target_dir})
target_link_libraries(ftsmc_mcu_service_scenario PUBLIC ftsmc::firmware ftsmc_mcu_scenario PRIVATE ftsmc::firmware_flags)
ftsmc_mcu_image(ftsmc-mcu-service-image SOURCES ${_target_dir}/service_main.cpp LIBS ftsmc_mcu_service_scenario)

# The whole firmware as a board links it (ControlTask + FDCAN driver +
# SysTick clock, everything static): measured by mcu_checks.py footprint,
# never run (QEMU's mps2 boards have no FDCAN).
ftsmc_mcu_image(ftsmc-mcu-footprint SOURCES ${_target_dir}/footprint_main.cpp LIBS ftsmc::firmware ftsmc::fdcan)
target_include_directories(ftsmc-mcu-footprint PRIVATE ${_target_dir})
target_link_options(ftsmc-mcu-footprint PRIVATE -Wl,--undefined=FDCAN1_IT0_IRQHandler)

# The same with service mode built in (the motion supervisor, the SDO
# server of node 127, the configuration record's storage in RAM):
# mcu.service_firmware_footprint.
ftsmc_mcu_image(ftsmc-mcu-service-footprint SOURCES ${_target_dir}/footprint_main.cpp LIBS ftsmc::firmware ftsmc::fdcan
  DEFINES FTSMC_FOOTPRINT_SERVICE=1)
target_include_directories(ftsmc-mcu-service-footprint PRIVATE ${_target_dir})
target_link_options(ftsmc-mcu-service-footprint PRIVATE -Wl,--undefined=FDCAN1_IT0_IRQHandler)

# The NUCLEO-G474RE board image (docs/mcu.md, "The NUCLEO-G474RE image"):
# its own startup, vector table and linker script (STM32G474RE flash and
# SRAM), no semihosting; .bin and .hex beside the ELF for st-flash/openocd.
# Untested on silicon; tests/mcu checks its vectors, symbols and budgets.
# The STM32G474 is a Cortex-M4F: built in that preset only.
if(NOT FTSMC_MCU_CPU STREQUAL "cortex-m4f")
  return()
endif()
set(_nucleo_dir ${CMAKE_CURRENT_SOURCE_DIR}/nucleo_g474re)
set(_nucleo_ld ${_nucleo_dir}/stm32g474re.ld)
add_executable(ftsmc-nucleo-g474re ${_nucleo_dir}/main.cpp ${_nucleo_dir}/startup.cpp)
set_target_properties(ftsmc-nucleo-g474re PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${_nucleo_ld})
target_include_directories(ftsmc-nucleo-g474re PRIVATE ${_nucleo_dir} ${_target_dir})
# SysTickClock at HCLK = 170 MHz, one interrupt per 1 ms (board_init.hpp).
target_compile_definitions(ftsmc-nucleo-g474re PRIVATE FTSMC_SYSCLK_PER_US=170 FTSMC_SYSTICK_PERIOD_US=1000)
target_link_options(ftsmc-nucleo-g474re PRIVATE -nostartfiles --specs=nano.specs -T${_nucleo_ld}
  -Wl,-Map=$<TARGET_FILE_DIR:ftsmc-nucleo-g474re>/ftsmc-nucleo-g474re.map -Wl,--print-memory-usage)
target_link_libraries(ftsmc-nucleo-g474re PRIVATE ftsmc::firmware ftsmc::fdcan ftsmc::firmware_flags m)
add_custom_command(TARGET ftsmc-nucleo-g474re POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:ftsmc-nucleo-g474re>
          $<TARGET_FILE_DIR:ftsmc-nucleo-g474re>/ftsmc-nucleo-g474re.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:ftsmc-nucleo-g474re>
          $<TARGET_FILE_DIR:ftsmc-nucleo-g474re>/ftsmc-nucleo-g474re.hex
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/ftsmc-nucleo-g474re.bin ${CMAKE_CURRENT_BINARY_DIR}/ftsmc-nucleo-g474re.hex
  VERBATIM)
