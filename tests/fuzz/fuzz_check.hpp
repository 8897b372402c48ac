// A property check for the fuzz targets: a failed one prints what and where, then aborts, so
// libFuzzer records the input as a crash (an invariant violation is treated like one).
#pragma once

#include <cstdio>
#include <cstdlib>

namespace flyshift::fuzz {

[[noreturn]] inline void property_failed(const char* what, const char* file, int line) {
  std::fprintf(stderr, "%s:%d: property violated: %s\n", file, line, what);
  std::abort();
}

}  // namespace flyshift::fuzz

#define FLYSHIFT_FUZZ_CHECK(condition)                                                   \
  do {                                                                                   \
    if (!(condition)) ::flyshift::fuzz::property_failed(#condition, __FILE__, __LINE__); \
  } while (false)
