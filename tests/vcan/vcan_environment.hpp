// Where the vcan tests find their interfaces: tools/vcan/run-with-vcan exports them (names
// unique to the run on a native kernel, vcan0/vcan1/vcan9 inside User-Mode Linux).
#pragma once

#include <cstdlib>
#include <string>

namespace flyshift::vcan_test {

inline std::string env_or(const char* name, const char* fallback) {
  const char* value = std::getenv(name);  // NOLINT(concurrency-mt-unsafe): read before threads
  return value != nullptr && *value != '\0' ? value : fallback;
}

// Two interfaces that are up (CAN FD MTU), and one that exists but is down.
inline std::string vcan0() {
  return env_or("FLYSHIFT_VCAN0", "vcan0");
}
inline std::string vcan1() {
  return env_or("FLYSHIFT_VCAN1", "vcan1");
}
inline std::string vcan_down() {
  return env_or("FLYSHIFT_VCAN_DOWN", "vcan9");
}
// One that is up with the classic MTU (16): no CAN FD.
inline std::string vcan_classic() {
  return env_or("FLYSHIFT_VCAN_CLASSIC", "vcan8");
}

// The Python that has Debian's python3-can (a venv's python would not).
inline constexpr const char* kSystemPython = "/usr/bin/python3";

}  // namespace flyshift::vcan_test
