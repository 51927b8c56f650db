// The body's corners in the path frame (footprint.hpp) against exact geometry: the corner placed in
// the world with the pose and projected back onto the path by FrenetProjector (an independent
// Newton projection), on a straight line, on circles turning left and right, and on an ellipse;
// the linearisation against central differences.
#include <pathmpc/detail/geometry.hpp>
#include <pathmpc/footprint.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/path.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using pathmpc::body_point_offset;
using pathmpc::BodyPoint;
using pathmpc::FrenetProjector;
using pathmpc::FrenetState;
using pathmpc::linearise_body_offset;
using pathmpc::MatrixX;
using pathmpc::Pose2;
using pathmpc::ProjectionStatus;
using pathmpc::ReferencePath;
using pathmpc::VehicleParameters;
using pathmpc_test::kPi;
using pathmpc_test::uniform;

namespace {

/// A circle of radius r through (0, 0), heading +x at the start; turning left (ccw) or right.
ReferencePath<double> footprint_circle_path(double r, bool left, int points = 720) {
  MatrixX<double> w(points, 2);
  for (int i = 0; i < points; ++i) {
    const double t = 2.0 * kPi * i / points;
    w(i, 0) = r * std::sin(t);
    w(i, 1) = left ? r * (1.0 - std::cos(t)) : -r * (1.0 - std::cos(t));
  }
  return ReferencePath<double>(w, true);
}

ReferencePath<double> footprint_straight_path() {
  MatrixX<double> w(2, 2);
  w << -5.0, 0.0, 15.0, 0.0;
  return ReferencePath<double>(w);
}

ReferencePath<double> footprint_ellipse_path(double a = 6.0, double b = 3.0, int points = 400) {
  MatrixX<double> w(points, 2);
  for (int i = 0; i < points; ++i) {
    const double t = 2.0 * kPi * i / points;
    w(i, 0) = a * std::cos(t);
    w(i, 1) = b * std::sin(t);
  }
  return ReferencePath<double>(w, true);
}

/// The body point in the world for the rear axle at Frenet state x.
Pose2<double> footprint_world_point(const ReferencePath<double>& path, const FrenetState<double>& x,
                                    const BodyPoint<double>& b) {
  const Pose2<double> pose = pathmpc::frenet_to_pose(path, x);
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  return {pose.x + c * b.ahead - s * b.left, pose.y + s * b.ahead + c * b.left, pose.yaw};
}

/// Signed difference a - b of two arc lengths (closed path: the short way round).
double footprint_arc_difference(const ReferencePath<double>& path, double a, double b) {
  double d = a - b;
  if (path.closed()) d -= path.length() * std::round(d / path.length());
  return d;
}

struct FootprintErrors {
  double s = 0, e_y = 0, e_y_straight = 0, e_y_at_s = 0;
};

/// The largest errors of body_point_offset (and of the straight-path formula e_y + ... for
/// comparison) against the projection, over random states and the four corners.
FootprintErrors footprint_errors(const ReferencePath<double>& path, int draws, std::uint64_t salt) {
  auto g = pathmpc_test::rng(salt);
  FrenetProjector<double> projector(path);
  const auto corners = pathmpc::body_side_points(VehicleParameters<double>{}, 2);
  FootprintErrors worst;
  for (int i = 0; i < draws; ++i) {
    const FrenetState<double> x{uniform(g, 1.0, path.length() - 1.0), uniform(g, -0.4, 0.4),
                                uniform(g, -1.0, 1.0)};
    const double kappa_at_s = path.evaluate(x.s).curvature;
    for (const BodyPoint<double>& b : corners) {
      const auto r = projector.project(footprint_world_point(path, x, b), x.s);
      REQUIRE(r.status == ProjectionStatus::ok);
      const auto o = body_point_offset(path, x, b);
      const auto o_at_s = body_point_offset(x, b, kappa_at_s);
      const double straight = x.e_y + b.ahead * std::sin(x.e_psi) + b.left * std::cos(x.e_psi);
      worst.s = std::max(worst.s, std::abs(footprint_arc_difference(path, o.s, r.state.s)));
      worst.e_y = std::max(worst.e_y, std::abs(o.e_y - r.state.e_y));
      worst.e_y_straight = std::max(worst.e_y_straight, std::abs(straight - r.state.e_y));
      worst.e_y_at_s = std::max(worst.e_y_at_s, std::abs(o_at_s.e_y - r.state.e_y));
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("body corners are the footprint rectangle's corners", "[footprint]") {
  auto g = pathmpc_test::rng(1301);
  VehicleParameters<double> v;
  for (int i = 0; i < 50; ++i) {
    v.length = uniform(g, 0.2, 5.0);
    v.width = uniform(g, 0.1, 2.0);
    v.rear_overhang = uniform(g, 0.0, 0.9 * v.length);
    const Pose2<double> pose{uniform(g, -5, 5), uniform(g, -5, 5), uniform(g, -kPi, kPi)};
    const auto rect = pathmpc::detail::vehicle_footprint(pose, v.length, v.width, v.rear_overhang);
    const auto expected = pathmpc::detail::rectangle_corners(rect);
    const auto corners = pathmpc::body_side_points(v, 2);
    REQUIRE(corners.size() == 4);
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    // Each corner in the world is one of the rectangle's, and no two are the same one.
    std::vector<int> matched;
    for (const BodyPoint<double>& b : corners) {
      const Eigen::Vector2d w(pose.x + c * b.ahead - s * b.left, pose.y + s * b.ahead + c * b.left);
      for (int k = 0; k < 4; ++k)
        if ((w - expected[std::size_t(k)]).norm() < 1e-12) matched.push_back(k);
    }
    std::sort(matched.begin(), matched.end());
    CHECK(matched == std::vector<int>{0, 1, 2, 3});
  }
  v.rear_overhang = v.length;
  CHECK_THROWS_WITH(pathmpc::body_side_points(v, 2), Catch::Contains("rear_overhang"));
}

TEST_CASE("body point offsets match the projection of the world corner", "[footprint]") {
  SECTION("straight path: kappa = 0, s + X and e_y + a sin + b cos exactly") {
    const FootprintErrors e = footprint_errors(footprint_straight_path(), 200, 1);
    CHECK(e.s < 1e-9);
    CHECK(e.e_y < 1e-9);
  }
  SECTION("circles turning left and right: the osculating circle is the path") {
    for (const bool left : {true, false}) {
      INFO((left ? "left" : "right"));
      const FootprintErrors e =
          footprint_errors(footprint_circle_path(2.0, left), 200, left ? 2 : 3);
      CHECK(e.s < 1e-6);
      CHECK(e.e_y < 1e-6);
      // The straight-path formula is off by centimetres at this curvature (0.5 1/m).
      CHECK(e.e_y_straight > 1e-2);
    }
  }
  SECTION("ellipse: varying curvature, an approximation far better than the straight formula") {
    const FootprintErrors e = footprint_errors(footprint_ellipse_path(), 300, 4);
    // Measured: 1.5 mm with the mid-reach curvature, 6.3 mm with the curvature at s, 64 mm for
    // the straight formula (4 corners of the default car, |e_psi| <= 1).
    CHECK(e.e_y < 2e-3);
    CHECK(e.e_y < 0.5 * e.e_y_at_s);
    CHECK(e.e_y < 0.1 * e.e_y_straight);
  }
}

TEST_CASE("small curvature: no cancellation, continuous at kappa = 0", "[footprint]") {
  const FrenetState<double> x{3.0, 0.21, 0.37};
  const BodyPoint<double> b{0.385, 0.1};
  const auto at0 = body_point_offset(x, b, 0.0);
  for (const double kappa : {1e-14, -1e-14, 1e-10, -1e-10}) {
    const auto o = body_point_offset(x, b, kappa);
    CHECK(o.s == Approx(at0.s).margin(1e-9));
    CHECK(o.e_y == Approx(at0.e_y).margin(1e-9));
  }
}

TEST_CASE("linearised body offset: derivatives match central differences", "[footprint]") {
  auto g = pathmpc_test::rng(1302);
  const auto corners = pathmpc::body_side_points(VehicleParameters<double>{}, 2);
  for (int i = 0; i < 200; ++i) {
    const FrenetState<double> x{uniform(g, 0.0, 10.0), uniform(g, -0.5, 0.5),
                                uniform(g, -1.2, 1.2)};
    const double kappa = uniform(g, -1.5, 1.5);
    for (const BodyPoint<double>& b : corners) {
      const auto lin = linearise_body_offset(x, b, kappa);
      const double h = 1e-6;
      auto e_at = [&](double dy, double dpsi) {
        return body_point_offset(FrenetState<double>{x.s, x.e_y + dy, x.e_psi + dpsi}, b, kappa)
            .e_y;
      };
      CHECK(lin.value == Approx(e_at(0, 0)).margin(1e-14));
      CHECK(lin.s == Approx(body_point_offset(x, b, kappa).s).margin(1e-14));
      CHECK(lin.d_e_y == Approx((e_at(h, 0) - e_at(-h, 0)) / (2 * h)).margin(1e-7));
      CHECK(lin.d_e_psi == Approx((e_at(0, h) - e_at(0, -h)) / (2 * h)).margin(1e-7));
    }
  }
}

TEST_CASE("body point offsets compile and agree in float", "[footprint]") {
  const FrenetState<float> xf{2.0f, 0.1f, 0.3f};
  const BodyPoint<float> bf{0.385f, -0.1f};
  const auto of = linearise_body_offset(xf, bf, 0.4f);
  const auto od = linearise_body_offset(FrenetState<double>{2.0, 0.1, 0.3},
                                        BodyPoint<double>{0.385, -0.1}, 0.4);
  CHECK(of.value == Approx(od.value).margin(1e-6));
  CHECK(of.d_e_psi == Approx(od.d_e_psi).margin(1e-5));
}
