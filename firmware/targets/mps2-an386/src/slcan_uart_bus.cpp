#include "flyshift/mps2/slcan_uart_bus.hpp"

#include "flyshift/hal/can_filter.hpp"
#include "flyshift/mps2/board.hpp"

namespace flyshift::mps2 {

namespace {

// CMSDK APB UART registers (offsets) and bits.
constexpr std::uint32_t kData = 0x000U;
constexpr std::uint32_t kState = 0x004U;
constexpr std::uint32_t kCtrl = 0x008U;
constexpr std::uint32_t kBaudDiv = 0x010U;
constexpr std::uint32_t kStateTxFull = 1U << 0U;
constexpr std::uint32_t kStateRxFull = 1U << 1U;
constexpr std::uint32_t kCtrlTxEnable = 1U << 0U;
constexpr std::uint32_t kCtrlRxEnable = 1U << 1U;
constexpr std::uint32_t kCtrlRxInterruptEnable = 1U << 3U;
constexpr std::uint32_t kIntClear = 0x00CU;  // INTSTATUS on read, INTCLEAR on write
constexpr std::uint32_t kIntRx = 1U << 1U;
constexpr std::uint32_t kNvicIser0 = 0xE000E100U;
constexpr std::uint32_t kUart0RxIrq = 0;

constexpr std::array<char, 16> kHex = {'0', '1', '2', '3', '4', '5', '6', '7',
                                       '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

// -1 for a character that is not a hexadecimal digit.
int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// The value of `count` hex digits at `text`, or -1.
std::int64_t hex_number(const char* text, std::size_t count) {
  std::int64_t value = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const int digit = hex_value(text[k]);
    if (digit < 0) return -1;
    value = value * 16 + digit;
  }
  return value;
}

}  // namespace

SlcanUartBus::SlcanUartBus(std::uint32_t base_address, std::uint32_t baud_divider)
    : base_(base_address), baud_divider_(baud_divider) {}

// Not const although it changes no member: it changes the UART.
// NOLINTNEXTLINE(readability-make-member-function-const)
void SlcanUartBus::start() {
  reg(base_ + kBaudDiv) = baud_divider_;
  reg(base_ + kCtrl) = kCtrlTxEnable | kCtrlRxEnable | kCtrlRxInterruptEnable;
  reg(kNvicIser0) = 1U << kUart0RxIrq;
}

void SlcanUartBus::on_receive_interrupt() {
  reg(base_ + kIntClear) = kIntRx;
  while ((reg(base_ + kState) & kStateRxFull) != 0U) {
    const char c = static_cast<char>(reg(base_ + kData) & 0xFFU);
    const std::uint32_t head = rx_bytes_head_;
    if (head - rx_bytes_tail_ == rx_bytes_.size()) {
      rx_bytes_dropped_ = rx_bytes_dropped_ + 1U;
      continue;
    }
    rx_bytes_[head % rx_bytes_.size()] = c;
    rx_bytes_head_ = head + 1U;
  }
}

void SlcanUartBus::take(char c) {
  if (c == '\r' || c == '\n') {
    if (line_length_ > 0U) decode_line();
    line_length_ = 0;
    line_overlong_ = false;
  } else if (line_length_ < line_.size()) {
    line_[line_length_++] = c;
  } else {
    line_overlong_ = true;
  }
}

void SlcanUartBus::poll() {
  while (rx_bytes_tail_ != rx_bytes_head_) {
    const std::uint32_t tail = rx_bytes_tail_;
    take(rx_bytes_[tail % rx_bytes_.size()]);
    rx_bytes_tail_ = tail + 1U;
  }
  counters_.controller_overruns = rx_bytes_dropped_;
  while (tx_count_ > 0U && (reg(base_ + kState) & kStateTxFull) == 0U) {
    reg(base_ + kData) = static_cast<std::uint8_t>(tx_[tx_head_]);
    tx_head_ = (tx_head_ + 1U) % tx_.size();
    --tx_count_;
  }
}

void SlcanUartBus::decode_line() {
  const char kind = line_[0];
  const bool extended = kind == 'T' || kind == 'R';
  const bool remote = kind == 'r' || kind == 'R';
  const std::size_t id_digits = extended ? 8U : 3U;
  bool good = !line_overlong_ && (kind == 't' || kind == 'T' || kind == 'r' || kind == 'R') &&
              line_length_ >= 1U + id_digits + 1U;
  hal::CanFrame frame{};
  if (good) {
    const std::int64_t id = hex_number(&line_[1], id_digits);
    const int length = hex_value(line_[1 + id_digits]);
    const std::size_t data_digits = remote ? 0U : 2U * static_cast<std::size_t>(length);
    good =
        id >= 0 && length >= 0 && length <= 8 && line_length_ == 1U + id_digits + 1U + data_digits;
    if (good) {
      frame.id = static_cast<std::uint32_t>(id);
      frame.set(hal::CanFlag::kExtended, extended);
      frame.set(hal::CanFlag::kRtr, remote);
      frame.length = static_cast<std::uint8_t>(length);
      for (std::size_t k = 0; k < data_digits / 2U; ++k) {
        const std::int64_t byte = hex_number(&line_[2 + id_digits + 2 * k], 2);
        good = good && byte >= 0;
        frame.data[k] = static_cast<std::uint8_t>(byte);
      }
      good = good && frame.check() == hal::CanFrameError::kOk;
    }
  }
  if (!good) {
    ++malformed_lines_;
    return;
  }
  if (!receive_all_ && !hal::passes_filters(std::span(filters_).first(filter_count_), frame))
    return;
  if (rx_count_ == rx_.size()) {
    ++counters_.rx_dropped;
    return;
  }
  rx_[(rx_head_ + rx_count_) % rx_.size()] = frame;
  ++rx_count_;
}

hal::SendStatus SlcanUartBus::send(const hal::CanFrame& frame) {
  if (frame.check() != hal::CanFrameError::kOk) return hal::SendStatus::kInvalidFrame;
  if (frame.is_fd()) return hal::SendStatus::kFdNotSupported;
  std::array<char, 32> text{};
  std::size_t n = 0;
  const bool extended = frame.is_extended();
  text[n++] = frame.is_rtr() ? (extended ? 'R' : 'r') : (extended ? 'T' : 't');
  const int id_digits = extended ? 8 : 3;
  for (int k = id_digits - 1; k >= 0; --k)
    text[n++] = kHex[(frame.id >> (4 * k)) & 0xFU];
  text[n++] = kHex[frame.length & 0xFU];
  for (const std::uint8_t byte : frame.payload()) {
    text[n++] = kHex[byte >> 4U];
    text[n++] = kHex[byte & 0xFU];
  }
  text[n++] = '\r';
  if (tx_.size() - tx_count_ < n) {
    ++counters_.tx_dropped;
    return hal::SendStatus::kTxBufferFull;
  }
  for (std::size_t k = 0; k < n; ++k)
    tx_[(tx_head_ + tx_count_ + k) % tx_.size()] = text[k];
  tx_count_ += n;
  ++counters_.tx_frames;
  return hal::SendStatus::kSent;
}

hal::ReceiveStatus SlcanUartBus::receive(hal::CanFrame& frame) {
  if (rx_count_ == 0U) return hal::ReceiveStatus::kEmpty;
  frame = rx_[rx_head_];
  rx_head_ = (rx_head_ + 1U) % rx_.size();
  --rx_count_;
  ++counters_.rx_frames;
  return hal::ReceiveStatus::kReceived;
}

hal::FilterStatus SlcanUartBus::set_filters(std::span<const hal::CanFilter> filters) {
  if (filters.size() > filters_.size()) return hal::FilterStatus::kTooManyFilters;
  for (std::size_t k = 0; k < filters.size(); ++k)
    filters_[k] = filters[k];
  filter_count_ = filters.size();
  receive_all_ = false;
  return hal::FilterStatus::kOk;
}

}  // namespace flyshift::mps2
