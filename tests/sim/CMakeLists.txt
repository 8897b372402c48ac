add_executable(flyshift-test-sim test_convergence.cpp test_scenario_files.cpp test_summary.cpp)
target_link_libraries(flyshift-test-sim PRIVATE flyshift::sim_core GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-sim PRIVATE
  FLYSHIFT_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim/scenarios")
gtest_discover_tests(flyshift-test-sim TEST_PREFIX "sim." PROPERTIES LABELS "unit;sim")

# The command-line tool itself, fed bad input.
add_executable(flyshift-test-sim-cli test_cli_bad_input.cpp)
target_link_libraries(flyshift-test-sim-cli PRIVATE GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-sim-cli PRIVATE
  FLYSHIFT_SIM_EXE="$<TARGET_FILE:flyshift-sim>"
  FLYSHIFT_SCENARIO_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../tools/sim/scenarios")
add_dependencies(flyshift-test-sim-cli flyshift-sim)
gtest_discover_tests(flyshift-test-sim-cli TEST_PREFIX "sim-cli." PROPERTIES LABELS "system;sim")
