// The host side of processor-in-the-loop (issue 7), for the PIL test and the PIL benchmark:
// record an input vector from a SIL run, run the host's Tcu<float> over it, run the target
// image under QEMU over it, and compare what both sent. The file formats are the target's
// (firmware/targets/mps2-an386/include/flyshift/pil/pil_vector.hpp).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace flyshift::pil {

struct RecordedVector {
  std::vector<std::uint8_t> bytes;  // the input vector file
  std::uint64_t steps = 0;
  std::uint64_t frames = 0;
};

// The scenario's FAT closed loop in SIL (the firmware in double driving the plant), cut at
// `seconds` when given; each step's time and the frames the TCU received, and the
// calibration the run used, in float. Errors name the file and the cause.
[[nodiscard]] bool record_vector(const std::string& scenario_path, std::optional<double> seconds,
                                 RecordedVector& vector, std::string& error);

struct HostRun {
  std::vector<std::uint8_t> output;  // the output file, as the target writes it
  std::uint64_t steps = 0;
  std::uint64_t frames_sent = 0;
  int shifts_completed = 0;          // shifts that began and ended back in Drive in another gear
  std::vector<std::uint8_t> phases;  // each step's shift phase (firmware::ShiftPhase) after it
};

// Tcu<float> over the vector, on the host.
[[nodiscard]] bool run_host(std::span<const std::uint8_t> vector, HostRun& run, std::string& error);

// Compares two output files frame by frame; empty when identical, else the first difference
// (step, time, frame) and how many steps differ.
[[nodiscard]] std::string compare_outputs(std::span<const std::uint8_t> expected,
                                          std::span<const std::uint8_t> actual);

// Per-step SysTick ticks from a cost file.
[[nodiscard]] bool read_cost(std::span<const std::uint8_t> bytes, std::vector<std::uint32_t>& ticks,
                             std::string& error);

struct QemuRun {
  int exit_status = -1;  // the image's exit status (semihosting), -1 when it did not exit
  bool timed_out = false;
  std::string console;  // what QEMU and the image printed
};

// qemu-system-arm -M mps2-an386 with semihosting, in `directory` (the image's file names
// are relative to it), killed after `timeout_s`. `icount_shift`: run with -icount shift=N
// (every instruction 2^N ns of virtual time), for counting instructions. `log_items`: QEMU's
// -d items (e.g. in_asm,exec), written to `log_file`.
[[nodiscard]] QemuRun run_qemu(const std::string& qemu, const std::string& image,
                               const std::vector<std::string>& arguments,
                               const std::string& directory, int timeout_s,
                               std::optional<int> icount_shift = std::nullopt,
                               const std::string& log_items = {}, const std::string& log_file = {});

// A word for the shell, single-quoted.
[[nodiscard]] std::string shell_quoted(const std::string& word);

[[nodiscard]] bool read_file(const std::string& path, std::vector<std::uint8_t>& bytes,
                             std::string& error);
// Through a temporary file and a rename: nothing half-written stays under `path`.
[[nodiscard]] bool write_file(const std::string& path, std::span<const std::uint8_t> bytes,
                              std::string& error);

}  // namespace flyshift::pil
