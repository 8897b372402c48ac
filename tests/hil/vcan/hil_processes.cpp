#include "hil_processes.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "flyshift/hal/candump_log.hpp"

namespace flyshift::hil_test {

Output run(const std::vector<std::string>& argv, int give_up_ms) {
  Output out;
  vcan_test::ChildProcess child(argv);
  if (!child.started()) return out;
  std::string line;
  while (child.read_line(line, give_up_ms)) {
    out.text += line;
    out.text += '\n';
  }
  out.status = child.wait();
  return out;
}

Background::Background(const std::vector<std::string>& argv, std::string output_file)
    : child_(argv), output_file_(std::move(output_file)) {
  if (child_.started()) reader_ = std::thread([this] { drain(); });
}

Background::~Background() {
  if (reader_.joinable()) {
    child_.kill();
    reader_.join();
  }
}

void Background::drain() {
  std::ofstream file;
  if (!output_file_.empty()) file.open(output_file_, std::ios::binary | std::ios::trunc);
  std::string line;
  while (child_.read_line(line, 3'600'000)) {
    if (file.is_open()) file << line << '\n';
    const std::lock_guard<std::mutex> lock(mutex_);
    ++lines_;
    if (!file.is_open() || output_.size() < 4096) {
      output_ += line;
      output_ += '\n';
    }
  }
  const std::lock_guard<std::mutex> lock(mutex_);
  ended_ = true;
}

std::size_t Background::lines() {
  const std::lock_guard<std::mutex> lock(mutex_);
  return lines_;
}

std::string Background::output_so_far() {
  const std::lock_guard<std::mutex> lock(mutex_);
  return output_;
}

bool Background::wait_for(const std::string& words, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < end) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (output_.find(words) != std::string::npos) return true;
      if (ended_) return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

Output Background::stop() {
  child_.kill();
  return finish();
}

Output Background::finish() {
  Output out;
  out.status = child_.wait();
  if (reader_.joinable()) reader_.join();
  out.text = output_so_far();
  return out;
}

std::string scratch_dir(const std::string& name) {
  const char* base = std::getenv("TMPDIR");  // NOLINT(concurrency-mt-unsafe)
  std::string pattern = std::string(base != nullptr && *base != '\0' ? base : "/tmp") +
                        "/flyshift-hil-" + name + "-XXXXXX";
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  if (::mkdtemp(buffer.data()) == nullptr) return {};
  return buffer.data();
}

std::vector<LoggedFrame> read_candump(const std::string& path, std::vector<std::string>& errors) {
  std::vector<LoggedFrame> frames;
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    errors.push_back(path + ": cannot open");
    return frames;
  }
  hal::CandumpReader reader(file);
  reader.set_error_handler([&](const hal::CandumpError& e) {
    errors.push_back(path + ":" + std::to_string(e.line_number) + ": " + e.reason + ": " + e.line);
  });
  hal::CandumpRecord record;
  while (reader.next(record))
    frames.push_back({record.frame.timestamp_ns, record.frame});
  return frames;
}

bool is_tcu_id(std::uint32_t id) {
  switch (id) {
    case 0x080:
    case 0x0C0:
    case 0x100:
    case 0x200:
    case 0x300:
    case 0x310:
    case 0x400:
      return true;
    default:
      return false;
  }
}

bool is_hil_id(std::uint32_t id) {
  return id == 0x010 || id == 0x011 || id == 0x7E0 || id == 0x7E1;
}

std::string frame_text(const hal::CanFrame& frame) {
  std::array<char, 256> buffer{};
  const std::size_t n = hal::format_candump_line(frame, "x", buffer);
  const std::string line(buffer.data(), n);
  const std::size_t at = line.find(" x ");
  return at == std::string::npos ? line : line.substr(at + 3, line.size() - at - 4);
}

std::map<std::int64_t, std::vector<hal::CanFrame>> steps_by_tick(
    const std::vector<LoggedFrame>& log) {
  std::map<std::int64_t, std::vector<hal::CanFrame>> steps;
  std::vector<hal::CanFrame> before_tick;  // the vehicle frames of the coming step
  std::int64_t current = -1;
  for (const LoggedFrame& f : log) {
    const hal::CanFrame& frame = f.frame;
    if (frame.is_error() || frame.is_extended()) continue;
    if (frame.id == 0x010 && frame.length >= 4) {
      current = static_cast<std::int64_t>(frame.data[0]) |
                (static_cast<std::int64_t>(frame.data[1]) << 8) |
                (static_cast<std::int64_t>(frame.data[2]) << 16) |
                (static_cast<std::int64_t>(frame.data[3]) << 24);
      std::vector<hal::CanFrame>& step = steps[current];
      step.insert(step.end(), before_tick.begin(), before_tick.end());
      before_tick.clear();
      continue;
    }
    if (is_hil_id(frame.id)) continue;
    if (is_tcu_id(frame.id) && current >= 0) {
      steps[current].push_back(frame);
    } else {
      before_tick.push_back(frame);
    }
  }
  return steps;
}

std::map<std::int64_t, std::vector<hal::CanFrame>> steps_by_timestamp(
    const std::vector<LoggedFrame>& log, std::int64_t step_ns) {
  std::map<std::int64_t, std::vector<hal::CanFrame>> steps;
  for (const LoggedFrame& f : log) {
    if (f.frame.is_error() || is_hil_id(f.frame.id)) continue;
    steps[(f.timestamp_ns + step_ns / 2) / step_ns].push_back(f.frame);
  }
  return steps;
}

ReportFigures report_figures(const std::string& report) {
  ReportFigures figures;
  std::istringstream lines(report);
  std::string line;
  while (std::getline(lines, line)) {
    double t = 0.0;
    if (std::sscanf(line.c_str(), "  time 10 -> 100 km/h : %lf s", &t) == 1) {
      figures.time_10_100_s = t;
    }
    ShiftFigures shift;
    if (std::sscanf(line.c_str(), "  %d -> %d %lf %lf", &shift.from, &shift.to, &shift.start_s,
                    &shift.duration_s) == 4) {
      figures.shifts.push_back(shift);
    }
    unsigned long long steps = 0;
    unsigned long long violations = 0;
    if (std::sscanf(line.c_str(), "  safety invariants: %llu steps checked, %llu violations",
                    &steps, &violations) == 2) {
      figures.violations = violations;
    }
  }
  return figures;
}

std::string summary_lines(const std::string& report) {
  std::istringstream lines(report);
  std::string line;
  std::string summary;
  bool in = false;
  while (std::getline(lines, line)) {
    if (line.rfind("  time 10 -> 100", 0) == 0) in = true;
    if (in) summary += line + "\n";
    if (in && line.rfind("  clutch energy total", 0) == 0) break;
  }
  return summary;
}

}  // namespace flyshift::hil_test
