add_executable(ftsmc_unit_tests
  math_test.cpp
  model_test.cpp
  law_test.cpp
  validate_test.cpp
  closed_loop_test.cpp
  law_robustness_test.cpp)
target_link_libraries(ftsmc_unit_tests PRIVATE ftsmc::law ftsmc::plant ftsmc::simcore GTest::gtest_main)
gtest_discover_tests(ftsmc_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The CLI refuses each invalid parameter with exit 2 and writes nothing.
add_test(NAME CliRejectsEachInvalidParameter
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_rejects.sh $<TARGET_FILE:ftsmc-sim>)
set_tests_properties(CliRejectsEachInvalidParameter PROPERTIES LABELS unit)

# ftsmc-controller --telemetry-divider and ftsmc-drive-sim --boot-delay-ms (issue 8).
if(TARGET ftsmc-controller AND TARGET ftsmc-drive-sim)
  add_test(NAME RigFlagsRejectTelemetryDividerBelowBudgetAndBadBootDelay
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rig_flags_reject.sh $<TARGET_FILE:ftsmc-controller>
            $<TARGET_FILE:ftsmc-drive-sim>)
  set_tests_properties(RigFlagsRejectTelemetryDividerBelowBudgetAndBadBootDelay PROPERTIES LABELS unit)
endif()

# firmware/ is float-only and heap-free, checked in its sources (the
# compiler flags -Wdouble-promotion -Werror catch implicit promotions).
add_test(NAME FirmwareSourcesAreFloatOnlyAndHeapFree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_rules.sh ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal/include)
set_tests_properties(FirmwareSourcesAreFloatOnlyAndHeapFree PROPERTIES LABELS unit)
add_test(NAME FirmwareRulesCheckCatchesADouble
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_rules.sh --self-test)
set_tests_properties(FirmwareRulesCheckCatchesADouble PROPERTIES LABELS unit)
