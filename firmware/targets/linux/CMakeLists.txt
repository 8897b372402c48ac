# flyshift-tcu: the firmware as a Linux process on SocketCAN (DESIGN.md §2: a thin target
# main around the target-independent flyshift::firmware). Host code: Linux headers, the heap
# and exceptions at start-up; the stepping loops allocate nothing.
#   flyshift::tcu_linux  calibration files (TOML), the TCU on a bus (real-time stepper, HIL
#                        lockstep session), the loops, the status lines; for the tests too.
#   flyshift-tcu         the program (README.md here: options, deployment).
# Installed (cmake --install, and the .deb that CPack makes from it): bin/flyshift-tcu,
# share/flyshift/calibration/default.toml and the systemd template unit flyshift-tcu@.service.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  return()  # a cross build for a microcontroller has its own target main
endif()
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
include(GNUInstallDirs)

add_library(flyshift_tcu_linux STATIC
  src/calibration_file.cpp
  src/latency_histogram.cpp
  src/tcu_port.cpp
  src/loops.cpp
  src/status.cpp)
add_library(flyshift::tcu_linux ALIAS flyshift_tcu_linux)
target_include_directories(flyshift_tcu_linux PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_tcu_linux
  PUBLIC flyshift::firmware flyshift::hal flyshift::can
  PRIVATE tomlplusplus::tomlplusplus flyshift::warnings)

add_executable(flyshift-tcu src/main.cpp)
target_link_libraries(flyshift-tcu PRIVATE flyshift::tcu_linux flyshift::hal_linux CLI11::CLI11
                                           flyshift::warnings)

set(FLYSHIFT_TCU_DEFAULT_CALIBRATION ${CMAKE_CURRENT_SOURCE_DIR}/calibration/default.toml
    CACHE INTERNAL "the calibration file flyshift-tcu ships")
