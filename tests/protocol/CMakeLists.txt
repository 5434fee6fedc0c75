# Protocol unit tests (label unit): CANopen codecs, CiA 402, bus load, the
# control task against the simulated drives over an in-memory bus.
add_executable(ftsmc_protocol_tests
  codec_test.cpp
  cia402_test.cpp
  control_task_test.cpp
  drive_conformance_test.cpp
  task_units_test.cpp)
target_link_libraries(ftsmc_protocol_tests PRIVATE ftsmc::firmware ftsmc::drive_core ftsmc::simcore GTest::gtest_main)
target_compile_options(ftsmc_protocol_tests PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(ftsmc_protocol_tests PRIVATE
  FTSMC_DRIVE_EDS="${PROJECT_SOURCE_DIR}/host_sim/drive_sim/ftsmc-drive.eds"
  FTSMC_CONTROLLER_EDS="${PROJECT_SOURCE_DIR}/host_sim/controller/ftsmc-controller.eds")
gtest_discover_tests(ftsmc_protocol_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
