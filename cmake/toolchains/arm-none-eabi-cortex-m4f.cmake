# Cross toolchain: Cortex-M4F (ARMv7E-M with the single-precision FPU) on Debian's
# gcc-arm-none-eabi with newlib (libnewlib-arm-none-eabi, libstdc++-arm-none-eabi-newlib).
# Used by the `cortex-m4f` configure preset and by the host build's cross sub-build.
#
# The flags that define the target live here, so every object of a cross build is compiled
# for the same core and float ABI (mixing float ABIs does not link):
#   -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard   the core and its FPU
#   -ffunction-sections -fdata-sections + --gc-sections       unused code and data leave
#   -ffp-contract=off   no fused multiply-add: the host (x86-64 SSE, no FMA by default)
#                       and the target round every operation alike, so PIL compares bits
#   -fno-exceptions -fno-rtti   the firmware rules hold for everything linked into an image
#   -fno-math-errno   sqrt becomes the FPU's vsqrt and sets no errno (which would link
#                     newlib's 1 KiB reentrancy structure into RAM); results are the same
#   -Wno-psabi   silences GCC's note that std::span is passed differently than by GCC < 7.1:
#                every object of an image is compiled by this one compiler
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy CACHE FILEPATH "objcopy for the target")
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size for the target")

# No operating system to run a test executable on: try_compile builds a static library.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(flyshift_m4f_flags "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard")
set(flyshift_m4f_code "-ffunction-sections -fdata-sections -ffp-contract=off -fno-math-errno -Wno-psabi")
set(CMAKE_C_FLAGS_INIT "${flyshift_m4f_flags} ${flyshift_m4f_code}")
set(CMAKE_CXX_FLAGS_INIT
    "${flyshift_m4f_flags} ${flyshift_m4f_code} -fno-exceptions -fno-rtti -fno-threadsafe-statics")
set(CMAKE_ASM_FLAGS_INIT "${flyshift_m4f_flags}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${flyshift_m4f_flags} -Wl,--gc-sections")

# Libraries and headers for the target come from the toolchain's own sysroot; programs run
# on the host. Packages may come from the host: the only one the cross build uses is Eigen,
# which is header-only and the same for every architecture.
set(CMAKE_FIND_ROOT_PATH /usr/lib/arm-none-eabi)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
