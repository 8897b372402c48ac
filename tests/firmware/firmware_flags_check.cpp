// The fixed-point headers compiled under flyshift::firmware_flags (-fno-exceptions -fno-rtti
// -fno-threadsafe-statics plus the project warnings): every member of both formats is
// instantiated, with Eigen and the CAN traits, and the test calls in here at run time.
#if defined(__cpp_exceptions) || defined(__EXCEPTIONS) || defined(__cpp_rtti) || defined(__GXX_RTTI)
#error "this translation unit must be compiled with flyshift::firmware_flags"
#endif

#include "firmware_flags_check.hpp"

#include <Eigen/Core>
#include <Eigen/LU>
#include <cstdint>

#include "flyshift/firmware/fixed_point.hpp"
#include "flyshift/firmware/fixed_point_can.hpp"
#include "flyshift/firmware/fixed_point_eigen.hpp"

template class flyshift::firmware::Fixed<16, std::int32_t>;
template class flyshift::firmware::Fixed<24, std::int64_t>;
template struct flyshift::can::ScalarTraits<flyshift::firmware::Q16_16>;
template struct flyshift::can::ScalarTraits<flyshift::firmware::Q40_24>;

namespace flyshift::firmware::test {

template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> solve_by_inverse(const Eigen::Matrix<Scalar, 2, 2>& matrix,
                                             const Eigen::Matrix<Scalar, 2, 1>& rhs) {
  return matrix.inverse() * rhs;
}

Eigen::Matrix<Q16_16, 2, 1> firmware_flags_solve(const Eigen::Matrix<Q16_16, 2, 2>& matrix,
                                                 const Eigen::Matrix<Q16_16, 2, 1>& rhs) {
  return solve_by_inverse(matrix, rhs);
}

Eigen::Matrix<Q40_24, 2, 1> firmware_flags_solve(const Eigen::Matrix<Q40_24, 2, 2>& matrix,
                                                 const Eigen::Matrix<Q40_24, 2, 1>& rhs) {
  return solve_by_inverse(matrix, rhs);
}

std::int64_t firmware_flags_can_round(Q16_16 value) {
  return can::ScalarTraits<Q16_16>::round_to_int64(value);
}

Q40_24 firmware_flags_sqrt(Q40_24 value) {
  return sqrt(value);
}

}  // namespace flyshift::firmware::test
