add_executable(ftsmc_unit_tests
  math_test.cpp
  model_test.cpp
  law_test.cpp
  validate_test.cpp
  closed_loop_test.cpp
  law_robustness_test.cpp
  baselines_test.cpp
  study_test.cpp)
target_link_libraries(ftsmc_unit_tests PRIVATE ftsmc::law ftsmc::plant ftsmc::simcore ftsmc::study GTest::gtest_main)
gtest_discover_tests(ftsmc_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# The CLI refuses each invalid parameter with exit 2 and writes nothing.
add_test(NAME CliRejectsEachInvalidParameter
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_rejects.sh $<TARGET_FILE:ftsmc-sim>)
set_tests_properties(CliRejectsEachInvalidParameter PROPERTIES LABELS unit)

# firmware/ is float-only and heap-free, checked in its sources (the
# compiler flags -Wdouble-promotion -Werror catch implicit promotions).
add_test(NAME FirmwareSourcesAreFloatOnlyAndHeapFree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_rules.sh ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal/include)
set_tests_properties(FirmwareSourcesAreFloatOnlyAndHeapFree PROPERTIES LABELS unit)
add_test(NAME FirmwareRulesCheckCatchesADouble
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware_rules.sh --self-test)
set_tests_properties(FirmwareRulesCheckCatchesADouble PROPERTIES LABELS unit)

# ftsmc-study: reproducible CSV bytes across thread counts, the design's
# --check-v verdict both ways, bad flags refused.
add_test(NAME StudyCliIsReproducibleAndChecksV
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/study_cli.sh $<TARGET_FILE:ftsmc-study>)
set_tests_properties(StudyCliIsReproducibleAndChecksV PROPERTIES LABELS unit)
