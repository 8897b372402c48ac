// Worst-case bus load of a DBC's cyclic traffic.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "flyshift/dbc/database.hpp"

namespace flyshift::dbc {

// Bits on the wire for one frame in the worst case of bit stuffing, including the 3-bit
// interframe space. Classic CAN: the stuffable part runs from SOF to the end of the CRC
// sequence (34 + 8n bits standard, 54 + 8n extended) and can gain one stuff bit per 4 bits
// after the first, floor((g + 8n - 1) / 4); CRC delimiter, ACK (2), EOF (7) and IFS (3) are
// never stuffed (13 bits). For n = 8: 135 bits standard, 160 extended.
[[nodiscard]] std::uint32_t classic_frame_worst_case_bits(bool is_extended,
                                                          std::uint32_t payload_bytes);

// CAN FD, all phases at one bit rate (no bit-rate switch): dynamic stuffing from SOF to
// the end of the data field, the 4-bit stuff count and the CRC (17 bits up to 16 bytes, 21
// above) with their fixed stuff bits (one before the stuff count and one per 4 bits after).
[[nodiscard]] std::uint32_t fd_frame_worst_case_bits(bool is_extended, std::uint32_t payload_bytes);

struct MessageLoad {
  const Message* message = nullptr;
  std::uint32_t frame_bits = 0;
  std::uint32_t cycle_time_ms = 0;  // 0: no cycle time, not counted in the total
  double bits_per_second = 0.0;
  double load_percent = 0.0;
};

struct BusLoad {
  std::vector<MessageLoad> messages;
  double total_bits_per_second = 0.0;
  double total_percent = 0.0;
  std::uint32_t messages_without_cycle_time = 0;
};

[[nodiscard]] BusLoad compute_bus_load(const Database& database, double bitrate_bits_per_second);

}  // namespace flyshift::dbc
