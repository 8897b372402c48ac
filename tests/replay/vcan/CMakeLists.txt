# flyshift-replay on SocketCAN, in User-Mode Linux (tools/vcan/run-with-vcan): a lockstep
# HIL recording (flyshift-tcu + flyshift-plant --record) replays bit for bit, and live replay
# onto vcan is received complete and in order by can-utils' candump, with its timing error
# reported. Labels vcan;replay. In a sanitizing build the programs are rebuilt here without
# ASan, which cannot run under UML (cmake/FlyshiftNoAsan.cmake).
if(NOT TARGET flyshift-plant OR NOT TARGET flyshift-tcu OR NOT TARGET flyshift-sim)
  return()
endif()
include(FlyshiftNoAsan)
flyshift_programs_for_uml(flyshift-replay replay flyshift-plant plant flyshift-tcu tcu
                          flyshift-sim sim flyshift_hal_log hal_log)

add_executable(flyshift-test-replay-vcan
  live_replay_test.cpp
  ${PROJECT_SOURCE_DIR}/tests/hil/vcan/hil_processes.cpp
  ${PROJECT_SOURCE_DIR}/tests/hil/vcan/hil_run.cpp
  ${PROJECT_SOURCE_DIR}/tests/vcan/child_process.cpp)
target_include_directories(flyshift-test-replay-vcan PRIVATE
  ${PROJECT_SOURCE_DIR}/tests/vcan ${PROJECT_SOURCE_DIR}/tests/hil/vcan)
target_link_libraries(flyshift-test-replay-vcan PRIVATE ${hal_log} flyshift::hal flyshift::can
                                                        flyshift::warnings GTest::gtest_main)
target_compile_definitions(flyshift-test-replay-vcan PRIVATE
  FLYSHIFT_REPLAY_EXE="$<TARGET_FILE:${replay}>"
  FLYSHIFT_HIL_PLANT="$<TARGET_FILE:${plant}>"
  FLYSHIFT_HIL_TCU="$<TARGET_FILE:${tcu}>"
  FLYSHIFT_HIL_SIM="$<TARGET_FILE:${sim}>"
  FLYSHIFT_HIL_SCENARIOS="${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop"
  FLYSHIFT_HIL_DATA="${PROJECT_SOURCE_DIR}/tests/hil/data"
  FLYSHIFT_REPLAY_SCENARIO="${PROJECT_SOURCE_DIR}/tests/hil/data/upshift_short.toml")
add_dependencies(flyshift-test-replay-vcan ${replay} ${plant} ${tcu} ${sim})
set_target_properties(flyshift-test-replay-vcan PROPERTIES
  CROSSCOMPILING_EMULATOR "${PROJECT_SOURCE_DIR}/tools/vcan/run-with-vcan;--timeout;240")
gtest_discover_tests(flyshift-test-replay-vcan TEST_PREFIX "replay-vcan."
                     PROPERTIES TIMEOUT 330 RUN_SERIAL TRUE)
set_property(DIRECTORY PROPERTY LABELS vcan replay)
