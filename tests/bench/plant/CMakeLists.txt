find_package(benchmark REQUIRED)
add_executable(flyshift-bench-plant bench_plant.cpp)
target_link_libraries(flyshift-bench-plant PRIVATE flyshift::model benchmark::benchmark flyshift::warnings)
set_target_properties(flyshift-bench-plant PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bench)
