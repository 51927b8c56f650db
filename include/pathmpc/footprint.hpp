// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file footprint.hpp
/// The vehicle's body in road-aligned coordinates: where a point of the body rectangle (a corner)
/// lies in the path frame for a Frenet state of the rear-axle centre, exactly on a path of
/// constant curvature, and that lateral offset linearised in (e_y, e_psi) for corner constraints
/// (docs/formulation.md §12, "Body points in the path frame"). The thesis constrains the
/// reference point only (its Eq. (19)); the body is this library's extension.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/path.hpp>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {

/// A point fixed to the body, relative to the rear-axle centre, in the body frame.
template <typename Scalar>
struct BodyPoint {
  Scalar ahead{0};  ///< [m] along the vehicle's heading (negative: behind the rear axle)
  Scalar left{0};   ///< [m] across it, positive to the vehicle's left
};

/// P = points_per_side points evenly spaced along each long side of the body, rear to front, the
/// right side first, then the left (OcpLayout's order of the body points, ocp_layout.hpp): point
/// i of a side is i length / (P - 1) ahead of the rear bumper (the rectangle reaches
/// length - rear_overhang ahead of the rear axle and rear_overhang behind). P = 2 gives the
/// corners.
/// @throws std::invalid_argument when params.validate() does or points_per_side < 2.
template <typename Scalar>
std::vector<BodyPoint<Scalar>> body_side_points(const VehicleParameters<Scalar>& params,
                                                Index points_per_side) {
  params.validate();
  if (points_per_side < 2)
    throw std::invalid_argument("body_side_points: points_per_side must be >= 2, got " +
                                std::to_string(points_per_side));
  std::vector<BodyPoint<Scalar>> points;
  points.reserve(std::size_t(2 * points_per_side));
  for (const Scalar left : {Scalar(-0.5) * params.width, Scalar(0.5) * params.width})
    for (Index i = 0; i < points_per_side; ++i)
      points.push_back(
          {-params.rear_overhang + params.length * Scalar(i) / Scalar(points_per_side - 1), left});
  return points;
}

/// Path-frame coordinates of a body point.
template <typename Scalar>
struct BodyPointOffset {
  Scalar s{0};    ///< [m] arc length of the point's foot on the path
  Scalar e_y{0};  ///< [m] its lateral offset, positive left
};

/// The lateral offset of a body point and its derivatives, for a linearised constraint
///   e_y,point ~ value + d_e_y (e_y - e_y0) + d_e_psi (e_psi - e_psi0).
template <typename Scalar>
struct LinearisedBodyOffset {
  Scalar s{0};        ///< [m] arc length of the point's foot (at the linearisation point)
  Scalar value{0};    ///< [m] lateral offset at the linearisation point
  Scalar d_e_y{0};    ///< d value / d e_y
  Scalar d_e_psi{0};  ///< d value / d e_psi [m/rad]
};

namespace detail {

/// The body point in the path's tangent frame at the foot s of the rear axle: X along the
/// tangent, Y along the left normal (Y includes e_y), and their derivatives in e_psi.
template <typename Scalar>
struct TangentFramePoint {
  Scalar X, Y, dX_dpsi, dY_dpsi;
};

/// With c = cos(x.e_psi), sn = sin(x.e_psi) given (one pair for every point of a body).
template <typename Scalar>
TangentFramePoint<Scalar> tangent_frame_point(const FrenetState<Scalar>& x,
                                              const BodyPoint<Scalar>& b, Scalar c, Scalar sn) {
  return {b.ahead * c - b.left * sn, x.e_y + b.ahead * sn + b.left * c, -b.ahead * sn - b.left * c,
          b.ahead * c - b.left * sn};
}

template <typename Scalar>
TangentFramePoint<Scalar> tangent_frame_point(const FrenetState<Scalar>& x,
                                              const BodyPoint<Scalar>& b) {
  return tangent_frame_point(x, b, std::cos(x.e_psi), std::sin(x.e_psi));
}

/// sqrt(q), q = (1 - kappa Y)^2 + (kappa X)^2: kappa times the point's distance from the centre
/// of curvature (1 on a straight path).
template <typename Scalar>
Scalar scaled_radius(const TangentFramePoint<Scalar>& p, Scalar kappa) {
  return std::sqrt((Scalar(1) - kappa * p.Y) * (Scalar(1) - kappa * p.Y) +
                   kappa * kappa * p.X * p.X);
}

/// The path-frame coordinates of p (tangent frame at arc length s), root = scaled_radius(p, kappa).
template <typename Scalar>
BodyPointOffset<Scalar> path_frame_offset(Scalar s, const TangentFramePoint<Scalar>& p,
                                          Scalar kappa, Scalar root) {
  BodyPointOffset<Scalar> out;
  out.s =
      kappa == Scalar(0) ? s + p.X : s + std::atan2(kappa * p.X, Scalar(1) - kappa * p.Y) / kappa;
  out.e_y = (Scalar(2) * p.Y - kappa * (p.X * p.X + p.Y * p.Y)) / (Scalar(1) + root);
  return out;
}

}  // namespace detail

