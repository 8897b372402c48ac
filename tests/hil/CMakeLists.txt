# HIL: the plant process (tools/plant, flyshift-plant) against the TCU process
# (firmware/targets/linux, flyshift-tcu) over SocketCAN.
#   unit/  the plant process's parts on the host (fault grammar, the TCU's frames decoded)
#          and its command line (the calibration it writes for flyshift-tcu, bad input),
#          labels unit;hil
#   vcan/  the two processes on vcan, in User-Mode Linux here (tools/vcan), label vcan
#   bench/ flyshift-bench-hil, the reaction latency over vcan (release builds)
if(NOT TARGET flyshift::plant_hil)
  return()
endif()

add_executable(flyshift-test-hil-unit
  unit/test_fault_spec.cpp
  unit/test_tcu_monitor.cpp
  unit/test_plant_cli.cpp
  ${PROJECT_SOURCE_DIR}/tests/vcan/child_process.cpp)
target_include_directories(flyshift-test-hil-unit PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan
                                                        ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(flyshift-test-hil-unit PRIVATE flyshift::plant_hil flyshift::tcu_linux
                                                     GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-hil-unit PRIVATE
  FLYSHIFT_PLANT_EXE="$<TARGET_FILE:flyshift-plant>"
  FLYSHIFT_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/tools/sim/scenarios")
add_dependencies(flyshift-test-hil-unit flyshift-plant)
gtest_discover_tests(flyshift-test-hil-unit TEST_PREFIX "hil-unit.")
set_property(DIRECTORY PROPERTY LABELS unit hil)  # PROPERTIES LABELS "a;b" keeps only "a"

# flyshift-bench-hil (tools/flyshift bench runs every tests/bench/flyshift-bench-* of the
# release build): the TCU's reaction latency over vcan and real-time jitter. A script that
# brings up vcan itself; not in a sanitizing build, whose programs cannot run under UML.
if(FLYSHIFT_BUILD_BENCHMARKS AND NOT FLYSHIFT_SANITIZE)
  configure_file(bench/flyshift-bench-hil.in flyshift-bench-hil.in @ONLY)
  file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/tests/bench/flyshift-bench-hil
       INPUT ${CMAKE_CURRENT_BINARY_DIR}/flyshift-bench-hil.in
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                        WORLD_READ WORLD_EXECUTE)
endif()

add_subdirectory(vcan)
