# flyshift-tcu on SocketCAN, through tools/vcan/run-with-vcan (natively where the kernel has
# vcan, else inside User-Mode Linux): lockstep against a plant played by the test (hand-built
# frames; SIL's own vehicle side, compared with SIL bit for bit), real time, the interface
# errors. One ctest entry per test case (its own vcan interfaces), label vcan.
#
# AddressSanitizer cannot run under UML (tools/vcan/README.md), so this directory builds with
# the dev preset's sanitizers minus `address` (UBSan stays), and compiles from source, with
# those flags, everything that runs there: a copy of flyshift-tcu (flyshift-tcu-uml: the
# firmware, the HAL's SocketCAN backend, flyshift::tcu_linux and main.cpp) and the test
# program (its in-process reference TCU and SIL's closed loop included). The ASan build of
# the same code is what tests/tcu/unit and tests/sim run.
if(NOT TARGET flyshift::hal_linux)
  return()
endif()
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)

# -fsanitize=address,undefined -> -fsanitize=undefined; -fsanitize=address alone is dropped.
foreach(property COMPILE_OPTIONS LINK_OPTIONS)
  get_directory_property(flags ${property})
  set(without_asan)
  foreach(flag IN LISTS flags)
    if(flag MATCHES "^-fsanitize=")
      string(REGEX REPLACE "(=|,)address(,|$)" "\\1" flag "${flag}")
      string(REGEX REPLACE ",$" "" flag "${flag}")
      if(flag STREQUAL "-fsanitize=")
        continue()
      endif()
    endif()
    list(APPEND without_asan "${flag}")
  endforeach()
  set_directory_properties(PROPERTIES ${property} "${without_asan}")
endforeach()

function(flyshift_sources_of target out)
  get_target_property(sources ${target} SOURCES)
  get_target_property(source_dir ${target} SOURCE_DIR)
  list(TRANSFORM sources PREPEND "${source_dir}/")
  set(${out} ${sources} PARENT_SCOPE)
endfunction()
flyshift_sources_of(flyshift_firmware firmware_sources)
flyshift_sources_of(flyshift_hal_linux hal_linux_sources)
flyshift_sources_of(flyshift_tcu_linux tcu_linux_sources)
flyshift_sources_of(flyshift-tcu tcu_main_sources)
# SIL's closed loop and its vehicle side (plant model, vehicle CAN adapter, scenario files),
# for the test that compares lockstep HIL with SIL.
set(sil_sources)
foreach(library flyshift_model flyshift_scenario flyshift_plant_can flyshift_sim_output_invariants
                flyshift_sim_core)
  flyshift_sources_of(${library} sources)
  list(APPEND sil_sources ${sources})
endforeach()

# The firmware under its own flags (no exceptions, no RTTI), as flyshift_firmware is built.
add_library(flyshift_tcu_uml_firmware OBJECT ${firmware_sources})
target_include_directories(flyshift_tcu_uml_firmware PUBLIC ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(flyshift_tcu_uml_firmware
  PUBLIC flyshift::firmware_numeric flyshift::hal flyshift::can
  PRIVATE flyshift::firmware_flags)

add_library(flyshift_tcu_uml_core STATIC ${tcu_linux_sources} ${hal_linux_sources})
target_include_directories(flyshift_tcu_uml_core PUBLIC
  ${PROJECT_SOURCE_DIR}/firmware/targets/linux/include)
target_link_libraries(flyshift_tcu_uml_core
  PUBLIC flyshift_tcu_uml_firmware
  PRIVATE tomlplusplus::tomlplusplus flyshift::warnings)

add_executable(flyshift-tcu-uml ${tcu_main_sources})
target_link_libraries(flyshift-tcu-uml PRIVATE flyshift_tcu_uml_core CLI11::CLI11
                                               flyshift::warnings)

add_library(flyshift_tcu_uml_sil STATIC ${sil_sources})
target_include_directories(flyshift_tcu_uml_sil PUBLIC
  ${PROJECT_SOURCE_DIR}/model/include ${PROJECT_SOURCE_DIR}/tools/scenario/include
  ${PROJECT_SOURCE_DIR}/tools/plant/include ${PROJECT_SOURCE_DIR}/tools/sim/include)
target_link_libraries(flyshift_tcu_uml_sil
  PUBLIC flyshift_tcu_uml_firmware Eigen3::Eigen
  PRIVATE tomlplusplus::tomlplusplus flyshift::warnings)

add_executable(flyshift-test-tcu-vcan
  lockstep_test.cpp
  realtime_test.cpp
  sil_agreement_test.cpp
  ${PROJECT_SOURCE_DIR}/tests/vcan/child_process.cpp)
target_include_directories(flyshift-test-tcu-vcan PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan)
target_link_libraries(flyshift-test-tcu-vcan PRIVATE flyshift_tcu_uml_core flyshift_tcu_uml_sil
                                                     flyshift::warnings GTest::gtest_main)
target_compile_definitions(flyshift-test-tcu-vcan PRIVATE
  FLYSHIFT_TCU_EXE="$<TARGET_FILE:flyshift-tcu-uml>"
  FLYSHIFT_TCU_DEFAULT_CALIBRATION="${FLYSHIFT_TCU_DEFAULT_CALIBRATION}"
  FLYSHIFT_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/tools/sim/scenarios")
add_dependencies(flyshift-test-tcu-vcan flyshift-tcu-uml)
set_target_properties(flyshift-test-tcu-vcan PROPERTIES
  CROSSCOMPILING_EMULATOR "${PROJECT_SOURCE_DIR}/tools/vcan/run-with-vcan")
# The SIL agreement runs 16000 lockstep steps (about a minute under UML, more on a loaded
# host): the runner's own limit for the command is raised from its 120 s.
gtest_discover_tests(flyshift-test-tcu-vcan TEST_PREFIX "vcan.tcu."
                     PROPERTIES TIMEOUT 400 ENVIRONMENT FLYSHIFT_VCAN_TIMEOUT=300)

set_property(DIRECTORY PROPERTY LABELS vcan tcu)
