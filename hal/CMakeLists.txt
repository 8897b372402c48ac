# hal: the boundary to hardware (DESIGN.md §2).
#   flyshift::hal        firmware-clean core: CanFrame, CanBus, CanFilter, BusState, Clock,
#                        MemoryBus. Built with the firmware flags; no Linux header in it.
#   flyshift::hal_linux  Linux backends: SocketCanBus and HostClock (CLOCK_MONOTONIC).
#   flyshift::hal_log    candump log reader and writer (host side: std::string, iostreams).

add_library(flyshift_hal STATIC src/memory_bus.cpp)
target_include_directories(flyshift_hal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# PRIVATE: the firmware flags check this library and its headers; host users of the
# headers (tools, tests) keep their own flags.
target_link_libraries(flyshift_hal PRIVATE flyshift::firmware_flags)
add_library(flyshift::hal ALIAS flyshift_hal)

if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(flyshift_hal_linux STATIC src/socketcan_bus.cpp src/host_clock.cpp)
  target_link_libraries(flyshift_hal_linux PUBLIC flyshift::hal PRIVATE flyshift::warnings)
  add_library(flyshift::hal_linux ALIAS flyshift_hal_linux)
endif()

add_library(flyshift_hal_log STATIC src/candump_log.cpp)
target_link_libraries(flyshift_hal_log PUBLIC flyshift::hal PRIVATE flyshift::warnings)
add_library(flyshift::hal_log ALIAS flyshift_hal_log)
