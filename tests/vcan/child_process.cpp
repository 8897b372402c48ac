#include "child_process.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>

namespace flyshift::vcan_test {

ChildProcess::ChildProcess(const std::vector<std::string>& argv) {
  std::array<int, 2> pipe_fds{-1, -1};
  if (::pipe2(pipe_fds.data(), O_CLOEXEC) != 0) {
    return;
  }
  // execvp wants mutable strings: copies, made before fork.
  std::vector<std::vector<char>> storage;
  storage.reserve(argv.size());
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& arg : argv) {
    storage.emplace_back(arg.c_str(), arg.c_str() + arg.size() + 1);
    args.push_back(storage.back().data());
  }
  args.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    ::dup2(pipe_fds[1], STDERR_FILENO);
    ::execvp(args[0], args.data());
    std::perror(args[0]);
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  if (pid < 0) {
    ::close(pipe_fds[0]);
    return;
  }
  pid_ = pid;
  stdout_fd_ = pipe_fds[0];
}

ChildProcess::~ChildProcess() {
  if (pid_ > 0 && status_ < 0) {
    kill();
    (void)wait();
  }
  if (stdout_fd_ >= 0) {
    ::close(stdout_fd_);
  }
}

bool ChildProcess::read_line(std::string& line, int give_up_ms) {
  for (;;) {
    const std::size_t newline = pending_.find('\n');
    if (newline != std::string::npos) {
      line = pending_.substr(0, newline);
      pending_.erase(0, newline + 1);
      return true;
    }
    if (stdout_fd_ < 0) {
      return false;
    }
    pollfd readable{stdout_fd_, POLLIN, 0};
    const int ready = ::poll(&readable, 1, give_up_ms);
    if (ready < 0 && errno == EINTR) {
      continue;
    }
    if (ready <= 0) {
      return false;
    }
    std::array<char, 4096> chunk{};
    const ssize_t got = ::read(stdout_fd_, chunk.data(), chunk.size());
    if (got <= 0) {
      if (!pending_.empty()) {
        line = pending_;
        pending_.clear();
        return true;
      }
      return false;
    }
    pending_.append(chunk.data(), static_cast<std::size_t>(got));
  }
}

int ChildProcess::wait() {
  if (pid_ <= 0) {
    return -1;
  }
  if (status_ >= 0) {
    return status_;
  }
  int raw = 0;
  while (::waitpid(pid_, &raw, 0) < 0 && errno == EINTR) {
  }
  status_ = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  return status_;
}

void ChildProcess::kill() const {
  if (pid_ > 0 && status_ < 0) {
    ::kill(pid_, SIGTERM);
  }
}

int run_command(const std::vector<std::string>& argv, std::string& output) {
  ChildProcess child(argv);
  if (!child.started()) {
    return -1;
  }
  std::string line;
  while (child.read_line(line, 60'000)) {
    output += line;
    output += '\n';
  }
  return child.wait();
}

}  // namespace flyshift::vcan_test
