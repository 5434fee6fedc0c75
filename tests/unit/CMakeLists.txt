add_executable(ftsmc_unit_tests
  math_test.cpp
  fastmath_test.cpp
  model_test.cpp
  law_test.cpp
  validate_test.cpp
  closed_loop_test.cpp
  law_robustness_test.cpp
  baselines_test.cpp
  study_test.cpp
  cli_test.cpp
  sim_script_test.cpp)
target_link_libraries(ftsmc_unit_tests PRIVATE ftsmc::law ftsmc::plant ftsmc::simcore ftsmc::study GTest::gtest_main)
gtest_discover_tests(ftsmc_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The CLI refuses each invalid parameter with exit 2 and writes nothing.
add_test(NAME CliRejectsEachInvalidParameter
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_rejects.sh $<TARGET_FILE:ftsmc-sim>)
set_tests_properties(CliRejectsEachInvalidParameter PROPERTIES LABELS unit)

# ftsmc-controller --telemetry-divider, ftsmc-drive-sim --boot-delay-ms, --spin-us of both.
if(TARGET ftsmc-controller AND TARGET ftsmc-drive-sim)
  add_test(NAME RigFlagsRejectTelemetryDividerBelowBudgetAndBadBootDelay
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_flags_reject.sh $<TARGET_FILE:ftsmc-controller>
            $<TARGET_FILE:ftsmc-drive-sim>)
  set_tests_properties(RigFlagsRejectTelemetryDividerBelowBudgetAndBadBootDelay PROPERTIES LABELS unit)
endif()

# firmware/ is float-only and heap-free, checked in its sources (the
# compiler flags -Wdouble-promotion -Werror catch implicit promotions).
add_test(NAME FirmwareSourcesAreFloatOnlyAndHeapFree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_rules.sh ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal/include ${PROJECT_SOURCE_DIR}/hal/stm32g4)
set_tests_properties(FirmwareSourcesAreFloatOnlyAndHeapFree PROPERTIES LABELS unit)
add_test(NAME FirmwareRulesCheckCatchesADouble
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_rules.sh --self-test)
set_tests_properties(FirmwareRulesCheckCatchesADouble PROPERTIES LABELS unit)

# tests/run-all's first step: a tool the scripts call but no package
# brought is named in one line before anything is built.
add_test(NAME InstallDepsNamesAMissingToolBeforeAnythingRuns
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_deps_check.sh
    ${PROJECT_SOURCE_DIR}/host_sim/scripts/install-deps)
set_tests_properties(InstallDepsNamesAMissingToolBeforeAnythingRuns PROPERTIES LABELS unit)

# ftsmc-controller and ftsmc-drive-sim: every flag validated (exit 2, one
# line naming the flag, no files) before the bus is touched.
add_test(NAME BusToolsRejectEachInvalidFlagWithoutWritingFiles
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools_reject.sh
    $<TARGET_FILE:ftsmc-controller> $<TARGET_FILE:ftsmc-drive-sim>)
set_tests_properties(BusToolsRejectEachInvalidFlagWithoutWritingFiles PROPERTIES LABELS unit)

# The bit-identity oracle of the HIL lockstep and flood rows
# (tests/hil/compare_csv.py): NaN/inf in one column, tolerance, short rows.
add_test(NAME CompareCsvFailsForNanInOneColumnAndForADifferenceAboveTol
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/compare_csv_test.py
    ${PROJECT_SOURCE_DIR}/tests/hil/compare_csv.py)
set_tests_properties(CompareCsvFailsForNanInOneColumnAndForADifferenceAboveTol PROPERTIES LABELS unit)
# The real-time HIL test's oracles (tests/hil/hil_realtime.py) on
# ftsmc-sim's trajectory and mutants of it: e(tf) zero or of the wrong sign,
# deadline-miss counters that disagree with the CSV or the latencies.
add_test(NAME RealTimeOracleFailsForETfOfTheWrongSignOrZeroAndForMissesNotCounted
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/realtime_oracle_test.py ${PROJECT_SOURCE_DIR}
    $<TARGET_FILE:ftsmc-sim>)
set_tests_properties(RealTimeOracleFailsForETfOfTheWrongSignOrZeroAndForMissesNotCounted PROPERTIES LABELS unit)
# The SJA1000 retry rule of the fault matrix (tests/fault/hil_fault.py):
# a retry only for a lost frame located inside the failed check's window.
add_test(NAME FaultRetryRuleRetriesOnlyForALossInsideTheJudgedWindow
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault_retry_rule_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(FaultRetryRuleRetriesOnlyForALossInsideTheJudgedWindow PROPERTIES LABELS unit)

# hal/: the board contract, the SPSC frame ring, the record store and the
# STM32G4 FDCAN driver against its behavioural model (docs/fdcan.md).
find_package(Threads REQUIRED)
add_executable(ftsmc_hal_unit_tests spsc_ring_test.cpp board_test.cpp fdcan_test.cpp
  fdcan_control_task_test.cpp storage_test.cpp flash_pages_test.cpp)
target_link_libraries(ftsmc_hal_unit_tests PRIVATE ftsmc::fdcan ftsmc::firmware ftsmc::hal
  ftsmc::drive_core Threads::Threads GTest::gtest_main)
target_compile_options(ftsmc_hal_unit_tests PRIVATE -Wall -Wextra -Werror)
gtest_discover_tests(ftsmc_hal_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# ftsmc-study: reproducible CSV bytes across thread counts, the design's
# --check-v verdict both ways, bad flags refused.
add_test(NAME StudyCliIsReproducibleAndChecksV
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study_cli.sh $<TARGET_FILE:ftsmc-study>)
set_tests_properties(StudyCliIsReproducibleAndChecksV PROPERTIES LABELS unit)

# tests/run-all fails a stage that runs fewer tests than its floor.
add_test(NAME RunAllFailsAStageThatRunsFewerTestsThanItsFloor
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_all_floors.sh ${PROJECT_SOURCE_DIR}/tests/run-all ${PROJECT_BINARY_DIR})
set_tests_properties(RunAllFailsAStageThatRunsFewerTestsThanItsFloor PROPERTIES LABELS unit)

# README.md and the docs quote the figures of the committed run-paper and
# run-study outputs (docs/paper/figures.json, docs/study.md); the paper's
# cases are re-run.
add_test(NAME DocsQuoteThePaperAndStudyFiguresOfTheCommittedRuns
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/doc_figures_test.py $<TARGET_FILE:ftsmc-sim> ${PROJECT_SOURCE_DIR})
set_tests_properties(DocsQuoteThePaperAndStudyFiguresOfTheCommittedRuns PROPERTIES LABELS unit TIMEOUT 120)

# The fault table in docs/faults.md names every test of the fault matrix
# (hil_fault.py SCENARIOS, which tests/fault/CMakeLists.txt registers).
add_test(NAME FaultTableRowsAreTheFaultMatrixScenarios
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fault_table_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(FaultTableRowsAreTheFaultMatrixScenarios PROPERTIES LABELS unit)

# docs/ftsmc-sim.md's default column is what ftsmc-sim does without the flag.
add_test(NAME SimFlagsTableDefaultsAreWhatTheSimulatorDoesWithoutTheFlags
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim_flags_doc_test.py $<TARGET_FILE:ftsmc-sim> ${PROJECT_SOURCE_DIR})
set_tests_properties(SimFlagsTableDefaultsAreWhatTheSimulatorDoesWithoutTheFlags PROPERTIES LABELS unit TIMEOUT 120)

# The README's figure and the files it points at exist.
add_test(NAME ReadmeFigureAndLinksPointAtFilesThatExist
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_links_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(ReadmeFigureAndLinksPointAtFilesThatExist PROPERTIES LABELS unit)

# The docs' quotes of the bus tuning are the one ftsmc-controller runs.
if(TARGET ftsmc-controller)
  add_test(NAME DocsQuoteTheBusTuningTheControllerRuns
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bus_tuning_docs_test.py ${PROJECT_SOURCE_DIR}
            $<TARGET_FILE:ftsmc-controller>)
  set_tests_properties(DocsQuoteTheBusTuningTheControllerRuns PROPERTIES LABELS unit)
endif()

# The committed study still matches the code: a reduced, seeded rerun of its
# evaluation (docs/study/smoke.json, written by run-study beside
# summary.json) gives the same CSV bytes, with the committed tunings.
add_test(NAME TheCommittedStudyMatchesAReducedSeededRerunOfItsEvaluation
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/study_stale_test.py
    $<TARGET_FILE:ftsmc-study> ${PROJECT_SOURCE_DIR})
set_tests_properties(TheCommittedStudyMatchesAReducedSeededRerunOfItsEvaluation PROPERTIES LABELS unit TIMEOUT 300)

# firmware/motion: move admission, timed waypoints, the motion supervisor
# and the configuration record (docs/motion.md).
add_executable(ftsmc_motion_unit_tests motion_move_test.cpp motion_waypoints_test.cpp
  motion_supervisor_test.cpp motion_config_test.cpp)
target_link_libraries(ftsmc_motion_unit_tests PRIVATE ftsmc::firmware ftsmc::hal ftsmc::plant GTest::gtest_main)
target_compile_options(ftsmc_motion_unit_tests PRIVATE -Wall -Wextra -Werror)
gtest_discover_tests(ftsmc_motion_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# hal/posix: the host's file backend of the record store, through the
# configuration record (what --store FILE keeps across a restart).
add_executable(ftsmc_file_slots_tests file_slots_test.cpp)
target_link_libraries(ftsmc_file_slots_tests PRIVATE ftsmc::posix_storage ftsmc::firmware ftsmc::hal GTest::gtest_main)
target_compile_options(ftsmc_file_slots_tests PRIVATE -Wall -Wextra -Werror)
gtest_discover_tests(ftsmc_file_slots_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
