// ARM semihosting (the "Semihosting for AArch32 and AArch64" specification): the target asks
// the debugger, or QEMU with -semihosting-config enable=on, to do I/O on the host. On
// M-profile the request is `bkpt 0xAB` with the operation number in r0 and a pointer to its
// argument block in r1; the result comes back in r0.
//
// Only for test images (PIL) and bring-up: on a board without a debugger attached, a
// semihosting request is a breakpoint the core cannot take, so the hard fault handler runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace flyshift::mps2::semihosting {

// Operation numbers (the specification's names).
enum class Operation : std::uint32_t {
  sys_open = 0x01,
  sys_close = 0x02,
  sys_write0 = 0x04,
  sys_write = 0x05,
  sys_read = 0x06,
  sys_get_cmdline = 0x15,
  sys_exit = 0x18,
  sys_exit_extended = 0x20,
};

// SYS_OPEN modes are the fopen() strings in this order.
enum class OpenMode : std::uint32_t {
  read_binary = 1,   // "rb"
  write_binary = 5,  // "wb": created, or truncated
};

// A host file handle; negative when SYS_OPEN failed.
struct File {
  std::int32_t handle = -1;
  [[nodiscard]] bool valid() const { return handle >= 0; }
};

// The raw request: r1 points at the argument block, or (call_with_word) is the argument.
std::int32_t call(Operation operation, const void* arguments);
std::int32_t call_with_word(Operation operation, std::uint32_t word);

// Opens `path` (NUL-terminated) on the host.
[[nodiscard]] File open(const char* path, OpenMode mode);
void close(File file);
// Reads up to `buffer.size()` bytes; returns how many were read (0 at end of file, -1 on an
// error: the specification cannot tell the two apart past the first byte, so a short read
// is a short read).
[[nodiscard]] std::int32_t read(File file, std::span<std::uint8_t> buffer);
// Writes every byte; false when the host wrote fewer.
[[nodiscard]] bool write(File file, std::span<const std::uint8_t> bytes);
// Text on the host's debug console (QEMU: its standard error... or output, by -nographic).
void print(const char* text);
// The command line the host passed (QEMU: -semihosting-config arg=...,arg=...), the words
// separated by spaces, NUL-terminated in `buffer`. Returns its length, or -1.
[[nodiscard]] std::int32_t command_line(std::span<char> buffer);
// Ends the program with an exit status (SYS_EXIT_EXTENDED); never returns.
[[noreturn]] void exit(std::uint32_t status);

}  // namespace flyshift::mps2::semihosting
