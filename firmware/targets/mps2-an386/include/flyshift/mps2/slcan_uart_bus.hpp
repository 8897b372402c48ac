// The mps2-an386's CAN port. The board (and QEMU's model of it) has no CAN controller, so the
// frames travel over its UART0 (CMSDK APB UART) in the serial-line CAN ("slcan", Lawicel)
// text format that USB-CAN adapters speak and Linux's slcand turns into a SocketCAN
// interface:  tIIILDD..\r (11-bit id), TIIIIIIIILDD..\r (29-bit), rIIIL\r / RIIIIIIIIL\r
// (remote), hexadecimal, L the length 0..8. Classic frames only.
//
// A board with a CAN controller replaces this class with its driver (README.md: porting).
// send() and receive() never block: send() queues the text, poll() moves bytes between the
// UART and the queues; call it from the main loop. The UART holds one received byte, so the
// receive interrupt (UART0RX, external interrupt 0) takes each byte into a ring as it comes:
// call on_receive_interrupt() from its handler.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "flyshift/hal/can_bus.hpp"

namespace flyshift::mps2 {

class SlcanUartBus final : public hal::CanBus {
 public:
  // UART0 of the AN386 image; `baud_divider` = UART clock / baud rate (at least 16).
  explicit SlcanUartBus(std::uint32_t base_address = 0x40004000U,
                        std::uint32_t baud_divider = 217U /* 25 MHz / 115200 */);

  // Enables the UART and its receive interrupt.
  void start();
  // The receive interrupt's work: the byte into the ring (dropped and counted when full).
  void on_receive_interrupt();
  // Moves received bytes into frames and queued text out to the UART, as far as it takes.
  void poll();

  hal::SendStatus send(const hal::CanFrame& frame) override;
  hal::ReceiveStatus receive(hal::CanFrame& frame) override;
  hal::FilterStatus set_filters(std::span<const hal::CanFilter> filters) override;
  [[nodiscard]] hal::BusState state() const override { return hal::BusState::kErrorActive; }
  [[nodiscard]] hal::BusCounters counters() const override { return counters_; }
  [[nodiscard]] bool supports_fd() const override { return false; }
  // Lines that were not a frame (bad character, length or id).
  [[nodiscard]] std::uint32_t malformed_lines() const { return malformed_lines_; }

 private:
  void decode_line();
  void take(char c);

  std::uint32_t base_;
  std::uint32_t baud_divider_;
  // Written by the interrupt (head), read by poll() (tail): one writer, one reader.
  std::array<char, 64> rx_bytes_{};
  volatile std::uint32_t rx_bytes_head_ = 0;
  volatile std::uint32_t rx_bytes_tail_ = 0;
  volatile std::uint32_t rx_bytes_dropped_ = 0;
  std::array<char, 32> line_{};  // the longest line: T + 8 + 1 + 16 characters
  std::size_t line_length_ = 0;
  bool line_overlong_ = false;
  std::array<hal::CanFrame, 16> rx_{};
  std::size_t rx_head_ = 0;
  std::size_t rx_count_ = 0;
  std::array<char, 512> tx_{};
  std::size_t tx_head_ = 0;
  std::size_t tx_count_ = 0;
  std::array<hal::CanFilter, hal::kMaxCanFilters> filters_{};
  std::size_t filter_count_ = 0;
  bool receive_all_ = true;
  hal::BusCounters counters_{};
  std::uint32_t malformed_lines_ = 0;
};

}  // namespace flyshift::mps2
