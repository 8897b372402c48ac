# flyshift-plant: the HIL plant process (the rest of the vehicle on SocketCAN, against a TCU
# in another process). flyshift::plant_hil holds its parts (fault grammar, the TCU's frames
# decoded, SIL's invariants from the wire, the lockstep and real-time loops) for the tests.
# --write-calibration writes flyshift-tcu's calibration file format (flyshift::tcu_linux).
if(NOT TARGET flyshift::hal_linux)  # Linux: flyshift::tcu_linux (firmware/targets/linux) too
  return()
endif()
find_package(CLI11 REQUIRED)

add_library(flyshift_plant_hil STATIC
  src/fault_spec.cpp
  src/tcu_monitor.cpp
  src/wire_invariants.cpp
  src/plant_process.cpp)
add_library(flyshift::plant_hil ALIAS flyshift_plant_hil)
target_include_directories(flyshift_plant_hil PUBLIC include)
target_link_libraries(flyshift_plant_hil
  PUBLIC flyshift::sim_core flyshift::plant_can flyshift::hal flyshift::can
  PRIVATE flyshift::hal_linux flyshift::hal_log flyshift::warnings)

add_executable(flyshift-plant ../src/main.cpp)
target_link_libraries(flyshift-plant PRIVATE flyshift::plant_hil flyshift::tcu_linux CLI11::CLI11
                                             flyshift::warnings)
