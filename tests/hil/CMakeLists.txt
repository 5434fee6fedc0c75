# HIL tests (label hil): real SocketCAN. Run all of them inside one VM boot:
#   host_sim/scripts/vcan-run -- ctest --test-dir build/default -L hil --output-on-failure
# Without $FTSMC_CAN_IFACE each test exits 77 (skipped).
set(HIL_PY /usr/bin/python3)
set(HIL_BIN ${PROJECT_BINARY_DIR}/host_sim)
set(HIL_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)

add_test(NAME HilVcanSmokeSendsAndReceivesFrames
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan_smoke.sh)

foreach(t
    lockstep:HilLockstepRunEqualsFtsmcSimBitForBit:300
    boot:HilBootEnablesBothDrivesOrNamesTheMissingOne:200
    watchdog:HilWatchdogsStopTheOtherSideWhenOneIsKilled:200
    interop:HilCaptureReplaysWithCanplayerAndDecodesInTshark:200
    realtime:HilRealTimeRunReportsLatencyAndDeadlineMisses:200
    conformance:HilGenericMasterChecksTheDriveThroughItsEdsAndSlowResetsBoot:300
    docs_examples:HilDocsRigExamplesRunAsPrintedWithoutEmcyOrFault:300)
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
