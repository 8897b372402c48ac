add_executable(flyshift-test-optimal
  test_interior_point.cpp
  test_upshift_problem.cpp)
target_link_libraries(flyshift-test-optimal PRIVATE flyshift::optimal GTest::gtest_main
                                                    flyshift::warnings)
gtest_discover_tests(flyshift-test-optimal TEST_PREFIX "optimal." PROPERTIES LABELS unit)
set_property(DIRECTORY PROPERTY LABELS optimal)  # PROPERTIES LABELS "a;b" keeps only "a"
