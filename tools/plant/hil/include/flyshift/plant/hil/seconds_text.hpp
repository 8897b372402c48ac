// A time on the plant's clock (ns) as "1.500 s", for the plant process's reports.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>

namespace flyshift::plant::hil {

[[nodiscard]] inline std::string seconds_text(std::int64_t ns, int digits = 3) {
  std::array<char, 32> buffer{};
  std::snprintf(buffer.data(), buffer.size(), "%.*f s", digits, static_cast<double>(ns) * 1e-9);
  return buffer.data();
}

}  // namespace flyshift::plant::hil
