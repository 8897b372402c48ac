// The PIL image: the firmware's TCU (Tcu<float>, default flags of the cortex-m4f build)
// stepped over an input vector recorded from a SIL run, read from the host by semihosting,
// its frames written back the same way (include/flyshift/pil/pil_vector.hpp), and the SysTick
// ticks each step took. The host runs the same TCU on the same vector and compares
// (tests/pil).
//
//   semihosting command line: PROGRAM INPUT OUTPUT [COST]   (no spaces in the paths)
//   exit status: 0 done, 2 bad command line or input, 3 I/O error, 4 fault
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "flyshift/firmware/tcu.hpp"
#include "flyshift/mps2/board.hpp"
#include "flyshift/mps2/semihosting.hpp"
#include "flyshift/mps2/systick.hpp"
#include "flyshift/pil/pil_vector.hpp"

namespace flyshift::mps2 {
[[nodiscard]] std::uint32_t stack_high_water_bytes();
}  // namespace flyshift::mps2

namespace {

namespace sh = flyshift::mps2::semihosting;
using flyshift::hal::CanFrame;

constexpr std::uint32_t kExitBadInput = 2;
constexpr std::uint32_t kExitIoError = 3;
constexpr std::uint32_t kExitFault = 4;

[[noreturn]] void fail(const char* what, const char* detail, std::uint32_t status) {
  sh::print("flyshift-pil: error: ");
  sh::print(what);
  sh::print(detail);
  sh::print("\n");
  sh::exit(status);
}

void print_number(std::uint64_t value) {
  std::array<char, 24> text{};
  std::size_t end = text.size() - 1;  // text[end] stays NUL
  do {
    text[--end] = static_cast<char>('0' + value % 10U);
    value /= 10U;
  } while (value != 0U && end > 0U);
  sh::print(&text[end]);
}

// The input file seen through a window that is refilled ahead of the reader, so that a whole
// step record is always in memory.
class InputWindow {
 public:
  void attach(sh::File file) { file_ = file; }

  // At least `bytes` bytes from the current position (fewer only at the end of the file).
  [[nodiscard]] std::span<const std::uint8_t> ahead(std::size_t bytes) {
    if (end_ - begin_ < bytes && !eof_) {
      std::size_t kept = 0;
      for (std::size_t k = begin_; k < end_; ++k)
        buffer_[kept++] = buffer_[k];
      begin_ = 0;
      end_ = kept;
      while (end_ < buffer_.size() && !eof_) {
        const std::int32_t got = sh::read(file_, std::span(buffer_).subspan(end_));
        if (got < 0) fail("reading the input vector failed", "", kExitIoError);
        if (got == 0) eof_ = true;
        end_ += static_cast<std::size_t>(got);
      }
    }
    return std::span<const std::uint8_t>(buffer_).subspan(begin_, end_ - begin_);
  }
  void consume(std::size_t bytes) { begin_ += bytes; }
  [[nodiscard]] bool at_end() { return ahead(1).empty(); }

 private:
  sh::File file_{0};  // attached before use; all-zero, so the object stays in .bss
  std::array<std::uint8_t, 4 * flyshift::pil::kMaxStepRecordBytes> buffer_{};
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
};

// Bytes gathered and written in large pieces: each semihosting call costs a trap to the host.
class OutputFile {
 public:
  // The writer is bound here, not in an initialiser: a pointer in a static object's initial
  // value would put the whole object, buffer and all, in .data (flash and RAM).
  void attach(sh::File file) {
    file_ = file;
    writer_ = flyshift::pil::ByteWriter(buffer_);
  }
  flyshift::pil::ByteWriter& writer() { return writer_; }
  void flush_if_full() {
    if (writer_.size() + flyshift::pil::kMaxStepRecordBytes > buffer_.size()) flush();
  }
  void flush() {
    if (writer_.overflow() || !sh::write(file_, writer_.written())) {
      fail("writing an output file failed", "", kExitIoError);
    }
    writer_.clear();
  }

