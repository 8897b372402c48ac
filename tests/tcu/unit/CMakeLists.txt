# flyshift-tcu without a bus: calibration files, the TCU on an in-process bus (lockstep and
# real-time steps), statistics and status lines, the command line, the .deb package.
add_executable(flyshift-test-tcu
  calibration_file_test.cpp
  tcu_port_test.cpp
  status_test.cpp)
target_link_libraries(flyshift-test-tcu PRIVATE flyshift::tcu_linux flyshift::warnings
                                                GTest::gtest_main)
target_compile_definitions(flyshift-test-tcu PRIVATE
  FLYSHIFT_TCU_DEFAULT_CALIBRATION="${FLYSHIFT_TCU_DEFAULT_CALIBRATION}")
gtest_discover_tests(flyshift-test-tcu TEST_PREFIX "tcu.")

# The shipped calibration against the SIL runner's calibration of the same car.
add_executable(flyshift-test-tcu-sil-calibration sil_calibration_test.cpp)
target_link_libraries(flyshift-test-tcu-sil-calibration PRIVATE
  flyshift::tcu_linux flyshift::sim_core flyshift::warnings GTest::gtest_main)
target_compile_definitions(flyshift-test-tcu-sil-calibration PRIVATE
  FLYSHIFT_TCU_DEFAULT_CALIBRATION="${FLYSHIFT_TCU_DEFAULT_CALIBRATION}"
  FLYSHIFT_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/tools/sim/scenarios")
gtest_discover_tests(flyshift-test-tcu-sil-calibration TEST_PREFIX "tcu.")

# The program itself, fed bad input.
add_executable(flyshift-test-tcu-cli cli_test.cpp)
target_link_libraries(flyshift-test-tcu-cli PRIVATE flyshift::warnings GTest::gtest_main)
target_include_directories(flyshift-test-tcu-cli PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(flyshift-test-tcu-cli PRIVATE
  FLYSHIFT_TCU_EXE="$<TARGET_FILE:flyshift-tcu>"
  FLYSHIFT_TCU_DEFAULT_CALIBRATION="${FLYSHIFT_TCU_DEFAULT_CALIBRATION}")
add_dependencies(flyshift-test-tcu-cli flyshift-tcu)
gtest_discover_tests(flyshift-test-tcu-cli TEST_PREFIX "tcu-cli.")

# PROPERTIES LABELS "unit;tcu" through gtest_discover_tests would keep only "unit".
set_property(DIRECTORY PROPERTY LABELS unit tcu)
