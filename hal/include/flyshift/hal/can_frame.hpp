// CanFrame: one classic CAN or CAN FD frame as the HAL, the codecs and the log tools see it.
//
// Firmware-clean: no allocation, no exceptions, no RTTI, no OS header. The layout is ours,
// not the kernel's struct can_frame / canfd_frame: the identifier carries no flag bits (they
// live in `flags`), so code above the HAL never has to mask CAN_EFF_FLAG & co. The SocketCAN
// backend converts at the boundary.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace flyshift::hal {

inline constexpr std::uint32_t kStandardIdMask = 0x7FFU;       // 11-bit base frame format
inline constexpr std::uint32_t kExtendedIdMask = 0x1FFFFFFFU;  // 29-bit extended format
inline constexpr std::size_t kClassicMaxLength = 8;
inline constexpr std::size_t kFdMaxLength = 64;

// Flag bits of CanFrame::flags. A bit set, not an enum of kinds, because they combine
// (an extended FD frame with bit-rate switch, an extended RTR frame).
enum class CanFlag : std::uint8_t {
  kExtended = 1U << 0U,  // 29-bit identifier
  kRtr = 1U << 1U,       // remote transmission request (classic only): no data, `length` = DLC
  kError = 1U << 2U,     // error frame: `id` holds the error class bits (linux/can/error.h)
  kFd = 1U << 3U,        // CAN FD frame (up to 64 bytes)
  kBrs = 1U << 4U,       // FD bit-rate switch
  kEsi = 1U << 5U,       // FD error state indicator (sender is error-passive)
};

// Error class bits carried in `id` of an error frame (the values of linux/can/error.h,
// repeated here so that firmware and log tools need no Linux header).
namespace can_error {
inline constexpr std::uint32_t kTxTimeout = 0x001U;
inline constexpr std::uint32_t kLostArbitration = 0x002U;
inline constexpr std::uint32_t kController = 0x004U;  // details in data[1]
inline constexpr std::uint32_t kProtocol = 0x008U;    // details in data[2], data[3]
inline constexpr std::uint32_t kTransceiver = 0x010U;
inline constexpr std::uint32_t kNoAck = 0x020U;
inline constexpr std::uint32_t kBusOff = 0x040U;
inline constexpr std::uint32_t kBusError = 0x080U;
inline constexpr std::uint32_t kRestarted = 0x100U;
inline constexpr std::uint32_t kCounters = 0x200U;  // TX/RX error counters in data[6], data[7]
inline constexpr std::uint32_t kMask = 0x1FFFFFFFU;

// data[1] of a controller-problem error frame.
inline constexpr std::uint8_t kCtrlRxOverflow = 0x01U;
inline constexpr std::uint8_t kCtrlTxOverflow = 0x02U;
inline constexpr std::uint8_t kCtrlRxWarning = 0x04U;
inline constexpr std::uint8_t kCtrlTxWarning = 0x08U;
inline constexpr std::uint8_t kCtrlRxPassive = 0x10U;
inline constexpr std::uint8_t kCtrlTxPassive = 0x20U;
inline constexpr std::uint8_t kCtrlActive = 0x40U;  // back to error-active
}  // namespace can_error

// CAN FD data length code (0..15) to payload length in bytes (0..8, 12, 16, 20, 24, 32, 48,
// 64). Codes above 15 are clamped to 15: the DLC field is four bits wide.
[[nodiscard]] constexpr std::uint8_t fd_dlc_to_length(std::uint8_t dlc) {
  constexpr std::array<std::uint8_t, 16> kLengths{0, 1,  2,  3,  4,  5,  6,  7,
                                                  8, 12, 16, 20, 24, 32, 48, 64};
  return kLengths[dlc > 15U ? 15U : dlc];
}

// Payload length to the smallest CAN FD DLC that holds it (a 13-byte payload goes out as
// DLC 10 = 16 bytes, padded). Lengths above 64 map to DLC 15.
[[nodiscard]] constexpr std::uint8_t fd_length_to_dlc(std::size_t length) {
  if (length <= 8U) {
    return static_cast<std::uint8_t>(length);
  }
  std::uint8_t dlc = 9;
  while (dlc < 15U && fd_dlc_to_length(dlc) < length) {
    ++dlc;
  }
  return dlc;
}

// True when `length` is a payload length a CAN FD frame can carry exactly (no padding).
[[nodiscard]] constexpr bool is_valid_fd_length(std::size_t length) {
  return length <= kFdMaxLength && fd_dlc_to_length(fd_length_to_dlc(length)) == length;
}

// Why a frame is not well-formed (CanFrame::check). kOk is the only good value.
enum class [[nodiscard]] CanFrameError : std::uint8_t{
    kOk,
    kIdTooLarge,        // id beyond 11 bits without kExtended, or beyond 29 bits
    kLengthTooLarge,    // above 8 for classic, above 64 for FD
    kInvalidFdLength,   // FD length that no DLC encodes (e.g. 13)
    kRtrWithFd,         // CAN FD has no remote frames
    kFdFlagsOnClassic,  // BRS or ESI without kFd
};

