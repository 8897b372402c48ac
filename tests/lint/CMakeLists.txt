find_program(CLANG_FORMAT clang-format REQUIRED)
find_program(CLANG_TIDY clang-tidy REQUIRED)
# One test for the format and one per top-level part for clang-tidy, so that ctest spreads
# them over the cores next to the other tests, and each has a timeout that means something.
# COST makes ctest start them first (a fresh build has no timing history).
add_test(NAME lint.format COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-lint.sh format
                                  ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(lint.format PROPERTIES LABELS "lint" TIMEOUT 300)
foreach(part firmware hal model tools/dbc tools/sim tools/plant tools/scenario)
  if(NOT IS_DIRECTORY ${PROJECT_SOURCE_DIR}/${part})
    continue()
  endif()
  string(REPLACE "/" "." name ${part})
  add_test(NAME lint.tidy.${name} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-lint.sh tidy
                                          ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} ${part})
  set_tests_properties(lint.tidy.${name} PROPERTIES LABELS "lint" TIMEOUT 1200 COST 1000)
endforeach()
# Everything under tools/ that the parts above do not cover (new tools get tidied too).
add_test(NAME lint.tidy.tools.other
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-lint.sh tidy ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} tools --exclude tools/dbc tools/sim tools/plant tools/scenario)
set_tests_properties(lint.tidy.tools.other PROPERTIES LABELS "lint" TIMEOUT 1200 COST 1000)
# The Cortex-M4F board's own units (startup and vector table, semihosting, the UART CAN, the
# PIL and firmware mains) are compiled by the cross sub-build only (cmake/FlyshiftCortexM4f.cmake):
# tidied from its compile database, clang-tidy given the cross compiler's target and headers.
if(FLYSHIFT_CORTEX_M4F AND FLYSHIFT_CORTEX_M4F_DIR)
  add_test(NAME lint.tidy.firmware.targets.mps2-an386
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-lint.sh tidy ${PROJECT_SOURCE_DIR}
                   ${FLYSHIFT_CORTEX_M4F_DIR} firmware/targets/mps2-an386
                   --cross-compiler ${FLYSHIFT_ARM_GXX})
  set_tests_properties(lint.tidy.firmware.targets.mps2-an386 PROPERTIES LABELS "lint" TIMEOUT 1200
                                                                         COST 1000)
endif()
# The tidy driver itself: a finding is reported through a unity file and through the
# one-by-one fallback, and a clean part passes.
add_test(NAME lint.tidy.selftest COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tidy_selftest.sh
                                         ${PROJECT_SOURCE_DIR})
set_tests_properties(lint.tidy.selftest PROPERTIES LABELS "lint" TIMEOUT 120)
