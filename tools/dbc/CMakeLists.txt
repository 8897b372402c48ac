# DBC tooling: the flyshift_dbc library (parser, linter, bus load, decoder, C++ generator)
# and the flyshift-dbc command line program.
find_package(CLI11 REQUIRED)

add_library(flyshift_dbc STATIC
  src/bus_load.cpp
  src/cpp_generator.cpp
  src/database.cpp
  src/diagnostics.cpp
  src/frame_decoder.cpp
  src/lexer.cpp
  src/lint.cpp
  src/parser.cpp
  src/signal_codec.cpp
  src/text_encoding.cpp)
target_include_directories(flyshift_dbc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_dbc PRIVATE flyshift::warnings)
add_library(flyshift::dbc ALIAS flyshift_dbc)

add_executable(flyshift-dbc cli/main.cpp)
target_link_libraries(flyshift-dbc PRIVATE flyshift::dbc flyshift::hal_log CLI11::CLI11
                                           flyshift::warnings)
