// Receive-side supervision of one TCU command message, as an actuator or ECU does it: the
// E2E checks (length, CRC, alive counter), the count of what was accepted and rejected, and
// the freshness of the last accepted command.
//
// Alive counter rules (AUTOSAR E2E profile 1 style, no tolerance for lost frames):
// - the counter must be the previous frame's + 1 (mod 16): the same counter again is
//   `repeated_counter`, any other step is `skipped_counter`. Both are rejected; a skip
//   re-synchronises on the new counter, so the next frame in sequence is accepted again;
// - the first frame ever, and the first frame after the command timed out, are taken with
//   any counter but a repeat (frames were lost, so a jump is expected; a sender stuck on one
//   frame must not revive the command once per timeout).
// A command is stale (timed out) when the last accepted one is older than timeout_cycles
// cycle times. Frames that are rejected do not refresh it.
#pragma once

#include <cstdint>
#include <optional>

namespace flyshift::plant {

enum class CommandVerdict : std::uint8_t {
  accepted,
  wrong_length,      // not the DBC length, or not a classic data frame (remote, FD)
  bad_crc,           // CRC8 does not match the payload and the message's data ID
  repeated_counter,  // alive counter equal to the previous frame's
  skipped_counter,   // alive counter advanced by more than one
  invalid_value,     // E2E-valid, but a signal out of its range or a value the node refuses
};

struct CommandCounters {
  std::uint64_t accepted = 0;
  std::uint64_t wrong_length = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t repeated_counter = 0;
  std::uint64_t skipped_counter = 0;
  std::uint64_t invalid_value = 0;

  [[nodiscard]] std::uint64_t rejected() const {
    return wrong_length + bad_crc + repeated_counter + skipped_counter + invalid_value;
  }
  [[nodiscard]] std::uint64_t count(CommandVerdict verdict) const;
};

class CommandSupervisor {
 public:
  // cycle_ns > 0 (the message's GenMsgCycleTime), timeout_cycles >= 1; else
  // std::invalid_argument.
  CommandSupervisor(std::int64_t cycle_ns, int timeout_cycles);

  void reset();

  // Alive-counter check of a frame whose length and CRC are good, received at now_ns.
  // Returns true when the frame is in sequence (or sets the reference); otherwise counts
  // the reason and returns false.
  [[nodiscard]] bool check_sequence(std::uint8_t alive_counter, std::int64_t now_ns);
  // Counts a rejection for any other reason (not `accepted`).
  void reject(CommandVerdict reason);
  // Counts an accepted command and refreshes the timeout.
  void accept(std::int64_t now_ns);

  [[nodiscard]] bool ever_accepted() const { return last_accepted_ns_.has_value(); }
  // True once a command has been accepted and the last one is older than the timeout.
  [[nodiscard]] bool timed_out(std::int64_t now_ns) const;
  [[nodiscard]] const CommandCounters& counters() const { return counters_; }
  [[nodiscard]] std::int64_t timeout_ns() const { return timeout_ns_; }

 private:
  std::int64_t timeout_ns_;
  std::optional<std::uint8_t> reference_counter_;
  std::optional<std::int64_t> last_accepted_ns_;
  CommandCounters counters_{};
};

}  // namespace flyshift::plant
