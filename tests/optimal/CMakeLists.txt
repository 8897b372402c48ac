add_executable(flyshift-test-optimal
  test_front.cpp
  test_interior_point.cpp
  test_strategy_shifts.cpp
  test_upshift_problem.cpp)
target_link_libraries(flyshift-test-optimal PRIVATE flyshift::optimal GTest::gtest_main
                                                    flyshift::warnings)
target_compile_options(flyshift-test-optimal PRIVATE ${FLYSHIFT_OPTIMAL_DEBUG_OPTIMISATION})
target_compile_definitions(flyshift-test-optimal PRIVATE
  FLYSHIFT_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop")
gtest_discover_tests(flyshift-test-optimal TEST_PREFIX "optimal." PROPERTIES LABELS unit)
set_property(DIRECTORY PROPERTY LABELS optimal)  # PROPERTIES LABELS "a;b" keeps only "a"

# The command line and its CSVs through flyshift-plot front (Debian's /usr/bin/python3).
find_program(FLYSHIFT_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME optimal.cli
  COMMAND ${FLYSHIFT_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_optimal_cli.py -v)
set_tests_properties(optimal.cli PROPERTIES
  LABELS "optimal;system"
  TIMEOUT 900
  ENVIRONMENT
    "FLYSHIFT_OPTIMAL=$<TARGET_FILE:flyshift-optimal>;FLYSHIFT_PLOT=${PROJECT_SOURCE_DIR}/tools/plot/flyshift-plot;FLYSHIFT_SCENARIO_DIR=${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop;MPLCONFIGDIR=${CMAKE_CURRENT_BINARY_DIR}/matplotlib")
