# Cortex-M4F images for the mps2-an386 board (QEMU: qemu-system-arm -M mps2-an386), built by
# a cross build (the cortex-m4f preset, or the host build's cortex-m4f sub-build):
#   flyshift-tcu-mps2-an386.elf/.bin/.hex  the firmware: Tcu<float> at 1 kHz on the board's
#                                          CAN port (ld/firmware.ld: 64 KiB flash, 16 KiB RAM)
#   flyshift-pil-mps2-an386.elf/.bin/.hex  the PIL image: the same TCU over an input vector,
#                                          by semihosting (ld/pil.ld)
# Each link prints a size report (text, data, bss, flash and RAM against the budget) and
# writes it next to the image as IMAGE.size.txt.
#
# In a host build only the PIL file format is defined here (flyshift::pil_format, header
# only), for the host side of PIL (tests/pil).
add_library(flyshift_pil_format INTERFACE)
target_include_directories(flyshift_pil_format INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_pil_format INTERFACE flyshift::firmware flyshift::hal)
add_library(flyshift::pil_format ALIAS flyshift_pil_format)

if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "arm")
  return()
endif()

# Startup and the no-heap definitions as objects, not a library: their strong definitions
# (operator new, _sbrk) must win over the C and C++ libraries' whether or not anything in
# the image refers to them first.
add_library(flyshift_mps2_board OBJECT src/startup.cpp src/no_heap.cpp)
target_include_directories(flyshift_mps2_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(flyshift_mps2_board PRIVATE flyshift::firmware_flags flyshift::warnings)

set(flyshift_mps2_ld_dir ${CMAKE_CURRENT_SOURCE_DIR}/ld)

# flyshift_mps2_image(NAME LINKER_SCRIPT FLASH_BUDGET RAM_BUDGET SOURCES...)
function(flyshift_mps2_image name linker_script flash_budget ram_budget)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:flyshift_mps2_board>)
  set_target_properties(${name} PROPERTIES SUFFIX .elf)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(${name} PRIVATE flyshift::firmware flyshift::hal flyshift::firmware_flags
                                        flyshift::warnings)
  target_link_options(${name} PRIVATE -nostartfiles -L${flyshift_mps2_ld_dir}
                      -T${flyshift_mps2_ld_dir}/${linker_script}
                      -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map)
  set_property(TARGET ${name} APPEND PROPERTY LINK_DEPENDS
               ${flyshift_mps2_ld_dir}/${linker_script} ${flyshift_mps2_ld_dir}/sections.ld)
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:${name}> $<TARGET_FILE_DIR:${name}>/${name}.bin
    COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:${name}> $<TARGET_FILE_DIR:${name}>/${name}.hex
    COMMAND ${CMAKE_COMMAND} -DSIZE_TOOL=${CMAKE_SIZE} -DIMAGE=$<TARGET_FILE:${name}>
            -DFLASH_BUDGET=${flash_budget} -DRAM_BUDGET=${ram_budget}
            -DREPORT=$<TARGET_FILE_DIR:${name}>/${name}.size.txt
            -P ${PROJECT_SOURCE_DIR}/cmake/FlyshiftSizeReport.cmake
    VERBATIM)
endfunction()

flyshift_mps2_image(flyshift-tcu-mps2-an386 firmware.ld 65536 16384
  src/firmware_main.cpp src/slcan_uart_bus.cpp)
flyshift_mps2_image(flyshift-pil-mps2-an386 pil.ld 4194304 4194304
  src/pil_main.cpp src/semihosting.cpp)
target_link_libraries(flyshift-pil-mps2-an386 PRIVATE flyshift::pil_format)

# Images that allocate, built only on request by the no-heap test (tests/pil): each must fail
# to link, naming the cause.
foreach(allocation IN ITEMS new malloc)
  string(TOUPPER ${allocation} upper)
  add_executable(flyshift-no-heap-probe-${allocation} EXCLUDE_FROM_ALL probes/allocation_probe.cpp
                 $<TARGET_OBJECTS:flyshift_mps2_board>)
  set_target_properties(flyshift-no-heap-probe-${allocation} PROPERTIES SUFFIX .elf)
  target_compile_definitions(flyshift-no-heap-probe-${allocation} PRIVATE FLYSHIFT_PROBE_${upper})
  target_include_directories(flyshift-no-heap-probe-${allocation} PRIVATE
                             ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_options(flyshift-no-heap-probe-${allocation} PRIVATE -nostartfiles
                      -L${flyshift_mps2_ld_dir} -T${flyshift_mps2_ld_dir}/firmware.ld)
endforeach()
