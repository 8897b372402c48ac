# The plant: FAT driveline and its manual baseline, engine + ECU, actuators, vehicle.
# Depends on nothing of ours; Eigen only.
add_library(flyshift_model
  src/coefficients.cpp
  src/configuration.cpp
  src/engine.cpp
  src/actuators.cpp
  src/driveline.cpp
  src/road_load.cpp
  src/plant.cpp
  src/scripted_driver.cpp)
add_library(flyshift::model ALIAS flyshift_model)
target_include_directories(flyshift_model PUBLIC include)
target_link_libraries(flyshift_model PUBLIC Eigen3::Eigen PRIVATE flyshift::warnings)
