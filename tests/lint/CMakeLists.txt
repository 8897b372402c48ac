find_program(CLANG_FORMAT clang-format REQUIRED)
find_program(CLANG_TIDY clang-tidy REQUIRED)
add_test(NAME lint COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-lint.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(lint PROPERTIES LABELS "lint" TIMEOUT 1500)
