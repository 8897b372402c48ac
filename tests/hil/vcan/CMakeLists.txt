# HIL on vcan: flyshift-tcu and flyshift-plant as two processes on a vcan interface, run by
# tools/vcan/run-with-vcan (natively where the kernel has vcan, else in User-Mode Linux),
# against flyshift-sim closed-loop (SIL), with python-can and can-utils' candump as
# independent participants. Labels vcan;hil.
#
# AddressSanitizer cannot run under UML (tools/vcan/README.md). In a sanitizing build
# (the dev preset: -fsanitize=address,undefined) this directory drops ASan, keeps UBSan and
# rebuilds the three programs and every project library they link from their sources here
# (hil_noasan_copy below), so that what runs in UML is the same code; it optimises them
# (-O2), because under UML every system call is slow and real time is tight. SIL and HIL in
# the comparisons are these same builds. Elsewhere the programs are used as they are.
if(NOT TARGET flyshift-plant OR NOT TARGET flyshift-tcu OR NOT TARGET flyshift-sim)
  message(STATUS "tests/hil/vcan: flyshift-plant, flyshift-tcu or flyshift-sim missing: no HIL tests")
  return()
endif()

set(sanitizing_with_asan FALSE)
foreach(property COMPILE_OPTIONS LINK_OPTIONS)
  get_directory_property(options ${property})
  set(kept)
  foreach(option IN LISTS options)
    if(option MATCHES "^-fsanitize=(.*)$")
      string(REPLACE "," ";" sanitizers "${CMAKE_MATCH_1}")
      if("address" IN_LIST sanitizers)
        set(sanitizing_with_asan TRUE)
      endif()
      list(REMOVE_ITEM sanitizers address)
      if(NOT sanitizers)
        continue()
      endif()
      string(REPLACE ";" "," sanitizers "${sanitizers}")
      set(option "-fsanitize=${sanitizers}")
    endif()
    list(APPEND kept "${option}")
  endforeach()
  set_directory_properties(PROPERTIES ${property} "${kept}")
endforeach()

# hil_noasan_copy(TARGET RESULT): TARGET rebuilt in this directory, with every project
# library it links (recursively) rebuilt likewise; imported and interface libraries are
# used as they are (they carry no compiled code). RESULT names the copy.
function(hil_noasan_copy target result)
  get_target_property(aliased ${target} ALIASED_TARGET)
  if(aliased)
    set(target ${aliased})
  endif()
  get_target_property(type ${target} TYPE)
  get_target_property(imported ${target} IMPORTED)
  if(imported OR NOT type MATCHES "^(STATIC_LIBRARY|EXECUTABLE)$")
    set(${result} ${target} PARENT_SCOPE)
    return()
  endif()
  set(copy ${target}-hil)
  if(TARGET ${copy})
    set(${result} ${copy} PARENT_SCOPE)
    return()
  endif()
  get_target_property(sources ${target} SOURCES)
  get_target_property(source_dir ${target} SOURCE_DIR)
  set(absolute)
  foreach(source IN LISTS sources)
    if(NOT IS_ABSOLUTE "${source}")
      set(source "${source_dir}/${source}")
    endif()
    list(APPEND absolute "${source}")
  endforeach()
  if(type STREQUAL "EXECUTABLE")
    add_executable(${copy} ${absolute})
  else()
    add_library(${copy} STATIC ${absolute})
  endif()
  foreach(property INCLUDE_DIRECTORIES COMPILE_DEFINITIONS INTERFACE_INCLUDE_DIRECTORIES
                   INTERFACE_COMPILE_DEFINITIONS INTERFACE_COMPILE_OPTIONS)
    get_target_property(value ${target} ${property})
    if(value)
      set_property(TARGET ${copy} PROPERTY ${property} "${value}")
    endif()
  endforeach()
  # The target's own options, less the sanitizer flags it took from its directory (the copy
  # has this directory's).
  get_target_property(options ${target} COMPILE_OPTIONS)
  if(options)
    list(FILTER options EXCLUDE REGEX "^-fsanitize|^-fno-sanitize")
    set_property(TARGET ${copy} APPEND PROPERTY COMPILE_OPTIONS "${options}")
  endif()
  foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
    get_target_property(items ${target} ${property})
    if(NOT items)
      continue()
    endif()
    set(mapped)
    foreach(item IN LISTS items)
      if(item MATCHES "^::@")  # a directory marker of target_link_libraries from elsewhere
        list(APPEND mapped "${item}")
      elseif(item MATCHES "^\\$<LINK_ONLY:(.+)>$")
        set(inner ${CMAKE_MATCH_1})
        if(TARGET ${inner})
          hil_noasan_copy(${inner} inner)
        endif()
        list(APPEND mapped "$<LINK_ONLY:${inner}>")
      elseif(TARGET ${item})
        hil_noasan_copy(${item} item)
        list(APPEND mapped ${item})
      else()
        list(APPEND mapped "${item}")
      endif()
    endforeach()
    set_property(TARGET ${copy} PROPERTY ${property} "${mapped}")
  endforeach()
  set(${result} ${copy} PARENT_SCOPE)
