# host_sim/client (ftsmc-client, docs/client.md): the CAN transport, the EDS parser, the SDO
# client against an in-test CiA 301 responder on python-can's virtual bus,
# the command's exit statuses and JSON lines, and the motion constants
# against the firmware headers. Needs Debian's python3-can
# (host_sim/scripts/install-deps build).
foreach(t
    "ClientEdsParserReadsTheCommittedEdsFilesAndTheMotionFixture:test_eds"
    "ClientSdoTransfersAreFramedAsCiA301AgainstAnInTestResponder:test_sdo"
    "ClientCommandExitsWithItsStatusAndPrintsOneJsonLine:test_cli"
    "ClientMotionConstantsAreTheFirmwareEnumsAndTheDocsEncoding:test_motion_constants"
    "ClientBusFramesAreSocketCanRecordsAndPythonCanLoadsOnlyWhenAsked:test_bus")
  string(REPLACE ":" ";" parts "${t}")
  list(GET parts 0 name)
  list(GET parts 1 file)
  add_test(NAME ${name} COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${file}.py -v)
  set_tests_properties(${name} PROPERTIES LABELS "unit;client" TIMEOUT 120
    ENVIRONMENT PYTHONDONTWRITEBYTECODE=1)
endforeach()
