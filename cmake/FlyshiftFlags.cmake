# Compile flags shared by every project target, as INTERFACE libraries so that host and
# (later) cross builds take the same set. Third-party headers come in as SYSTEM includes
# through their imported targets, so -Werror applies to project code only.

add_library(flyshift_warnings INTERFACE)
target_compile_options(flyshift_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Werror -Wshadow -Wdouble-promotion -Wimplicit-fallthrough
  -Wconversion -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wnull-dereference)
add_library(flyshift::warnings ALIAS flyshift_warnings)

# Firmware rules (DESIGN.md §2): no exceptions, no RTTI, no thread-safe statics. No
# floating-point contraction either: a fused multiply-add rounds once where the source rounds
# twice, so host and target (PIL, issue 7) give the same bits only when neither fuses.
add_library(flyshift_firmware_flags INTERFACE)
target_compile_options(flyshift_firmware_flags INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti -fno-threadsafe-statics -ffp-contract=off>)
target_link_libraries(flyshift_firmware_flags INTERFACE flyshift_warnings)
add_library(flyshift::firmware_flags ALIAS flyshift_firmware_flags)

if(FLYSHIFT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(FLYSHIFT_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# gcov instrumentation (the coverage preset): every project target, the firmware library
# (under flyshift::firmware_flags: --coverage needs neither exceptions nor RTTI) and the tests
# alike, so that the firmware's headers count where the tests instantiate them too.
if(FLYSHIFT_COVERAGE)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    message(FATAL_ERROR "FLYSHIFT_COVERAGE needs GCC (gcov and gcovr), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  add_compile_options(--coverage)
  add_link_options(--coverage)
endif()
