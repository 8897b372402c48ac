# HIL: the plant process (tools/plant, flyshift-plant) against the TCU process
# (firmware/targets/linux, flyshift-tcu) over SocketCAN.
#   unit/  the plant process's parts on the host (fault grammar, the TCU's frames decoded)
#          and its command line (the calibration it writes for flyshift-tcu, bad input),
#          labels unit;hil
#   vcan/  the two processes on vcan, in User-Mode Linux here (tools/vcan), label vcan
if(NOT TARGET flyshift::plant_hil)
  return()
endif()

add_executable(flyshift-test-hil-unit
  unit/test_fault_spec.cpp
  unit/test_tcu_monitor.cpp
  unit/test_plant_cli.cpp
  ${PROJECT_SOURCE_DIR}/tests/vcan/child_process.cpp)
target_include_directories(flyshift-test-hil-unit PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan)
target_link_libraries(flyshift-test-hil-unit PRIVATE flyshift::plant_hil flyshift::tcu_linux
                                                     GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-hil-unit PRIVATE
  FLYSHIFT_PLANT_EXE="$<TARGET_FILE:flyshift-plant>"
  FLYSHIFT_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/tools/sim/scenarios")
add_dependencies(flyshift-test-hil-unit flyshift-plant)
gtest_discover_tests(flyshift-test-hil-unit TEST_PREFIX "hil-unit.")
set_property(DIRECTORY PROPERTY LABELS unit hil)  # PROPERTIES LABELS "a;b" keeps only "a"

add_subdirectory(vcan)
