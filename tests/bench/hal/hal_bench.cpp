// Benchmarks of hal's hot paths. Lines come from a real recording (ICSim, classic frames),
// mixed with FD and extended lines, so the figures are for realistic line lengths.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdint>
#include <fstream>
#include <istream>
#include <sstream>
#include <streambuf>
#include <string>
#include <string_view>
#include <vector>

#include "flyshift/hal/candump_log.hpp"
#include "flyshift/hal/memory_bus.hpp"

namespace flyshift::hal {
namespace {

std::string load_log_text() {
  std::ifstream file(FLYSHIFT_ICSIM_LOG, std::ios::binary);
  std::stringstream text;
  text << file.rdbuf();
  std::string log = text.str();
  // A few FD and extended frames, as a TCU log would have them.
  log +=
      "(1398128224.000000) can0 18FEF100#1122334455667788\n"
      "(1398128224.000100) can0 123##5112233445566778899AABBCC\n"
      "(1398128224.000200) can0 1ABCDEF0##1000102030405060708090A0B0C0D0E0F101112131415161718191A1B"
      "1C1D1E1F\n";
  return log;
}

std::vector<std::string_view> split_lines(const std::string& text) {
  std::vector<std::string_view> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) {
      end = text.size();
    }
    lines.emplace_back(text.data() + begin, end - begin);
    begin = end + 1;
  }
  return lines;
}

// parse_candump_line alone: lines already in memory, no I/O.
void BM_ParseCandumpLine(benchmark::State& state) {
  const std::string text = load_log_text();
  const std::vector<std::string_view> lines = split_lines(text);
  if (lines.size() < 1000) {
    state.SkipWithError("ICSim log missing");
    return;
  }
  CanFrame frame;
  CandumpLineInfo info;
  CandumpLineError error;
  std::size_t i = 0;
  std::uint64_t frames = 0;
  for (auto _ : state) {
    frames += parse_candump_line(lines[i], frame, info, error) == CandumpLineKind::kFrame ? 1 : 0;
    benchmark::DoNotOptimize(frame);
    if (++i == lines.size()) {
      i = 0;
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["lines/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  benchmark::DoNotOptimize(frames);
}
BENCHMARK(BM_ParseCandumpLine);

// A read-only stream over text in memory, without copying it (std::istringstream would copy
// the whole log on every iteration and measure that instead).
class MemoryStreamBuffer : public std::streambuf {
 public:
  explicit MemoryStreamBuffer(std::string& text) {
    setg(text.data(), text.data(), text.data() + text.size());
  }
};

// CandumpReader over a stream: buffered block reads, line split and parse.
void BM_CandumpReaderStream(benchmark::State& state) {
  const std::string text = load_log_text();
  std::string big;
  for (int copy = 0; copy < 100; ++copy) {
    big += text;
  }
  std::uint64_t lines = 0;
  for (auto _ : state) {
    MemoryStreamBuffer buffer(big);
    std::istream input(&buffer);
    CandumpReader reader(input);
    CandumpRecord record;
    while (reader.next(record)) {
      benchmark::DoNotOptimize(record.frame);
    }
    lines += reader.lines_read();
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(lines));
  state.counters["lines/s"] =
      benchmark::Counter(static_cast<double>(lines), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CandumpReaderStream)->Unit(benchmark::kMillisecond);

void BM_FormatCandumpLine(benchmark::State& state) {
  std::array<std::uint8_t, 8> bytes{0xD0, 0x32, 0x00, 0x09, 0x11, 0x22, 0x33, 0x44};
  CanFrame frame = CanFrame::classic(0x166, bytes);
  frame.timestamp_ns = 1398128223'803317000;
  std::array<char, 256> line{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(format_candump_line(frame, "can0", line));
    frame.timestamp_ns += 1000;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_FormatCandumpLine);

// One frame sent by one node and received by another.
void BM_MemoryBusSendReceive(benchmark::State& state) {
  MemoryBus bus;
  StaticMemoryBusNode<16> sender(bus);
  StaticMemoryBusNode<16> receiver(bus);
  std::array<std::uint8_t, 8> bytes{1, 2, 3, 4, 5, 6, 7, 8};
  const CanFrame frame = CanFrame::classic(0x123, bytes);
  CanFrame received;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sender.send(frame));
    benchmark::DoNotOptimize(receiver.receive(received));
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_MemoryBusSendReceive);

// Fan-out: one sender, four receivers with filters (two of them pass the frame).
void BM_MemoryBusFanOutFiltered(benchmark::State& state) {
  MemoryBus bus;
  StaticMemoryBusNode<16> sender(bus);
  std::array<StaticMemoryBusNode<16>, 4> receivers{
      StaticMemoryBusNode<16>(bus), StaticMemoryBusNode<16>(bus), StaticMemoryBusNode<16>(bus),
      StaticMemoryBusNode<16>(bus)};
  const std::array<CanFilter, 2> pass{CanFilter::exact(0x100), CanFilter::exact(0x123)};
  const std::array<CanFilter, 2> block{CanFilter::exact(0x100), CanFilter::exact(0x200)};
  for (std::size_t i = 0; i < receivers.size(); ++i) {
    benchmark::DoNotOptimize(receivers[i].set_filters(i % 2 == 0 ? pass : block));
  }
  const CanFrame frame = CanFrame::classic(0x123, {});
  CanFrame received;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sender.send(frame));
    for (auto& receiver : receivers) {
      benchmark::DoNotOptimize(receiver.receive(received));
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}
BENCHMARK(BM_MemoryBusFanOutFiltered);

}  // namespace
}  // namespace flyshift::hal
