// CanBus: the one interface the firmware and the tools use to talk CAN, whatever is behind
// it (SocketCAN on Linux, MemoryBus in tests and SIL, a controller driver on a target).
//
// Contract, the same for every backend:
// - send() and receive() never block. send() either queues the frame for transmission or
//   says why not; a frame that could not be queued is counted (tx_dropped), never lost
//   silently. receive() hands out one frame or kEmpty.
// - A bus does not receive the frames it sent itself (no self-reception by default).
// - Receive filters work like SocketCAN's can_filter list: a data or remote frame is
//   received when it matches at least one filter; an empty list receives no data frames;
//   a new bus receives everything. Error frames bypass the filters (they carry no id).
// - Error frames are decoded into state() (BusStateTracker) and also handed out by
//   receive() with CanFlag::kError, so that loggers see them; code that only wants data
//   skips frames with is_error().
// - Frames dropped because a receive queue was full are counted in rx_dropped.
//
// Firmware-clean: no allocation, no exceptions, no RTTI, no OS header.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_filter.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::hal {

enum class [[nodiscard]] SendStatus : std::uint8_t{
    kSent,            // queued for transmission
    kTxBufferFull,    // transmit queue still full after the backend's retry policy; counted
    kInvalidFrame,    // CanFrame::check() failed; nothing sent
    kFdNotSupported,  // FD frame on a bus (or interface MTU) without CAN FD
    kBusOff,          // controller is bus-off or the interface is down
    kIoError,         // any other failure of the backend; details in its last_error()
};

enum class [[nodiscard]] ReceiveStatus : std::uint8_t{
    kReceived,  // `frame` holds the next frame
    kEmpty,     // nothing pending; `frame` unchanged
    kIoError,   // backend failure; details in its last_error()
};

enum class [[nodiscard]] FilterStatus : std::uint8_t{
    kOk,
    kTooManyFilters,  // more than kMaxCanFilters
    kIoError,
};

struct BusCounters {
  std::uint64_t rx_frames = 0;            // frames handed out by receive(), error frames too
  std::uint64_t tx_frames = 0;            // frames accepted by send()
  std::uint64_t rx_dropped = 0;           // frames lost because a receive queue was full
  std::uint64_t controller_overruns = 0;  // RX/TX overflows reported by the controller
  std::uint64_t tx_retries = 0;           // send attempts repeated because the queue was full
  std::uint64_t tx_dropped = 0;           // frames send() refused with kTxBufferFull
  std::uint64_t error_frames = 0;         // error frames seen
  std::uint64_t bus_off_events = 0;
  std::uint64_t restarts = 0;
};

class CanBus {
 public:
  CanBus(const CanBus&) = delete;
  CanBus& operator=(const CanBus&) = delete;
  CanBus(CanBus&&) = delete;
  CanBus& operator=(CanBus&&) = delete;
  virtual ~CanBus() = default;

  virtual SendStatus send(const CanFrame& frame) = 0;
  virtual ReceiveStatus receive(CanFrame& frame) = 0;
  // Replaces the filter list (see the contract above). At most kMaxCanFilters entries.
  virtual FilterStatus set_filters(std::span<const CanFilter> filters) = 0;
  [[nodiscard]] virtual BusState state() const = 0;
  [[nodiscard]] virtual BusCounters counters() const = 0;
  [[nodiscard]] virtual bool supports_fd() const = 0;

 protected:
  CanBus() = default;
};

}  // namespace flyshift::hal
