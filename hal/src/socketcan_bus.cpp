#include "flyshift/hal/socketcan_bus.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>

namespace flyshift::hal {
namespace {

// Our flags-free id and CanFlag bits <-> the kernel's can_id with EFF/RTR/ERR flag bits.
canid_t to_kernel_id(const CanFrame& frame) {
  if (frame.is_error()) {
    return (frame.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  }
  canid_t id =
      frame.is_extended() ? ((frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (frame.id & CAN_SFF_MASK);
  if (frame.is_rtr()) {
    id |= CAN_RTR_FLAG;
  }
  return id;
}

void from_kernel_id(canid_t kernel_id, CanFrame& frame) {
  frame.flags = 0;
  if ((kernel_id & CAN_ERR_FLAG) != 0U) {
    frame.set(CanFlag::kError);
    frame.id = kernel_id & CAN_ERR_MASK;
    return;
  }
  if ((kernel_id & CAN_EFF_FLAG) != 0U) {
    frame.set(CanFlag::kExtended);
    frame.id = kernel_id & CAN_EFF_MASK;
  } else {
    frame.id = kernel_id & CAN_SFF_MASK;
  }
  if ((kernel_id & CAN_RTR_FLAG) != 0U) {
    frame.set(CanFlag::kRtr);
  }
}

std::string errno_text(int error_number) {
  return std::strerror(error_number);
}

// A wait of `duration_ns` (negative taken as 0) as the timespec ppoll and nanosleep want.
timespec to_timespec(std::int64_t duration_ns) {
  const std::int64_t ns = std::max<std::int64_t>(duration_ns, 0);
  return timespec{static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
}

}  // namespace

SocketCanBus::~SocketCanBus() {
  close();
}

void SocketCanBus::close() {
  if (fd_ >= 0) {
    ::close(fd_);
  }
  fd_ = -1;
  fd_enabled_ = false;
}

void SocketCanBus::set_error(std::string_view what, int error_number) {
  last_error_ = interface_;
  last_error_ += ": ";
  last_error_ += what;
  if (error_number != 0) {
    last_error_ += " (";
    last_error_ += errno_text(error_number);
    last_error_ += ")";
  }
}

OpenStatus SocketCanBus::open(std::string_view interface, const SocketCanOptions& options) {
  close();
  interface_ = interface;
  options_ = options;
  tracker_ = BusStateTracker{};
  counters_ = BusCounters{};
  kernel_drop_count_ = 0;
  if (interface.empty() || interface.size() >= IFNAMSIZ) {
    set_error("bad interface name (empty or longer than 15 characters)", 0);
    return OpenStatus::kBadInterfaceName;
  }

  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int error_number = errno;
    if (error_number == EAFNOSUPPORT || error_number == EPROTONOSUPPORT) {
      set_error("this kernel has no SocketCAN raw support (modprobe can can-raw)", error_number);
      return OpenStatus::kNoCanSupport;
    }
    set_error("socket(PF_CAN, SOCK_RAW, CAN_RAW) failed", error_number);
    return OpenStatus::kSystemError;
  }
  fd_ = fd;

  ifreq request{};
  std::copy(interface.begin(), interface.end(), std::begin(request.ifr_name));
  if (::ioctl(fd_, SIOCGIFINDEX, &request) < 0) {
    const int error_number = errno;
    close();
    if (error_number == ENODEV) {
      set_error("no such CAN interface (for a virtual one: ip link add dev " + interface_ +
                    " type vcan && ip link set up " + interface_ + ")",
                0);
      return OpenStatus::kNoSuchInterface;
    }
    set_error("SIOCGIFINDEX failed", error_number);
    return OpenStatus::kSystemError;
  }
  const int interface_index = request.ifr_ifindex;

  if (::ioctl(fd_, SIOCGIFHWADDR, &request) == 0 && request.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    close();
    set_error("not a CAN interface", 0);
    return OpenStatus::kNotCanInterface;
  }
  if (::ioctl(fd_, SIOCGIFFLAGS, &request) < 0) {
    const int error_number = errno;
    close();
    set_error("SIOCGIFFLAGS failed", error_number);
    return OpenStatus::kSystemError;
  }
  if ((request.ifr_flags & IFF_UP) == 0) {
    close();
    set_error("interface is down (ip link set up " + interface_ + ")", 0);
    return OpenStatus::kInterfaceDown;
  }
  if (::ioctl(fd_, SIOCGIFMTU, &request) < 0) {
    const int error_number = errno;
    close();
    set_error("SIOCGIFMTU failed", error_number);
    return OpenStatus::kSystemError;
  }
  const bool interface_has_fd = request.ifr_mtu >= static_cast<int>(CANFD_MTU);

  const auto set_option = [this](int level, int name, const void* value, socklen_t size,
                                 std::string_view what) {
    if (::setsockopt(fd_, level, name, value, size) == 0) {
      return true;
    }
    const int error_number = errno;
    set_error(std::string("setsockopt ") + std::string(what) + " failed", error_number);
    return false;
  };
  const int own = options.receive_own_messages ? 1 : 0;
  const can_err_mask_t error_mask = CAN_ERR_MASK;
  const int on = 1;
  bool ok =
      set_option(SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &own, sizeof own, "CAN_RAW_RECV_OWN_MSGS") &&
      set_option(SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &error_mask, sizeof error_mask,
                 "CAN_RAW_ERR_FILTER") &&
      set_option(SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on, "SO_TIMESTAMPNS") &&
      set_option(SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on, "SO_RXQ_OVFL");
  if (ok && options.receive_buffer_bytes > 0) {
    ok = set_option(SOL_SOCKET, SO_RCVBUF, &options.receive_buffer_bytes,
                    sizeof options.receive_buffer_bytes, "SO_RCVBUF");
  }
  if (ok && options.enable_fd && interface_has_fd) {
    ok = set_option(SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on, "CAN_RAW_FD_FRAMES");
    fd_enabled_ = ok;
  }
  if (!ok) {
    close();
    return OpenStatus::kSystemError;
  }

  sockaddr_can address{};
  address.can_family = AF_CAN;
  address.can_ifindex = interface_index;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof address) < 0) {
    const int error_number = errno;
    close();
    set_error("bind failed", error_number);
    return OpenStatus::kSystemError;
  }
  last_error_.clear();
  return OpenStatus::kOk;
}

SendStatus SocketCanBus::send(const CanFrame& frame) {
  if (fd_ < 0) {
    set_error("send on a closed bus", 0);
    return SendStatus::kIoError;
  }
  if (frame.check() != CanFrameError::kOk) {
    return SendStatus::kInvalidFrame;
  }
  if (frame.is_fd() && !fd_enabled_) {
    return SendStatus::kFdNotSupported;
  }

  canfd_frame kernel_frame{};
  kernel_frame.can_id = to_kernel_id(frame);
  kernel_frame.len = frame.length;
  if (frame.is_fd()) {
    kernel_frame.flags = CANFD_FDF;
    if (frame.has(CanFlag::kBrs)) {
      kernel_frame.flags |= CANFD_BRS;
    }
    if (frame.has(CanFlag::kEsi)) {
      kernel_frame.flags |= CANFD_ESI;
    }
  }
  const auto payload = frame.payload();
  std::copy(payload.begin(), payload.end(), std::begin(kernel_frame.data));
  const std::size_t size = frame.is_fd() ? CANFD_MTU : CAN_MTU;

  for (int attempt = 0;; ++attempt) {
    const ssize_t written = ::write(fd_, &kernel_frame, size);
    if (written == static_cast<ssize_t>(size)) {
      ++counters_.tx_frames;
      return SendStatus::kSent;
    }
    const int error_number = written < 0 ? errno : EIO;
    if (error_number == EINTR) {
      continue;
    }
    if (error_number == ENOBUFS || error_number == EAGAIN) {
      if (attempt >= options_.max_send_retries) {
        ++counters_.tx_dropped;
        set_error("transmit queue full, frame dropped after retries", error_number);
        return SendStatus::kTxBufferFull;
      }
      ++counters_.tx_retries;
      pollfd writable{fd_, POLLOUT, 0};
      const timespec wait = to_timespec(options_.retry_wait_ns);
      (void)::ppoll(&writable, 1, &wait, nullptr);
      if (error_number == ENOBUFS) {
        // The device queue being full does not show in POLLOUT: wait the full slot.
        (void)::nanosleep(&wait, nullptr);
      }
      continue;
    }
    if (error_number == ENETDOWN) {
      set_error("interface down or bus-off", error_number);
      return SendStatus::kBusOff;
    }
    set_error("write failed", error_number);
    return SendStatus::kIoError;
  }
}

ReceiveStatus SocketCanBus::receive(CanFrame& frame) {
  if (fd_ < 0) {
    set_error("receive on a closed bus", 0);
    return ReceiveStatus::kIoError;
  }
  canfd_frame kernel_frame{};
  iovec io{&kernel_frame, sizeof kernel_frame};
  alignas(cmsghdr)
      std::array<char, CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))>
          control{};
  msghdr message{};
  message.msg_iov = &io;
  message.msg_iovlen = 1;
  message.msg_control = control.data();
  message.msg_controllen = control.size();