/// Where a body point lies in the path frame when the rear axle is at x, on a path of curvature
/// kappa around x.s (the osculating circle: exact for constant curvature, an approximation of
/// error O(kappa' a^2) otherwise). With q = (1 - kappa Y)^2 + (kappa X)^2 (formulation §12):
///   s_point = s + atan2(kappa X, 1 - kappa Y) / kappa        (s + X when kappa = 0),
///   e_point = (2 Y - kappa (X^2 + Y^2)) / (1 + sqrt(q))       (= (1 - sqrt q) / kappa, Y at 0),
/// the second written without cancellation for small kappa. Valid while 1 - kappa e_point > 0:
/// the point is on the path's side of the centre of curvature.
template <typename Scalar>
BodyPointOffset<Scalar> body_point_offset(const FrenetState<Scalar>& x, const BodyPoint<Scalar>& b,
                                          Scalar kappa) {
  const auto p = detail::tangent_frame_point(x, b);
  return detail::path_frame_offset(x.s, p, kappa, detail::scaled_radius(p, kappa));
}

namespace detail {

/// linearise_body_offset() of the point p in the tangent frame at arc length s.
template <typename Scalar>
LinearisedBodyOffset<Scalar> linearise_body_offset(const TangentFramePoint<Scalar>& p, Scalar s,
                                                   Scalar kappa) {
  const Scalar rho = detail::scaled_radius(p, kappa);
  const BodyPointOffset<Scalar> at = detail::path_frame_offset(s, p, kappa, rho);
  const Scalar de_dX = -kappa * p.X / rho;
  const Scalar de_dY = (Scalar(1) - kappa * p.Y) / rho;
  LinearisedBodyOffset<Scalar> out;
  out.s = at.s;
  out.value = at.e_y;
  out.d_e_y = de_dY;
  out.d_e_psi = de_dX * p.dX_dpsi + de_dY * p.dY_dpsi;
  return out;
}

}  // namespace detail

/// body_point_offset() at x and the derivatives of its lateral offset in e_y and e_psi (at fixed
/// s and kappa): with rho = sqrt(q), d e_point / dX = -kappa X / rho and
/// d e_point / dY = (1 - kappa Y) / rho, and dX/de_y = 0, dY/de_y = 1.
template <typename Scalar>
LinearisedBodyOffset<Scalar> linearise_body_offset(const FrenetState<Scalar>& x,
                                                   const BodyPoint<Scalar>& b, Scalar kappa) {
  return detail::linearise_body_offset(detail::tangent_frame_point(x, b), x.s, kappa);
}

/// The curvature to use for a body point: the path's at the middle of the point's reach along the
/// tangent, x.s + X / 2. This second-order choice keeps the osculating-circle error small where
/// the curvature varies (on an ellipse of semi-axes 6 and 3 m, about a quarter of the error of
/// the curvature at x.s; tests/test_footprint.cpp).
template <typename Scalar>
Scalar body_point_curvature(const ReferencePath<Scalar>& path, const FrenetState<Scalar>& x,
                            const BodyPoint<Scalar>& b) {
  const Scalar X = detail::tangent_frame_point(x, b).X;
  return path.evaluate(x.s + Scalar(0.5) * X).curvature;
}

/// body_point_offset() with the curvature of body_point_curvature().
template <typename Scalar>
BodyPointOffset<Scalar> body_point_offset(const ReferencePath<Scalar>& path,
                                          const FrenetState<Scalar>& x,
                                          const BodyPoint<Scalar>& b) {
  return body_point_offset(x, b, body_point_curvature(path, x, b));
}

/// linearise_body_offset() with the curvature of body_point_curvature() (held fixed).
template <typename Scalar>
LinearisedBodyOffset<Scalar> linearise_body_offset(const ReferencePath<Scalar>& path,
                                                   const FrenetState<Scalar>& x,
                                                   const BodyPoint<Scalar>& b) {
  return linearise_body_offset(x, b, body_point_curvature(path, x, b));
}

/// How far a straight piece of the body's side, `length` long (the controller: the spacing of
/// neighbouring side points), reaches beyond its ends toward the centre of curvature, in the path
/// frame, when the ends are at the lateral offset `bound` on a path of curvature kappa
/// (docs/formulation.md §12, "Body constraints"). On a circle the lateral offset is the radius
/// minus the distance from the centre, and a straight chord comes closer to the centre than its
/// ends: with g = 1 - kappa_toward bound_toward (kappa_toward times the ends' distance from the
/// centre), the sagitta
///     bulge = (length^2 / 4) kappa_toward / (g + sqrt(g^2 - (kappa_toward length / 2)^2)),
/// written without cancellation as kappa -> 0 (where it tends to length^2 kappa / 8).
/// kappa_toward >= 0 is the curvature toward the bound's side (kappa for an upper bound on the
/// left, -kappa for a lower bound on the right; 0 when the path bends away: the side then bulges
/// away from the bound and the corners are the extremes) and bound_toward the bound's offset
/// toward the centre (ub, or -lb). Where the side cannot fit (g < kappa_toward length / 2, the
/// ends within half a length of the centre) the result is length / 2, the formula's value there.
template <typename Scalar>
Scalar side_bulge(Scalar length, Scalar kappa_toward, Scalar bound_toward) {
  if (!(kappa_toward > Scalar(0))) return Scalar(0);
  const Scalar g = Scalar(1) - kappa_toward * bound_toward;
  const Scalar half_chord = Scalar(0.5) * kappa_toward * length;
  if (!(g >= half_chord)) return Scalar(0.5) * length;
  return Scalar(0.25) * length * length * kappa_toward /
         (g + std::sqrt((g - half_chord) * (g + half_chord)));
}

}  // namespace pathmpc
