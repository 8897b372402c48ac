// The messages the TCU receives and sends (the DBC contract's RX set and TX whitelist), in
// the order every per-message array of the step's stages uses.
#pragma once

#include <cstddef>
#include <cstdint>

namespace flyshift::firmware {

// The received messages, in this order in TcuDiagnostics::rx.
enum class RxMessage : std::uint8_t {
  engine_data = 0,
  engine_status,
  clutch_status,
  gear_status,
  primary_speed,
  output_speed,
  flywheel_speed,
  driver_controls,
  count,
};
inline constexpr std::size_t kRxMessageCount = static_cast<std::size_t>(RxMessage::count);

// Bit k of a set of received messages: RxMessage k.
[[nodiscard]] constexpr std::uint32_t bit_of(RxMessage which) {
  return 1U << static_cast<unsigned>(which);
}
inline constexpr std::uint32_t kAllRxMessages = (1U << kRxMessageCount) - 1U;

// The transmitted messages (the TX whitelist), in this order.
enum class TxMessage : std::uint8_t {
  clutch_command = 0,
  gear_command,
  engine_request,
  status,
  estimates1,
  estimates2,
  faults,
  count,
};
inline constexpr std::size_t kTxMessageCount = static_cast<std::size_t>(TxMessage::count);
// At most one frame of each TX message per step.
inline constexpr std::size_t kMaxTxFramesPerStep = kTxMessageCount;

}  // namespace flyshift::firmware
