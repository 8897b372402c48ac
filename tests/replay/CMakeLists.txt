# flyshift-replay: validation replay of SIL/lockstep logs bit for bit, what-if calibrations,
# corrupted lines, ASC = candump = gzip, CSV, windows, alignment, the bad-input catalogue
# (label replay); live replay onto vcan in User-Mode Linux (vcan/, labels vcan;replay).
if(NOT TARGET flyshift-replay)
  return()
endif()

# The shared logs: made once per ctest run (fixture replay_logs).
set(replay_data ${CMAKE_CURRENT_BINARY_DIR}/data)
add_test(NAME replay.make_logs
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make-logs.sh $<TARGET_FILE:flyshift-sim>
                 $<TARGET_FILE:flyshift-plant> ${PROJECT_SOURCE_DIR}/tests/hil/data/upshift_short.toml
                 ${replay_data})
set_tests_properties(replay.make_logs PROPERTIES FIXTURES_SETUP replay_logs)

add_executable(flyshift-test-replay test_replay_cli.cpp test_frame_comparison.cpp)
target_include_directories(flyshift-test-replay PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(flyshift-test-replay PRIVATE flyshift::replay flyshift::can ZLIB::ZLIB
                                                   GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-replay PRIVATE
  FLYSHIFT_REPLAY_EXE="$<TARGET_FILE:flyshift-replay>"
  FLYSHIFT_REPLAY_DATA="${replay_data}"
  FLYSHIFT_CONTRACT_DBC="${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc")
add_dependencies(flyshift-test-replay flyshift-replay flyshift-sim flyshift-plant)
gtest_discover_tests(flyshift-test-replay TEST_PREFIX "replay."
                     PROPERTIES FIXTURES_REQUIRED replay_logs)
set_property(DIRECTORY PROPERTY LABELS replay)

add_subdirectory(vcan)
