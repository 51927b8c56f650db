// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/geometry.hpp
/// Planar geometry of oriented rectangles: corners, point–rectangle signed distance (also to a
/// rectangle with rounded corners, i.e. its Minkowski sum with a disc), and rectangle–rectangle
/// signed distance by separating axes. Used by the simulation metrics and reusable by any module
/// that needs footprints or obstacle shapes.
///
/// Conventions: SI units, angles in radians counter-clockwise from the global x axis. A signed
/// distance is positive outside, 0 on the boundary and negative inside (or overlapping). All
/// functions are allocation-free and templated on Scalar.

#include <pathmpc/common.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

namespace pathmpc {
namespace detail {

/// An oriented rectangle: centre (x, y) [m], full side lengths [m] and yaw [rad] of its length
/// axis. The fields mirror Obstacle so that an obstacle converts field by field.
template <typename Scalar>
struct OrientedRectangle {
  Scalar x{0};       ///< [m] centre
  Scalar y{0};       ///< [m] centre
  Scalar length{0};  ///< [m] side along the yaw direction, >= 0
  Scalar width{0};   ///< [m] side across the yaw direction, >= 0
  Scalar yaw{0};     ///< [rad]
};

/// The footprint of a vehicle whose reference point (rear-axle centre) has the given pose: a
/// rectangle of the given length and width that reaches rear_overhang behind the reference point.
template <typename Scalar>
OrientedRectangle<Scalar> vehicle_footprint(const Pose2<Scalar>& pose, Scalar length, Scalar width,
                                            Scalar rear_overhang) {
  const Scalar ahead = Scalar(0.5) * length - rear_overhang;  // centre ahead of the rear axle
  OrientedRectangle<Scalar> r;
  r.x = pose.x + ahead * std::cos(pose.yaw);
  r.y = pose.y + ahead * std::sin(pose.yaw);
  r.length = length;
  r.width = width;
  r.yaw = pose.yaw;
  return r;
}

/// Point p expressed in the rectangle's frame (origin at its centre, x along its length).
template <typename Scalar>
Vector2<Scalar> to_rectangle_frame(const OrientedRectangle<Scalar>& r, const Vector2<Scalar>& p) {
  const Scalar c = std::cos(r.yaw), s = std::sin(r.yaw);
  const Scalar dx = p.x() - r.x, dy = p.y() - r.y;
  return Vector2<Scalar>(c * dx + s * dy, -s * dx + c * dy);
}

/// The four corners in counter-clockwise order, starting at the rear-right one (-L/2, -W/2).
template <typename Scalar>
std::array<Vector2<Scalar>, 4> rectangle_corners(const OrientedRectangle<Scalar>& r) {
  const Scalar c = std::cos(r.yaw), s = std::sin(r.yaw);
  const Scalar hl = Scalar(0.5) * r.length, hw = Scalar(0.5) * r.width;
  const Scalar lx[4] = {-hl, hl, hl, -hl};
  const Scalar ly[4] = {-hw, -hw, hw, hw};
  std::array<Vector2<Scalar>, 4> out;
  for (int i = 0; i < 4; ++i)
    out[static_cast<std::size_t>(i)] =
        Vector2<Scalar>(r.x + c * lx[i] - s * ly[i], r.y + s * lx[i] + c * ly[i]);
  return out;
}

/// Euclidean distance from p to the segment [a, b] (a == b allowed).
template <typename Scalar>
Scalar point_segment_distance(const Vector2<Scalar>& p, const Vector2<Scalar>& a,
                              const Vector2<Scalar>& b) {
  const Vector2<Scalar> ab = b - a;
  const Scalar len2 = ab.squaredNorm();
  Scalar t = len2 > Scalar(0) ? (p - a).dot(ab) / len2 : Scalar(0);
  t = std::min(Scalar(1), std::max(Scalar(0), t));
  return (p - (a + t * ab)).norm();
}

/// Signed distance [m] from p to the rectangle: the Euclidean distance to it when outside, minus
/// the distance to the nearest side when inside (exact in both cases).
template <typename Scalar>
Scalar point_rectangle_signed_distance(const Vector2<Scalar>& p,
                                       const OrientedRectangle<Scalar>& r) {
  const Vector2<Scalar> q = to_rectangle_frame(r, p);
  const Scalar dx = std::abs(q.x()) - Scalar(0.5) * r.length;
  const Scalar dy = std::abs(q.y()) - Scalar(0.5) * r.width;
  const Scalar ox = std::max(dx, Scalar(0)), oy = std::max(dy, Scalar(0));
  const Scalar outside = std::hypot(ox, oy);
  const Scalar inside = std::min(std::max(dx, dy), Scalar(0));
  return outside + inside;
}

/// Signed distance [m] from p to the rounded rectangle {q : dist(q, r) <= radius} (the Minkowski
/// sum of the rectangle and a disc of the given radius >= 0). Exact inside and outside: the
/// rounded rectangle's signed distance is the rectangle's minus the radius.
template <typename Scalar>
Scalar point_rounded_rectangle_signed_distance(const Vector2<Scalar>& p,
                                               const OrientedRectangle<Scalar>& r, Scalar radius) {
  return point_rectangle_signed_distance(p, r) - radius;
}

/// Extent [lo, hi] of the rectangle projected onto the unit axis n.
template <typename Scalar>
void project_rectangle(const OrientedRectangle<Scalar>& r, const Vector2<Scalar>& n, Scalar& lo,
                       Scalar& hi) {
  const Scalar c = std::cos(r.yaw), s = std::sin(r.yaw);
  const Scalar centre = n.x() * r.x + n.y() * r.y;
  const Scalar radius = Scalar(0.5) * r.length * std::abs(n.x() * c + n.y() * s) +
                        Scalar(0.5) * r.width * std::abs(-n.x() * s + n.y() * c);
  lo = centre - radius;
  hi = centre + radius;
}

/// Signed distance [m] between two rectangles, and a unit direction n from a towards b along
/// which it is attained: min over b of n.q minus max over a of n.p equals the returned value
/// (the direction from a's closest point to b's when disjoint, the separating axis of the
/// penetration depth when overlapping). n is zero when the rectangles touch (distance 0 apart),
/// where no single direction is known.
///  - Disjoint (or touching): the Euclidean distance between them, >= 0 (the minimum over the
///    vertex–edge pairs of both, which is exact for convex polygons).
///  - Overlapping: minus the penetration depth, i.e. minus the length of the shortest
///    translation that separates them (makes them touch). Along a unit axis n that translation is
///    min(hi_a - lo_b, hi_b - lo_a) of the two projections (which also covers one projection
///    containing the other); the depth is the smallest such value over the four edge normals
///    (separating-axis theorem; exact for convex polygons, whose Minkowski difference has only
///    those normals).
template <typename Scalar>
Scalar rectangle_rectangle_signed_distance(const OrientedRectangle<Scalar>& a,
                                           const OrientedRectangle<Scalar>& b,
                                           Vector2<Scalar>& direction) {
  const Scalar angles[4] = {a.yaw, a.yaw + pi<Scalar>() / Scalar(2), b.yaw,
                            b.yaw + pi<Scalar>() / Scalar(2)};
  Scalar min_overlap = infinity<Scalar>();
  direction = Vector2<Scalar>::Zero();
  for (const Scalar angle : angles) {
    const Vector2<Scalar> n(std::cos(angle), std::sin(angle));
    Scalar alo, ahi, blo, bhi;
    project_rectangle(a, n, alo, ahi);
    project_rectangle(b, n, blo, bhi);
    // < 0: n separates them. a below b along n (ahi - blo the smaller): b lies towards +n.
    const Scalar overlap = std::min(ahi - blo, bhi - alo);
    if (overlap < min_overlap) {
      min_overlap = overlap;
      direction = ahi - blo <= bhi - alo ? n : Vector2<Scalar>(-n);
    }
  }
  if (min_overlap > Scalar(0)) return -min_overlap;  // overlapping: minus penetration depth

  const std::array<Vector2<Scalar>, 4> ca = rectangle_corners(a), cb = rectangle_corners(b);
  Scalar d = infinity<Scalar>();
  Vector2<Scalar> from = Vector2<Scalar>::Zero(), to = Vector2<Scalar>::Zero();  // a's, b's
  auto closest = [](const Vector2<Scalar>& p, const Vector2<Scalar>& s0,
                    const Vector2<Scalar>& s1) {
    const Vector2<Scalar> ab = s1 - s0;
    const Scalar len2 = ab.squaredNorm();
    Scalar t = len2 > Scalar(0) ? (p - s0).dot(ab) / len2 : Scalar(0);
    t = std::min(Scalar(1), std::max(Scalar(0), t));
    return Vector2<Scalar>(s0 + t * ab);
  };
  for (std::size_t i = 0; i < 4; ++i) {
    const std::size_t j = (i + 1) % 4;
    for (std::size_t k = 0; k < 4; ++k) {
      const Vector2<Scalar> on_b = closest(ca[k], cb[i], cb[j]);
      const Scalar db = (ca[k] - on_b).norm();
      if (db < d) {
        d = db;
        from = ca[k];
        to = on_b;
      }
      const Vector2<Scalar> on_a = closest(cb[k], ca[i], ca[j]);
      const Scalar da = (cb[k] - on_a).norm();
      if (da < d) {
        d = da;
        from = on_a;
        to = cb[k];
      }
    }
  }
  direction = d > Scalar(0) ? Vector2<Scalar>((to - from) / d) : Vector2<Scalar>::Zero();
  return d;
}

/// Signed distance [m] between two rectangles (the definition above, without the direction).
template <typename Scalar>
Scalar rectangle_rectangle_signed_distance(const OrientedRectangle<Scalar>& a,
                                           const OrientedRectangle<Scalar>& b) {
  Vector2<Scalar> unused;
  return rectangle_rectangle_signed_distance(a, b, unused);
}

}  // namespace detail
}  // namespace pathmpc
