# Scenario files (TOML) and input tables (CSV) shared by the simulators.
find_package(tomlplusplus REQUIRED)
add_library(flyshift_scenario
  src/scenario_file.cpp
  src/inputs_csv.cpp
  src/input_schedule.cpp
  src/parameter_overrides.cpp)
add_library(flyshift::scenario ALIAS flyshift_scenario)
target_include_directories(flyshift_scenario PUBLIC include)
target_link_libraries(flyshift_scenario PUBLIC flyshift::model PRIVATE tomlplusplus::tomlplusplus
                                                                      flyshift::warnings)
