#include "flyshift/dbc/bus_load.hpp"

#include <cmath>

namespace flyshift::dbc {
namespace {

constexpr std::uint32_t kUnstuffedTrailerBits = 1 + 2 + 7 + 3;  // CRC delim, ACK, EOF, IFS

}  // namespace

std::uint32_t classic_frame_worst_case_bits(bool is_extended, std::uint32_t payload_bytes) {
  // SOF + ID(11) + RTR + IDE + r0 + DLC(4) + CRC(15) = 34;
  // extended adds SRR, IDE and 18 ID bits, and has r1 and r0: 54.
  const std::uint32_t stuffable = (is_extended ? 54U : 34U) + 8U * payload_bytes;
  return stuffable + (stuffable - 1U) / 4U + kUnstuffedTrailerBits;
}

std::uint32_t fd_frame_worst_case_bits(bool is_extended, std::uint32_t payload_bytes) {
  // SOF + ID(11) + RRS + IDE + FDF + res + BRS + ESI + DLC(4) = 22; extended: SOF + ID(11) +
  // SRR + IDE + ID(18) + RRS + FDF + res + BRS + ESI + DLC(4) = 41.
  const std::uint32_t dynamic = (is_extended ? 41U : 22U) + 8U * payload_bytes;
  const std::uint32_t crc_bits = payload_bytes <= 16 ? 17U : 21U;
  const std::uint32_t stuff_count_bits = 4;
  const std::uint32_t fixed_stuff_bits = 1U + (stuff_count_bits + crc_bits) / 4U;
  return dynamic + (dynamic - 1U) / 4U + stuff_count_bits + crc_bits + fixed_stuff_bits +
         kUnstuffedTrailerBits;
}

BusLoad compute_bus_load(const Database& database, double bitrate_bits_per_second) {
  BusLoad load;
  for (const Message& message : database.messages) {
    MessageLoad entry;
    entry.message = &message;
    entry.frame_bits =
        database.is_fd(message)
            ? fd_frame_worst_case_bits(message.is_extended, message.length_bytes)
            : classic_frame_worst_case_bits(message.is_extended, message.length_bytes);
    const auto cycle = database.message_attribute_number(message, "GenMsgCycleTime");
    if (cycle && *cycle > 0.0) {
      entry.cycle_time_ms = static_cast<std::uint32_t>(std::lround(*cycle));
      entry.bits_per_second = entry.frame_bits * 1000.0 / *cycle;
      entry.load_percent = 100.0 * entry.bits_per_second / bitrate_bits_per_second;
      load.total_bits_per_second += entry.bits_per_second;
    } else {
      ++load.messages_without_cycle_time;
    }
    load.messages.push_back(entry);
  }
  load.total_percent = 100.0 * load.total_bits_per_second / bitrate_bits_per_second;
  return load;
}

}  // namespace flyshift::dbc
