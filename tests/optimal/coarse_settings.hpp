// The optimal tests' grid: 8 intervals a phase (the tool's default is 16), the solver's
// iterations on stdout with FLYSHIFT_OPTIMAL_VERBOSE set.
#pragma once

#include <cstdlib>

#include "flyshift/optimal/upshift_problem.hpp"

namespace flyshift::optimal::test {

inline UpshiftSettings coarse() {
  UpshiftSettings s;
  s.intervals_per_phase = 8;
  s.solver.verbose = std::getenv("FLYSHIFT_OPTIMAL_VERBOSE") != nullptr;
  return s;
}

}  // namespace flyshift::optimal::test
