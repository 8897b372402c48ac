#include "flyshift/hal/can_log_reader.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cstring>

namespace flyshift::hal {
namespace {

constexpr std::size_t kSniffBytes = 4096;

bool is_whitespace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

bool starts_with_ignoring_case(std::string_view text, std::string_view prefix) {
  if (text.size() < prefix.size()) return false;
  for (std::size_t i = 0; i < prefix.size(); ++i) {
    const char a = text[i];
    const char lowered = (a >= 'A' && a <= 'Z') ? static_cast<char>(a - 'A' + 'a') : a;
    if (lowered != prefix[i]) return false;
  }
  return true;
}

}  // namespace

std::optional<CanLogFormat> parse_can_log_format(std::string_view name) {
  if (name == "auto") return CanLogFormat::kAuto;
  if (name == "candump") return CanLogFormat::kCandump;
  if (name == "asc") return CanLogFormat::kAsc;
  return std::nullopt;
}

std::string_view can_log_format_name(CanLogFormat format) {
  switch (format) {
    case CanLogFormat::kCandump:
      return "candump";
    case CanLogFormat::kAsc:
      return "asc";
    case CanLogFormat::kAuto:
      break;
  }
  return "auto";
}

CanLogFormat detect_can_log_format(std::string_view head) {
  std::size_t p = 0;
  while (p < head.size() && is_whitespace(head[p]))
    ++p;
  const std::string_view line = head.substr(p, head.find('\n', p) - p);
  if (line.empty()) return CanLogFormat::kAuto;
  if (line[0] == '(' || line.starts_with("DROPCOUNT")) return CanLogFormat::kCandump;
  for (const std::string_view keyword :
       {"date ", "base ", "internal events", "no internal events", "begin triggerblock", "//"}) {
    if (starts_with_ignoring_case(line, keyword)) return CanLogFormat::kAsc;
  }
  // A headerless ASC: "  0.123456 1 ..." (digits, '.', digits, a blank).
  std::size_t q = 0;
  while (q < line.size() && line[q] >= '0' && line[q] <= '9')
    ++q;
  if (q == 0 || q >= line.size() || line[q] != '.') return CanLogFormat::kAuto;
  const std::size_t fraction = ++q;
  while (q < line.size() && line[q] >= '0' && line[q] <= '9')
    ++q;
  if (q == fraction || q >= line.size() || (line[q] != ' ' && line[q] != '\t')) {
    return CanLogFormat::kAuto;
  }
  return CanLogFormat::kAsc;
}

// The bytes taken to detect the format, then the rest of the source.
class CanLogReader::PrefixedSource final : public ByteSource {
 public:
  PrefixedSource(std::unique_ptr<ByteSource> inner, std::string prefix)
      : inner_(std::move(inner)), prefix_(std::move(prefix)) {}
  [[nodiscard]] std::size_t read(std::span<char> out) override {
    if (used_ < prefix_.size()) {
      const std::size_t n = std::min(out.size(), prefix_.size() - used_);
      std::memcpy(out.data(), prefix_.data() + used_, n);
      used_ += n;
      return n;
    }
    const std::size_t got = inner_->read(out);
    if (inner_->failed()) set_error(inner_->error());
    return got;
  }

 private:
  std::unique_ptr<ByteSource> inner_;
  std::string prefix_;
  std::size_t used_ = 0;
};

CanLogReader::CanLogReader(const std::string& path, CanLogFormat format, std::size_t buffer_bytes) {
  std::unique_ptr<ByteSource> raw = open_byte_source(path);
  if (raw->failed()) {
    open_error_ = raw->error();
    return;
  }
  compressed_ = dynamic_cast<GzipByteSource*>(raw.get()) != nullptr;
  struct stat info {};
  if (path != "-" && ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode)) {
    file_bytes_ = static_cast<std::uint64_t>(info.st_size);
  }
  // The first bytes (decompressed) decide the format; they are handed to the reader after.
  std::string head(kSniffBytes, '\0');
  std::size_t have = 0;
  while (have < head.size()) {
    const std::size_t got = raw->read({head.data() + have, head.size() - have});
    if (got == 0) break;
    have += got;
  }
  head.resize(have);
  if (raw->failed()) {
    open_error_ = raw->error();
    return;
  }
  if (format == CanLogFormat::kAuto) {
    if (head.empty()) {
      open_error_ = path + ": empty file, no CAN frames";
      return;
    }
    format = detect_can_log_format(head);
    if (format == CanLogFormat::kAuto) {
      const bool binary = std::any_of(head.begin(), head.end(), [](char c) {
        const auto u = static_cast<unsigned char>(c);
        return u == 0 || (u < 0x20 && c != '\n' && c != '\r' && c != '\t');
      });
      open_error_ =
          path + ":1: not a CAN log: " +
          (binary ? std::string("binary data (control bytes), neither candump nor ASC text")
                  : std::string("the first line is neither a candump line '(TIME) IFACE "
                                "ID#DATA' nor a Vector ASC header or event"));
      return;
    }
  }
  format_ = format;
  source_ = std::make_unique<PrefixedSource>(std::move(raw), std::move(head));
  if (format == CanLogFormat::kCandump) {
    candump_ = std::make_unique<CandumpReader>(*source_, buffer_bytes);
  } else {
    asc_ = std::make_unique<AscReader>(*source_, buffer_bytes);
  }
}

CanLogReader::~CanLogReader() = default;

bool CanLogReader::next(CandumpRecord& record) {
  if (candump_) return candump_->next(record);
  if (asc_) return asc_->next(record);
  return false;
}

void CanLogReader::set_error_handler(std::function<void(const LogLineError&)> handler) {
  if (candump_) {
    candump_->set_error_handler(std::move(handler));
  } else if (asc_) {
    asc_->set_error_handler(std::move(handler));
  }
}

const std::vector<LogLineError>& CanLogReader::errors() const {
  if (candump_) return candump_->errors();
  if (asc_) return asc_->errors();
  return no_errors_;
}

std::uint64_t CanLogReader::error_count() const {
  return candump_ ? candump_->error_count() : (asc_ ? asc_->error_count() : 0);
}
std::uint64_t CanLogReader::lines_read() const {
  return candump_ ? candump_->lines_read() : (asc_ ? asc_->lines_read() : 0);
}
std::uint64_t CanLogReader::frames_read() const {
  return candump_ ? candump_->frames_read() : (asc_ ? asc_->frames_read() : 0);
}
std::uint64_t CanLogReader::bytes_read() const {
  return candump_ ? candump_->bytes_read() : (asc_ ? asc_->bytes_read() : 0);
}
bool CanLogReader::io_failed() const {
  return candump_ ? candump_->io_failed() : (asc_ && asc_->io_failed());
}
const std::string& CanLogReader::io_error() const {
  if (candump_) return candump_->io_error();
  if (asc_) return asc_->io_error();
  return no_error_;
}

}  // namespace flyshift::hal
