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
# Cross builds (the Cortex-M4F images are -Os) compile the TCU's step, tcu.cpp, at -O2: at -Os
# GCC keeps the step's many small helpers (the RX supervisors' checks, the codecs' per-signal
# encode and decode, the conditioning's lambdas) as out-of-line calls, which cost a third of
# the step; at -O2 they are inlined and the image is even smaller (46.4 instead of 48.3 KiB
# of flash; median 2872 -> 2071 instructions a step, flyshift-bench-pil). The rest of the
# image stays -Os. Rounding is unchanged (-ffp-contract=off, no fast-math): PIL frames are
# the same bit for bit.
if(CMAKE_CROSSCOMPILING)
  set_source_files_properties(src/tcu.cpp PROPERTIES COMPILE_OPTIONS -O2)
endif()
add_subdirectory(targets/linux)  # flyshift-tcu on SocketCAN (Linux builds only)
add_subdirectory(targets/mps2-an386)  # Cortex-M4F images (cross builds); the PIL file format
