find_package(benchmark QUIET)
find_package(Eigen3 3.3 QUIET NO_MODULE)
# Orocos KDL: the benchmark's model baseline (Debian liborocos-kdl-dev,
# host_sim/scripts/install-deps bench; tests/run-all and tests/bench/run-bench
# install it).
find_package(orocos_kdl QUIET)

if(benchmark_FOUND)
  add_executable(ftsmc-bench bench_law.cpp)
  target_link_libraries(ftsmc-bench PRIVATE ftsmc::law ftsmc::simcore benchmark::benchmark)
  if(Eigen3_FOUND)
    target_compile_definitions(ftsmc-bench PRIVATE FTSMC_HAVE_EIGEN)
    target_link_libraries(ftsmc-bench PRIVATE Eigen3::Eigen)
    if(orocos_kdl_FOUND)
      target_compile_definitions(ftsmc-bench PRIVATE FTSMC_HAVE_KDL)
      target_include_directories(ftsmc-bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
      target_link_libraries(ftsmc-bench PRIVATE ${orocos_kdl_LIBRARIES})
    endif()
  endif()
else()
  # Not a silent skip: without the library its tests would vanish, so the
  # unit label gets a failing test that says what to install.
  message(WARNING "Google Benchmark not found: BenchSmokeWritesReport and HilBenchRigSmoke fail until 'host_sim/scripts/install-deps build'")
  add_test(NAME Bench.NeedsGoogleBenchmark
    COMMAND sh -c "echo 'libbenchmark-dev is not installed: run host_sim/scripts/install-deps build and reconfigure' >&2; exit 1")
  set_tests_properties(Bench.NeedsGoogleBenchmark PROPERTIES LABELS unit)
endif()

if(Eigen3_FOUND)
  add_executable(ftsmc_eigen_crosscheck eigen_crosscheck_test.cpp)
  target_link_libraries(ftsmc_eigen_crosscheck PRIVATE ftsmc::law Eigen3::Eigen GTest::gtest_main)
  gtest_discover_tests(ftsmc_eigen_crosscheck PROPERTIES LABELS unit)

  add_executable(ftsmc_baselines_test comparators_test.cpp)
  target_link_libraries(ftsmc_baselines_test PRIVATE ftsmc::law Eigen3::Eigen GTest::gtest_main)
  if(orocos_kdl_FOUND)
    target_compile_definitions(ftsmc_baselines_test PRIVATE FTSMC_HAVE_KDL)
    target_include_directories(ftsmc_baselines_test PRIVATE ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(ftsmc_baselines_test PRIVATE ${orocos_kdl_LIBRARIES})
  else()
    # Not a silent skip: without KDL the unit label has a failing test that
    # says what to install.
    message(WARNING "Orocos KDL not found: KdlCrossCheck fails until 'host_sim/scripts/install-deps bench'")
    add_test(NAME KdlCrossCheck.NeedsOrocosKdl
      COMMAND sh -c "echo 'liborocos-kdl-dev is not installed: run host_sim/scripts/install-deps bench and reconfigure' >&2; exit 1")
    set_tests_properties(KdlCrossCheck.NeedsOrocosKdl PROPERTIES LABELS unit)
  endif()
  gtest_discover_tests(ftsmc_baselines_test PROPERTIES LABELS unit)
else()
  # Not a silent skip (as for Google Benchmark above).
  message(WARNING "Eigen3 not found: the Eigen cross-check and baseline tests fail until 'host_sim/scripts/install-deps build'")
  add_test(NAME EigenCrossCheck.NeedsEigen3
    COMMAND sh -c "echo 'libeigen3-dev is not installed: run host_sim/scripts/install-deps build and reconfigure' >&2; exit 1")
  set_tests_properties(EigenCrossCheck.NeedsEigen3 PROPERTIES LABELS unit)
endif()

# Smokes of the benchmark report (tests/bench/run-bench) so that it cannot
# rot: a few iterations of everything, the figures mean nothing and nothing
# fails on speed. Fail on a missing figure, a failed agreement check (KDL,
# Eigen law) or a broken tool.
if(benchmark_FOUND)
  add_test(NAME BenchSmokeWritesReport
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench.py --build ${PROJECT_BINARY_DIR}
            --out ${CMAKE_CURRENT_BINARY_DIR}/smoke/bench.json
            --docs ${CMAKE_CURRENT_BINARY_DIR}/smoke/benchmarks.md --smoke)
  set_tests_properties(BenchSmokeWritesReport PROPERTIES LABELS unit TIMEOUT 300)
  # The rig half, inside the hil label's VM boot (77 = no CAN interface).
  add_test(NAME HilBenchRigSmoke
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/vm-bench.sh ${PROJECT_BINARY_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/hil-smoke/vm.json --smoke)
  set_tests_properties(HilBenchRigSmoke PROPERTIES LABELS hil TIMEOUT 300 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()

add_executable(ftsmc_csv_format_test csv_format_test.cpp)
target_link_libraries(ftsmc_csv_format_test PRIVATE ftsmc::simcore GTest::gtest_main)
gtest_discover_tests(ftsmc_csv_format_test PROPERTIES LABELS unit)
