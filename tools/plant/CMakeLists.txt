# The plant side of the vehicle CAN: the engine ECU, the clutch and gear actuators, the speed
# sensors and the driver controls as the TCU sees them on the bus (can_dbc/flyshift.dbc).
#   flyshift::plant_can  VehicleCanAdapter: TCU commands -> model::PlantInputs, plant sensor
#                        output -> cyclic E2E-protected frames; fault switches. Host code
#                        (heap, exceptions), used by SIL over MemoryBus and by the HIL plant.
add_library(flyshift_plant_can
  src/clutch_characteristic.cpp
  src/command_supervisor.cpp
  src/cyclic_schedule.cpp
  src/speed_sensor_channel.cpp
  src/vehicle_can_adapter.cpp
  src/vehicle_can_transmit.cpp)
add_library(flyshift::plant_can ALIAS flyshift_plant_can)
target_include_directories(flyshift_plant_can PUBLIC include)
target_link_libraries(flyshift_plant_can PUBLIC flyshift::model flyshift::hal flyshift::can
                                         PRIVATE flyshift::warnings)
add_subdirectory(hil)
