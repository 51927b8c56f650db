// Read by cmake/pathmpcEigenAbi.cmake at configure time, never run: one string in the object file
// with the Eigen settings that decide how matrices are laid out and allocated under the compile
// options of the build (the vector instruction set that -march selects, the EIGEN_* macros, a
// sanitizer). Compiled code and the code that uses it must agree on them.
#include <Eigen/Core>

#define PATHMPC_DIGITS(n) \
  char('0' + ((n) / 100) % 10), char('0' + ((n) / 10) % 10), char('0' + (n) % 10)

extern const char pathmpc_eigen_abi[];
// clang-format off
const char pathmpc_eigen_abi[] = {
    'P', 'A', 'T', 'H', 'M', 'P', 'C', '_', 'E', 'I', 'G', 'E', 'N', '_', 'A', 'B', 'I', '[',
    PATHMPC_DIGITS(EIGEN_MAX_ALIGN_BYTES), ',', PATHMPC_DIGITS(EIGEN_MAX_STATIC_ALIGN_BYTES), ',',
    PATHMPC_DIGITS(EIGEN_DEFAULT_ALIGN_BYTES), ',', PATHMPC_DIGITS(EIGEN_MALLOC_ALREADY_ALIGNED),
    ']', '\0'};
// clang-format on
