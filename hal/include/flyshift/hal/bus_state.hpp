// BusState and BusStateTracker: the controller's error state as error frames report it.
// Shared by every backend so that SocketCAN, MemoryBus and target drivers decode error
// frames the same way. Firmware-clean.
#pragma once

#include <cstdint>

#include "flyshift/hal/can_frame.hpp"

namespace flyshift::hal {

enum class BusState : std::uint8_t {
  kErrorActive,   // normal operation (error counters < 96)
  kErrorWarning,  // an error counter reached the warning level (>= 96)
  kErrorPassive,  // an error counter reached 128: the node may no longer send active errors
  kBusOff,        // transmit error counter beyond 255: the node is off the bus
  kRestarted,     // the controller restarted after bus-off; active again once it reports so
};

[[nodiscard]] constexpr const char* to_string(BusState state) {
  switch (state) {
    case BusState::kErrorActive:
      return "error-active";
    case BusState::kErrorWarning:
      return "error-warning";
    case BusState::kErrorPassive:
      return "error-passive";
    case BusState::kBusOff:
      return "bus-off";
    case BusState::kRestarted:
      return "restarted";
  }
  return "unknown";
}

class BusStateTracker {
 public:
  // Updates the state from one error frame (frames without kError are ignored). The
  // order of the checks matters: bus-off outranks a restart reported in the same frame,
  // a restart outranks controller details, passive outranks warning.
  constexpr void apply(const CanFrame& frame) {
    if (!frame.is_error()) {
      return;
    }
    ++error_frames_;
    const std::uint32_t error_class = frame.id;
    if ((error_class & can_error::kCounters) != 0U) {
      tx_error_count_ = frame.data[6];
      rx_error_count_ = frame.data[7];
    }
    if ((error_class & can_error::kController) != 0U) {
      const std::uint8_t detail = frame.data[1];
      if ((detail & (can_error::kCtrlRxOverflow | can_error::kCtrlTxOverflow)) != 0U) {
        ++controller_overruns_;
      }
      if ((detail & (can_error::kCtrlRxPassive | can_error::kCtrlTxPassive)) != 0U) {
        state_ = BusState::kErrorPassive;
      } else if ((detail & (can_error::kCtrlRxWarning | can_error::kCtrlTxWarning)) != 0U) {
        state_ = BusState::kErrorWarning;
      } else if ((detail & can_error::kCtrlActive) != 0U) {
        state_ = BusState::kErrorActive;
      }
    }
    if ((error_class & can_error::kRestarted) != 0U) {
      state_ = BusState::kRestarted;
      ++restarts_;
    }
    if ((error_class & can_error::kBusOff) != 0U) {
      if (state_ != BusState::kBusOff) {
        ++bus_off_events_;
      }
      state_ = BusState::kBusOff;
    }
  }

  [[nodiscard]] constexpr BusState state() const { return state_; }
  [[nodiscard]] constexpr std::uint64_t error_frames() const { return error_frames_; }
  [[nodiscard]] constexpr std::uint64_t controller_overruns() const { return controller_overruns_; }
  [[nodiscard]] constexpr std::uint64_t bus_off_events() const { return bus_off_events_; }
  [[nodiscard]] constexpr std::uint64_t restarts() const { return restarts_; }
  // Last error counters an error frame with can_error::kCounters reported.
  [[nodiscard]] constexpr std::uint8_t tx_error_count() const { return tx_error_count_; }
  [[nodiscard]] constexpr std::uint8_t rx_error_count() const { return rx_error_count_; }

 private:
  BusState state_ = BusState::kErrorActive;
  std::uint64_t error_frames_ = 0;
  std::uint64_t controller_overruns_ = 0;
  std::uint64_t bus_off_events_ = 0;
  std::uint64_t restarts_ = 0;
  std::uint8_t tx_error_count_ = 0;
  std::uint8_t rx_error_count_ = 0;
};

}  // namespace flyshift::hal
