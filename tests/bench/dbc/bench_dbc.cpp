// Benchmarks of the CAN contract's generated codecs and of `flyshift-dbc decode`.
//
// PackUnpack/<message>/<scalar>: physical -> bytes -> physical for one message, ns per
// round trip. DecodeVsPythonCan: generates a 1 M-frame candump log of the contract's
// messages (once, in the build tree), times `flyshift-dbc decode --csv` and the text form
// on it (the whole process, output to /dev/null) and python-can's CanutilsLogReader reading the
// same file (its read loop only), and reports frames/s of both and their ratio.
#include <benchmark/benchmark.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "flyshift/can/flyshift.hpp"
#include "python_can_reference.hpp"

namespace {

namespace can = flyshift::can;

template <typename Message, typename Scalar>
void pack_unpack(benchmark::State& state) {
  typename Message::template Physical<Scalar> sent{};
  typename Message::template Physical<Scalar> received{};
  std::array<std::uint8_t, Message::kLengthBytes> payload{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(sent);
    const auto packed = Message::pack(sent, payload);
    const auto unpacked = Message::unpack(payload, received);
    benchmark::DoNotOptimize(packed);
    benchmark::DoNotOptimize(unpacked);
    benchmark::DoNotOptimize(received);
  }
}

template <typename Message>
void register_message() {
  const std::string name(Message::kName);
  benchmark::RegisterBenchmark(("PackUnpack/" + name + "/double").c_str(),
                               pack_unpack<Message, double>);
  benchmark::RegisterBenchmark(("PackUnpack/" + name + "/float").c_str(),
                               pack_unpack<Message, float>);
}

constexpr std::size_t kLogFrames = 1'000'000;

// One frame a line, the contract's ids and lengths, random payloads.
std::string make_log() {
  const std::filesystem::path path =
      std::filesystem::path(FLYSHIFT_BENCH_WORK_DIR) / "dbc_decode_1M.log";
  if (std::filesystem::exists(path)) return path.string();
  std::filesystem::create_directories(path.parent_path());
  const std::filesystem::path temporary = path.string() + ".tmp";
  std::ofstream out(temporary, std::ios::binary);
  std::mt19937_64 random(1);
  std::array<char, 96> line{};
  for (std::size_t k = 0; k < kLogFrames; ++k) {
    const auto& info = can::kMessages[k % can::kMessages.size()];
    int length = std::snprintf(line.data(), line.size(), "(%zu.%06zu) can0 %03X#", k / 1000,
                               (k % 1000) * 1000, static_cast<unsigned>(info.frame_id));
    for (std::size_t byte = 0; byte < info.length_bytes; ++byte) {
      length += std::snprintf(line.data() + length, line.size() - static_cast<std::size_t>(length),
                              "%02X", static_cast<unsigned>(random() & 0xFFU));
    }
    line[static_cast<std::size_t>(length)] = '\n';
    out.write(line.data(), length + 1);
  }
  out.close();
  std::filesystem::rename(temporary, path);
  return path.string();
}

void decode_vs_python_can(benchmark::State& state) {
  const std::string log = make_log();
  for (auto _ : state) {
    const double ours =
        flyshift::bench::seconds_of(std::string(FLYSHIFT_DBC_TOOL) + " decode " +
                                    FLYSHIFT_CONTRACT_DBC + " " + log + " --csv >/dev/null 2>&1");
    const double ours_text =
        flyshift::bench::seconds_of(std::string(FLYSHIFT_DBC_TOOL) + " decode " +
                                    FLYSHIFT_CONTRACT_DBC + " " + log + " >/dev/null 2>&1");
    const flyshift::bench::PythonCanRead python = flyshift::bench::python_can_read(log);
    const double python_loop = python.loop_s;
    if (ours <= 0.0 || python_loop <= 0.0 || python.frames != kLogFrames) {
      state.SkipWithError("decode or python-can run failed (is python3-can installed?)");
      return;
    }
    state.SetIterationTime(ours);
    state.counters["flyshift_dbc_decode_frames_per_s"] = static_cast<double>(kLogFrames) / ours;
    state.counters["flyshift_dbc_decode_text_frames_per_s"] =
        static_cast<double>(kLogFrames) / ours_text;
    state.counters["python_can_reader_frames_per_s"] =
        static_cast<double>(kLogFrames) / python_loop;
    state.counters["ratio_decode_vs_python_can_read"] = python_loop / ours;
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_message<can::TCU_ClutchCommand>();
  register_message<can::CLU_ClutchStatus>();
  register_message<can::ECU_EngineData>();
  register_message<can::SPD_PrimarySpeed>();
  register_message<can::TCU_GearCommand>();
  register_message<can::GEA_GearStatus>();
  register_message<can::TCU_EngineRequest>();
  register_message<can::ECU_EngineStatus>();
  register_message<can::SPD_OutputSpeed>();
  register_message<can::SPD_FlywheelSpeed>();
  register_message<can::DRV_DriverControls>();
  register_message<can::TCU_Status>();
  register_message<can::TCU_Estimates1>();
  register_message<can::TCU_Estimates2>();
  register_message<can::TCU_Faults>();
  benchmark::RegisterBenchmark("DecodeVsPythonCan/1M_frames", decode_vs_python_can)
      ->UseManualTime()
      ->Iterations(1)
      ->Unit(benchmark::kSecond);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
