# Numeric types
#   flyshift::firmware_numeric  INTERFACE, header-only: Fixed<F, Storage> (Q16_16, Q40_24)
#                               with its Eigen NumTraits and CAN ScalarTraits. Users compile
#                               the headers with their own flags; tests/firmware checks them
#                               under flyshift::firmware_flags.
add_library(flyshift_firmware_numeric INTERFACE)
target_include_directories(flyshift_firmware_numeric INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_firmware_numeric INTERFACE Eigen3::Eigen flyshift::can)
add_library(flyshift::firmware_numeric ALIAS flyshift_firmware_numeric)

# The controller: a target-independent library (no heap, no exceptions, no RTTI, no OS
# header), instantiated for double, float and Q40_24. Depends only on the HAL's interfaces
# and the generated CAN codecs.
add_library(flyshift_firmware STATIC
  src/calibration.cpp
  src/observer.cpp
  src/sequencer.cpp
  src/tcu.cpp)
target_include_directories(flyshift_firmware PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_firmware
  PUBLIC flyshift::firmware_numeric flyshift::hal flyshift::can
  # The library itself is built as firmware; its users (host tools, tests) keep their flags.
  PRIVATE flyshift::firmware_flags flyshift::warnings)
add_library(flyshift::firmware ALIAS flyshift_firmware)
add_subdirectory(targets/linux)  # flyshift-tcu on SocketCAN (Linux builds only)
add_subdirectory(targets/mps2-an386)  # Cortex-M4F images (cross builds); the PIL file format
