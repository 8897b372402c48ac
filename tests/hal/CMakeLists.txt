# Unit tests of hal/: frame helpers, filters, bus-state decoding, clocks, MemoryBus, the
# candump log reader/writer and the tools' output file (AtomicFile). No kernel CAN needed
# (the SocketCAN tests are in tests/vcan).
add_executable(flyshift-test-hal
  can_frame_test.cpp
  can_filter_test.cpp
  bus_state_test.cpp
  clock_test.cpp
  memory_bus_test.cpp
  candump_log_test.cpp
  asc_log_test.cpp
  byte_source_test.cpp
  python_can_log_test.cpp
  atomic_file_test.cpp)
target_link_libraries(flyshift-test-hal PRIVATE
  flyshift::hal flyshift::hal_log ZLIB::ZLIB flyshift::warnings GTest::gtest_main)
if(TARGET flyshift::hal_linux)
  target_sources(flyshift-test-hal PRIVATE host_clock_test.cpp)
  target_link_libraries(flyshift-test-hal PRIVATE flyshift::hal_linux)
endif()
target_compile_definitions(flyshift-test-hal PRIVATE
  FLYSHIFT_ICSIM_LOG="${PROJECT_SOURCE_DIR}/../shared/can-logs/icsim/sample-can.log"
  FLYSHIFT_CAN_LOGS_DIR="${PROJECT_SOURCE_DIR}/../shared/can-logs"
  FLYSHIFT_PYTHON_CAN_LOG="${CMAKE_CURRENT_SOURCE_DIR}/python_can_log.py")
# Labels for every test of this directory: gtest_discover_tests(PROPERTIES LABELS "unit;hal")
# would split the list into LABELS unit + a property named "hal", losing the hal label.
set_property(DIRECTORY PROPERTY LABELS unit hal)
gtest_discover_tests(flyshift-test-hal TEST_PREFIX "hal.")
