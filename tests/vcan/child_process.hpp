// ChildProcess: an external tool (candump, cansend, python-can) run with its stdout read
// line by line, for the interoperability tests.
#pragma once

#include <sys/types.h>

#include <string>
#include <vector>

namespace flyshift::vcan_test {

class ChildProcess {
 public:
  // Starts `argv` (argv[0] searched in PATH) with stdout (and stderr) on a pipe.
  explicit ChildProcess(const std::vector<std::string>& argv);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ChildProcess(ChildProcess&&) = delete;
  ChildProcess& operator=(ChildProcess&&) = delete;
  ~ChildProcess();  // kills and reaps the child if it still runs

  [[nodiscard]] bool started() const { return pid_ > 0; }
  // Next output line without '\n'; false at end of output or after `give_up_ms` without a
  // line (a liveness bound so that a broken peer fails the test instead of hanging it).
  [[nodiscard]] bool read_line(std::string& line, int give_up_ms = 20'000);
  // Exit status (the code, or 128 + signal); waits for the child to end.
  [[nodiscard]] int wait();
  void kill() const;

 private:
  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string pending_;
  int status_ = -1;
};

// Runs `argv` to completion; returns its exit status and appends its output to `output`.
[[nodiscard]] int run_command(const std::vector<std::string>& argv, std::string& output);

}  // namespace flyshift::vcan_test
