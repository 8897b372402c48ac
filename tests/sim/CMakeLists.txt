add_executable(flyshift-test-sim test_convergence.cpp test_scenario_files.cpp test_summary.cpp)
target_link_libraries(flyshift-test-sim PRIVATE flyshift::sim_core GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-sim PRIVATE
  FLYSHIFT_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim/scenarios")
gtest_discover_tests(flyshift-test-sim TEST_PREFIX "sim." PROPERTIES LABELS unit)

# The command-line tool itself, fed bad input.
add_executable(flyshift-test-sim-cli test_cli_bad_input.cpp)
target_link_libraries(flyshift-test-sim-cli PRIVATE GTest::gtest_main flyshift::warnings)
target_include_directories(flyshift-test-sim-cli PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(flyshift-test-sim-cli PRIVATE
  FLYSHIFT_SIM_EXE="$<TARGET_FILE:flyshift-sim>"
  FLYSHIFT_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim/scenarios")
add_dependencies(flyshift-test-sim-cli flyshift-sim)
gtest_discover_tests(flyshift-test-sim-cli TEST_PREFIX "sim-cli." PROPERTIES LABELS system)

# SIL: firmware and plant closed loop (safety invariants at every step).
add_executable(flyshift-test-sil test_closed_loop.cpp test_closed_loop_scalars.cpp
                                 test_fault_matrix.cpp)
target_link_libraries(flyshift-test-sil PRIVATE flyshift::sim_core GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-sil PRIVATE
  FLYSHIFT_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim/scenarios")
gtest_discover_tests(flyshift-test-sil TEST_PREFIX "sil." PROPERTIES LABELS sil)

# Its own binary: it replaces the global allocation functions.
add_executable(flyshift-test-sil-allocation test_closed_loop_allocation.cpp)
target_link_libraries(flyshift-test-sil-allocation PRIVATE flyshift::sim_core GTest::gtest_main
                                                           flyshift::warnings)
target_compile_definitions(flyshift-test-sil-allocation PRIVATE
  FLYSHIFT_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim/scenarios")
gtest_discover_tests(flyshift-test-sil-allocation TEST_PREFIX "sil." PROPERTIES LABELS sil)
set_property(DIRECTORY PROPERTY LABELS sim)  # PROPERTIES LABELS "a;b" keeps only "a"
