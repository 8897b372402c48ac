#include "flyshift/hal/asc_log.hpp"

#include <algorithm>
#include <array>
#include <cstdio>
#include <limits>

#include "flyshift/hal/line_reader.hpp"

namespace flyshift::hal {
namespace {

constexpr std::uint8_t kAscFlagRemote = 0x10U;  // bit 4 of a CANFD line's <flags>
constexpr std::int64_t kMaxSeconds =
    (std::numeric_limits<std::int64_t>::max() - 999'999'999) / 1'000'000'000;

char lower(char c) {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// White-space separated tokens of one line, each with its column.
class Tokens {
 public:
  explicit Tokens(std::string_view line) : line_(line) {}
  // The next token, empty at the end of the line.
  std::string_view next() {
    while (p_ < line_.size() && is_blank(line_[p_]))
      ++p_;
    const std::size_t begin = p_;
    while (p_ < line_.size() && !is_blank(line_[p_]))
      ++p_;
    column_ = begin + 1;
    return line_.substr(begin, p_ - begin);
  }
  // Column of the token next() returned last (1-based).
  [[nodiscard]] std::size_t column() const { return column_; }
  [[nodiscard]] std::size_t end_column() const { return line_.size() + 1; }

 private:
  std::string_view line_;
  std::size_t p_ = 0;
  std::size_t column_ = 1;
};

AscLineKind fail(CandumpLineError& error, std::size_t column, const char* reason) {
  error.column = column;
  error.reason = reason;
  return AscLineKind::kError;
}

// Unsigned number in base 16 or 10; false when `text` is empty, has another character or
// exceeds `max`.
bool parse_number(std::string_view text, bool decimal, std::uint64_t max, std::uint64_t& value) {
  if (text.empty() || text.size() > 20) return false;
  std::uint64_t v = 0;
  const std::uint64_t base = decimal ? 10 : 16;
  for (const char c : text) {
    std::uint64_t digit = 0;
    if (c >= '0' && c <= '9') {
      digit = static_cast<std::uint64_t>(c - '0');
    } else if (!decimal && lower(c) >= 'a' && lower(c) <= 'f') {
      digit = static_cast<std::uint64_t>(lower(c) - 'a') + 10U;
    } else {
      return false;
    }
    if (digit > max || v > (max - digit) / base) return false;
    v = v * base + digit;
  }
  value = v;
  return true;
}

// "SECONDS.FRACTION" with 1..9 fraction digits.
bool parse_time(std::string_view text, std::int64_t& ns) {
  const std::size_t dot = text.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == text.size() ||
      text.size() - dot - 1 > 9) {
    return false;
  }
  std::uint64_t seconds = 0;
  std::uint64_t fraction = 0;
  if (!parse_number(text.substr(0, dot), true, static_cast<std::uint64_t>(kMaxSeconds), seconds) ||
      !parse_number(text.substr(dot + 1), true, 999'999'999, fraction)) {
    return false;
  }
  for (std::size_t d = text.size() - dot - 1; d < 9; ++d)
    fraction *= 10;
  ns = static_cast<std::int64_t>(seconds) * 1'000'000'000 + static_cast<std::int64_t>(fraction);
  return true;
}

bool is_decimal_number(std::string_view token) {
  return !token.empty() &&
         std::all_of(token.begin(), token.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool parse_direction(std::string_view token, CandumpDirection& direction) {
  if (equals_ignoring_case(token, "rx")) {
    direction = CandumpDirection::kRx;
    return true;
  }
  if (equals_ignoring_case(token, "tx")) {
    direction = CandumpDirection::kTx;
    return true;
  }
  return false;
}

// An identifier, extended with a trailing 'x'.
AscLineKind parse_id(std::string_view token, std::size_t column, const AscContext& context,
                     CanFrame& frame, CandumpLineError& error) {
  const bool extended = !token.empty() && lower(token.back()) == 'x';
  if (extended) token.remove_suffix(1);
  std::uint64_t id = 0;
  if (!parse_number(token, context.decimal, kExtendedIdMask, id)) {
    return fail(error, column,
                context.decimal ? "expected a decimal CAN identifier (extended: trailing 'x')"
                                : "expected a hex CAN identifier within 29 bits (extended: 'x')");
  }
  if (!extended && id > kStandardIdMask) {
    return fail(error, column, "standard identifier beyond 0x7FF (extended ids end in 'x')");
  }
  frame.id = static_cast<std::uint32_t>(id);
  frame.set(CanFlag::kExtended, extended);
  return AscLineKind::kFrame;
}

// An ASC error frame: no error class, no data.
AscLineKind error_frame(CanFrame& frame) {
  frame.set(CanFlag::kError);
  frame.id = 0;
  frame.length = 0;
  return AscLineKind::kFrame;
}

// `count` data bytes from the tokens.
AscLineKind parse_bytes(Tokens& tokens, std::size_t count, const AscContext& context,
                        CanFrame& frame, CandumpLineError& error) {
  for (std::size_t k = 0; k < count; ++k) {
    const std::string_view token = tokens.next();
    if (token.empty()) return fail(error, tokens.column(), "fewer data bytes than the length");
    std::uint64_t byte = 0;
    if (!parse_number(token, context.decimal, 0xFF, byte)) {
      return fail(error, tokens.column(), "expected a data byte");
    }
    frame.data[k] = static_cast<std::uint8_t>(byte);
  }
  frame.length = static_cast<std::uint8_t>(count);
  return AscLineKind::kFrame;
}

AscLineKind parse_header(std::string_view first, Tokens& tokens, AscContext& context) {
  if (equals_ignoring_case(first, "base")) {
    const std::string_view base = tokens.next();
    context.decimal = equals_ignoring_case(base, "dec");
    if (equals_ignoring_case(tokens.next(), "timestamps")) {
      context.relative_timestamps = equals_ignoring_case(tokens.next(), "relative");
    }
  } else if (equals_ignoring_case(first, "begin")) {
    context.last_timestamp_ns = 0;
  }
  return AscLineKind::kHeader;
}

AscLineKind parse_classic(Tokens& tokens, const AscContext& context, CanFrame& frame,
                          AscLineInfo& info, CandumpLineError& error) {
  const std::string_view id = tokens.next();
  const std::size_t id_column = tokens.column();
  if (equals_ignoring_case(id, "errorframe")) {
    return error_frame(frame);
  }
  const std::string_view direction = tokens.next();
  if (!parse_direction(direction, info.direction)) return AscLineKind::kEvent;
  if (parse_id(id, id_column, context, frame, error) == AscLineKind::kError) {
    return AscLineKind::kError;
  }
  const std::string_view kind = tokens.next();
  if (!kind.empty() && lower(kind[0]) == 'r') {
    frame.set(CanFlag::kRtr);
    frame.length = 0;
    const std::string_view dlc_token = tokens.next();
    if (is_decimal_number(dlc_token)) {
      std::uint64_t dlc = 0;
      if (!parse_number(dlc_token, context.decimal, 8, dlc)) {
        return fail(error, tokens.column(), "remote frame DLC beyond 8");
      }
      frame.length = static_cast<std::uint8_t>(dlc);
    }
    return AscLineKind::kFrame;
  }
  if (kind.size() != 1 || lower(kind[0]) != 'd') {
    return fail(error, tokens.column(), "expected 'd' (data) or 'r' (remote) after Rx/Tx");
  }
  std::uint64_t dlc = 0;
  // Up to 64 (0x40): python-can reads such a classic line too, its first 8 bytes.
  if (!parse_number(tokens.next(), context.decimal, 64, dlc)) {
    return fail(error, tokens.column(), "expected a DLC 0..F (at most 64)");
  }
  return parse_bytes(tokens, std::min<std::size_t>(dlc, kClassicMaxLength), context, frame, error);
}

AscLineKind parse_fd(Tokens& tokens, const AscContext& context, CanFrame& frame, AscLineInfo& info,
                     CandumpLineError& error) {
  info.channel = tokens.next();
  if (!is_decimal_number(info.channel)) {
    return fail(error, tokens.column(), "expected the channel number after CANFD");
  }
  if (!parse_direction(tokens.next(), info.direction)) {
    return fail(error, tokens.column(), "expected Rx or Tx");
  }
  const std::string_view id = tokens.next();
  const std::size_t id_column = tokens.column();
  if (equals_ignoring_case(id, "errorframe")) {
    return error_frame(frame);
  }
  if (parse_id(id, id_column, context, frame, error) == AscLineKind::kError) {
    return AscLineKind::kError;
  }
  std::string_view brs = tokens.next();
  if (!is_decimal_number(brs)) brs = tokens.next();  // a symbolic message name came first
  const std::string_view esi = tokens.next();
  if ((brs != "0" && brs != "1") || (esi != "0" && esi != "1")) {
    return fail(error, tokens.column(), "expected the BRS and ESI bits (0 or 1)");
  }
  std::uint64_t dlc = 0;
  if (!parse_number(tokens.next(), false, 15, dlc)) {
    return fail(error, tokens.column(), "expected a CAN FD DLC 0..f");
  }
  std::uint64_t length = 0;
  const std::string_view length_token = tokens.next();
  const std::size_t length_column = tokens.column();
  if (!parse_number(length_token, true, kFdMaxLength, length) || !is_valid_fd_length(length)) {
    return fail(error, length_column,
                "expected the data length 0..8, 12, 16, 20, 24, 32, 48 or 64");
  }
  if (length == 0) {
    // Zero bytes: a remote frame if <flags> (three fields on) has the remote bit.
    static_cast<void>(tokens.next());
    static_cast<void>(tokens.next());
    std::uint64_t flags = 0;
    if (parse_number(tokens.next(), false, 0xFFFFFFFFU, flags) && (flags & kAscFlagRemote) != 0U) {
      frame.set(CanFlag::kRtr);
      frame.length = static_cast<std::uint8_t>(std::min<std::uint64_t>(dlc, 8));
      return AscLineKind::kFrame;
    }
  } else if (fd_dlc_to_length(static_cast<std::uint8_t>(dlc)) != length) {
    return fail(error, length_column, "the data length does not match the DLC");
  }
  frame.set(CanFlag::kFd);
  frame.set(CanFlag::kBrs, brs == "1");
  frame.set(CanFlag::kEsi, esi == "1");
  return parse_bytes(tokens, length, context, frame, error);
}

}  // namespace

AscLineKind parse_asc_line(std::string_view line, AscContext& context, CanFrame& frame,
                           AscLineInfo& info, CandumpLineError& error) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  Tokens tokens(line);
  const std::string_view first = tokens.next();
  if (first.empty()) return AscLineKind::kBlank;
  if (first.starts_with("//")) return AscLineKind::kHeader;
  for (const std::string_view keyword : {"date", "base", "internal", "no", "begin", "end"}) {
    if (equals_ignoring_case(first, keyword)) return parse_header(first, tokens, context);
  }
  std::int64_t timestamp_ns = 0;
  if (!parse_time(first, timestamp_ns)) {
    return fail(error, tokens.column(),
                "expected a timestamp (seconds.fraction) or an ASC header keyword");
  }
  if (context.relative_timestamps) timestamp_ns += context.last_timestamp_ns;
  if (timestamp_ns < 0) return fail(error, 1, "timestamp beyond the year 2262");
  const std::string_view second = tokens.next();
  frame.flags = 0;
  frame.timestamp_ns = timestamp_ns;
  info.direction = CandumpDirection::kUnknown;
  AscLineKind kind = AscLineKind::kEvent;
  if (equals_ignoring_case(second, "canfd")) {
    kind = parse_fd(tokens, context, frame, info, error);
  } else if (is_decimal_number(second)) {
    info.channel = second;
    kind = parse_classic(tokens, context, frame, info, error);
  }
  if (kind != AscLineKind::kError) context.last_timestamp_ns = timestamp_ns;
  return kind;
}

std::string asc_header() {
  return "date Thu Jan 1 00:00:00.000 1970\n"
         "base hex  timestamps absolute\n"
         "internal events logged\n"
         "// written by flyshift\n"
         "Begin Triggerblock Thu Jan 1 00:00:00.000 1970\n";
}

std::size_t format_asc_line(const CanFrame& frame, std::string_view channel,
                            CandumpDirection direction, std::span<char> out) {
  if (out.size() < kAscMaxLineLengthWithoutChannel + channel.size()) return 0;
  const char* dir = direction == CandumpDirection::kTx ? "Tx" : "Rx";
  const auto ns = static_cast<unsigned long long>(std::max<std::int64_t>(frame.timestamp_ns, 0));
  const unsigned long long seconds = ns / 1'000'000'000U;
  const unsigned long long micros = (ns % 1'000'000'000U) / 1000U;
  const int channel_length = static_cast<int>(channel.size());
  std::array<char, 16> id{};
  std::snprintf(id.data(), id.size(), "%X%s", static_cast<unsigned>(frame.id),
                frame.is_extended() ? "x" : "");
  int n = 0;
  // Where the next snprintf writes and how much room it has (n never exceeds the size:
  // the buffer holds the longest line).
  const auto at = [&] { return out.data() + n; };
  const auto room = [&] { return out.size() - static_cast<std::size_t>(n); };
  if (frame.is_fd()) {
    n += std::snprintf(at(), room(), "%4llu.%06llu CANFD %3.*s %s %9s %32s %d %d %x %2u", seconds,
                       micros, channel_length, channel.data(), dir, id.data(), "",
                       frame.has(CanFlag::kBrs) ? 1 : 0, frame.has(CanFlag::kEsi) ? 1 : 0,
                       static_cast<unsigned>(fd_length_to_dlc(frame.length)),
                       static_cast<unsigned>(frame.length));
    for (std::size_t k = 0; k < frame.length; ++k)
      n += std::snprintf(at(), room(), " %02X", static_cast<unsigned>(frame.data[k]));
    n += std::snprintf(at(), room(), "   0 0 %x 0 0 0 0 0\n",
                       frame.has(CanFlag::kBrs) ? 0x3000U : 0x1000U);
  } else if (frame.is_error()) {
    n += std::snprintf(at(), room(), "%4llu.%06llu %.*s ErrorFrame\n", seconds, micros,
                       channel_length, channel.data());
  } else if (frame.is_rtr()) {
    n += std::snprintf(at(), room(), "%4llu.%06llu %.*s  %-15s %-4s r %u\n", seconds, micros,
                       channel_length, channel.data(), id.data(), dir,
                       static_cast<unsigned>(frame.length));
  } else {
    n += std::snprintf(at(), room(), "%4llu.%06llu %.*s  %-15s %-4s d %u", seconds, micros,
                       channel_length, channel.data(), id.data(), dir,
                       static_cast<unsigned>(frame.length));
    for (std::size_t k = 0; k < frame.length; ++k)
      n += std::snprintf(at(), room(), " %02X", static_cast<unsigned>(frame.data[k]));
    n += std::snprintf(at(), room(), "\n");
  }
  return n > 0 && static_cast<std::size_t>(n) < out.size() ? static_cast<std::size_t>(n) : 0;
}

AscReader::AscReader(ByteSource& source, std::size_t buffer_bytes) : lines_(source, buffer_bytes) {}

bool AscReader::next(CandumpRecord& record) {
  std::string_view line;
  AscLineInfo info;
  CandumpLineError error;
  while (lines_.next(line)) {
    if (lines_.too_long()) {
      errors_.report(lines_.line_number(), line, 1, "line longer than the read buffer");
      continue;
    }
    switch (parse_asc_line(line, context_, record.frame, info, error)) {
      case AscLineKind::kFrame:
        record.interface = info.channel;
        record.direction = info.direction;
        record.line_number = lines_.line_number();
        ++frames_read_;
        return true;
      case AscLineKind::kEvent:
        ++events_skipped_;
        break;
      case AscLineKind::kHeader:
      case AscLineKind::kBlank:
        break;
      case AscLineKind::kError:
        errors_.report(lines_.line_number(), line, error.column, error.reason);
        break;
    }
  }
  return false;
}

}  // namespace flyshift::hal
