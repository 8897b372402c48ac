# What several benchmarks share: python-can's CanutilsLogReader timed on a log (the
# reference the log readers are measured against) and the timing of a whole command.
find_program(FLYSHIFT_BENCH_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_library(flyshift_bench_common INTERFACE)
target_include_directories(flyshift_bench_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(flyshift_bench_common INTERFACE
  FLYSHIFT_PYTHON="${FLYSHIFT_BENCH_PYTHON}"
  FLYSHIFT_PYTHON_CAN_READER="${CMAKE_CURRENT_SOURCE_DIR}/python_can_read.py")
