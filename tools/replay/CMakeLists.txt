# flyshift-replay: CAN logs re-run through the TCU firmware for validation, or played onto a
# bus (README.md, section flyshift-replay).
#   flyshift::replay   the replay engine (Replayer), frame comparison, signal CSV, live
#                      player, progress bar; for the program, its tests and its benchmark.
#   flyshift-replay    the program.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()  # the calibration loader (firmware/targets/linux) and SocketCAN are Linux only
endif()
find_package(CLI11 REQUIRED)

add_library(flyshift_replay STATIC
  src/frame_comparison.cpp
  src/live_player.cpp
  src/progress_bar.cpp
  src/replayer.cpp
  src/signal_csv.cpp)
add_library(flyshift::replay ALIAS flyshift_replay)
target_include_directories(flyshift_replay PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_replay
  PUBLIC flyshift::tcu_linux flyshift::firmware flyshift::dbc flyshift::hal_log flyshift::hal_linux
  PRIVATE flyshift::warnings)

add_executable(flyshift-replay src/main.cpp)
target_link_libraries(flyshift-replay PRIVATE flyshift::replay CLI11::CLI11 flyshift::warnings)
target_compile_definitions(flyshift-replay PRIVATE
  FLYSHIFT_REPLAY_DEFAULT_DBC="${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc")