struct CanFrame {
  std::int64_t timestamp_ns = 0;  // reception (or log) time; 0 when unknown
  std::uint32_t id = 0;           // 11 or 29 bits, no flag bits; error class for kError
  std::uint8_t flags = 0;         // CanFlag bits
  std::uint8_t length = 0;        // payload bytes; for RTR the requested DLC
  std::array<std::uint8_t, kFdMaxLength> data{};

  [[nodiscard]] constexpr bool has(CanFlag flag) const {
    return (flags & static_cast<std::uint8_t>(flag)) != 0U;
  }
  constexpr void set(CanFlag flag, bool on = true) {
    const auto bit = static_cast<std::uint8_t>(flag);
    flags = static_cast<std::uint8_t>(on ? (flags | bit) : (flags & ~bit));
  }
  [[nodiscard]] constexpr bool is_extended() const { return has(CanFlag::kExtended); }
  [[nodiscard]] constexpr bool is_rtr() const { return has(CanFlag::kRtr); }
  [[nodiscard]] constexpr bool is_error() const { return has(CanFlag::kError); }
  [[nodiscard]] constexpr bool is_fd() const { return has(CanFlag::kFd); }

  // The bytes that carry data: `length` bytes, none for a remote frame.
  [[nodiscard]] constexpr std::span<const std::uint8_t> payload() const {
    return {data.data(), is_rtr() ? std::size_t{0} : std::size_t{length}};
  }
  [[nodiscard]] constexpr std::span<std::uint8_t> payload() {
    return {data.data(), is_rtr() ? std::size_t{0} : std::size_t{length}};
  }

  // Copies `bytes` into data and sets length. Returns false, leaving the frame unchanged,
  // when the bytes do not fit this frame kind (more than 8 classic, more than 64 FD).
  [[nodiscard]] constexpr bool set_payload(std::span<const std::uint8_t> bytes) {
    const std::size_t max_length = is_fd() ? kFdMaxLength : kClassicMaxLength;
    if (bytes.size() > max_length) {
      return false;
    }
    for (std::size_t i = 0; i < bytes.size(); ++i) {
      data[i] = bytes[i];
    }
    length = static_cast<std::uint8_t>(bytes.size());
    return true;
  }

  [[nodiscard]] constexpr CanFrameError check() const {
    if (is_error()) {
      if (id > can_error::kMask) {
        return CanFrameError::kIdTooLarge;
      }
    } else if (id > (is_extended() ? kExtendedIdMask : kStandardIdMask)) {
      return CanFrameError::kIdTooLarge;
    }
    if (is_fd()) {
      if (is_rtr()) {
        return CanFrameError::kRtrWithFd;
      }
      if (length > kFdMaxLength) {
        return CanFrameError::kLengthTooLarge;
      }
      if (!is_valid_fd_length(length)) {
        return CanFrameError::kInvalidFdLength;
      }
    } else {
      if (has(CanFlag::kBrs) || has(CanFlag::kEsi)) {
        return CanFrameError::kFdFlagsOnClassic;
      }
      if (length > kClassicMaxLength) {
        return CanFrameError::kLengthTooLarge;
      }
    }
    return CanFrameError::kOk;
  }

  // Same frame on the wire: id, flags, length and payload bytes; the timestamp and bytes
  // beyond `length` do not count.
  [[nodiscard]] constexpr bool same_content(const CanFrame& other) const {
    if (id != other.id || flags != other.flags || length != other.length) {
      return false;
    }
    const auto mine = payload();
    const auto theirs = other.payload();
    for (std::size_t i = 0; i < mine.size(); ++i) {
      if (mine[i] != theirs[i]) {
        return false;
      }
    }
    return true;
  }

  // Equal as received: same content and same timestamp.
  [[nodiscard]] friend constexpr bool operator==(const CanFrame& a, const CanFrame& b) {
    return a.timestamp_ns == b.timestamp_ns && a.same_content(b);
  }

  // Factories for the common cases; they do not validate (call check()).
  [[nodiscard]] static constexpr CanFrame classic(std::uint32_t id,
                                                  std::span<const std::uint8_t> bytes,
                                                  bool extended = false) {
    CanFrame frame;
    frame.id = id;
    frame.set(CanFlag::kExtended, extended);
    const std::size_t n = bytes.size() < kClassicMaxLength ? bytes.size() : kClassicMaxLength;
    (void)frame.set_payload(bytes.first(n));
    return frame;
  }
  [[nodiscard]] static constexpr CanFrame fd(std::uint32_t id, std::span<const std::uint8_t> bytes,
                                             bool extended = false, bool bit_rate_switch = false) {
    CanFrame frame;
    frame.id = id;
    frame.set(CanFlag::kFd);
    frame.set(CanFlag::kExtended, extended);
    frame.set(CanFlag::kBrs, bit_rate_switch);
    const std::size_t n = bytes.size() < kFdMaxLength ? bytes.size() : kFdMaxLength;
    (void)frame.set_payload(bytes.first(n));
    return frame;
  }
  [[nodiscard]] static constexpr CanFrame remote(std::uint32_t id, std::uint8_t dlc,
                                                 bool extended = false) {
    CanFrame frame;
    frame.id = id;
    frame.set(CanFlag::kRtr);
    frame.set(CanFlag::kExtended, extended);
    frame.length = dlc;
    return frame;
  }
};

}  // namespace flyshift::hal
