#include "pil_host.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>

#include "flyshift/firmware/calibration_values.hpp"
#include "flyshift/firmware/tcu.hpp"
#include "flyshift/hal/atomic_file.hpp"
#include "flyshift/pil/pil_vector.hpp"
#include "flyshift/scenario/scenario.hpp"
#include "flyshift/sim/closed_loop.hpp"
#include "support/run_command.hpp"

namespace flyshift::pil {

namespace {

void append(std::vector<std::uint8_t>& to, const ByteWriter& writer) {
  const auto bytes = writer.written();
  to.insert(to.end(), bytes.begin(), bytes.end());
}

}  // namespace

bool record_vector(const std::string& scenario_path, std::optional<double> seconds,
                   RecordedVector& vector, std::string& error) {
  auto scenario = scenario::load_scenario(scenario_path);
  if (!scenario.ok()) {
    error = scenario.error().message();
    return false;
  }
  scenario::Scenario run = scenario.value();
  if (seconds) run.t_end_s = std::min(run.t_end_s, *seconds);
  auto configuration = scenario::build_configuration(run);
  if (!configuration.ok()) {
    error = configuration.error().message();
    return false;
  }
  auto calibration = sim::build_calibration(run, configuration.value(), false);
  if (!calibration.ok()) {
    error = calibration.error().message();
    return false;
  }
  vector = RecordedVector{};
  std::array<std::uint8_t, 8 + 4 + 4 * kMaxCalibrationValues> header{};
  ByteWriter header_writer(header);
  write_input_header(header_writer, firmware::calibration_cast<float>(calibration.value()));
  append(vector.bytes, header_writer);

  std::vector<std::uint8_t> record(kMaxStepRecordBytes);
  bool too_many_frames = false;
  sim::ClosedLoopHooks hooks;
  hooks.sink = [&](const sim::StepView& view) {
    if (view.received.size() > kMaxFramesPerStep) too_many_frames = true;
    ByteWriter writer(record);
    writer.step(view.now_ns,
                view.received.first(std::min(view.received.size(), kMaxFramesPerStep)));
    append(vector.bytes, writer);
    ++vector.steps;
    vector.frames += view.received.size();
  };
  static_cast<void>(sim::run_closed_loop(run, configuration.value(), calibration.value(), hooks));
  if (too_many_frames) {
    error = scenario_path + ": a step received more than " + std::to_string(kMaxFramesPerStep) +
            " frames, more than the PIL input vector holds";
    return false;
  }
  return true;
}

bool run_host(std::span<const std::uint8_t> vector, HostRun& run, std::string& error) {
  run = HostRun{};
  ByteReader in(vector);
  firmware::Calibration<float> calibration{};
  if (!read_input_header(in, calibration)) {
    error = "the input vector has no valid header (magic, calibration)";
    return false;
  }
  auto tcu = std::make_unique<firmware::Tcu<float>>();
  if (!tcu->configure(calibration).ok()) {
    error = "the input vector's calibration is invalid";
    return false;
  }
  std::array<std::uint8_t, 8> magic{};
  ByteWriter magic_writer(magic);
  magic_writer.bytes(kOutputMagic);
  append(run.output, magic_writer);

  std::vector<hal::CanFrame> received(kMaxFramesPerStep);
  std::array<hal::CanFrame, firmware::kMaxTxFramesPerStep> sent{};
  std::vector<std::uint8_t> record(kMaxStepRecordBytes);
  bool in_shift = false;
  int from_gear = 0;
  while (!in.at_end()) {
    std::int64_t now_ns = 0;
    const std::size_t count = in.step(now_ns, received);
    if (!in.ok()) {
      error =
          "the input vector has a malformed step record at byte " + std::to_string(in.position());
      return false;
    }
    const std::size_t written =
        tcu->step(now_ns, std::span<const hal::CanFrame>(received).first(count), sent);
    ByteWriter writer(record);
    writer.step(now_ns, std::span<const hal::CanFrame>(sent).first(written));
    append(run.output, writer);
    ++run.steps;
    run.frames_sent += written;

    const auto& d = tcu->diagnostics();
    run.phases.push_back(static_cast<std::uint8_t>(d.sequencer.phase));
    if (!in_shift && d.sequencer.shift_in_progress) {
      in_shift = true;
      from_gear = d.signals.engaged_gear;
    } else if (in_shift && !d.sequencer.shift_in_progress) {
      in_shift = false;
      if (d.sequencer.phase == firmware::ShiftPhase::drive && d.signals.engaged_gear != from_gear &&
          d.signals.engaged_gear != 0) {
        ++run.shifts_completed;
      }
    }
  }
  return true;
}

std::string compare_outputs(std::span<const std::uint8_t> expected,
                            std::span<const std::uint8_t> actual) {
  ByteReader a(expected);
  ByteReader b(actual);
  if (!a.magic(kOutputMagic)) return "the host output has no valid magic";
  if (!b.magic(kOutputMagic)) return "the target output has no valid magic";
  std::vector<hal::CanFrame> frames_a(kMaxFramesPerStep);
  std::vector<hal::CanFrame> frames_b(kMaxFramesPerStep);
  std::uint64_t step = 0;
  std::uint64_t steps_differing = 0;
  std::string first;
  while (!a.at_end() || !b.at_end()) {
    if (a.at_end() != b.at_end()) {
      std::ostringstream out;
      out << (a.at_end() ? "the target" : "the host") << " output has more steps than the "
          << (a.at_end() ? "host's" : "target's") << " (" << step << " in common)";
      if (!first.empty()) out << "; before that: " << first;
      return out.str();
    }
    std::int64_t time_a = 0;
    std::int64_t time_b = 0;
    const std::size_t count_a = a.step(time_a, frames_a);
    const std::size_t count_b = b.step(time_b, frames_b);
    if (!a.ok()) return "the host output is malformed at step " + std::to_string(step);
    if (!b.ok()) return "the target output is malformed at step " + std::to_string(step);
    bool same = time_a == time_b && count_a == count_b;
    std::size_t k = 0;
    for (; same && k < count_a; ++k)
      same = frames_a[k] == frames_b[k];
    if (!same) {
      ++steps_differing;
      if (first.empty()) {
        std::ostringstream out;
        out << "step " << step << " (t = " << time_a << " ns): ";
        if (time_a != time_b || count_a != count_b) {
          out << "host " << count_a << " frames at " << time_a << " ns, target " << count_b
              << " frames at " << time_b << " ns";
        } else {
          const hal::CanFrame& x = frames_a[k - 1];
          const hal::CanFrame& y = frames_b[k - 1];
          out << "frame " << (k - 1) << " id 0x" << std::hex << x.id << " (target 0x" << y.id << ")"
              << std::dec << ", host bytes";
          for (const auto byte : x.payload())
            out << ' ' << static_cast<int>(byte);
          out << ", target bytes";
          for (const auto byte : y.payload())
            out << ' ' << static_cast<int>(byte);
        }
        first = out.str();
      }
    }
    ++step;
  }
  if (steps_differing == 0) return {};
  return std::to_string(steps_differing) + " of " + std::to_string(step) +
         " steps differ; the first: " + first;
}

bool read_cost(std::span<const std::uint8_t> bytes, std::vector<std::uint32_t>& ticks,
               std::string& error) {
  ByteReader in(bytes);
  if (!in.magic(kCostMagic)) {
    error = "the cost file has no valid magic";
    return false;
  }
  ticks.clear();
  while (!in.at_end())
    ticks.push_back(in.u32());
  if (!in.ok()) {
    error = "the cost file ends inside a value";
    return false;
  }
  return true;
}

QemuRun run_qemu(const std::string& qemu, const std::string& image,
                 const std::vector<std::string>& arguments, const std::string& directory,
                 int timeout_s, std::optional<int> icount_shift, const std::string& log_items,
                 const std::string& log_file) {
  // -semihosting-config arg=... takes the words of the image's command line; commas would
  // need doubling, spaces cannot be told from word breaks (the caller passes plain names).
  std::string config = "enable=on,target=native";
  for (const std::string& word : arguments)
    config += ",arg=" + word;
  // timeout(1) kills QEMU after timeout_s and then exits 137 (128 + SIGKILL).
  std::string program = "cd " + shell_quoted(directory) + " && exec timeout --signal=KILL " +
                        std::to_string(timeout_s) + " " + shell_quoted(qemu);
  std::string options =
      "-M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none"
      " -semihosting-config " +
      shell_quoted(config) + " -kernel " + shell_quoted(image);
  if (icount_shift) options += " -icount shift=" + std::to_string(*icount_shift) + ",align=off";
  if (!log_items.empty())
    options += " -d " + shell_quoted(log_items) + " -D " + shell_quoted(log_file);
  const test_support::CommandResult result = test_support::run_command(program, options);
  QemuRun run;
  run.console = result.output;
  run.timed_out = result.exit_code == 137;
  run.exit_status = run.timed_out ? -1 : result.exit_code;
  return run;
}

// Single quotes for the shell: 'it'\''s'.
std::string shell_quoted(const std::string& word) {
  std::string out = "'";
  for (const char c : word) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

bool read_file(const std::string& path, std::vector<std::uint8_t>& bytes, std::string& error) {
  // stdio, not istreambuf_iterator: GCC 12 -O3 sees a null dereference in the latter.
  const std::unique_ptr<FILE, int (*)(FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) {
    error = path + ": cannot open: " + std::strerror(errno);
    return false;
  }
  bytes.clear();
  std::array<std::uint8_t, 65536> buffer{};
  std::size_t got = 0;
  while ((got = std::fread(buffer.data(), 1, buffer.size(), file.get())) > 0) {
    bytes.insert(bytes.end(), buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(got));
  }
  if (std::ferror(file.get()) != 0) {
    error = path + ": reading failed";
    return false;
  }
  return true;
}

bool write_file(const std::string& path, std::span<const std::uint8_t> bytes, std::string& error) {
  hal::AtomicFile out;
  if (!out.open(path, error)) return false;
  out.write({reinterpret_cast<const char*>(bytes.data()), bytes.size()});
  return out.commit(error);
}

}  // namespace flyshift::pil
