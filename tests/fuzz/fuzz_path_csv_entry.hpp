// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tests/fuzz/fuzz_path_csv_entry.hpp
/// Fuzz entry for the path CSV reader (include/pathmpc/path_csv.hpp), the path fit (path.hpp) and
/// the projection (frenet.hpp): read_path_csv() on arbitrary text (expected rejection:
/// std::runtime_error). When it reads, ReferencePath<double> is fitted open and closed through
/// the waypoints (expected rejection: InvalidPathError / std::invalid_argument); a path that
/// fits must evaluate to finite values at a few arc lengths (inside, at and beyond the ends) and
/// project a point on it and a point beside it with a usable, finite state.

#include "fuzz_common.hpp"

#include <pathmpc/frenet.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/path_csv.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace pathmpc_fuzz {

namespace path_csv_detail {

constexpr const char* kTarget = "fuzz_path_csv";

inline void check_path(const pathmpc::ReferencePath<double>& path, bool has_widths,
                       const char* label) {
  using pathmpc::Index;
  const std::string tag = std::string(label) + ": ";
  const double L = path.length();
  fuzz_check(std::isfinite(L) && L > 0, kTarget, tag + "length " + num(L));
  fuzz_check(path.num_segments() >= 1, kTarget, tag + "no segments");
  double extent = 0;  // size of the waypoint cloud, for tolerances
  for (Index i = 0; i < path.num_waypoints(); ++i) {
    const auto w = path.waypoint(i);
    extent = std::max({extent, std::abs(w.x()), std::abs(w.y())});
  }
  // Paths far below a micrometre (waypoints 1e-150 apart) have curvatures beyond 1e150 whose
  // derivatives overflow: not a use case, not checked.
  if (!(L >= 1e-9)) return;
  const double s_values[] = {0.0, L * 0.25, L * 0.5, L * (1.0 - 1e-12),
                             L,   -0.5 * L, 1.5 * L, std::nextafter(L, 0.0)};
  for (const double s : s_values) {
    if (!std::isfinite(s)) continue;  // 1.5 L overflows for a path of length ~1e308
    const std::string at = tag + "s = " + num(s) + " (length " + num(L) + "): ";
    const pathmpc::PathPoint<double> p = path.evaluate(s);
    fuzz_check(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.heading) &&
                   std::isfinite(p.curvature) && std::isfinite(p.curvature_derivative),
               kTarget, at + "evaluate() not finite");
    fuzz_check(p.heading > -pathmpc::pi<double>() && p.heading <= pathmpc::pi<double>(), kTarget,
               at + "heading outside (-pi, pi]: " + num(p.heading));
    const pathmpc::PathFrame<double> f = path.frame(s);
    fuzz_check(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.tx) &&
                   std::isfinite(f.ty) && std::isfinite(f.curvature),
               kTarget, at + "frame() not finite");
    fuzz_check(std::abs(std::hypot(f.tx, f.ty) - 1.0) < 1e-9, kTarget,
               at + "tangent not a unit vector");
    const double wl = path.width_left(s), wr = path.width_right(s);
    if (has_widths) {
      fuzz_check(std::isfinite(wl) && std::isfinite(wr) && wl >= 0 && wr >= 0, kTarget,
                 at + "widths not finite and >= 0: " + num(wr) + ", " + num(wl));
    } else {
      fuzz_check(wl == pathmpc::infinity<double>() && wr == pathmpc::infinity<double>(), kTarget,
                 at + "widths of a path without widths not +inf");
    }
    fuzz_check(path.segment_index(s) >= 0 && path.segment_index(s) < path.num_segments(), kTarget,
               at + "segment_index out of range");
  }

  // Projection of a point on the path and of one beside it (distance ~ 0 and frenet_to_pose
  // gives the pose back). Only for paths of sensible size: with coordinates near 1e308 the
  // squared distances overflow (not a use case).
  if (!(extent <= 1e6) || !(L <= 1e7) || !(L >= 1e-6)) return;
  pathmpc::ProjectionSettings<double> ps;
  ps.max_distance = pathmpc::infinity<double>();
  ps.search_window = std::max(1.0, 0.1 * L);
  pathmpc::FrenetProjector<double> projector(path, ps);
  const pathmpc::PathPoint<double> mid = path.evaluate(0.5 * L);
  const double tol = 1e-6 * (1.0 + extent);
  for (const double offset : {0.0, 1e-3 * (1.0 + extent)}) {
    pathmpc::Pose2<double> pose;
    pose.x = mid.x - offset * std::sin(mid.heading);
    pose.y = mid.y + offset * std::cos(mid.heading);
    pose.yaw = mid.heading;
    projector.reset();
    const pathmpc::ProjectionResult<double> r = projector.project(pose);
    const std::string at = tag + "projection of a point " + num(offset) +
                           " m left of s = " + num(0.5 * L) + ": status " +
                           pathmpc::to_string(r.status) + ": ";
    fuzz_check(r.status != pathmpc::ProjectionStatus::invalid_input &&
                   r.status != pathmpc::ProjectionStatus::too_far_from_path,
               kTarget, at + "not usable");
    fuzz_check(std::isfinite(r.state.s) && std::isfinite(r.state.e_y) &&
                   std::isfinite(r.state.e_psi) && std::isfinite(r.distance),
               kTarget, at + "state not finite");
    // The foot point is a stationary point of the distance (or the pose lies beyond an end).
    // (That it is the closest one is not checked: the global search refines the three best
    // pieces only, and a path that comes back near itself can hide the closest point.)
    if (r.status == pathmpc::ProjectionStatus::ok) {
      const pathmpc::PathFrame<double> f = path.frame(r.state.s);
      const double along = (pose.x - f.x) * f.tx + (pose.y - f.y) * f.ty;
      fuzz_check(std::abs(along) <= tol, kTarget,
                 at + "foot point at s = " + num(r.state.s) + " is not perpendicular (along " +
                     num(along) + ", distance " + num(r.distance) + ")");
    }
    const pathmpc::Pose2<double> back = pathmpc::frenet_to_pose(path, r.state);
    fuzz_check(std::hypot(back.x - pose.x, back.y - pose.y) <= tol, kTarget,
               at + "frenet_to_pose does not give the pose back");
    // Warm-started again from the result.
    const pathmpc::ProjectionResult<double> r2 = projector.project(pose);
    fuzz_check(
        std::isfinite(r2.state.s) && std::isfinite(r2.distance) && r2.distance <= r.distance + tol,
        kTarget, at + "warm-started projection is farther than the first");
  }
}

