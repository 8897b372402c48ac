# Unit tests of the firmware's fixed-point scalar (Q16_16, Q40_24): rounding, saturation,
# sqrt, Eigen and CAN-codec integration, and a property test against an __int128 reference.
# Two flag sets in one program: firmware_flags_check.cpp is built under
# flyshift::firmware_flags (no exceptions, no RTTI; it #errors otherwise),
# fixed_point_test.cpp with the host's ordinary flags (it #errors without exceptions), and
# the tests check that both give the same results.
add_library(flyshift_fixed_point_flags_check OBJECT firmware_flags_check.cpp)
target_link_libraries(flyshift_fixed_point_flags_check PRIVATE
  flyshift::firmware_numeric flyshift::firmware_flags)

add_executable(flyshift-test-fixed-point fixed_point_test.cpp
                                         $<TARGET_OBJECTS:flyshift_fixed_point_flags_check>)
# The numeric headers' include directory only, so that no firmware flag reaches this target.
target_include_directories(flyshift-test-fixed-point PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(flyshift-test-fixed-point PRIVATE
  flyshift::warnings Eigen3::Eigen flyshift::can GTest::gtest_main)
gtest_discover_tests(flyshift-test-fixed-point TEST_PREFIX "firmware.")
# The labels as a directory property: gtest_discover_tests(PROPERTIES LABELS "a;b") would
# split the list and keep only "a".
set_property(DIRECTORY PROPERTY LABELS unit firmware)

# The controller's own units: calibration validation (and the safe state it forces), receive
# supervision, the safety monitor's reaction table.
add_executable(flyshift-test-firmware test_calibration.cpp test_rx_supervision.cpp)
target_link_libraries(flyshift-test-firmware PRIVATE flyshift::firmware flyshift::warnings GTest::gtest_main)
gtest_discover_tests(flyshift-test-firmware TEST_PREFIX "firmware.")
# The numeric helpers, the shift sequencer (against a stub driveline model) and its
# transition table, the engine handshake, and the TCU's reactions stepped with frames.
target_sources(flyshift-test-firmware PRIVATE test_numeric.cpp test_sequencer.cpp
                                             test_shift_transitions.cpp test_sequencer_units.cpp
                                             test_sequencer_tracking.cpp
                                             test_engine_handshake.cpp
                                             test_tcu_reactions.cpp)
# The transition table's test reads the drawing in its header.
target_compile_definitions(flyshift-test-firmware PRIVATE
  FLYSHIFT_FIRMWARE_INCLUDE_DIR="${PROJECT_SOURCE_DIR}/firmware/include")

# The controller's models: the shift scheduler's rules and limits, and the FAT observer against
# trajectories integrated from the driveline equations (typed over double, float and Q40_24).
add_executable(flyshift-test-firmware-models test_scheduler.cpp test_observer.cpp)
target_link_libraries(flyshift-test-firmware-models PRIVATE flyshift::firmware flyshift::warnings GTest::gtest_main)
gtest_discover_tests(flyshift-test-firmware-models TEST_PREFIX "firmware.")
# The safety monitor's reaction table, speed plausibility and clutch tracking, as specifications.
target_sources(flyshift-test-firmware-models PRIVATE test_safety_monitor.cpp test_speed_plausibility.cpp test_clutch_tracking.cpp)

# The stages of Tcu::step (firmware/include/flyshift/firmware/tcu/), each as a unit. The step
# clock, the monitor's inputs, mode arbitration and the output guard:
add_executable(flyshift-test-firmware-stages
  test_step_clock.cpp test_monitor_assembly.cpp test_mode_arbitration.cpp test_output_guard.cpp)
target_link_libraries(flyshift-test-firmware-stages PRIVATE flyshift::firmware flyshift::warnings GTest::gtest_main)
gtest_discover_tests(flyshift-test-firmware-stages TEST_PREFIX "firmware.")
# Receive and decode, encode and send, against the generated codecs:
add_executable(flyshift-test-firmware-stages-can test_receive_stage.cpp test_transmit_stage.cpp)
target_link_libraries(flyshift-test-firmware-stages-can PRIVATE flyshift::firmware flyshift::warnings GTest::gtest_main)
gtest_discover_tests(flyshift-test-firmware-stages-can TEST_PREFIX "firmware.")
# Signal conditioning and the shift machine stage (with a stub driveline model):
add_executable(flyshift-test-firmware-stages-control test_signal_conditioning.cpp
                                                     test_shift_machine_stage.cpp)
target_link_libraries(flyshift-test-firmware-stages-control PRIVATE flyshift::firmware flyshift::warnings GTest::gtest_main)
gtest_discover_tests(flyshift-test-firmware-stages-control TEST_PREFIX "firmware.")
