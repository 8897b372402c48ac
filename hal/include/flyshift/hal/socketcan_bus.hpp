// SocketCanBus: CanBus on a Linux SocketCAN interface (vcan in tests, can0 in a car), one
// PF_CAN raw socket bound to one interface. The header names no Linux type, so code that
// only holds a CanBus& stays OS-free; the implementation is Linux-only.
//
// Behaviour beyond the CanBus contract:
// - Own frames are not received (CAN_RAW_RECV_OWN_MSGS off); other sockets on the same
//   interface still see them (the kernel's CAN_RAW_LOOPBACK default stays on).
// - CAN FD is used when the interface MTU is CANFD_MTU and options.enable_fd is set.
// - Every error class is subscribed (CAN_RAW_ERR_FILTER = CAN_ERR_MASK); error frames
//   update state() and are handed out by receive().
// - Timestamps are the kernel's receive timestamps (SO_TIMESTAMPNS), which SocketCAN takes
//   from CLOCK_REALTIME: wall-clock nanoseconds since 1970, comparable with candump logs,
//   not with HostClock. They never go back unless the wall clock is set back.
// - rx_dropped is the kernel's per-socket drop count (SO_RXQ_OVFL): frames that arrived
//   while the receive buffer was full.
// - Send retry policy: when the kernel cannot take a frame (ENOBUFS from a full device
//   queue, or EAGAIN from a full socket send buffer), send() waits up to
//   options.retry_wait_ns for the socket to become writable and tries again, at most
//   options.max_send_retries times, so one send() blocks at most
//   max_send_retries * retry_wait_ns. Each retry counts in tx_retries; a frame still refused
//   returns kTxBufferFull and counts in tx_dropped.
// - The interface going down (ip link set down, a USB adapter pulled): the kernel leaves one
//   pending ENETDOWN that the next receive() reports as kIoError ("Network is down");
//   send() returns kBusOff while the link is down. The socket stays bound and works again
//   once the link is up; nothing needs reopening.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "flyshift/hal/bus_state.hpp"
#include "flyshift/hal/can_bus.hpp"
#include "flyshift/hal/can_filter.hpp"
#include "flyshift/hal/can_frame.hpp"

namespace flyshift::hal {

struct SocketCanOptions {
  bool enable_fd = true;                 // CAN_RAW_FD_FRAMES when the MTU allows
  bool receive_own_messages = false;     // CAN_RAW_RECV_OWN_MSGS
  int max_send_retries = 3;              // see the retry policy above
  std::int64_t retry_wait_ns = 200'000;  // per retry
  int receive_buffer_bytes = 0;          // SO_RCVBUF; 0 keeps the kernel default
};

enum class [[nodiscard]] OpenStatus : std::uint8_t{
    kOk,
    kBadInterfaceName,  // empty or longer than IFNAMSIZ - 1
    kNoCanSupport,      // socket(PF_CAN) refused: kernel without can / can-raw
    kNoSuchInterface,
    kNotCanInterface,  // exists but is not ARPHRD_CAN
    kInterfaceDown,    // exists but is not up (ip link set up ...)
    kSystemError,      // a socket call failed; last_error() says which and why
};

class SocketCanBus final : public CanBus {
 public:
  SocketCanBus() = default;
  SocketCanBus(const SocketCanBus&) = delete;
  SocketCanBus& operator=(const SocketCanBus&) = delete;
  SocketCanBus(SocketCanBus&&) = delete;
  SocketCanBus& operator=(SocketCanBus&&) = delete;
  ~SocketCanBus() override;

  // Opens a raw socket on `interface`. On failure last_error() names the interface and the
  // reason, e.g. "vcan0: no such CAN interface (create it: ip link add dev vcan0 type vcan)".
  OpenStatus open(std::string_view interface, const SocketCanOptions& options = {});
  void close();
  [[nodiscard]] bool is_open() const { return fd_ >= 0; }

  SendStatus send(const CanFrame& frame) override;
  ReceiveStatus receive(CanFrame& frame) override;
  FilterStatus set_filters(std::span<const CanFilter> filters) override;
  [[nodiscard]] BusState state() const override { return tracker_.state(); }
  [[nodiscard]] BusCounters counters() const override;
  [[nodiscard]] bool supports_fd() const override { return fd_enabled_; }

  // The socket, for poll/epoll (readable: a frame or an error frame is waiting).
  [[nodiscard]] int native_handle() const { return fd_; }
  [[nodiscard]] const std::string& interface_name() const { return interface_; }
  // What the last failed call went wrong on, with the interface name.
  [[nodiscard]] const std::string& last_error() const { return last_error_; }

 private:
  void set_error(std::string_view what, int error_number);

  int fd_ = -1;
  bool fd_enabled_ = false;
  SocketCanOptions options_;
  std::string interface_;
  std::string last_error_;
  BusStateTracker tracker_;
  BusCounters counters_;
  std::uint32_t kernel_drop_count_ = 0;  // last SO_RXQ_OVFL value seen
};

}  // namespace flyshift::hal
