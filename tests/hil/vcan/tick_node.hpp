// A node of its own on the HIL bus that acts at the plant's lockstep ticks: a thread with
// its own socket (hal::SocketCanBus, receiving HIL_Tick only) that calls
// on_tick(k, queued, bus) for every HIL_Tick(k), in order, until stopped. What it sends after tick
// k reaches the TCU in step k + 1 (or k, had the TCU not read the tick yet: both sockets see one
// order). The fault matrix's babbling node and the injector of the TCU controller's error frames
// (vcan has no controller: any raw socket may write an error frame, and vcan hands it to
// every socket that subscribed error frames, flyshift-tcu's and flyshift-plant's).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>

#include "flyshift/hal/socketcan_bus.hpp"

namespace flyshift::hil_test {

class TickNode {
 public:
  // `queued`: how many later ticks had already arrived when this one is acted on (0 when
  // the node keeps up). A node that stands for bus traffic skips the ticks it is late for:
  // sending them all at once would put more frames between two steps than a real bus
  // carries in that time.
  using OnTick =
      std::function<void(std::uint32_t step, std::size_t queued, hal::SocketCanBus& bus)>;

  // Opens `interface` and starts listening (error() says why it could not).
  TickNode(const std::string& interface, OnTick on_tick);
  TickNode(const TickNode&) = delete;
  TickNode& operator=(const TickNode&) = delete;
  TickNode(TickNode&&) = delete;
  TickNode& operator=(TickNode&&) = delete;
  ~TickNode();

  [[nodiscard]] const std::string& error() const { return error_; }
  // Ends the thread (after the tick it is acting on); then ticks() is final.
  void stop();
  [[nodiscard]] std::uint64_t ticks() const { return ticks_.load(); }

 private:
  void listen();

  OnTick on_tick_;
  hal::SocketCanBus bus_;
  std::string error_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> ticks_{0};
  std::thread thread_;
};

}  // namespace flyshift::hil_test
