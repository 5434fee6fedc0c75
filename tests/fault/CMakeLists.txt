# Fault matrix (label fault): one test per row of the fault table (docs/faults.md),
# over real SocketCAN, with seeded injection in ftsmc-drive-sim. Run all of
# them inside one VM boot:
#   host_sim/scripts/vcan-run --rw $PWD/build -- ctest --test-dir build/default -L fault --output-on-failure
# Without $FTSMC_CAN_IFACE each test exits 77 (skipped; tests/run-all counts a skip as a failure).
set(FAULT_PY /usr/bin/python3)
set(FAULT_BIN ${PROJECT_BINARY_DIR}/host_sim)
set(FAULT_OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
# One test per entry of hil_fault.py's SCENARIOS (its --list), read at
# configure time; CMake reconfigures when the script changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hil_fault.py)
execute_process(COMMAND ${FAULT_PY} ${CMAKE_CURRENT_SOURCE_DIR}/hil_fault.py --list
  OUTPUT_VARIABLE _fault_rows RESULT_VARIABLE _fault_rc)
if(NOT _fault_rc EQUAL 0 OR _fault_rows STREQUAL "")
  message(FATAL_ERROR "hil_fault.py --list failed (${_fault_rc})")
endif()
string(REGEX REPLACE "\n$" "" _fault_rows "${_fault_rows}")
string(REPLACE "\n" ";" _fault_rows "${_fault_rows}")
foreach(t ${_fault_rows})
  string(REPLACE ":" ";" parts ${t})
  list(GET parts 0 scenario)
  list(GET parts 1 name)
  add_test(NAME ${name}
    COMMAND ${FAULT_PY} ${CMAKE_CURRENT_SOURCE_DIR}/hil_fault.py ${FAULT_BIN} ${FAULT_OUT} ${scenario})
  set_tests_properties(${name} PROPERTIES TIMEOUT 240 LABELS fault SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endforeach()
