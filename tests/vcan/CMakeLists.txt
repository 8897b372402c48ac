# SocketCAN tests on vcan, run by tools/vcan/run-with-vcan: natively where the kernel has
# vcan, else inside User-Mode Linux. One ctest entry per test case (vcan.<Suite>.<Case>),
# each with its own vcan interfaces (its own UML boot, about 3 s), labelled `vcan`.
#
# AddressSanitizer cannot run under UML (the reason is in tools/vcan/run-with-vcan), so this
# directory swaps the dev preset's -fsanitize=address,undefined for UBSan alone, and builds
# the hal code the tests use from source with the same flags (an ASan-built
# flyshift_hal_linux would not link without the ASan runtime). The same hal code runs under
# ASan in tests/hal.
if(NOT TARGET flyshift::hal_linux)
  return()
endif()

include(FlyshiftNoAsan)
flyshift_drop_asan_here(sanitizing_with_asan)

set(hal_sources)
foreach(library flyshift_hal_linux flyshift_hal_log)
  get_target_property(sources ${library} SOURCES)
  get_target_property(source_dir ${library} SOURCE_DIR)
  list(TRANSFORM sources PREPEND "${source_dir}/")
  list(APPEND hal_sources ${sources})
endforeach()

add_executable(flyshift-test-vcan
  socketcan_bus_test.cpp
  burst_test.cpp
  interop_test.cpp
  child_process.cpp
  ${hal_sources})
target_link_libraries(flyshift-test-vcan PRIVATE flyshift::hal ZLIB::ZLIB flyshift::warnings GTest::gtest_main)
target_compile_definitions(flyshift-test-vcan PRIVATE
  FLYSHIFT_PYTHON_CAN_PEER="${CMAKE_CURRENT_SOURCE_DIR}/python_can_peer.py")
set_target_properties(flyshift-test-vcan PROPERTIES
  CROSSCOMPILING_EMULATOR "${PROJECT_SOURCE_DIR}/tools/vcan/run-with-vcan")
gtest_discover_tests(flyshift-test-vcan
  TEST_PREFIX "vcan."
  PROPERTIES LABELS "vcan" TIMEOUT 300)
