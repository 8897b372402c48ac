# Unit tests of tools/plant: the vehicle CAN adapter (plant side of the TCU's bus), its
# parts, its fault switches, and a closed loop through hal::MemoryBus with the plant model.
add_executable(flyshift-test-plant
  test_clutch_characteristic.cpp
  test_cyclic_schedule.cpp
  test_speed_sensor_channel.cpp
  test_vehicle_can_receive.cpp
  test_vehicle_can_timeout.cpp
  test_vehicle_can_transmit.cpp
  test_vehicle_can_faults.cpp
  test_closed_loop.cpp)
target_link_libraries(flyshift-test-plant PRIVATE flyshift::plant_can GTest::gtest_main
                                                  flyshift::warnings)
gtest_discover_tests(flyshift-test-plant TEST_PREFIX "plant.")
# The directory's labels reach every discovered test (a list passed through
# gtest_discover_tests' PROPERTIES loses all but its first element).
set_property(DIRECTORY PROPERTY LABELS unit plant)
