#include "tick_node.hpp"

#include <poll.h>

#include <array>

#include "flyshift/can/flyshift_hil.hpp"

namespace flyshift::hil_test {

TickNode::TickNode(const std::string& interface, OnTick on_tick) : on_tick_(std::move(on_tick)) {
  if (bus_.open(interface) != hal::OpenStatus::kOk) {
    error_ = bus_.last_error();
    return;
  }
  const std::array<hal::CanFilter, 1> ticks{hal::CanFilter::exact(can::hil::HIL_Tick::kFrameId)};
  if (bus_.set_filters(ticks) != hal::FilterStatus::kOk) {
    error_ = bus_.last_error();
    return;
  }
  thread_ = std::thread([this] { listen(); });
}

TickNode::~TickNode() {
  stop();
}

void TickNode::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void TickNode::listen() {
  hal::CanFrame frame{};
  std::array<std::uint32_t, 4096> steps{};
  while (!stop_) {
    pollfd readable{bus_.native_handle(), POLLIN, 0};
    if (::poll(&readable, 1, 20) <= 0) continue;
    // Every tick that has arrived, then each acted on knowing how many follow it.
    std::size_t count = 0;
    while (count < steps.size() && bus_.receive(frame) == hal::ReceiveStatus::kReceived) {
      if (frame.is_error() || frame.id != can::hil::HIL_Tick::kFrameId) continue;
      can::hil::HIL_Tick::Raw tick{};
      if (!can::hil::HIL_Tick::unpack(frame.payload(), tick).frame_done()) continue;
      steps[count++] = tick.HilStepCounter;
    }
    for (std::size_t k = 0; k < count; ++k) {
      ++ticks_;
      on_tick_(steps[k], count - 1 - k, bus_);
    }
  }
}

}  // namespace flyshift::hil_test
