find_package(benchmark REQUIRED)
add_executable(flyshift-bench-tcu bench_tcu.cpp)
target_link_libraries(flyshift-bench-tcu PRIVATE flyshift::sim_core benchmark::benchmark flyshift::warnings)
target_compile_definitions(flyshift-bench-tcu PRIVATE
  FLYSHIFT_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/tools/sim/scenarios")
set_target_properties(flyshift-bench-tcu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bench)
