# MCU checks (label mcu), part of the HOST build. They read the cross build
# (cmake --workflow --preset cortex-m4f) from FTSMC_MCU_BUILD_DIR and are
# skipped (exit 77, with a message) when it or qemu-system-arm is absent.
set(FTSMC_MCU_BUILD_DIR ${CMAKE_SOURCE_DIR}/build/cortex-m4f CACHE PATH
    "Cortex-M4F cross build that the mcu tests check")
set(FTSMC_MCU_M7_BUILD_DIR ${CMAKE_SOURCE_DIR}/build/cortex-m7 CACHE PATH
    "Cortex-M7 cross build (library symbol check)")
find_program(FTSMC_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT FTSMC_PYTHON3)
  find_program(FTSMC_PYTHON3 python3 REQUIRED)
endif()
find_program(FTSMC_QEMU_ARM qemu-system-arm)
if(NOT FTSMC_QEMU_ARM)
  set(FTSMC_QEMU_ARM qemu-system-arm)  # the tests skip with a message
endif()

set(_target ${CMAKE_SOURCE_DIR}/toolchain/target)

# The scenario on the host: the same source as the image, -ffp-contract=off
# as the MCU presets (x86-64 without -march has no FMA to contract into).
add_executable(ftsmc-mcu-scenario-host scenario_host_main.cpp ${_target}/scenario.cpp)
target_include_directories(ftsmc-mcu-scenario-host PRIVATE ${_target})
target_link_libraries(ftsmc-mcu-scenario-host PRIVATE ftsmc::firmware ftsmc::float_plant ftsmc::firmware_flags)
target_compile_options(ftsmc-mcu-scenario-host PRIVATE -ffp-contract=off)

# The yardstick for the tolerance: every libm result moved by +-1 ulp
# (FTSMC_ULP_SEED=1..8; 0 = unperturbed). docs/mcu.md, "Host vs target".
add_executable(ftsmc-mcu-scenario-host-ulp scenario_host_main.cpp ulp_perturb.cpp
  ${_target}/scenario.cpp)
target_include_directories(ftsmc-mcu-scenario-host-ulp PRIVATE ${_target})
target_link_libraries(ftsmc-mcu-scenario-host-ulp PRIVATE ftsmc::firmware ftsmc::float_plant ftsmc::firmware_flags)
target_compile_options(ftsmc-mcu-scenario-host-ulp PRIVATE -ffp-contract=off)
target_link_options(ftsmc-mcu-scenario-host-ulp PRIVATE
  -Wl,--wrap=sinf,--wrap=cosf,--wrap=expf,--wrap=powf
  -Wl,--wrap=_ZN5ftsmc5exp_fEf,--wrap=_ZN5ftsmc9pow_ratioEfRKNS_13RatioExponentE
  -Wl,--wrap=_ZN5ftsmc7sin_cosEf)

