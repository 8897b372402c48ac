#include "flyshift/sim/safety_report.hpp"

#include <array>
#include <cstdio>

namespace flyshift::sim {

std::string printf_string(const char* format, double a, double b, double c) {
  std::array<char, 256> buffer{};
  std::snprintf(buffer.data(), buffer.size(), format, a, b, c);
  return buffer.data();
}

void SafetyReport::add(std::int64_t now_ns, const char* rule, std::string detail) {
  ++violations;
  if (first.size() < kKept)
    first.push_back({static_cast<double>(now_ns) * 1e-9, rule, std::move(detail)});
}

std::string SafetyReport::format() const {
  std::string text = "safety invariants: " + std::to_string(steps_checked) + " steps checked, " +
                     std::to_string(violations) + " violations\n";
  for (const SafetyViolation& v : first) {
    text += printf_string("  t=%.3f s  ", v.t_s) + v.rule + ": " + v.detail + "\n";
  }
  return text;
}

}  // namespace flyshift::sim
