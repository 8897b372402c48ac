#include "flyshift/hal/candump_log.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>
#include <ostream>
#include <utility>

#include "flyshift/hal/line_reader.hpp"

namespace flyshift::hal {
namespace {

constexpr std::uint32_t kCanErrFlag = 0x20000000U;  // linux/can.h CAN_ERR_FLAG
constexpr std::uint8_t kNotHex = 0xFFU;
constexpr std::uint8_t kFdFlagBrs = 0x1U;  // linux/can.h CANFD_BRS
constexpr std::uint8_t kFdFlagEsi = 0x2U;  // linux/can.h CANFD_ESI
constexpr std::int64_t kMaxTimestampSeconds =
    (std::numeric_limits<std::int64_t>::max() - 999'999'999) / 1'000'000'000;

constexpr std::array<std::uint8_t, 256> make_hex_table() {
  std::array<std::uint8_t, 256> table{};
  for (auto& entry : table) {
    entry = kNotHex;
  }
  for (std::uint8_t d = 0; d < 10; ++d) {
    table[static_cast<std::uint8_t>('0' + d)] = d;
  }
  for (std::uint8_t d = 0; d < 6; ++d) {
    table[static_cast<std::uint8_t>('A' + d)] = static_cast<std::uint8_t>(10 + d);
    table[static_cast<std::uint8_t>('a' + d)] = static_cast<std::uint8_t>(10 + d);
  }
  return table;
}
constexpr std::array<std::uint8_t, 256> kHexValue = make_hex_table();

inline std::uint8_t hex_value(char c) {
  return kHexValue[static_cast<unsigned char>(c)];
}
inline bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// A cursor over one line that knows its column, so that every error can say where.
class Cursor {
 public:
  explicit Cursor(std::string_view text)
      : begin_(text.data()), p_(text.data()), end_(text.data() + text.size()) {}
  [[nodiscard]] bool at_end() const { return p_ == end_; }
  [[nodiscard]] char peek() const { return p_ == end_ ? '\0' : *p_; }
  void advance() { ++p_; }
  [[nodiscard]] const char* position() const { return p_; }
  [[nodiscard]] std::size_t column() const { return static_cast<std::size_t>(p_ - begin_) + 1; }
  void skip_blanks() {
    while (p_ != end_ && is_blank(*p_)) {
      ++p_;
    }
  }
  [[nodiscard]] std::string_view remaining() const {
    return {p_, static_cast<std::size_t>(end_ - p_)};
  }

