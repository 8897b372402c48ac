# flyshift-bench-dbc: generated pack+unpack cost per message, and `flyshift-dbc decode`
# frames/s on a 1 M-frame candump log next to python-can's CanutilsLogReader on the same file.
find_package(benchmark REQUIRED)

add_executable(flyshift-bench-dbc bench_dbc.cpp)
target_link_libraries(flyshift-bench-dbc PRIVATE flyshift::can flyshift_bench_common
                                                 benchmark::benchmark flyshift::warnings)
target_compile_definitions(flyshift-bench-dbc PRIVATE
  FLYSHIFT_DBC_TOOL="$<TARGET_FILE:flyshift-dbc>"
  FLYSHIFT_CONTRACT_DBC="${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc"
  FLYSHIFT_BENCH_WORK_DIR="${CMAKE_BINARY_DIR}/tests/bench")
add_dependencies(flyshift-bench-dbc flyshift-dbc)
set_target_properties(flyshift-bench-dbc PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                    ${CMAKE_BINARY_DIR}/tests/bench)