  ssize_t received = -1;
  do {
    received = ::recvmsg(fd_, &message, MSG_DONTWAIT);
  } while (received < 0 && errno == EINTR);
  if (received < 0) {
    const int error_number = errno;
    if (error_number == EAGAIN || error_number == EWOULDBLOCK) {
      return ReceiveStatus::kEmpty;
    }
    set_error("recvmsg failed", error_number);
    return ReceiveStatus::kIoError;
  }
  const auto size = static_cast<std::size_t>(received);
  if (size != CAN_MTU && size != CANFD_MTU) {
    set_error("recvmsg returned a frame of unexpected size", 0);
    return ReceiveStatus::kIoError;
  }

  std::int64_t timestamp_ns = 0;
  bool have_timestamp = false;
  for (cmsghdr* header = CMSG_FIRSTHDR(&message); header != nullptr;
       header = CMSG_NXTHDR(&message, header)) {
    if (header->cmsg_level != SOL_SOCKET) {
      continue;
    }
    if (header->cmsg_type == SCM_TIMESTAMPNS) {
      timespec stamp{};
      std::memcpy(&stamp, CMSG_DATA(header), sizeof stamp);
      timestamp_ns = static_cast<std::int64_t>(stamp.tv_sec) * 1'000'000'000 + stamp.tv_nsec;
      have_timestamp = true;
    } else if (header->cmsg_type == SO_RXQ_OVFL) {
      std::uint32_t drops = 0;
      std::memcpy(&drops, CMSG_DATA(header), sizeof drops);
      // The kernel's count is cumulative per socket and wraps at 2^32.
      counters_.rx_dropped += static_cast<std::uint32_t>(drops - kernel_drop_count_);
      kernel_drop_count_ = drops;
    }
  }
  if (!have_timestamp) {
    timespec now{};
    (void)clock_gettime(CLOCK_REALTIME, &now);  // same clock the kernel stamps with
    timestamp_ns = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
  }

