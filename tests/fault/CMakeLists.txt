# Fault matrix (label fault): one test per row of the README's fault table,
# over real SocketCAN, with seeded injection in ftsmc-drive-sim. Run all of
# them inside one VM boot:
#   host_sim/scripts/vcan-run --rw $PWD/build -- ctest --test-dir build/default -L fault --output-on-failure
# Without $FTSMC_CAN_IFACE each test exits 77 (skipped; tests/run-all counts a skip as a failure).
set(FAULT_PY /usr/bin/python3)
set(FAULT_BIN ${PROJECT_BINARY_DIR}/host_sim)
set(FAULT_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
foreach(t
    lost_tpdo:FaultOneLostTpdoIsHeldThroughByTheNextSync
    lost_burst:FaultLostTpdosUpToTheMissLimitLatchFeedbackMissing
    delayed:FaultDelayedTpdoIsReplacedByTheOnTimeOne
    duplicated:FaultDuplicatedTpdoIsTolerated
    wrong_dlc:FaultTpdoWithWrongDlcIsMalformedFeedbackInItsCycle
    garbage:FaultTpdoWithGarbageBytesIsImplausibleFeedbackInItsCycle
    position_jump:FaultPositionJumpIsImplausibleFeedbackInItsCycle
    foreign_cobid:FaultTpdoOnAnotherNodesCobIdIsReplacedByTheOwnFrame
    heartbeat_stop:FaultDriveHeartbeatStopIsHeartbeatLostAfterTheTimeout
    emcy:FaultDriveEmcyQuickStopsWithinOneCycle
    reboot:FaultDriveRebootIsDriveNotOperationalWithinOneCycle
    preop:FaultDriveEnteringPreOperationalQuickStopsItself
    sdo_silent:FaultSilentSdoServerDuringBootIsAnSdoTimeout
    drive_exit:FaultDriveProcessDeathIsFeedbackMissingAfterTheMissLimit
    nmt_reset_comm:FaultNmtResetCommunicationMidRunQuickStopsTheDrives
    controller_killed:FaultDeadControllerIsQuickStoppedBySyncWatchdogWithDefaults
    sigterm:SignalMidRunQuickStopsAndLeavesWholeCsvAndSummary
    flood_foreign:FaultForeignFloodIsRiddenThroughBitIdenticallyUnlessTheReceiverOverruns
    flood_random:FaultFloodOfRandomFramesLatchesAFaultWithTorqueInLimits
    flood_spoofed_tpdo:FaultFloodOfSpoofedTpdo1IsImplausibleFeedbackAtOnce)
  string(REPLACE ":" ";" parts ${t})
  list(GET parts 0 scenario)
  list(GET parts 1 name)
  add_test(NAME ${name}
    COMMAND ${FAULT_PY} ${CMAKE_CURRENT_SOURCE_DIR}/hil_fault.py ${FAULT_BIN} ${FAULT_OUT} ${scenario})
  set_tests_properties(${name} PROPERTIES TIMEOUT 240 LABELS fault SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endforeach()
