cmake_minimum_required(VERSION 3.25)
project(flyshift VERSION 0.1.0 DESCRIPTION "TCU firmware for a flywheel-assisted AMT" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FLYSHIFT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FLYSHIFT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FLYSHIFT_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
# The libFuzzer configuration (clang; tests/fuzz builds it as an ExternalProject of the dev
# build): every target gets -fsanitize=fuzzer-no-link, tests/fuzz adds the fuzz programs.
option(FLYSHIFT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only)" OFF)
# The fuzz smoke tests (label fuzz) and the clang build they run: in the dev build, which
# `tools/flyshift test` and `tools/flyshift fuzz` use; the release preset (benchmarks, the
# demo) leaves them out, so the demo's first build does not compile the tree a third time.
option(FLYSHIFT_FUZZ_SMOKE "Build the fuzz programs (clang) and their smoke tests" ON)
# gcc's --coverage on every project target (the coverage preset, `tools/flyshift coverage`).
option(FLYSHIFT_COVERAGE "Instrument project code for gcov (--coverage)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(FlyshiftFlags)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(hal)

# A cross build (the cortex-m4f preset) makes the firmware and its target images only.
if(CMAKE_CROSSCOMPILING)
  add_subdirectory(can_dbc)
  add_subdirectory(firmware)
  return()
endif()

add_subdirectory(model)
add_subdirectory(tools)
add_subdirectory(can_dbc)
add_subdirectory(firmware)
include(FlyshiftCortexM4f)

if(FLYSHIFT_FUZZ)
  add_subdirectory(tests/fuzz)
elseif(FLYSHIFT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  include(FlyshiftFirmwareUnitTests)
endif()
