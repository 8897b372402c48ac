# libFuzzer targets (README.md here). Two sides of one directory:
# - FLYSHIFT_FUZZ (the clang configuration this directory's ExternalProject creates): the
#   fuzz programs, built with -fsanitize=fuzzer,address,undefined, and nothing else of the
#   tree than what they link.
# - the ordinary (dev) build: that ExternalProject, built with the tree, and one smoke test
#   per target (label `fuzz`): its regression inputs once each, then FLYSHIFT_FUZZ_SECONDS of
#   fuzzing from the committed seeds with the target's dictionary, libFuzzer seed 1 (a
#   reproducible prefix of the longer runs: run-fuzzer).
set(flyshift_fuzz_targets dbc_parser candump_reader asc_reader codec_unpack tcu_step)

if(FLYSHIFT_FUZZ)
  add_custom_target(flyshift-fuzzers)
  function(flyshift_add_fuzzer name)
    add_executable(flyshift-fuzz-${name} ${name}_fuzzer.cpp)
    target_link_libraries(flyshift-fuzz-${name} PRIVATE ${ARGN} flyshift::warnings)
    target_link_options(flyshift-fuzz-${name} PRIVATE -fsanitize=fuzzer)
    add_dependencies(flyshift-fuzzers flyshift-fuzz-${name})
  endfunction()
  flyshift_add_fuzzer(dbc_parser flyshift::dbc)
  flyshift_add_fuzzer(candump_reader flyshift::hal_log)
  flyshift_add_fuzzer(asc_reader flyshift::hal_log)
  flyshift_add_fuzzer(codec_unpack flyshift::firmware_numeric flyshift::can)
  flyshift_add_fuzzer(tcu_step flyshift::firmware flyshift::sim_output_invariants)
  return()
endif()

set(FLYSHIFT_FUZZ_SECONDS 15 CACHE STRING "seconds of fuzzing per target in each smoke test")
set(flyshift_fuzz_dir ${CMAKE_BINARY_DIR}/fuzz)
find_program(FLYSHIFT_FUZZ_CXX NAMES clang++-14 clang++)
if(NOT FLYSHIFT_FUZZ_CXX)
  # Not silently skipped: the suite says what is missing.
  add_test(NAME fuzz.toolchain COMMAND sh -c
           "echo 'clang++-14 not found: run tools/flyshift setup (clang-14, libclang-rt-14-dev)'; exit 1")
  set_tests_properties(fuzz.toolchain PROPERTIES LABELS fuzz)
  return()
endif()

include(ExternalProject)
# The fuzz build uses the dev build's flyshift-dbc to generate the codecs, and builds only
# the fuzz programs (and what they link) with clang at -O1, assertions on.
ExternalProject_Add(flyshift_fuzz_build
  SOURCE_DIR ${PROJECT_SOURCE_DIR}
  BINARY_DIR ${flyshift_fuzz_dir}
  CMAKE_GENERATOR Ninja
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${FLYSHIFT_FUZZ_CXX} -DCMAKE_BUILD_TYPE= "-DCMAKE_CXX_FLAGS=-O1 -g"
             -DFLYSHIFT_FUZZ=ON -DFLYSHIFT_SANITIZE=ON -DFLYSHIFT_BUILD_TESTS=OFF
             -DFLYSHIFT_BUILD_BENCHMARKS=OFF -DFLYSHIFT_HOST_DBC_TOOL=$<TARGET_FILE:flyshift-dbc>
  BUILD_COMMAND ${CMAKE_COMMAND} --build <BINARY_DIR> --target flyshift-fuzzers -j 2
  INSTALL_COMMAND ""
  BUILD_ALWAYS TRUE
  USES_TERMINAL_BUILD TRUE
  DEPENDS flyshift-dbc)

foreach(name IN LISTS flyshift_fuzz_targets)
  add_test(NAME fuzz.${name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-fuzzer ${name}
                   ${flyshift_fuzz_dir}/tests/fuzz/flyshift-fuzz-${name} ${FLYSHIFT_FUZZ_SECONDS}
                   ${CMAKE_CURRENT_BINARY_DIR}/smoke/${name} 1)
  math(EXPR timeout "${FLYSHIFT_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endforeach()
