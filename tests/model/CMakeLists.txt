add_executable(flyshift-test-model
  test_coefficients.cpp
  test_equations.cpp
  test_engine.cpp
  test_stick_slip.cpp
  test_plant_invariants.cpp)
target_link_libraries(flyshift-test-model PRIVATE flyshift::model GTest::gtest_main flyshift::warnings)
gtest_discover_tests(flyshift-test-model TEST_PREFIX "model." PROPERTIES LABELS unit)

# Replaces the global allocation functions to count them, so it is a program of its own.
add_executable(flyshift-test-model-allocation test_no_allocation.cpp)
target_link_libraries(flyshift-test-model-allocation PRIVATE flyshift::model GTest::gtest_main
                                                              flyshift::warnings)
gtest_discover_tests(flyshift-test-model-allocation TEST_PREFIX "model."
                     PROPERTIES LABELS unit)
set_property(DIRECTORY PROPERTY LABELS model)  # PROPERTIES LABELS "a;b" keeps only "a"
