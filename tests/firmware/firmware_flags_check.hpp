// Functions compiled in firmware_flags_check.cpp (under the firmware flags), called by the
// tests.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_eigen.hpp"

namespace flyshift::firmware::test {

Eigen::Matrix<Q16_16, 2, 1> firmware_flags_solve(const Eigen::Matrix<Q16_16, 2, 2>& matrix,
                                                 const Eigen::Matrix<Q16_16, 2, 1>& rhs);
Eigen::Matrix<Q40_24, 2, 1> firmware_flags_solve(const Eigen::Matrix<Q40_24, 2, 2>& matrix,
                                                 const Eigen::Matrix<Q40_24, 2, 1>& rhs);
std::int64_t firmware_flags_can_round(Q16_16 value);
Q40_24 firmware_flags_sqrt(Q40_24 value);

}  // namespace flyshift::firmware::test
