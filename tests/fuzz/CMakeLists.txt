# libFuzzer over the firmware's CAN input (label fuzz). Built with clang
# outside the GCC build because libFuzzer is clang's.
find_program(FTSMC_CLANGXX clang++)
if(FTSMC_CLANGXX)
  add_test(NAME FuzzArbitraryCanTrafficNeverBreaksTheControlTask
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-fuzz.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR} 3000)
  set_tests_properties(FuzzArbitraryCanTrafficNeverBreaksTheControlTask PROPERTIES
    LABELS fuzz TIMEOUT 900 ENVIRONMENT "FTSMC_FUZZ_CXX=${FTSMC_CLANGXX}")
else()
  # Not a silent skip: the fuzz label gets a failing test naming the package.
  message(WARNING "clang++ not found: the fuzz test fails until 'host_sim/scripts/install-deps fuzz'")
  add_test(NAME Fuzz.NeedsClang
    COMMAND sh -c "echo 'clang is not installed: run host_sim/scripts/install-deps fuzz and reconfigure' >&2; exit 1")
  set_tests_properties(Fuzz.NeedsClang PROPERTIES LABELS fuzz)
endif()
