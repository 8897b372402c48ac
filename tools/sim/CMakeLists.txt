# flyshift-sim: the offline simulator (open loop now; closed loop with the firmware later).
find_package(CLI11 REQUIRED)

add_library(flyshift_sim_core
  src/open_loop.cpp
  src/manoeuvre_summary.cpp
  src/trajectory_csv.cpp
  src/closed_loop.cpp
  src/vehicle_side.cpp
  src/safety_invariants.cpp)
add_library(flyshift::sim_core ALIAS flyshift_sim_core)
target_include_directories(flyshift_sim_core PUBLIC include)
target_link_libraries(flyshift_sim_core PUBLIC flyshift::model flyshift::scenario flyshift::firmware
                                                flyshift::plant_can flyshift::hal
                                         PRIVATE flyshift::warnings)

add_executable(flyshift-sim src/main.cpp)
target_link_libraries(flyshift-sim PRIVATE flyshift::sim_core flyshift::hal_log CLI11::CLI11 flyshift::warnings)
