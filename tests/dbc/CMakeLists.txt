# Tests of the DBC tooling (tools/dbc), the CAN contract (can_dbc) and its generated codecs.
set(FLYSHIFT_DBC_CORPUS_DIR "${PROJECT_SOURCE_DIR}/../shared/dbc-corpus"
    CACHE PATH "DBC files written by others (opendbc, cantools), read-only test data")
find_program(FLYSHIFT_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)

# Signal shapes the contract does not use, generated at build time like can_dbc/ (strict:
# the file must stay lint-clean), for test_generated_shapes.cpp and the firmware-flags check.
set(flyshift_shapes_dbc ${CMAKE_CURRENT_SOURCE_DIR}/data/codec_shapes.dbc)
set(flyshift_shapes_header ${CMAKE_CURRENT_BINARY_DIR}/include/flyshift/test/codec_shapes.hpp)
add_custom_command(
  OUTPUT ${flyshift_shapes_header}
  COMMAND flyshift-dbc generate ${flyshift_shapes_dbc} --out ${flyshift_shapes_header}
          --namespace flyshift::test_shapes --strict
  DEPENDS flyshift-dbc ${flyshift_shapes_dbc}
  COMMENT "Generating codec_shapes.hpp from tests/dbc/data/codec_shapes.dbc"
  VERBATIM)
add_custom_target(flyshift_test_shapes_generate DEPENDS ${flyshift_shapes_header})
add_library(flyshift_test_shapes INTERFACE)
target_include_directories(flyshift_test_shapes INTERFACE ${CMAKE_CURRENT_BINARY_DIR}/include)
target_link_libraries(flyshift_test_shapes INTERFACE flyshift::can)
add_dependencies(flyshift_test_shapes flyshift_test_shapes_generate)

add_executable(flyshift-test-dbc
  test_bus_load.cpp
  test_contract.cpp
  test_fixed_point_scalar.cpp
  test_frame_decoder.cpp
  test_corpus.cpp
  test_e2e.cpp
  test_generated_codec.cpp
  test_generated_shapes.cpp
  test_generator.cpp
  test_lint.cpp
  test_parser.cpp
  test_reference_decoder.cpp
  test_text_encoding.cpp)
target_link_libraries(flyshift-test-dbc PRIVATE flyshift::dbc flyshift::can flyshift_test_shapes
                                                GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-dbc PRIVATE
  FLYSHIFT_DBC_CORPUS_DIR="${FLYSHIFT_DBC_CORPUS_DIR}"
  FLYSHIFT_CAN_DBC_DIR="${PROJECT_SOURCE_DIR}/can_dbc"
  FLYSHIFT_CODEC_SHAPES_DBC="${flyshift_shapes_dbc}")
gtest_discover_tests(flyshift-test-dbc TEST_PREFIX "dbc." PROPERTIES LABELS dbc)

# The generated headers must compile under the firmware's flags (no exceptions, no RTTI),
# for float and double physical values.
add_library(flyshift_can_firmware_check OBJECT firmware_check.cpp)
target_link_libraries(flyshift_can_firmware_check PRIVATE flyshift::can flyshift_test_shapes
                                                          flyshift::firmware_flags)
add_dependencies(flyshift-test-dbc flyshift_can_firmware_check)

# Independent implementations: Debian's python3-canmatrix decodes the same random frames.
add_test(NAME dbc.canmatrix_agreement
  COMMAND ${FLYSHIFT_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/canmatrix_compare.py
          --tool $<TARGET_FILE:flyshift-dbc>
          --work ${CMAKE_CURRENT_BINARY_DIR}/canmatrix
          --report ${CMAKE_CURRENT_BINARY_DIR}/canmatrix/report.json
          ${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc ${PROJECT_SOURCE_DIR}/can_dbc/flyshift_hil.dbc
          --corpus ${FLYSHIFT_DBC_CORPUS_DIR})
set_tests_properties(dbc.canmatrix_agreement PROPERTIES LABELS dbc TIMEOUT 900)

# The command line: bad input gives a clear message and a non-zero exit.
add_test(NAME dbc.cli_bad_input
  COMMAND ${FLYSHIFT_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli_bad_input.py
          --tool $<TARGET_FILE:flyshift-dbc> --work ${CMAKE_CURRENT_BINARY_DIR}/cli
          --dbc ${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc)
set_tests_properties(dbc.cli_bad_input PROPERTIES LABELS dbc)

# Our own contract passes the strict check and stays under 50 % bus load.
add_test(NAME dbc.contract_strict_check
  COMMAND flyshift-dbc check ${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc --strict)
add_test(NAME dbc.contract_hil_strict_check
  COMMAND flyshift-dbc check ${PROJECT_SOURCE_DIR}/can_dbc/flyshift_hil.dbc --strict)
set_tests_properties(dbc.contract_strict_check dbc.contract_hil_strict_check PROPERTIES LABELS dbc)
