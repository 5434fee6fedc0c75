# HIL tests (label hil): real SocketCAN. Run all of them inside one VM boot:
#   host_sim/scripts/vcan-run -- ctest --test-dir build/default -L hil --output-on-failure
# Without $FTSMC_CAN_IFACE each test exits 77 (skipped).
set(HIL_PY /usr/bin/python3)
set(HIL_BIN ${PROJECT_BINARY_DIR}/host_sim)
set(HIL_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)

# The SocketCAN backend against a real CAN controller driver (label
# sja1000: only under vcan-run --sja1000, tests/run-all's SJA1000 stage).
add_executable(ftsmc-socketcan-probe socketcan_probe.cpp)
target_link_libraries(ftsmc-socketcan-probe PRIVATE ftsmc::socketcan)
target_compile_options(ftsmc-socketcan-probe PRIVATE -Wall -Wextra -Werror)

add_test(NAME HilVcanSmokeSendsAndReceivesFrames
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan_smoke.sh)

foreach(t
    lockstep:HilLockstepRunEqualsFtsmcSimBitForBit:300
    boot:HilBootEnablesBothDrivesOrNamesTheMissingOne:200
    watchdog:HilWatchdogsStopTheOtherSideWhenOneIsKilled:200
    interop:HilCaptureReplaysWithCanplayerAndDecodesInTshark:200
    realtime:HilRealTimeRunReportsLatencyAndDeadlineMisses:200
    conformance:HilGenericMasterChecksTheDriveThroughItsEdsAndSlowResetsBoot:300
    docs_examples:HilDocsRigExamplesRunAsPrintedWithoutEmcyOrFault:1200
    bus_state:HilErrorPassiveIsRiddenThroughAndBusOffLatchesAndSilencesTheController:200
    client:HilClientCommandsTheServiceModeControllerOverSdo:600
    service_script:HilServiceRunEqualsFtsmcSimScriptBitForBit:600
    client_store:HilClientStoresVAndARestartedControllerRestoresIt:300
    controller_master:HilGenericMasterReadsAndWritesEveryControllerObject:300
    client_realtime:HilClientRealTimeMoveArrivesWithinTheArrivalTolerance:300)
  string(REPLACE ":" ";" parts ${t})
  list(GET parts 0 script)
  list(GET parts 1 name)
  list(GET parts 2 timeout)
  add_test(NAME ${name}
    COMMAND ${HIL_PY} ${CMAKE_CURRENT_SOURCE_DIR}/hil_${script}.py ${HIL_BIN} ${HIL_OUT})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout})
endforeach()

get_property(_hil_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${_hil_tests} PROPERTIES LABELS hil SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
# Label bus: also run on the real CAN controller driver (vcan-run --sja1000,
# controller on can0, drives on can1; tests/run-all's SJA1000 stage, with
# the fault label).
set_tests_properties(HilLockstepRunEqualsFtsmcSimBitForBit HilWatchdogsStopTheOtherSideWhenOneIsKilled
  PROPERTIES LABELS "hil;bus")

# Label sja1000 (not hil): needs the real controller pair of
# vcan-run --sja1000; tests/run-all's SJA1000 stage runs it.
add_test(NAME HilSja1000TxQueueFullIsRetriedAndReceiveLossIsNeverSilent
  COMMAND ${HIL_PY} ${CMAKE_CURRENT_SOURCE_DIR}/hil_sja1000.py ${HIL_BIN} ${HIL_OUT})
set_tests_properties(HilSja1000TxQueueFullIsRetriedAndReceiveLossIsNeverSilent PROPERTIES
  LABELS sja1000 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 300)
