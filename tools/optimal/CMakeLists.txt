# flyshift-optimal: the offline optimal-control bound of a shift (issue 14), on the plant
# model's equations. Host code (heap, std::function); a solver written here on Eigen.
#   flyshift::optimal  the NLP, its interior-point solver, multiple shooting, the up-shift
#                      problem on model/, its replay through model::Plant, the Pareto front
add_library(flyshift_optimal STATIC
  src/block_nlp.cpp
  src/interior_point.cpp
  src/multiple_shooting.cpp
  src/upshift_problem.cpp)
add_library(flyshift::optimal ALIAS flyshift_optimal)
target_include_directories(flyshift_optimal PUBLIC include)
target_link_libraries(flyshift_optimal PUBLIC flyshift::model flyshift::firmware Eigen3::Eigen PRIVATE flyshift::warnings)

find_package(CLI11 REQUIRED)
add_executable(flyshift-optimal src/main.cpp)
target_link_libraries(flyshift-optimal PRIVATE flyshift::optimal CLI11::CLI11 flyshift::warnings)