 private:
  sh::File file_{0};  // attached before use; all-zero, so the object stays in .bss
  std::array<std::uint8_t, 4 * flyshift::pil::kMaxStepRecordBytes> buffer_{};
  flyshift::pil::ByteWriter writer_{std::span<std::uint8_t>{}};
};

struct Arguments {
  std::array<char, 512> text{};
  std::array<const char*, 4> words{};
  std::size_t count = 0;
};

// Splits the semihosting command line at spaces, in place.
void parse(Arguments& arguments) {
  const std::int32_t length = sh::command_line(arguments.text);
  if (length < 0) fail("no semihosting command line", "", kExitBadInput);
  bool in_word = false;
  for (std::size_t k = 0; k < static_cast<std::size_t>(length); ++k) {
    char& c = arguments.text[k];
    if (c == ' ') {
      c = '\0';
      in_word = false;
    } else if (!in_word) {
      in_word = true;
      if (arguments.count == arguments.words.size()) {
        fail("usage: PROGRAM INPUT OUTPUT [COST]", " (too many words)", kExitBadInput);
      }
      arguments.words[arguments.count++] = &c;
    }
  }
  if (arguments.count < 3) fail("usage: PROGRAM INPUT OUTPUT [COST]", "", kExitBadInput);
}

sh::File open_or_fail(const char* path, sh::OpenMode mode) {
  const sh::File file = sh::open(path, mode);
  if (!file.valid()) fail("cannot open ", path, kExitIoError);
  return file;
}

// Static storage: the TCU and the buffers are the image's .bss, nothing is on the stack.
flyshift::firmware::Tcu<float> tcu;
Arguments arguments;
InputWindow input;
OutputFile output;
OutputFile cost;
std::array<CanFrame, flyshift::pil::kMaxFramesPerStep> received{};
std::array<CanFrame, flyshift::firmware::kMaxTxFramesPerStep> sent{};

}  // namespace

namespace flyshift::mps2 {
void on_fault(const char* what) {
  fail("fault: ", what, kExitFault);
}
}  // namespace flyshift::mps2

// Not used: SysTick runs free, without its interrupt.
extern "C" void SysTick_Handler() {}

void flyshift_main();
void flyshift_main() {
  parse(arguments);
  input.attach(open_or_fail(arguments.words[1], sh::OpenMode::read_binary));
  output.attach(open_or_fail(arguments.words[2], sh::OpenMode::write_binary));
  const bool with_cost = arguments.count > 3;
  if (with_cost) cost.attach(open_or_fail(arguments.words[3], sh::OpenMode::write_binary));

  {
    flyshift::pil::ByteReader header(input.ahead(4096));
    flyshift::firmware::Calibration<float> calibration{};
    if (!flyshift::pil::read_input_header(header, calibration)) {
      fail("the input vector has no valid header (magic, calibration)", "", kExitBadInput);
    }
    input.consume(header.position());
    if (!tcu.configure(calibration).ok()) {
      fail("the input vector's calibration is invalid", "", kExitBadInput);
    }
  }
  output.writer().bytes(flyshift::pil::kOutputMagic);
  if (with_cost) cost.writer().bytes(flyshift::pil::kCostMagic);

  flyshift::mps2::systick::start_free_running();
  // What a measurement of nothing reads: subtracted from every step's ticks.
  const std::uint32_t empty_start = flyshift::mps2::systick::now();
  const std::uint32_t empty_end = flyshift::mps2::systick::now();
  const std::uint32_t overhead = flyshift::mps2::systick::elapsed(empty_start, empty_end);

  std::uint64_t steps = 0;
  std::uint64_t frames_in = 0;
  std::uint64_t frames_out = 0;
  while (!input.at_end()) {
    flyshift::pil::ByteReader record(input.ahead(flyshift::pil::kMaxStepRecordBytes));
    std::int64_t now_ns = 0;
    const std::size_t count = record.step(now_ns, received);
    if (!record.ok()) fail("the input vector has a malformed step record", "", kExitBadInput);
    input.consume(record.position());

    const std::uint32_t start = flyshift::mps2::systick::now();
    const std::size_t written =
        tcu.step(now_ns, std::span<const CanFrame>(received).first(count), sent);
    const std::uint32_t end = flyshift::mps2::systick::now();

    output.writer().step(now_ns, std::span<const CanFrame>(sent).first(written));
    output.flush_if_full();
    if (with_cost) {
      const std::uint32_t ticks = flyshift::mps2::systick::elapsed(start, end);
      cost.writer().u32(ticks > overhead ? ticks - overhead : 0U);
      cost.flush_if_full();
    }
    ++steps;
    frames_in += count;
    frames_out += written;
  }
  output.flush();
  if (with_cost) cost.flush();

  sh::print("flyshift-pil: ");
  print_number(steps);
  sh::print(" steps, ");
  print_number(frames_in);
  sh::print(" frames in, ");
  print_number(frames_out);
  sh::print(" frames out; stack high-water ");
  print_number(flyshift::mps2::stack_high_water_bytes());
  sh::print(" bytes\n");
  sh::exit(0);
}
