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
//   flyshift-bench-pil [--seconds S] [--shift N] [--scenario FILE.toml]
//     (the defaults: the whole manoeuvre, N = 6, the paper's up-shift test; another closed-loop
//     scenario measures its calibration, e.g. closed_loop/upshift_fill.toml)
//   flyshift-bench-pil --profile [--seconds S]      (default 1 s) which function costs what:
//       QEMU logs every translation block it translates and executes (-d in_asm,exec,nochain,
//       some 500 MB a simulated second), and the instructions executed inside Tcu::step are
//       attributed to the functions of the image (arm-none-eabi-nm). Slow: about 40 s a second.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "pil_host.hpp"
#include "support/run_command.hpp"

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

struct Symbol {
  std::uint32_t address = 0;
  std::uint32_t size = 0;
  std::string name;
};

// The image's functions, sorted by address.
bool read_symbols(const std::string& image, std::vector<Symbol>& symbols, std::string& error) {
  const flyshift::test_support::CommandResult nm = flyshift::test_support::run_command(
      "arm-none-eabi-nm", "-C -S " + flyshift::pil::shell_quoted(image));
  if (nm.exit_code != 0) {
    error = "arm-none-eabi-nm " + image + " failed: " + nm.output;
    return false;
  }
  std::istringstream lines(nm.output);
  std::string line;
  while (std::getline(lines, line)) {
    unsigned address = 0;
    unsigned size = 0;
    char kind = 0;
    int consumed = 0;
    if (std::sscanf(line.c_str(), "%x %x %c %n", &address, &size, &kind, &consumed) == 3 &&
        (kind == 't' || kind == 'T' || kind == 'w' || kind == 'W')) {
      symbols.push_back({address, size, line.substr(static_cast<std::size_t>(consumed))});
    }
  }
  std::sort(symbols.begin(), symbols.end(),
            [](const Symbol& a, const Symbol& b) { return a.address < b.address; });
  return true;
}

const Symbol* symbol_at(const std::vector<Symbol>& symbols, std::uint32_t address) {
  auto it = std::upper_bound(symbols.begin(), symbols.end(), address,
                             [](std::uint32_t a, const Symbol& s) { return a < s.address; });
  if (it == symbols.begin()) return nullptr;
  --it;
  return address < it->address + it->size ? &*it : nullptr;
}

int profile(const std::string& dir, std::uint64_t steps) {
  std::string error;
  std::vector<Symbol> symbols;
  if (!read_symbols(FLYSHIFT_PIL_IMAGE, symbols, error)) return fail(error);
  const auto find = [&symbols](const std::string& prefix) -> const Symbol* {
    for (const Symbol& s : symbols) {
      if (s.name.rfind(prefix, 0) == 0) return &s;
    }
    return nullptr;
  };
  const Symbol* step = find("flyshift::firmware::Tcu<float>::step(");
  const Symbol* caller = find("flyshift_main()");
  if (step == nullptr || caller == nullptr)
    return fail("no Tcu<float>::step or flyshift_main in the image");
  const std::string log = dir + "/qemu-trace.log";
  const flyshift::pil::QemuRun target = flyshift::pil::run_qemu(
      FLYSHIFT_QEMU_ARM, FLYSHIFT_PIL_IMAGE, {"flyshift-pil", "upshift.pilin", "profile.pilout"},
      dir, kQemuTimeoutS, std::nullopt, "in_asm,exec,nochain", log);
  if (target.exit_status != 0) return fail("the PIL image failed:\n" + target.console);

  // in_asm: "0x000012ab:  instruction" lines after each "IN:" header give a block's length;
  // exec: "Trace N: HOST [FLAGS/PC/...]" each time a block runs.
  std::ifstream in(log);
  std::map<std::uint32_t, std::uint32_t> block_length;
  std::map<std::string, std::uint64_t> per_function;
  std::uint64_t total = 0;
  std::optional<std::uint32_t> block;
  bool in_step = false;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("Trace ", 0) == 0) {
      const std::size_t open = line.find('[');
      const std::size_t slash = line.find('/', open);
      if (open == std::string::npos || slash == std::string::npos) continue;
      const auto pc =
          static_cast<std::uint32_t>(std::stoul(line.substr(slash + 1, 8), nullptr, 16));
      if (pc == step->address) {
        in_step = true;
      } else if (in_step && pc >= caller->address && pc < caller->address + caller->size) {
        in_step = false;
      }
      if (in_step) {
        const std::uint32_t length = block_length[pc];
        const Symbol* s = symbol_at(symbols, pc);
        per_function[s != nullptr ? s->name : "?"] += length;
        total += length;
      }
    } else if (line.rfind("IN:", 0) == 0) {
      block.reset();
    } else if (line.rfind("0x", 0) == 0 && line.size() > 11 && line[10] == ':') {
      const auto pc = static_cast<std::uint32_t>(std::stoul(line.substr(2, 8), nullptr, 16));
      if (!block) block = pc;
      ++block_length[*block];
    }
  }
  std::remove(log.c_str());
  std::vector<std::pair<std::uint64_t, std::string>> sorted;
  for (const auto& [name, count] : per_function)
    sorted.emplace_back(count, name);
  std::sort(sorted.rbegin(), sorted.rend());
  std::printf(
      "flyshift-bench-pil --profile: instructions inside Tcu<float>::step, by function "
      "(exclusive), over %llu steps: %.0f a step\n",
      static_cast<unsigned long long>(steps),
      static_cast<double>(total) / static_cast<double>(steps));
  for (const auto& [count, name] : sorted) {
    if (count * 200 < total) break;  // the functions above 0.5 %
    std::printf("  %6.0f  %5.1f %%  %.110s\n",
                static_cast<double>(count) / static_cast<double>(steps),
                100.0 * static_cast<double>(count) / static_cast<double>(total), name.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<double> seconds;
  int shift = 6;
  bool profiling = false;
  std::string scenario_path = FLYSHIFT_UPSHIFT_SCENARIO;
  for (int k = 1; k < argc; ++k) {
    const std::string option = argv[k];
    if (option == "--profile") {
      profiling = true;
    } else if (option == "--scenario" && k + 1 < argc) {
      scenario_path = argv[++k];
    } else if ((option == "--seconds" || option == "--shift") && k + 1 < argc) {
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
                  "' (usage: flyshift-bench-pil [--seconds S] [--shift N] [--scenario FILE])");
    }
  }

  const std::string dir = std::string(FLYSHIFT_PIL_BENCH_DIR) + "/bench-pil";
  std::filesystem::create_directories(dir);
  std::string error;
  if (profiling && !seconds) seconds = 1.0;
  flyshift::pil::RecordedVector vector;
  if (!flyshift::pil::record_vector(scenario_path, seconds, vector, error)) return fail(error);
  if (!flyshift::pil::write_file(dir + "/upshift.pilin", vector.bytes, error)) return fail(error);
  if (profiling) return profile(dir, vector.steps);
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
      "-icount shift=%d), %s, %zu steps of 1 ms, %d shifts\n",
      shift, std::filesystem::path(scenario_path).filename().c_str(), total.count,
      host.shifts_completed);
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
