// flyshift-bench-pil: what one control step of the TCU costs on the Cortex-M4F, counted in
// instructions under QEMU (issue 7: median <= 2000, worst <= 8000 per 1-ms step, under 5 % of a
// 168-MHz core), over the paper's whole up-shift manoeuvre (SIL input vector, 40 s, I -> IV).
//
// The counter: SysTick, read before and after each Tcu::step by the PIL image, with QEMU in
// -icount mode. With -icount shift=N QEMU advances virtual time by exactly 2^N ns per
// instruction executed, and SysTick counts virtual time at the AN386's 25-MHz core clock, so
//   instructions = ticks * (1e9 / 25e6) / 2^N.
// N = 6 gives 1.6 ticks per instruction, so one tick is less than one instruction and the
// count is exact to +-1 (shift=0 would give one tick per 40 instructions). The DWT cycle
// counter is no alternative: QEMU 7.2 does not emulate the DWT for M-profile (DWT_CTRL and
// CYCCNT read 0 with the counter enabled).
// Instructions are not cycles: on silicon, loads, divisions and branches take more than one
// cycle and flash wait states add more; the count is the emulator's exact, repeatable part.
//
//   flyshift-bench-pil [--seconds S] [--shift N]    (the defaults: the whole manoeuvre, N = 6)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "pil_host.hpp"

namespace {

constexpr double kCoreClockHz = 25e6;  // mps2-an386 SYSCLK
constexpr int kQemuTimeoutS = 600;

int fail(const std::string& message) {
  std::cerr << "flyshift-bench-pil: error: " << message << '\n';
  return 1;
}

struct Statistics {
  std::size_t count = 0;
  double median = 0.0;
  double p99 = 0.0;
  double worst = 0.0;
  std::size_t worst_index = 0;
};

Statistics statistics(const std::vector<double>& values, const std::vector<std::size_t>& index) {
  Statistics s;
  s.count = values.size();
  if (values.empty()) return s;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const auto at = [&sorted](double q) {
    return sorted[static_cast<std::size_t>(
        std::lround(q * static_cast<double>(sorted.size() - 1)))];
  };
  s.median = at(0.5);
  s.p99 = at(0.99);
  const auto worst = std::max_element(values.begin(), values.end());
  s.worst = *worst;
  s.worst_index = index[static_cast<std::size_t>(worst - values.begin())];
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<double> seconds;
  int shift = 6;
  for (int k = 1; k < argc; ++k) {
    const std::string option = argv[k];
    if ((option == "--seconds" || option == "--shift") && k + 1 < argc) {
      char* end = nullptr;
      const double value = std::strtod(argv[++k], &end);
      if (end == argv[k] || *end != '\0' || !(value > 0.0)) {
        return fail(option + ": '" + argv[k] + "' is not a positive number");
      }
      if (option == "--seconds") {
        seconds = value;
      } else {
        shift = static_cast<int>(value);
        if (shift != value || shift > 10)
          return fail("--shift: an integer 1..10, not " + std::string(argv[k]));
      }
    } else {
      return fail("unknown argument '" + option +
                  "' (usage: flyshift-bench-pil [--seconds S] [--shift N])");
    }
  }

  const std::string dir = std::string(FLYSHIFT_PIL_BENCH_DIR) + "/bench-pil";
  std::filesystem::create_directories(dir);
  std::string error;
  flyshift::pil::RecordedVector vector;
  if (!flyshift::pil::record_vector(FLYSHIFT_UPSHIFT_SCENARIO, seconds, vector, error))
    return fail(error);
  if (!flyshift::pil::write_file(dir + "/upshift.pilin", vector.bytes, error)) return fail(error);
  flyshift::pil::HostRun host;
  if (!flyshift::pil::run_host(vector.bytes, host, error)) return fail(error);

  const flyshift::pil::QemuRun target = flyshift::pil::run_qemu(
      FLYSHIFT_QEMU_ARM, FLYSHIFT_PIL_IMAGE,
      {"flyshift-pil", "upshift.pilin", "upshift.target.pilout", "upshift.cost"}, dir,
      kQemuTimeoutS, shift);
  if (target.timed_out) return fail("QEMU ran longer than " + std::to_string(kQemuTimeoutS) + " s");
  if (target.exit_status != 0) return fail("the PIL image failed:\n" + target.console);
  std::vector<std::uint8_t> bytes;
  std::vector<std::uint32_t> ticks;
  if (!flyshift::pil::read_file(dir + "/upshift.cost", bytes, error) ||
      !flyshift::pil::read_cost(bytes, ticks, error)) {
    return fail(error);
  }
  if (ticks.size() != host.steps) {
    return fail("the cost file has " + std::to_string(ticks.size()) + " steps, the vector " +
                std::to_string(host.steps));
  }
  if (!flyshift::pil::read_file(dir + "/upshift.target.pilout", bytes, error)) return fail(error);
  const std::string difference = flyshift::pil::compare_outputs(host.output, bytes);

  const double instructions_per_tick = 1e9 / kCoreClockHz / std::ldexp(1.0, shift);
  std::vector<double> all;
  std::vector<std::size_t> all_index;
  std::array<std::vector<double>, 8> by_phase;
  std::array<std::vector<std::size_t>, 8> by_phase_index;
  for (std::size_t k = 0; k < ticks.size(); ++k) {
    const double instructions = std::round(ticks[k] * instructions_per_tick);
    all.push_back(instructions);
    all_index.push_back(k);
    const std::size_t phase = std::min<std::size_t>(host.phases[k], 7);
    by_phase[phase].push_back(instructions);
    by_phase_index[phase].push_back(k);
  }
  const Statistics total = statistics(all, all_index);
  std::printf(
      "flyshift-bench-pil: Tcu<float>::step on Cortex-M4F (qemu-system-arm -M mps2-an386, "
      "-icount shift=%d), the up-shift manoeuvre, %zu steps of 1 ms, %d shifts\n",
      shift, total.count, host.shifts_completed);
  std::printf(
      "  instructions per step: median %.0f, 99th percentile %.0f, worst %.0f (step %zu, "
      "t = %.3f s)\n",
      total.median, total.p99, total.worst, total.worst_index,
      static_cast<double>(total.worst_index) * 1e-3);
  std::printf("  targets: median <= 2000 %s, worst <= 8000 %s\n",
              total.median <= 2000 ? "met" : "MISSED", total.worst <= 8000 ? "met" : "MISSED");
  std::printf(
      "  at 168 MHz, one instruction a cycle: median %.2f %%, worst %.2f %% of the 1-ms step\n",
      total.median / 168e3 * 100.0, total.worst / 168e3 * 100.0);
  constexpr std::array<const char*, 8> kPhaseNames = {
      "drive",        "clutch_release", "neutral",        "gear_engage",
      "ratio_change", "clutch_engage",  "torque_restore", "abort"};
  std::printf("  by shift phase (after the step):\n");
  for (std::size_t p = 0; p < by_phase.size(); ++p) {
    if (by_phase[p].empty()) continue;
    const Statistics s = statistics(by_phase[p], by_phase_index[p]);
    std::printf("    %-15s %6zu steps  median %5.0f  worst %5.0f\n", kPhaseNames[p], s.count,
                s.median, s.worst);
  }
  std::printf("  target frames identical to the host's: %s\n",
              difference.empty() ? "yes" : difference.c_str());
  std::printf("  %s", target.console.c_str());
  return 0;
}
