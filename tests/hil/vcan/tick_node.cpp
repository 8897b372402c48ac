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
  while (!stop_) {
    pollfd readable{bus_.native_handle(), POLLIN, 0};
    if (::poll(&readable, 1, 20) <= 0) continue;
    while (bus_.receive(frame) == hal::ReceiveStatus::kReceived) {
      if (frame.is_error() || frame.id != can::hil::HIL_Tick::kFrameId) continue;
      can::hil::HIL_Tick::Raw tick{};
      if (!can::hil::HIL_Tick::unpack(frame.payload(), tick).frame_done()) continue;
      ++ticks_;
      on_tick_(tick.HilStepCounter, bus_);
    }
  }
}

}  // namespace flyshift::hil_test