  from_kernel_id(kernel_frame.can_id, frame);
  frame.timestamp_ns = timestamp_ns;
  if (size == CANFD_MTU) {
    frame.set(CanFlag::kFd);
    frame.set(CanFlag::kBrs, (kernel_frame.flags & CANFD_BRS) != 0U);
    frame.set(CanFlag::kEsi, (kernel_frame.flags & CANFD_ESI) != 0U);
    frame.length = std::min<std::uint8_t>(kernel_frame.len, kFdMaxLength);
  } else {
    frame.length = std::min<std::uint8_t>(kernel_frame.len, kClassicMaxLength);
  }
  if (!frame.is_rtr()) {
    std::copy_n(std::begin(kernel_frame.data), frame.length, frame.data.begin());
  }
  tracker_.apply(frame);
  ++counters_.rx_frames;
  return ReceiveStatus::kReceived;
}

FilterStatus SocketCanBus::set_filters(std::span<const CanFilter> filters) {
  if (filters.size() > kMaxCanFilters) {
    return FilterStatus::kTooManyFilters;
  }
  if (fd_ < 0) {
    set_error("set_filters on a closed bus", 0);
    return FilterStatus::kIoError;
  }
  std::array<can_filter, kMaxCanFilters> kernel_filters{};
  for (std::size_t i = 0; i < filters.size(); ++i) {
    const CanFilter& filter = filters[i];
    canid_t id = filter.id & CAN_EFF_MASK;
    canid_t mask = filter.id_mask & CAN_EFF_MASK;
    if (filter.format != FrameFormat::kAny) {
      mask |= CAN_EFF_FLAG;
      if (filter.format == FrameFormat::kExtended) {
        id |= CAN_EFF_FLAG;
      }
    }
    if (filter.inverted) {
      id |= CAN_INV_FILTER;
    }
    kernel_filters[i] = can_filter{id, mask};
  }
  const auto size = static_cast<socklen_t>(filters.size() * sizeof(can_filter));
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER,
                   filters.empty() ? nullptr : kernel_filters.data(), size) < 0) {
    set_error("setsockopt CAN_RAW_FILTER failed", errno);
    return FilterStatus::kIoError;
  }
  return FilterStatus::kOk;
}

BusCounters SocketCanBus::counters() const {
  BusCounters counters = counters_;
  counters.error_frames = tracker_.error_frames();
  counters.controller_overruns = tracker_.controller_overruns();
  counters.bus_off_events = tracker_.bus_off_events();
  counters.restarts = tracker_.restarts();
  return counters;
}

}  // namespace flyshift::hal
