# hal: the boundary to hardware (DESIGN.md §2).
#   flyshift::hal        firmware-clean core: CanFrame, CanBus, CanFilter, BusState, Clock,
#                        MemoryBus. Header-only, checked under the firmware flags; no Linux header.
#   flyshift::hal_linux  Linux backends: SocketCanBus and HostClock (CLOCK_MONOTONIC).
#   flyshift::hal_log    CAN logs (host side): candump reader and writer, Vector ASC reader and
#                        writer, gzip and file byte sources, the format-detecting CanLogReader;
#                        the tools' output files (AtomicFile: a temporary renamed into place).

# Header-only on purpose: a static library built with -fno-rtti cannot hold polymorphic
# classes (CanBus, MemoryBusNode) that RTTI host code derives from or instantiates (the
# typeinfo is missing at link time). So every user compiles the headers with its own flags,
# and flyshift_hal_firmware_check compiles them all with the firmware flags.
add_library(flyshift_hal INTERFACE)
target_include_directories(flyshift_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_library(flyshift_hal_firmware_check OBJECT src/firmware_check.cpp)
target_include_directories(flyshift_hal_firmware_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_hal_firmware_check PRIVATE flyshift::firmware_flags)
add_dependencies(flyshift_hal flyshift_hal_firmware_check)
add_library(flyshift::hal ALIAS flyshift_hal)

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(flyshift_hal_linux STATIC src/socketcan_bus.cpp src/host_clock.cpp)
  target_link_libraries(flyshift_hal_linux PUBLIC flyshift::hal PRIVATE flyshift::warnings)
  add_library(flyshift::hal_linux ALIAS flyshift_hal_linux)
endif()

if(CMAKE_CROSSCOMPILING)
  return()  # the log tools are host code
endif()
find_package(ZLIB REQUIRED GLOBAL)  # GLOBAL: the HIL tests rebuild hal_log in their own directory
add_library(flyshift_hal_log STATIC
  src/byte_source.cpp
  src/gzip_byte_source.cpp
  src/line_reader.cpp
  src/candump_log.cpp
  src/asc_log.cpp
  src/can_log_reader.cpp
  src/atomic_file.cpp)
target_link_libraries(flyshift_hal_log PUBLIC flyshift::hal PRIVATE ZLIB::ZLIB flyshift::warnings)
add_library(flyshift::hal_log ALIAS flyshift_hal_log)
