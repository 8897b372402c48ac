# flyshift-bench-replay: frames/s of a full validation replay (parse, the firmware at its
# control rate, comparison) and of parsing alone, on >= 1 M-frame logs, in the same run as
# python-can's CanutilsLogReader on the same file (the ratio).
find_package(benchmark REQUIRED)
add_executable(flyshift-bench-replay bench_replay.cpp)
target_link_libraries(flyshift-bench-replay PRIVATE flyshift::replay flyshift_bench_common
                                                    benchmark::benchmark flyshift::warnings)
target_compile_definitions(flyshift-bench-replay PRIVATE
  FLYSHIFT_SIM_TOOL="$<TARGET_FILE:flyshift-sim>"
  FLYSHIFT_PLANT_TOOL="$<TARGET_FILE:flyshift-plant>"
  FLYSHIFT_SCENARIO="${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop/upshift.toml"
  FLYSHIFT_CONTRACT_DBC="${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc"
  FLYSHIFT_BENCH_WORK_DIR="${CMAKE_BINARY_DIR}/tests/bench")
add_dependencies(flyshift-bench-replay flyshift-sim flyshift-plant)
set_target_properties(flyshift-bench-replay PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                                       ${CMAKE_BINARY_DIR}/tests/bench)
