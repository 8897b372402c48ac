// The vcan tests' view of flyshift-tcu: the program started with arguments, its output
// read line by line, and the plant's end of the bus.
#pragma once

#include <poll.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "child_process.hpp"
#include "flyshift/can/flyshift_hil.hpp"
#include "flyshift/hal/socketcan_bus.hpp"

namespace flyshift::tcu_test {

// flyshift-tcu with `arguments`, its output collected. wait_ready() reads up to the ready
// line; finish() the rest, then the exit status.
class TcuProcess {
 public:
  explicit TcuProcess(const std::vector<std::string>& arguments)
      : child_(with_program(arguments)) {}

  [[nodiscard]] bool wait_ready() {
    std::string line;
    while (child_.read_line(line, 30'000)) {
      output_ += line + '\n';
      if (line.starts_with("flyshift-tcu: ready")) return true;
    }
    return false;
  }
  // Asks the TCU to stop (SIGTERM).
  void stop() const { child_.kill(); }
  [[nodiscard]] int finish() {
    std::string line;
    while (child_.read_line(line, 60'000))
      output_ += line + '\n';
    return child_.wait();
  }
  [[nodiscard]] const std::string& output() const { return output_; }

 private:
  // Built front to back: inserting at begin() made GCC 12 -O3 report a null dereference
  // inside std::string's move (a false positive, but -Werror).
  static std::vector<std::string> with_program(const std::vector<std::string>& arguments) {
    std::vector<std::string> all;
    all.reserve(arguments.size() + 1);
    all.emplace_back(FLYSHIFT_TCU_EXE);
    for (const std::string& argument : arguments)
      all.push_back(argument);
    return all;
  }
  vcan_test::ChildProcess child_;
  std::string output_;
};

// The next frame within `timeout_ms`, error frames skipped; false on timeout.
inline bool receive_within(hal::SocketCanBus& bus, hal::CanFrame& frame, int timeout_ms) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  for (;;) {
    const hal::ReceiveStatus status = bus.receive(frame);
    if (status == hal::ReceiveStatus::kReceived && !frame.is_error()) return true;
    if (status == hal::ReceiveStatus::kIoError) return false;
    if (status == hal::ReceiveStatus::kReceived) continue;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    pollfd readable{bus.native_handle(), POLLIN, 0};
    static_cast<void>(::poll(&readable, 1, static_cast<int>(left.count())));
  }
}

inline hal::CanFrame tick_frame(std::uint32_t k, std::uint16_t period_us = 1000) {
  hal::CanFrame frame{};
  frame.id = can::hil::HIL_Tick::kFrameId;
  frame.length = static_cast<std::uint8_t>(can::hil::HIL_Tick::kLengthBytes);
  can::hil::HIL_Tick::Physical<double> tick{};
  tick.HilStepCounter = k;
  tick.HilStepPeriod_us = period_us;
  static_cast<void>(can::hil::HIL_Tick::pack(tick, frame.payload()));
  return frame;
}

inline bool same_frame(const hal::CanFrame& a, const hal::CanFrame& b) {
  if (a.id != b.id || a.flags != b.flags || a.length != b.length) return false;
  for (std::size_t i = 0; i < a.length; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

}  // namespace flyshift::tcu_test
