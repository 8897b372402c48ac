// python-can as the reference of the log benchmarks: its CanutilsLogReader's read loop
// timed on a file by python_can_read.py (Debian's python3-can under /usr/bin/python3), and
// the wall time of a whole command.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdlib>
#include <fstream>
#include <string>

namespace flyshift::bench {

// Wall time of `command` run by the shell, s; -1 when it fails.
inline double seconds_of(const std::string& command) {
  const auto start = std::chrono::steady_clock::now();
  const int status = std::system(command.c_str());  // NOLINT(cert-env33-c): a benchmark driver
  const auto stop = std::chrono::steady_clock::now();
  if (status != 0) return -1.0;
  return std::chrono::duration<double>(stop - start).count();
}

struct PythonCanRead {
  std::size_t frames = 0;
  double loop_s = -1.0;  // the read loop only, without interpreter start-up; -1: failed
};

// python-can's CanutilsLogReader over `log`; its result goes to LOG.python-can.txt.
inline PythonCanRead python_can_read(const std::string& log) {
  const std::string out = log + ".python-can.txt";
  const std::string command = std::string(FLYSHIFT_PYTHON) + " " + FLYSHIFT_PYTHON_CAN_READER +
                              " " + log + " > " + out + " 2>/dev/null";
  PythonCanRead result;
  if (seconds_of(command) <= 0.0) return result;
  if (std::ifstream file(out); file) file >> result.frames >> result.loop_s;
  return result;
}

}  // namespace flyshift::bench
