# Protocol unit tests (label unit): CANopen codecs, CiA 402, bus load, the
# control task against the simulated drives over an in-memory bus.
add_executable(ftsmc_protocol_tests
  codec_test.cpp
  cia402_test.cpp
  control_task_test.cpp
  drive_conformance_test.cpp
  shipped_timeouts_test.cpp
  task_units_test.cpp
  cycle_test.cpp
  od_test.cpp
  service_test.cpp)
target_link_libraries(ftsmc_protocol_tests PRIVATE ftsmc::firmware ftsmc::drive_core ftsmc::simcore GTest::gtest_main)
target_compile_options(ftsmc_protocol_tests PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(ftsmc_protocol_tests PRIVATE
  FTSMC_DRIVE_EDS="${PROJECT_SOURCE_DIR}/host_sim/drive_sim/ftsmc-drive.eds"
  FTSMC_CIA_OBJECTS="${CMAKE_CURRENT_SOURCE_DIR}/cia_objects.txt"
  FTSMC_CONTROLLER_EDS="${PROJECT_SOURCE_DIR}/host_sim/controller/ftsmc-controller.eds"
  FTSMC_TEST_OUT_DIR="${CMAKE_CURRENT_BINARY_DIR}"
  FTSMC_DOCS_HIL="${PROJECT_SOURCE_DIR}/docs/hil.md"
  FTSMC_DOCS_OD="${PROJECT_SOURCE_DIR}/docs/object-dictionary.md"
  FTSMC_DOCS_MOTION="${PROJECT_SOURCE_DIR}/docs/motion.md")
gtest_discover_tests(ftsmc_protocol_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# host_sim/scripts/telemetry-plot on a candump log of the in-process rig
# (written by the gtest below, run explicitly as the fixture's set-up).
add_test(NAME TelemetryCandumpSampleOfTheRig
  COMMAND ftsmc_protocol_tests --gtest_filter=ControlTask.WritesACandumpLogOfALockstepRunForTheTelemetryPlotTool)
set_tests_properties(TelemetryCandumpSampleOfTheRig PROPERTIES LABELS unit FIXTURES_SETUP telemetry_sample)
add_test(NAME TelemetryPlotDecodesACandumpLogOfTheRig
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/telemetry_plot_test.py
          ${PROJECT_SOURCE_DIR}/host_sim/scripts/telemetry-plot
          ${CMAKE_CURRENT_BINARY_DIR}/telemetry-sample.candump ${CMAKE_CURRENT_BINARY_DIR}/telemetry-plots)
set_tests_properties(TelemetryPlotDecodesACandumpLogOfTheRig PROPERTIES
  LABELS unit FIXTURES_REQUIRED telemetry_sample TIMEOUT 120)
