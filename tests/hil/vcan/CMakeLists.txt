# HIL on vcan: flyshift-tcu and flyshift-plant as two processes on a vcan interface, run by
# tools/vcan/run-with-vcan (natively where the kernel has vcan, else in User-Mode Linux),
# against flyshift-sim closed-loop (SIL), with python-can and can-utils' candump as
# independent participants. Labels vcan;hil.
#
# AddressSanitizer cannot run under UML (tools/vcan/README.md). In a sanitizing build
# (the dev preset: -fsanitize=address,undefined) this directory drops ASan, keeps UBSan and
# rebuilds the three programs and every project library they link from their sources here
# (flyshift_noasan_copy, cmake/FlyshiftNoAsan.cmake), so that what runs in UML is the same code; it optimises them
# (-O2), because under UML every system call is slow and real time is tight. SIL and HIL in
# the comparisons are these same builds. Elsewhere the programs are used as they are.
if(NOT TARGET flyshift-plant OR NOT TARGET flyshift-tcu OR NOT TARGET flyshift-sim)
  message(STATUS "tests/hil/vcan: flyshift-plant, flyshift-tcu or flyshift-sim missing: no HIL tests")
  return()
endif()

include(FlyshiftNoAsan)
flyshift_programs_for_uml(flyshift-plant plant flyshift-tcu tcu flyshift-sim sim)

set(hal_sources)
foreach(library flyshift_hal_log flyshift_hal_linux)
  get_target_property(sources ${library} SOURCES)
  get_target_property(source_dir ${library} SOURCE_DIR)
  list(TRANSFORM sources PREPEND "${source_dir}/")
  list(APPEND hal_sources ${sources})
endforeach()

add_executable(flyshift-test-hil
  hil_test.cpp
  fault_matrix_test.cpp
  hil_processes.cpp
  hil_run.cpp
  tick_node.cpp
  ${PROJECT_SOURCE_DIR}/tests/vcan/child_process.cpp
  ${hal_sources})
target_include_directories(flyshift-test-hil PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan)
target_link_libraries(flyshift-test-hil PRIVATE flyshift::hal flyshift::can ZLIB::ZLIB flyshift::warnings
                                                GTest::gtest_main)
target_compile_definitions(flyshift-test-hil PRIVATE
  FLYSHIFT_HIL_PLANT="$<TARGET_FILE:${plant}>"
  FLYSHIFT_HIL_TCU="$<TARGET_FILE:${tcu}>"
  FLYSHIFT_HIL_SIM="$<TARGET_FILE:${sim}>"
  FLYSHIFT_HIL_DRIVER_TESTER="${CMAKE_CURRENT_SOURCE_DIR}/driver_tester.py"
  FLYSHIFT_HIL_DBC="${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc"
  FLYSHIFT_HIL_SCENARIOS="${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop"
  FLYSHIFT_HIL_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../data")
add_dependencies(flyshift-test-hil ${plant} ${tcu} ${sim})
# One UML boot per test case; the lockstep runs take tens of seconds there.
set_target_properties(flyshift-test-hil PROPERTIES
  CROSSCOMPILING_EMULATOR "${PROJECT_SOURCE_DIR}/tools/vcan/run-with-vcan;--timeout;420")
# Real time wants the (single) CPU of the UML guest and as much of the host as it can get.
gtest_discover_tests(flyshift-test-hil
  TEST_PREFIX "hil."
  TEST_FILTER "RealTime*"
  PROPERTIES TIMEOUT 540 RUN_SERIAL TRUE)
gtest_discover_tests(flyshift-test-hil
  TEST_PREFIX "hil."
  TEST_FILTER "-RealTime*"
  PROPERTIES TIMEOUT 540)
set_property(DIRECTORY PROPERTY LABELS vcan hil)
