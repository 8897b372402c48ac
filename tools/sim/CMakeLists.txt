# flyshift-sim: the offline simulator (open loop now; closed loop with the firmware later).
find_package(CLI11 REQUIRED)

# The plant-free safety invariants on the TCU's outputs: also linked by the firmware fuzzer
# (tests/fuzz), which builds only what it needs.
add_library(flyshift_sim_output_invariants STATIC src/safety_report.cpp src/output_invariants.cpp)
add_library(flyshift::sim_output_invariants ALIAS flyshift_sim_output_invariants)
target_include_directories(flyshift_sim_output_invariants PUBLIC include)
target_link_libraries(flyshift_sim_output_invariants PUBLIC flyshift::firmware flyshift::hal
                                                     PRIVATE flyshift::warnings)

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
                                                flyshift::plant_can flyshift::hal flyshift::hal_log
                                                flyshift::sim_output_invariants
                                         PRIVATE flyshift::warnings)

add_executable(flyshift-sim src/main.cpp)
# --bound sets each up shift beside its optimal-control bound (tools/optimal, built on sim_core).
target_link_libraries(flyshift-sim PRIVATE flyshift::sim_core flyshift::optimal flyshift::hal_log
                                           CLI11::CLI11 flyshift::warnings)