inline int run(const std::string& text) {
  pathmpc::PathCsvData<double> d;
  {
    std::istringstream in(text);
    try {
      d = pathmpc::read_path_csv<double>(in, 1.0, "fuzz.csv");
    } catch (const std::runtime_error&) {
      return 0;  // the expected rejection
    }
  }
  const pathmpc::Index n = d.xy.rows();
  fuzz_check(n >= 1 && d.xy.cols() == 2 && pathmpc::Index(d.line.size()) == n, kTarget,
             "inconsistent PathCsvData");
  fuzz_check(d.xy.allFinite(), kTarget, "non-finite waypoint accepted");
  if (d.has_widths) {
    fuzz_check(d.width_right.size() == n && d.width_left.size() == n && d.width_right.allFinite() &&
                   d.width_left.allFinite() && d.width_right.minCoeff() >= 0 &&
                   d.width_left.minCoeff() >= 0,
               kTarget, "bad widths accepted");
  }
  // The float reader rounds (or overflows to inf); it must not crash.
  {
    std::istringstream in(text);
    try {
      (void)pathmpc::read_path_csv<float>(in, 1.0f, "fuzz.csv");
    } catch (const std::runtime_error&) {
      fuzz_fail(kTarget, "read_path_csv<float> rejects what <double> reads");
    }
  }
  for (const bool closed : {false, true}) {
    pathmpc::ReferencePath<double> path;
    try {
      path = d.has_widths
                 ? pathmpc::ReferencePath<double>(d.xy, d.width_right, d.width_left, closed)
                 : pathmpc::ReferencePath<double>(d.xy, closed);
    } catch (const pathmpc::InvalidPathError& e) {
      fuzz_check(e.waypoint() >= -1 && e.waypoint() < n, kTarget,
                 "InvalidPathError::waypoint() out of range");
      continue;  // the expected rejection
    } catch (const std::invalid_argument&) {
      continue;  // also documented for the constructors
    }
    check_path(path, d.has_widths, closed ? "closed" : "open");
  }
  return 0;
}

}  // namespace path_csv_detail

/// The fuzz entry: returns 0.
inline int fuzz_path_csv(const std::uint8_t* data, std::size_t size) {
  return path_csv_detail::run(std::string(reinterpret_cast<const char*>(data), size));
}

}  // namespace pathmpc_fuzz
