# flyshift-bench-pil: instructions per TCU step on the Cortex-M4F under QEMU -icount
# (bench_pil.cpp says how they are counted). Needs the cortex-m4f sub-build and QEMU, as the
# PIL tests do.
if(NOT TARGET flyshift::pil_host)
  return()
endif()
add_executable(flyshift-bench-pil bench_pil.cpp)
target_link_libraries(flyshift-bench-pil PRIVATE flyshift::pil_host flyshift::warnings)
target_compile_definitions(flyshift-bench-pil PRIVATE ${FLYSHIFT_PIL_DEFINITIONS}
                           FLYSHIFT_PIL_BENCH_DIR="${CMAKE_BINARY_DIR}/tests/bench")
add_dependencies(flyshift-bench-pil flyshift_cortex_m4f)
set_target_properties(flyshift-bench-pil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bench)
