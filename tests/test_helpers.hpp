// Shared helpers for the pathmpc tests: per-scalar tolerances, seeded RNG, finite differences.
#pragma once

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cstdint>
#include <limits>
#include <random>
#include <type_traits>

namespace pathmpc_test {

/// Tolerances that suit each scalar type (Sophus/ensmallen habit).
template <typename Scalar>
struct Tol;
template <>
struct Tol<double> {
  static constexpr double tight = 1e-10;
  static constexpr double loose = 1e-7;
};
template <>
struct Tol<float> {
  static constexpr float tight = 1e-5f;
  static constexpr float loose = 1e-3f;
};

/// A generator seeded from Catch's --rng-seed plus a per-test salt, so every test is reproducible.
inline std::mt19937_64 rng(std::uint64_t salt = 0) {
  return std::mt19937_64(static_cast<std::uint64_t>(Catch::rngSeed()) * 1000003u + salt);
}

inline double uniform(std::mt19937_64& g, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(g);
}

/// pi and infinity in double, for test data.
inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A tolerance that suits the scalar type: d for double, f for float.
template <typename T>
double tol(double d, double f) {
  return std::is_same<T, float>::value ? f : d;
}

}  // namespace pathmpc_test
