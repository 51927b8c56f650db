// The point-mass lap-time bound that the closed-loop laps are judged against (shared by
// tests/test_longitudinal.cpp and tests/test_dynamic_closed_loop.cpp).
#pragma once

#include <pathmpc/path.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pathmpc_test {

// The lap time of a point mass on the centre line (the bound the laps are judged against):
// v(s) <= min(cruise, sqrt(a_lat / |kappa(s)|)) on a 0.25 m grid, a forward pass from v0 with
// the acceleration limit and a backward pass with the braking limit (the end of the lap is free),
// then the time as the integral of ds / v with v linear between grid points.
inline double point_mass_lap_time(const pathmpc::ReferencePath<double>& path, double cruise,
                                  double a_lat, double a_max, double a_brake, double v0) {
  const pathmpc::Index n = static_cast<pathmpc::Index>(std::ceil(path.length() / 0.25));
  const double h = path.length() / double(n);
  std::vector<double> v(std::size_t(n + 1));
  for (pathmpc::Index i = 0; i <= n; ++i) {
    const double kappa = std::abs(path.curvature(double(i) * h));
    v[std::size_t(i)] = kappa > 0 ? std::min(cruise, std::sqrt(a_lat / kappa)) : cruise;
  }
  v[0] = std::min(v[0], v0);
  for (std::size_t i = 0; i + 1 < v.size(); ++i)
    v[i + 1] = std::min(v[i + 1], std::sqrt(v[i] * v[i] + 2 * a_max * h));
  for (std::size_t i = v.size() - 1; i-- > 0;)
    v[i] = std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2 * a_brake * h));
  double t = 0;
  for (std::size_t i = 0; i + 1 < v.size(); ++i) t += 2 * h / (v[i] + v[i + 1]);
  return t;
}

}  // namespace pathmpc_test
