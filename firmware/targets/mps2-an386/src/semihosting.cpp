#include "flyshift/mps2/semihosting.hpp"

#include <array>

namespace flyshift::mps2::semihosting {

namespace {
// The reason code of a normal end (the specification's ADP_Stopped_ApplicationExit).
constexpr std::uint32_t kApplicationExit = 0x20026U;

std::uint32_t address_of(const void* pointer) {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(pointer));
}
}  // namespace

std::int32_t call(Operation operation, const void* arguments) {
  return call_with_word(operation, address_of(arguments));
}

std::int32_t call_with_word(Operation operation, std::uint32_t word) {
  // The host reads and writes the argument block and the memory it points at: the "memory"
  // clobber keeps the compiler from caching any of it across the breakpoint.
  std::int32_t result = 0;
  asm volatile(
      "mov r0, %1\n\t"
      "mov r1, %2\n\t"
      "bkpt 0xAB\n\t"
      "mov %0, r0"
      : "=r"(result)
      : "r"(static_cast<std::uint32_t>(operation)), "r"(word)
      : "r0", "r1", "memory");
  return result;
}

File open(const char* path, OpenMode mode) {
  std::size_t length = 0;
  while (path[length] != '\0')
    ++length;
  const std::array<std::uint32_t, 3> arguments = {
      address_of(path), static_cast<std::uint32_t>(mode), static_cast<std::uint32_t>(length)};
  return File{call(Operation::sys_open, arguments.data())};
}

void close(File file) {
  const std::array<std::uint32_t, 1> arguments = {static_cast<std::uint32_t>(file.handle)};
  static_cast<void>(call(Operation::sys_close, arguments.data()));
}

std::int32_t read(File file, std::span<std::uint8_t> buffer) {
  const std::array<std::uint32_t, 3> arguments = {static_cast<std::uint32_t>(file.handle),
                                                  address_of(buffer.data()),
                                                  static_cast<std::uint32_t>(buffer.size())};
  // SYS_READ answers with the number of bytes NOT read.
  const std::int32_t not_read = call(Operation::sys_read, arguments.data());
  if (not_read < 0 || static_cast<std::size_t>(not_read) > buffer.size()) return -1;
  return static_cast<std::int32_t>(buffer.size() - static_cast<std::size_t>(not_read));
}

bool write(File file, std::span<const std::uint8_t> bytes) {
  const std::array<std::uint32_t, 3> arguments = {static_cast<std::uint32_t>(file.handle),
                                                  address_of(bytes.data()),
                                                  static_cast<std::uint32_t>(bytes.size())};
  // SYS_WRITE answers with the number of bytes NOT written.
  return call(Operation::sys_write, arguments.data()) == 0;
}

void print(const char* text) {
  static_cast<void>(call(Operation::sys_write0, text));
}

std::int32_t command_line(std::span<char> buffer) {
  if (buffer.empty()) return -1;
  std::array<std::uint32_t, 2> arguments = {address_of(buffer.data()),
                                            static_cast<std::uint32_t>(buffer.size())};
  if (call(Operation::sys_get_cmdline, arguments.data()) != 0) return -1;
  // On return the second word holds the length, without the terminating NUL.
  return arguments[1] < buffer.size() ? static_cast<std::int32_t>(arguments[1]) : -1;
}

void exit(std::uint32_t status) {
  const std::array<std::uint32_t, 2> arguments = {kApplicationExit, status};
  static_cast<void>(call(Operation::sys_exit_extended, arguments.data()));
  // A host without the extension ignores it: the plain SYS_EXIT (its reason code in r1
  // itself, on 32-bit targets) cannot carry a status.
  static_cast<void>(call_with_word(Operation::sys_exit, kApplicationExit));
  for (;;) {
  }
}

}  // namespace flyshift::mps2::semihosting
