# hal: the boundary to hardware (DESIGN.md §2).
#   flyshift::hal            firmware-clean core: CanFrame, CanBus, Clock, MemoryBus
#   flyshift::hal_socketcan  Linux SocketCAN backend and the host clock
#   flyshift::hal_log        candump log reader and writer (host side)

add_library(flyshift_hal INTERFACE)
target_include_directories(flyshift_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_hal INTERFACE flyshift::firmware_flags)
add_library(flyshift::hal ALIAS flyshift_hal)