 private:
  const char* begin_;
  const char* p_;
  const char* end_;
};

CandumpLineKind fail(CandumpLineError& error, const Cursor& at, const char* reason) {
  error.column = at.column();
  error.reason = reason;
  return CandumpLineKind::kError;
}

// "(seconds.fraction)" with 1..9 fraction digits.
bool parse_timestamp(Cursor& cursor, std::int64_t& timestamp_ns, CandumpLineError& error) {
  if (cursor.peek() != '(') {
    (void)fail(error, cursor, "expected '(' opening the timestamp");
    return false;
  }
  cursor.advance();
  std::int64_t seconds = 0;
  int second_digits = 0;
  while (is_digit(cursor.peek())) {
    ++second_digits;
    seconds = seconds * 10 + (cursor.peek() - '0');
    // Nanoseconds in an int64 reach to 2262-04-11: later stamps cannot be represented.
    if (seconds > kMaxTimestampSeconds) {
      (void)fail(error, cursor, "timestamp seconds too large (beyond the year 2262)");
      return false;
    }
    cursor.advance();
  }
  if (second_digits == 0) {
    (void)fail(error, cursor, "expected digits of the timestamp seconds");
    return false;
  }
  if (cursor.peek() != '.') {
    (void)fail(error, cursor, "expected '.' in the timestamp");
    return false;
  }
  cursor.advance();
  std::int64_t fraction = 0;
  int fraction_digits = 0;
  while (is_digit(cursor.peek())) {
    if (++fraction_digits > 9) {
      (void)fail(error, cursor, "more than 9 fraction digits in the timestamp");
      return false;
    }
    fraction = fraction * 10 + (cursor.peek() - '0');
    cursor.advance();
  }
  if (fraction_digits == 0) {
    (void)fail(error, cursor, "expected fraction digits in the timestamp");
    return false;
  }
  if (cursor.peek() != ')') {
    (void)fail(error, cursor, "expected ')' closing the timestamp");
    return false;
  }
  cursor.advance();
  for (int d = fraction_digits; d < 9; ++d) {
    fraction *= 10;
  }
  timestamp_ns = seconds * 1'000'000'000 + fraction;
  return true;
}

// Hex bytes, optionally separated by '.', up to `max_length`; stops at a blank, '_' or
// the end of the line.
bool parse_data(Cursor& cursor, std::size_t max_length, CanFrame& frame, CandumpLineError& error) {
  std::size_t length = 0;
  while (!cursor.at_end()) {
    const char c = cursor.peek();
    if (is_blank(c) || c == '_') {
      break;
    }
    if (c == '.' && length > 0) {
      cursor.advance();
      continue;
    }
    if (length == max_length) {
      (void)fail(error, cursor,
                 max_length == kClassicMaxLength ? "more than 8 data bytes in a classic frame"
                                                 : "more than 64 data bytes in a CAN FD frame");
      return false;
    }
    const std::uint8_t high = hex_value(c);
    if (high == kNotHex) {
      (void)fail(error, cursor, "expected a hex digit in the data");
      return false;
    }
    cursor.advance();
    const std::uint8_t low = hex_value(cursor.peek());
    if (low == kNotHex) {
      (void)fail(error, cursor, "odd number of hex digits in the data");
      return false;
    }
    cursor.advance();
    frame.data[length++] = static_cast<std::uint8_t>((high << 4U) | low);
  }
  frame.length = static_cast<std::uint8_t>(length);
  return true;
}

CandumpLineKind parse_drop_count(Cursor cursor, CandumpLineInfo& info, CandumpLineError& error) {
  constexpr std::string_view kPrefix = "DROPCOUNT: dropped ";
  if (!cursor.remaining().starts_with(kPrefix)) {
    for (std::size_t i = 0; i < kPrefix.size() && cursor.peek() == kPrefix[i]; ++i) {
      cursor.advance();
    }
    return fail(error, cursor, "malformed DROPCOUNT line (expected 'DROPCOUNT: dropped N')");
  }
  for (std::size_t i = 0; i < kPrefix.size(); ++i) {
    cursor.advance();
  }
  std::uint64_t count = 0;
  int digits = 0;
  while (is_digit(cursor.peek())) {
    if (++digits > 19) {
      return fail(error, cursor, "DROPCOUNT count too large");
    }
    count = count * 10 + static_cast<std::uint64_t>(cursor.peek() - '0');
    cursor.advance();
  }
  if (digits == 0) {
    return fail(error, cursor, "expected the number of dropped frames");
  }
  info.dropped_frames = count;
  info.interface = {};
  info.direction = CandumpDirection::kUnknown;
  return CandumpLineKind::kDropCount;
}

// Eight ASCII decimal digits at `text` to their value, all at once in a 64-bit word (SWAR):
// false unless every one of the eight bytes is a digit.
bool eight_digits(const char* text, std::uint64_t& value) {
  std::uint64_t word = 0;
  std::memcpy(&word, text, sizeof word);  // little-endian: text[0] in the lowest byte
  constexpr std::uint64_t kZeros = 0x3030303030303030ULL;
  constexpr std::uint64_t kHighNibbles = 0xF0F0F0F0F0F0F0F0ULL;
  // Each byte 0x30..0x39: its high nibble is 3, and adding 6 does not carry into it.
  if ((word & kHighNibbles) != kZeros ||
      ((word + 0x0606060606060606ULL) & kHighNibbles) != kZeros) {
    return false;
  }
  word -= kZeros;  // eight digit values d0 (first, lowest byte) .. d7
  // Pairs: byte 2k becomes 10*d(2k) + d(2k+1); then quads, then the eight.
  word = (word * 10 + (word >> 8)) & 0x00FF00FF00FF00FFULL;
  word = (word * 100 + (word >> 16)) & 0x0000FFFF0000FFFFULL;
  word = (word * 10000 + (word >> 32)) & 0x00000000FFFFFFFFULL;
  value = word;
  return true;
}

// The common line, `(SECONDS.UUUUUU) IFACE III#DD..` or with an 8-digit extended id, parsed
// in one pass without per-character bounds checks: most of what a log reader costs. Any
// other shape (or anything odd) returns false, and the general parser below decides, so
// the fast path accepts only lines that the general one reads to the same frame.
bool parse_common_line(std::string_view line, CanFrame& frame, CandumpLineInfo& info) {
  const char* p = line.data();
  const char* const end = p + line.size();
  if (end != p && end[-1] == '\r') return false;
  // Shortest: "(0.000000) i 123#" = 17 characters.
  if (line.size() < 17 || *p != '(') return false;
  ++p;
  std::int64_t seconds = 0;
  std::uint64_t eight = 0;
  if (line.size() >= 19 && p[10] == '.' && eight_digits(p, eight) && is_digit(p[8]) &&
      is_digit(p[9])) {
    // candump's own form, ten digits of seconds: eight at once, then two.
    seconds =
        static_cast<std::int64_t>(eight * 100U) + std::int64_t{p[8] - '0'} * 10 + (p[9] - '0');
    p += 10;
  } else {
    const char* digits_begin = p;
    // At most 11 digits are read (an int64 holds them); more than 10 are the general parser's.
    while (p < end && is_digit(*p) && p - digits_begin <= 10)
      seconds = seconds * 10 + (*p++ - '0');
    const std::ptrdiff_t second_digits = p - digits_begin;
    if (second_digits == 0 || second_digits > 10) return false;
  }
  if (seconds > kMaxTimestampSeconds) return false;
  if (end - p < 9 || *p != '.') return false;
  std::int64_t micros = 0;
  for (int k = 1; k <= 6; ++k) {
    if (!is_digit(p[k])) return false;
    micros = micros * 10 + (p[k] - '0');
  }
  p += 7;
  if (*p != ')' || p[1] != ' ') return false;
  p += 2;
  const char* interface_begin = p;
  while (p < end && *p != ' ') {
    if (*p == '\t') return false;
    ++p;
  }
  if (p == interface_begin || p == end) return false;
  info.interface = {interface_begin, static_cast<std::size_t>(p - interface_begin)};
  ++p;
  std::uint32_t id = 0;
  const char* id_begin = p;
  while (p < end) {
    const std::uint8_t digit = hex_value(*p);
    if (digit == kNotHex) break;
    id = (id << 4U) | digit;
    ++p;
    if (p - id_begin > 8) return false;
  }
  if (p == end || *p != '#') return false;
  const std::ptrdiff_t id_digits = p - id_begin;
  std::uint8_t flags = 0;
  if (id_digits == 3) {
    if (id > kStandardIdMask) return false;
  } else if (id_digits == 8) {
    if (id > kExtendedIdMask) return false;  // also the error flag
    flags = static_cast<std::uint8_t>(CanFlag::kExtended);
  } else {
    return false;
  }
  ++p;
  const auto hex_chars = static_cast<std::size_t>(end - p);
  if (hex_chars > 2 * kClassicMaxLength || (hex_chars & 1U) != 0U) return false;
  const std::size_t length = hex_chars / 2;
  for (std::size_t k = 0; k < length; ++k) {
    const std::uint8_t high = hex_value(p[2 * k]);
    const std::uint8_t low = hex_value(p[2 * k + 1]);
    if (high == kNotHex || low == kNotHex) return false;
    frame.data[k] = static_cast<std::uint8_t>((high << 4U) | low);
  }
  frame.timestamp_ns = seconds * 1'000'000'000 + micros * 1000;
  frame.id = id;
  frame.flags = flags;
  frame.length = static_cast<std::uint8_t>(length);
  info.direction = CandumpDirection::kUnknown;
  info.dropped_frames = 0;
  return true;
}

}  // namespace

CandumpLineKind parse_candump_line(std::string_view line, CanFrame& frame, CandumpLineInfo& info,
                                   CandumpLineError& error) {
  if (parse_common_line(line, frame, info)) return CandumpLineKind::kFrame;
  if (!line.empty() && line.back() == '\r') {
    line.remove_suffix(1);
  }
  Cursor cursor(line);
  cursor.skip_blanks();
  if (cursor.at_end()) {
    return CandumpLineKind::kBlank;
  }
  if (cursor.peek() == 'D') {
    return parse_drop_count(cursor, info, error);
  }

  std::int64_t timestamp_ns = 0;
  if (!parse_timestamp(cursor, timestamp_ns, error)) {
    return CandumpLineKind::kError;
  }
  if (!is_blank(cursor.peek())) {
    return fail(error, cursor, "expected a blank after the timestamp");
  }
  cursor.skip_blanks();

  const char* interface_begin = cursor.position();
  while (!cursor.at_end() && !is_blank(cursor.peek())) {
    cursor.advance();
  }
  if (cursor.position() == interface_begin) {
    return fail(error, cursor, "expected an interface name");
  }
  info.interface = {interface_begin, static_cast<std::size_t>(cursor.position() - interface_begin)};
  cursor.skip_blanks();

  // Identifier: 3 hex digits standard, 8 extended (or an error frame with CAN_ERR_FLAG).
  const std::size_t id_column = cursor.column();
  std::uint32_t raw_id = 0;
  int id_digits = 0;
  for (std::uint8_t digit = hex_value(cursor.peek()); digit != kNotHex;
       digit = hex_value(cursor.peek())) {
    if (++id_digits > 8) {
      return fail(error, cursor, "identifier longer than 8 hex digits");
    }
    raw_id = (raw_id << 4U) | digit;
    cursor.advance();
  }
  if (cursor.peek() != '#') {
    return fail(
        error, cursor,
        id_digits == 0 ? "expected a hex CAN identifier" : "expected '#' after the identifier");
  }
  frame.timestamp_ns = timestamp_ns;
  frame.flags = 0;
  if (id_digits == 3) {
    if (raw_id > kStandardIdMask) {
      error.column = id_column;
      error.reason = "standard (3-digit) identifier beyond 0x7FF";
      return CandumpLineKind::kError;
    }
    frame.id = raw_id;
  } else if (id_digits == 8) {
    if ((raw_id & kCanErrFlag) != 0U) {
      frame.id = raw_id & ~kCanErrFlag;
      frame.set(CanFlag::kError);
    } else {
      frame.id = raw_id;
      frame.set(CanFlag::kExtended);
    }
    if (frame.id > kExtendedIdMask) {
      error.column = id_column;
      error.reason = "extended (8-digit) identifier beyond 29 bits";
      return CandumpLineKind::kError;
    }
  } else {
    error.column = id_column;
    error.reason = "identifier must have 3 (standard) or 8 (extended) hex digits";
    return CandumpLineKind::kError;
  }
  cursor.advance();  // '#'

  if (cursor.peek() == '#') {  // CAN FD
    if (frame.is_error()) {
      return fail(error, cursor, "error frame written as CAN FD");
    }
    cursor.advance();
    const std::uint8_t fd_flags = hex_value(cursor.peek());
    if (fd_flags == kNotHex) {
      return fail(error, cursor, "expected the CAN FD flags nibble after '##'");
    }
    cursor.advance();
    frame.set(CanFlag::kFd);
    frame.set(CanFlag::kBrs, (fd_flags & kFdFlagBrs) != 0U);
    frame.set(CanFlag::kEsi, (fd_flags & kFdFlagEsi) != 0U);
    const std::size_t data_column = cursor.column();
    if (!parse_data(cursor, kFdMaxLength, frame, error)) {
      return CandumpLineKind::kError;
    }
    if (!is_valid_fd_length(frame.length)) {
      error.column = data_column;
      error.reason = "CAN FD length is not one of 0..8, 12, 16, 20, 24, 32, 48, 64";
      return CandumpLineKind::kError;
    }
  } else if (cursor.peek() == 'R' || cursor.peek() == 'r') {  // remote frame
    cursor.advance();
    frame.set(CanFlag::kRtr);
    frame.length = 0;
    if (is_digit(cursor.peek())) {
      const auto dlc = static_cast<std::uint8_t>(cursor.peek() - '0');
      if (dlc > 8U) {
        return fail(error, cursor, "remote frame DLC beyond 8");
      }
      frame.length = dlc;
      cursor.advance();
    }
  } else {
    if (!parse_data(cursor, kClassicMaxLength, frame, error)) {
      return CandumpLineKind::kError;
    }
    if (cursor.peek() == '_') {  // len8_dlc of an 8-byte classic frame: DLC 9..F
      if (frame.length != 8U) {
        return fail(error, cursor, "'_<dlc>' suffix on a frame without 8 bytes");
      }
      cursor.advance();
      const std::uint8_t dlc = hex_value(cursor.peek());
      if (dlc == kNotHex || dlc < 9U) {
        return fail(error, cursor, "expected a DLC 9..F after '_'");
      }
      cursor.advance();
    }
  }

  info.direction = CandumpDirection::kUnknown;
  info.dropped_frames = 0;
  if (cursor.at_end()) {
    return CandumpLineKind::kFrame;
  }
  if (!is_blank(cursor.peek())) {
    return fail(error, cursor, "unexpected character after the frame");
  }
  cursor.skip_blanks();
  if (cursor.at_end()) {
    return CandumpLineKind::kFrame;
  }
  // python-can's CanutilsLogWriter adds the direction: R(eceived) or T(ransmitted).
  const char direction = cursor.peek();
  if (direction == 'R' || direction == 'T') {
    cursor.advance();
    cursor.skip_blanks();
    if (cursor.at_end()) {
      info.direction = direction == 'R' ? CandumpDirection::kRx : CandumpDirection::kTx;
      return CandumpLineKind::kFrame;
    }
  }
  return fail(error, cursor,
              "unexpected text after the frame (only a direction R or T may follow)");
}

namespace {

constexpr std::array<char, 16> kHexDigits{'0', '1', '2', '3', '4', '5', '6', '7',
                                          '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

char* put_hex(char* out, std::uint32_t value, int digits) {
  for (int i = digits - 1; i >= 0; --i) {
    out[i] = kHexDigits[value & 0xFU];
    value >>= 4U;
  }
  return out + digits;
}

char* put_decimal(char* out, std::uint64_t value, int min_digits) {
  std::array<char, 20> reversed{};
  int n = 0;
  do {
    reversed[static_cast<std::size_t>(n++)] = static_cast<char>('0' + value % 10);
    value /= 10;
  } while (value != 0);
  while (n < min_digits) {
    reversed[static_cast<std::size_t>(n++)] = '0';
  }
  while (n > 0) {
    *out++ = reversed[static_cast<std::size_t>(--n)];
  }
  return out;
}

}  // namespace

std::size_t format_candump_line(const CanFrame& frame, std::string_view interface,
                                std::span<char> out, CandumpTimestampDigits digits,
                                CandumpDirection direction) {
  if (out.size() < kCandumpMaxLineLengthWithoutInterface + interface.size()) {
    return 0;
  }
  char* p = out.data();
  const std::int64_t timestamp_ns = std::max<std::int64_t>(frame.timestamp_ns, 0);
  const auto ns = static_cast<std::uint64_t>(timestamp_ns);
  *p++ = '(';
  p = put_decimal(p, ns / 1'000'000'000U, 10);
  *p++ = '.';
  if (digits == CandumpTimestampDigits::kNanoseconds) {
    p = put_decimal(p, ns % 1'000'000'000U, 9);
  } else {
    p = put_decimal(p, (ns % 1'000'000'000U) / 1000U, 6);
  }
  *p++ = ')';
  *p++ = ' ';
  p = std::copy(interface.begin(), interface.end(), p);
  *p++ = ' ';
  if (frame.is_error()) {
    p = put_hex(p, (frame.id & can_error::kMask) | kCanErrFlag, 8);
  } else if (frame.is_extended()) {
    p = put_hex(p, frame.id & kExtendedIdMask, 8);
  } else {
    p = put_hex(p, frame.id & kStandardIdMask, 3);
  }
  *p++ = '#';
  if (frame.is_fd()) {
    *p++ = '#';
    std::uint8_t fd_flags = 0;
    if (frame.has(CanFlag::kBrs)) {
      fd_flags |= kFdFlagBrs;
    }
    if (frame.has(CanFlag::kEsi)) {
      fd_flags |= kFdFlagEsi;
    }
    *p++ = kHexDigits[fd_flags];
  }
  if (frame.is_rtr() && !frame.is_fd()) {
    *p++ = 'R';
    if (frame.length > 0U) {
      *p++ = static_cast<char>('0' + std::min<std::uint8_t>(frame.length, 8));
    }
  } else {
    const std::size_t length =
        std::min<std::size_t>(frame.length, frame.is_fd() ? kFdMaxLength : kClassicMaxLength);
    for (std::size_t i = 0; i < length; ++i) {
      *p++ = kHexDigits[frame.data[i] >> 4U];
      *p++ = kHexDigits[frame.data[i] & 0xFU];
    }
  }
  if (direction != CandumpDirection::kUnknown) {
    *p++ = ' ';
    *p++ = direction == CandumpDirection::kRx ? 'R' : 'T';
  }
  *p++ = '\n';
  return static_cast<std::size_t>(p - out.data());
}

CandumpReader::CandumpReader(std::istream& input, std::size_t buffer_bytes)
    : owned_source_(std::make_unique<StreamByteSource>(input)),
      lines_(*owned_source_, buffer_bytes) {}

CandumpReader::CandumpReader(ByteSource& source, std::size_t buffer_bytes)
    : lines_(source, buffer_bytes) {}

bool CandumpReader::next(CandumpRecord& record) {
  std::string_view line;
  CandumpLineInfo info;
  CandumpLineError error;
  while (lines_.next(line)) {
    if (lines_.too_long()) {
      errors_.report(lines_.line_number(), line, 1, "line longer than the read buffer");
      continue;
    }
    switch (parse_candump_line(line, record.frame, info, error)) {
      case CandumpLineKind::kFrame:
        record.interface = info.interface;
        record.direction = info.direction;
        record.line_number = lines_.line_number();
        ++frames_read_;
        return true;
      case CandumpLineKind::kDropCount:
        dropped_frames_ += info.dropped_frames;
        break;
      case CandumpLineKind::kBlank:
        break;
      case CandumpLineKind::kError:
        errors_.report(lines_.line_number(), line, error.column, error.reason);
        break;
    }
  }
  return false;
}

bool CandumpWriter::write(const CanFrame& frame, std::string_view interface,
                          CandumpDirection direction) {
  line_.resize(kCandumpMaxLineLengthWithoutInterface + interface.size());
  const std::size_t length = format_candump_line(frame, interface, line_, digits_, direction);
  output_->write(line_.data(), static_cast<std::streamsize>(length));
  return static_cast<bool>(*output_);
}

bool CandumpWriter::write_drop_count(std::uint64_t dropped, std::string_view interface,
                                     std::uint64_t total_dropped) {
  *output_ << "DROPCOUNT: dropped " << dropped << " CAN frame" << (dropped > 1 ? "s" : "")
           << " on '" << interface << "' socket (total drops " << total_dropped << ")\n";
  return static_cast<bool>(*output_);
}

}  // namespace flyshift::hal
