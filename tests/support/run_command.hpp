// Runs a program as a user would from a shell and collects what it says: the command-line
// tests of every tool (flyshift-sim, flyshift-tcu, ...) share this one helper.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace flyshift::test_support {

struct CommandResult {
  int exit_code = -1;  // -1: not started, or killed by a signal (a crash)
  std::string output;  // stdout and stderr
};

// `program arguments 2>&1` through the shell.
inline CommandResult run_command(const std::string& program, const std::string& arguments) {
  const std::string command = program + " " + arguments + " 2>&1";
  CommandResult result;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), pipe) != nullptr)
    result.output += buffer.data();
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace flyshift::test_support
