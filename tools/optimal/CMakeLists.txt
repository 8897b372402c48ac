# flyshift-optimal: the offline optimal-control bound of a shift (issue 14), on the plant
# model's equations. Host code (heap, std::function); a solver written here on Eigen.
#   flyshift::optimal  the NLP, its interior-point solver, multiple shooting, the up-shift
#                      problem on model/, its replay through model::Plant, the Pareto front
add_library(flyshift_optimal STATIC
  src/block_nlp.cpp
  src/front.cpp
  src/interior_point.cpp
  src/multiple_shooting.cpp
  src/strategy_shifts.cpp
  src/upshift_problem.cpp)
add_library(flyshift::optimal ALIAS flyshift_optimal)
target_include_directories(flyshift_optimal PUBLIC include)
target_link_libraries(flyshift_optimal PUBLIC flyshift::model flyshift::firmware flyshift::sim_core flyshift::scenario Eigen3::Eigen PRIVATE flyshift::warnings)

# The solver is Eigen's dense algebra in inner loops: unoptimised (Debug), each front point
# takes some 60 times as long as in Release. Debug builds optimise this library and its
# tests (the sanitizers stay on); coverage builds keep -O0 for exact line counts.
if(FLYSHIFT_COVERAGE)
  set(FLYSHIFT_OPTIMAL_DEBUG_OPTIMISATION "" CACHE INTERNAL "")
else()
  set(FLYSHIFT_OPTIMAL_DEBUG_OPTIMISATION $<$<CONFIG:Debug>:-O2> CACHE INTERNAL "")
endif()
target_compile_options(flyshift_optimal PRIVATE ${FLYSHIFT_OPTIMAL_DEBUG_OPTIMISATION})

find_package(CLI11 REQUIRED)
add_executable(flyshift-optimal src/main.cpp)
target_link_libraries(flyshift-optimal PRIVATE flyshift::optimal CLI11::CLI11 flyshift::warnings)