# The control-task image's cases on the host (same sources as the image).
add_library(ftsmc_task_scenario_host STATIC ${_target}/task_scenario.cpp ${_target}/scenario.cpp)
target_include_directories(ftsmc_task_scenario_host PUBLIC ${_target})
target_link_libraries(ftsmc_task_scenario_host PUBLIC ftsmc::firmware ftsmc::float_plant PRIVATE ftsmc::firmware_flags)
target_compile_options(ftsmc_task_scenario_host PRIVATE -ffp-contract=off)
add_executable(ftsmc-mcu-task-host task_host_main.cpp)
target_link_libraries(ftsmc-mcu-task-host PRIVATE ftsmc_task_scenario_host ftsmc::firmware_flags)
target_compile_options(ftsmc-mcu-task-host PRIVATE -ffp-contract=off)
# The service-mode image's case on the host (same sources as the image).
add_executable(ftsmc-mcu-service-host service_host_main.cpp ${_target}/service_scenario.cpp ${_target}/scenario.cpp)
target_include_directories(ftsmc-mcu-service-host PRIVATE ${_target})
target_link_libraries(ftsmc-mcu-service-host PRIVATE ftsmc::firmware ftsmc::float_plant ftsmc::firmware_flags)
target_compile_options(ftsmc-mcu-service-host PRIVATE -ffp-contract=off)
# ... and against ftsmc-sim's loop with the float plant (label unit).
add_executable(ftsmc_task_equivalence_tests task_equivalence_test.cpp)
target_link_libraries(ftsmc_task_equivalence_tests PRIVATE ftsmc_task_scenario_host ftsmc::simcore GTest::gtest_main)
gtest_discover_tests(ftsmc_task_equivalence_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The NUCLEO-G474RE start-up against a register model (label mcu).
add_executable(ftsmc_nucleo_board_tests nucleo_board_test.cpp)
target_include_directories(ftsmc_nucleo_board_tests PRIVATE ${CMAKE_SOURCE_DIR}/toolchain/nucleo_g474re
  ${CMAKE_SOURCE_DIR}/tests/unit)
target_link_libraries(ftsmc_nucleo_board_tests PRIVATE ftsmc::fdcan ftsmc::firmware GTest::gtest_main)
target_compile_options(ftsmc_nucleo_board_tests PRIVATE -Wall -Wextra -Werror)
gtest_discover_tests(ftsmc_nucleo_board_tests PROPERTIES LABELS mcu DISCOVERY_TIMEOUT 60)

set(_checks ${FTSMC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mcu_checks.py
  --mcu-build ${FTSMC_MCU_BUILD_DIR} --qemu ${FTSMC_QEMU_ARM})
set(_tc ${FTSMC_MCU_BUILD_DIR}/toolchain)
set(_lib ${FTSMC_MCU_BUILD_DIR}/firmware/libftsmc_law.a)
set(_fwlib ${FTSMC_MCU_BUILD_DIR}/firmware/libftsmc_firmware.a)
set(_fdcanlib ${FTSMC_MCU_BUILD_DIR}/hal/stm32g4/libftsmc_fdcan.a)  # STM32G4 FDCAN driver (docs/fdcan.md)

# The scenario and the control task call no libm (trig, e^x and the NTSMC
# power are ftsmc's own float code) and both sides build with
# -ffp-contract=off: every field must be bit-identical, a stricter check than the ulp-derived tolerances, which
# still apply to an FMA-contracted cross build (FTSMC_MCU_FP_CONTRACT=fast,
# checked by hand without the flag: docs/mcu.md).
set(_bit_identical --require-bit-identical)
add_test(NAME mcu.scenario_host_vs_target COMMAND ${_checks} scenario
  --image ${_tc}/ftsmc-mcu-image.elf --host $<TARGET_FILE:ftsmc-mcu-scenario-host> ${_bit_identical})
add_test(NAME mcu.control_task_host_vs_target COMMAND ${_checks} task
  --image ${_tc}/ftsmc-mcu-task-image.elf --host $<TARGET_FILE:ftsmc-mcu-task-host>
  --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/toolchain --ci-dir ${FTSMC_MCU_BUILD_DIR}/firmware ${_bit_identical})
add_test(NAME mcu.control_task_m7_host_vs_target COMMAND ${FTSMC_PYTHON3}
  ${CMAKE_CURRENT_SOURCE_DIR}/mcu_checks.py --mcu-build ${FTSMC_MCU_M7_BUILD_DIR} --qemu ${FTSMC_QEMU_ARM}
  task --machine mps2-an500
  --image ${FTSMC_MCU_M7_BUILD_DIR}/toolchain/ftsmc-mcu-task-image.elf --host $<TARGET_FILE:ftsmc-mcu-task-host>
  --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt
  --ci-dir ${FTSMC_MCU_M7_BUILD_DIR}/toolchain --ci-dir ${FTSMC_MCU_M7_BUILD_DIR}/firmware ${_bit_identical})
# Service mode (kService = true) commanded by the on-target master's SDO
# frames: every line host vs target identical, the script's verdicts, the
# cycle's cost with the command path active and the stack, against the
# service_* budgets.
add_test(NAME mcu.service_host_vs_target COMMAND ${_checks} service
  --image ${_tc}/ftsmc-mcu-service-image.elf --host $<TARGET_FILE:ftsmc-mcu-service-host>
  --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/toolchain --ci-dir ${FTSMC_MCU_BUILD_DIR}/firmware)
add_test(NAME mcu.service_firmware_footprint COMMAND ${_checks} footprint
  --image ${_tc}/ftsmc-mcu-service-footprint.elf --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt
  --prefix service_ --idle-root "_ZN5ftsmc6motion17advance_admission.*"
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/toolchain --ci-dir ${FTSMC_MCU_BUILD_DIR}/firmware
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/hal)
add_test(NAME mcu.firmware_footprint COMMAND ${_checks} footprint
  --image ${_tc}/ftsmc-mcu-footprint.elf --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/toolchain --ci-dir ${FTSMC_MCU_BUILD_DIR}/firmware
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/hal)
# The NUCLEO-G474RE image: its vector table against IRQ numbers transcribed
# by hand from ST's CMSIS stm32g474xx.h IRQn_Type (SysTick_IRQn = -1,
# FDCAN1_IT0_IRQn = 21, FMAC_IRQn = 101 the last of 102 lines), and the
# whole-firmware budgets of the footprint image (the same ControlTask, FDCAN
# driver and SysTick clock, on the board's startup and clock code).
add_test(NAME mcu.nucleo_vector_table COMMAND ${_checks} vectors
  --image ${_tc}/ftsmc-nucleo-g474re.elf --irqs 102 --base 0x08000000
  --expect SysTick_Handler=-1 --expect FDCAN1_IT0_IRQHandler=21)
add_test(NAME mcu.nucleo_budgets COMMAND ${_checks} footprint
  --image ${_tc}/ftsmc-nucleo-g474re.elf --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/toolchain --ci-dir ${FTSMC_MCU_BUILD_DIR}/firmware
  --ci-dir ${FTSMC_MCU_BUILD_DIR}/hal)
add_test(NAME mcu.exit_status_propagates COMMAND ${_checks} exitcode
  --image ${_tc}/ftsmc-mcu-exit-probe.elf --expect 3)
add_test(NAME mcu.symbols COMMAND ${_checks} symbols
  --image ${_tc}/ftsmc-mcu-image.elf --image ${_tc}/ftsmc-mcu-bench.elf
  --image ${_tc}/ftsmc-mcu-task-image.elf --image ${_tc}/ftsmc-mcu-footprint.elf
  --image ${_tc}/ftsmc-mcu-service-image.elf --image ${_tc}/ftsmc-mcu-service-footprint.elf
  --image ${_tc}/ftsmc-nucleo-g474re.elf
  --lib ${_lib} --lib ${_fdcanlib}
  --lib ${_fwlib})
add_test(NAME mcu.budgets COMMAND ${_checks} budgets
  --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt --image ${_tc}/ftsmc-mcu-image.elf
  --lib ${_lib} --lib ${_fwlib} --lib ${_fdcanlib} --ci-dir ${FTSMC_MCU_BUILD_DIR}/firmware)
add_test(NAME mcu.step_trace COMMAND ${_checks} trace
  --image ${_tc}/ftsmc-mcu-bench-trace.elf --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt)
# Every step of the 10 s closed loop, maximum per phase against the same
# budget (QEMU -icount: a deterministic instruction count, not a timing).
add_test(NAME mcu.step_insns_closed_loop COMMAND ${_checks} bench
  --image ${_tc}/ftsmc-mcu-bench.elf --budgets ${CMAKE_SOURCE_DIR}/toolchain/budgets.txt)
add_test(NAME mcu.m7_library_symbols COMMAND ${FTSMC_PYTHON3}
  ${CMAKE_CURRENT_SOURCE_DIR}/mcu_checks.py --mcu-build ${FTSMC_MCU_M7_BUILD_DIR} symbols
  --lib ${FTSMC_MCU_M7_BUILD_DIR}/firmware/libftsmc_law.a
  --lib ${FTSMC_MCU_M7_BUILD_DIR}/firmware/libftsmc_firmware.a
  --lib ${FTSMC_MCU_M7_BUILD_DIR}/hal/stm32g4/libftsmc_fdcan.a)
set_tests_properties(mcu.scenario_host_vs_target mcu.control_task_host_vs_target
  mcu.control_task_m7_host_vs_target mcu.firmware_footprint mcu.service_host_vs_target mcu.service_firmware_footprint mcu.exit_status_propagates mcu.symbols
  mcu.budgets mcu.step_trace mcu.step_insns_closed_loop mcu.m7_library_symbols
  mcu.nucleo_vector_table mcu.nucleo_budgets
  PROPERTIES LABELS mcu SKIP_RETURN_CODE 77 TIMEOUT 600)

# docs/motion.md quotes toolchain/bench-motion.sh's instruction counts.
add_test(NAME mcu.motion_bench_figures_in_docs COMMAND ${FTSMC_PYTHON3}
  ${CMAKE_CURRENT_SOURCE_DIR}/motion_doc_figures.py ${CMAKE_SOURCE_DIR}/toolchain/bench-motion.sh
  ${FTSMC_MCU_BUILD_DIR} ${CMAKE_SOURCE_DIR}/docs/motion.md)
set_tests_properties(mcu.motion_bench_figures_in_docs PROPERTIES LABELS mcu SKIP_RETURN_CODE 77 TIMEOUT 120)
