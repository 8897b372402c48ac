# Processor-in-the-loop (issue 7): the firmware's TCU cross-built for Cortex-M4F
# (flyshift-pil-mps2-an386.elf, from the cortex-m4f sub-build, cmake/FlyshiftCortexM4f.cmake)
# runs in qemu-system-arm -M mps2-an386 over an input vector recorded from the SIL up-shift
# run, and sends the very frames the host's Tcu<float> sends over the same vector. Also: the
# target image refuses a bad vector, and an image that allocates does not link. Label pil.
if(NOT TARGET flyshift_cortex_m4f)
  message(STATUS "tests/pil: no Cortex-M4F cross build (FLYSHIFT_CORTEX_M4F=OFF): no PIL tests")
  return()
endif()
find_program(FLYSHIFT_QEMU_ARM qemu-system-arm)
if(NOT FLYSHIFT_QEMU_ARM)
  message(FATAL_ERROR "qemu-system-arm not found: the PIL tests need the Debian package "
                      "qemu-system-arm (tools/flyshift setup installs it), or configure with "
                      "-DFLYSHIFT_CORTEX_M4F=OFF")
endif()

add_library(flyshift_pil_host STATIC pil_host.cpp)
target_include_directories(flyshift_pil_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(flyshift_pil_host PUBLIC flyshift::pil_format flyshift::sim_core
                                        PRIVATE flyshift::warnings)
add_library(flyshift::pil_host ALIAS flyshift_pil_host)

set(FLYSHIFT_PIL_DEFINITIONS
  FLYSHIFT_QEMU_ARM="${FLYSHIFT_QEMU_ARM}"
  FLYSHIFT_PIL_IMAGE="${FLYSHIFT_PIL_IMAGE}"
  FLYSHIFT_CORTEX_M4F_DIR="${FLYSHIFT_CORTEX_M4F_DIR}"
  FLYSHIFT_CMAKE="${CMAKE_COMMAND}"
  FLYSHIFT_UPSHIFT_SCENARIO="${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop/upshift.toml"
  CACHE INTERNAL "where the PIL programs find QEMU, the image and the up-shift scenario")

add_executable(flyshift-test-pil test_pil.cpp)
target_link_libraries(flyshift-test-pil PRIVATE flyshift::pil_host GTest::gtest_main flyshift::warnings)
target_compile_definitions(flyshift-test-pil PRIVATE ${FLYSHIFT_PIL_DEFINITIONS}
                           FLYSHIFT_PIL_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(flyshift-test-pil flyshift_cortex_m4f)
gtest_discover_tests(flyshift-test-pil TEST_PREFIX "pil." PROPERTIES TIMEOUT 120)
set_property(DIRECTORY PROPERTY LABELS pil)
