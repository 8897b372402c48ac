# flyshift-bench-hal: candump lines parsed per second (the parser alone, and the streaming
# reader), candump formatting, MemoryBus send+receive per frame.
find_package(benchmark REQUIRED)
add_executable(flyshift-bench-hal hal_bench.cpp)
target_link_libraries(flyshift-bench-hal PRIVATE
  flyshift::hal flyshift::hal_log flyshift::warnings benchmark::benchmark_main)
target_compile_definitions(flyshift-bench-hal PRIVATE
  FLYSHIFT_ICSIM_LOG="${PROJECT_SOURCE_DIR}/../shared/can-logs/icsim/sample-can.log")
# tools/flyshift bench runs every build/<preset>/tests/bench/flyshift-bench-*.
set_target_properties(flyshift-bench-hal PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/tests/bench")
