// What the safety invariants found: a count of violations and the first few, located in time.
// Shared by the SIL checks (SafetyInvariants), the plant-free checks on the TCU's outputs
// (OutputInvariants, also run by the firmware fuzzer) and the HIL plant's wire view.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace flyshift::sim {

struct SafetyViolation {
  double t_s = 0.0;
  std::string rule;
  std::string detail;
};

struct SafetyReport {
  std::uint64_t steps_checked = 0;
  std::uint64_t violations = 0;
  std::vector<SafetyViolation> first;  // the first kKept, in time order
  static constexpr std::size_t kKept = 20;

  void add(std::int64_t now_ns, const char* rule, std::string detail);
  [[nodiscard]] std::string format() const;
};

// printf into a std::string, for the violations' details.
[[nodiscard]] std::string printf_string(const char* format, double a, double b = 0.0,
                                        double c = 0.0);

}  // namespace flyshift::sim