endfunction()

if(sanitizing_with_asan)
  # Imported targets are local to the directory that finds them: the copies need their own.
  find_package(CLI11 REQUIRED)
  find_package(tomlplusplus REQUIRED)
  add_compile_options(-O2)
  hil_noasan_copy(flyshift-plant plant)
  hil_noasan_copy(flyshift-tcu tcu)
  hil_noasan_copy(flyshift-sim sim)
else()
  set(plant flyshift-plant)
  set(tcu flyshift-tcu)
  set(sim flyshift-sim)
endif()

set(hal_sources)
foreach(library flyshift_hal_log flyshift_hal_linux)
  get_target_property(sources ${library} SOURCES)
  get_target_property(source_dir ${library} SOURCE_DIR)
  list(TRANSFORM sources PREPEND "${source_dir}/")
  list(APPEND hal_sources ${sources})
endforeach()

add_executable(flyshift-test-hil
  hil_test.cpp
  fault_matrix_test.cpp
  hil_processes.cpp
  hil_run.cpp
  tick_node.cpp
  ${PROJECT_SOURCE_DIR}/tests/vcan/child_process.cpp
  ${hal_sources})
target_include_directories(flyshift-test-hil PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan)
target_link_libraries(flyshift-test-hil PRIVATE flyshift::hal flyshift::can flyshift::warnings
                                                GTest::gtest_main)
target_compile_definitions(flyshift-test-hil PRIVATE
  FLYSHIFT_HIL_PLANT="$<TARGET_FILE:${plant}>"
  FLYSHIFT_HIL_TCU="$<TARGET_FILE:${tcu}>"
  FLYSHIFT_HIL_SIM="$<TARGET_FILE:${sim}>"
  FLYSHIFT_HIL_DRIVER_TESTER="${CMAKE_CURRENT_SOURCE_DIR}/driver_tester.py"
  FLYSHIFT_HIL_DBC="${PROJECT_SOURCE_DIR}/can_dbc/flyshift.dbc"
  FLYSHIFT_HIL_SCENARIOS="${PROJECT_SOURCE_DIR}/tools/sim/scenarios/closed_loop"
  FLYSHIFT_HIL_DATA="${CMAKE_CURRENT_SOURCE_DIR}/../data")
add_dependencies(flyshift-test-hil ${plant} ${tcu} ${sim})
# One UML boot per test case; the lockstep runs take tens of seconds there.
set_target_properties(flyshift-test-hil PROPERTIES
  CROSSCOMPILING_EMULATOR "${PROJECT_SOURCE_DIR}/tools/vcan/run-with-vcan;--timeout;420")
# Real time wants the (single) CPU of the UML guest and as much of the host as it can get.
gtest_discover_tests(flyshift-test-hil
  TEST_PREFIX "hil."
  TEST_FILTER "RealTime*"
  PROPERTIES TIMEOUT 540 RUN_SERIAL TRUE)
gtest_discover_tests(flyshift-test-hil
  TEST_PREFIX "hil."
  TEST_FILTER "-RealTime*"
  PROPERTIES TIMEOUT 540)
set_property(DIRECTORY PROPERTY LABELS vcan hil)
