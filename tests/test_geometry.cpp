// Tests of detail/geometry.hpp: point–rectangle and rectangle–rectangle signed distances against
// closed forms and brute force (dense boundary sampling, dense support-function directions).
#include <pathmpc/detail/geometry.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>

using pathmpc::Vector2;
using pathmpc::detail::OrientedRectangle;
using pathmpc::detail::point_rectangle_signed_distance;
using pathmpc::detail::point_rounded_rectangle_signed_distance;
using pathmpc::detail::rectangle_corners;
using pathmpc::detail::rectangle_rectangle_signed_distance;

namespace {

using pathmpc_test::kPi;

OrientedRectangle<double> rect(double x, double y, double length, double width, double yaw) {
  OrientedRectangle<double> r;
  r.x = x;
  r.y = y;
  r.length = length;
  r.width = width;
  r.yaw = yaw;
  return r;
}

OrientedRectangle<double> random_rect(std::mt19937_64& g, double spread) {
  using pathmpc_test::uniform;
  return rect(uniform(g, -spread, spread), uniform(g, -spread, spread), uniform(g, 0.05, 1.0),
              uniform(g, 0.05, 1.0), uniform(g, -kPi, kPi));
}

// n points along each side of the boundary.
std::vector<Vector2<double>> boundary_samples(const OrientedRectangle<double>& r, int n) {
  const auto c = rectangle_corners(r);
  std::vector<Vector2<double>> pts;
  pts.reserve(static_cast<std::size_t>(4 * n));
  for (std::size_t i = 0; i < 4; ++i) {
    const Vector2<double> a = c[i], b = c[(i + 1) % 4];
    for (int k = 0; k < n; ++k) pts.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  return pts;
}

// Inside test by edge half-planes of the corner polygon (independent of to_rectangle_frame).
bool inside_polygon(const OrientedRectangle<double>& r, const Vector2<double>& p) {
  const auto c = rectangle_corners(r);
  for (std::size_t i = 0; i < 4; ++i) {
    const Vector2<double> e = c[(i + 1) % 4] - c[i], q = p - c[i];
    if (e.x() * q.y() - e.y() * q.x() < 0) return false;  // right of a CCW edge
  }
  return true;
}

// Brute force point–rectangle signed distance: sampled boundary distance with the polygon sign.
double brute_point_distance(const OrientedRectangle<double>& r, const Vector2<double>& p, int n) {
  double d = 1e300;
  for (const auto& q : boundary_samples(r, n)) d = std::min(d, (p - q).norm());
  return inside_polygon(r, p) ? -d : d;
}

// Brute force penetration depth: min over dense unit directions n of h_A(n) - min_B(n . b),
// the support function of the Minkowski difference A - B, from the corners.
double brute_depth(const OrientedRectangle<double>& a, const OrientedRectangle<double>& b, int n) {
  const auto ca = rectangle_corners(a), cb = rectangle_corners(b);
  double best = 1e300;
  for (int k = 0; k < n; ++k) {
    const double th = 2 * kPi * k / n;
    const Vector2<double> dir(std::cos(th), std::sin(th));
    double ha = -1e300, lb = 1e300;
    for (std::size_t i = 0; i < 4; ++i) {
      ha = std::max(ha, dir.dot(ca[i]));
      lb = std::min(lb, dir.dot(cb[i]));
    }
    best = std::min(best, ha - lb);
  }
  return best;
}

}  // namespace

TEST_CASE("corners are counter-clockwise and rotate with yaw", "[geometry]") {
  const auto c = rectangle_corners(rect(1.0, 2.0, 4.0, 2.0, kPi / 2));
  // Rear-right corner (-2, -1) in the body frame rotated by 90 deg: (1 + 1, 2 - 2).
  CHECK(c[0].x() == Approx(2.0));
  CHECK(c[0].y() == Approx(0.0).margin(1e-12));
  CHECK(c[1].x() == Approx(2.0));
  CHECK(c[1].y() == Approx(4.0));
  CHECK(c[2].x() == Approx(0.0).margin(1e-12));
  CHECK(c[2].y() == Approx(4.0));
  const auto fp =
      pathmpc::detail::vehicle_footprint(pathmpc::Pose2<double>{0.0, 0.0, 0.0}, 0.45, 0.2, 0.065);
  CHECK(fp.x == Approx(0.225 - 0.065));
  CHECK(fp.y == Approx(0.0));
}

TEST_CASE("point-rectangle signed distance: closed forms", "[geometry]") {
  const auto r = rect(0.0, 0.0, 2.0, 1.0, 0.0);  // [-1, 1] x [-0.5, 0.5]
  CHECK(point_rectangle_signed_distance(Vector2<double>(3.0, 0.0), r) == Approx(2.0));
  CHECK(point_rectangle_signed_distance(Vector2<double>(0.0, -1.5), r) == Approx(1.0));
  CHECK(point_rectangle_signed_distance(Vector2<double>(4.0, 4.5), r) == Approx(5.0));  // 3-4-5
  CHECK(point_rectangle_signed_distance(Vector2<double>(0.0, 0.0), r) == Approx(-0.5));
  CHECK(point_rectangle_signed_distance(Vector2<double>(0.9, 0.1), r) == Approx(-0.1));
  CHECK(point_rectangle_signed_distance(Vector2<double>(1.0, 0.2), r) == Approx(0.0).margin(1e-15));
  // Rounded rectangle (Minkowski sum with a disc of radius 0.25): distance minus the radius,
  // also at a corner, where the rounded shape is a circular arc.
  CHECK(point_rounded_rectangle_signed_distance(Vector2<double>(3.0, 0.0), r, 0.25) ==
        Approx(1.75));
  CHECK(point_rounded_rectangle_signed_distance(Vector2<double>(1.0 + 0.3, 0.5 + 0.4), r, 0.25) ==
        Approx(0.25));
  CHECK(point_rounded_rectangle_signed_distance(Vector2<double>(0.0, 0.0), r, 0.25) ==
        Approx(-0.75));
  // Rotated by 30 deg: a point on the rotated length axis.
  const auto rr = rect(1.0, -1.0, 2.0, 1.0, kPi / 6);
  const Vector2<double> p(1.0 + 3.0 * std::cos(kPi / 6), -1.0 + 3.0 * std::sin(kPi / 6));
  CHECK(point_rectangle_signed_distance(p, rr) == Approx(2.0));
}

TEMPLATE_TEST_CASE("point-rectangle signed distance matches brute force", "[geometry]", float,
                   double) {
  auto g = pathmpc_test::rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const auto r = random_rect(g, 0.5);
    const Vector2<double> p(pathmpc_test::uniform(g, -1.5, 1.5),
                            pathmpc_test::uniform(g, -1.5, 1.5));
    const double expected = brute_point_distance(r, p, 4000);
    OrientedRectangle<TestType> rt;
    rt.x = static_cast<TestType>(r.x);
    rt.y = static_cast<TestType>(r.y);
    rt.length = static_cast<TestType>(r.length);
    rt.width = static_cast<TestType>(r.width);
    rt.yaw = static_cast<TestType>(r.yaw);
    const Vector2<TestType> pt = p.cast<TestType>();
    const double got = static_cast<double>(point_rectangle_signed_distance(pt, rt));
    INFO("trial " << trial << " expected " << expected << " got " << got);
    // Samples h <= 1/4000 m apart: the sampled distance over-estimates |d| by at most
    // sqrt(d^2 + h^2/4) - |d| <= min(h/2, h^2 / (8 |d|)).
    const double tol = std::is_same<TestType, float>::value ? 2e-6 : 1e-12;
    const double h = 1.0 / 4000;
    const double sampling = std::min(h / 2, h * h / (8 * std::abs(expected)));
    CHECK(std::abs(got) <= std::abs(expected) + tol);
    CHECK(std::abs(got) >= std::abs(expected) - sampling - tol);
    CHECK((got < 0) == inside_polygon(r, p));
  }
}

TEST_CASE("rectangle-rectangle signed distance: closed forms", "[geometry]") {
  const auto a = rect(0.0, 0.0, 1.0, 1.0, 0.0);
  CHECK(rectangle_rectangle_signed_distance(a, rect(1.5, 0.2, 1.0, 1.0, 0.0)) == Approx(0.5));
  CHECK(rectangle_rectangle_signed_distance(a, rect(1.5, 1.5, 1.0, 1.0, 0.0)) ==
        Approx(std::sqrt(0.5)));  // corner to corner
  CHECK(rectangle_rectangle_signed_distance(a, rect(0.8, 0.1, 1.0, 1.0, 0.0)) == Approx(-0.2));
  CHECK(rectangle_rectangle_signed_distance(a, rect(1.0, 0.0, 1.0, 1.0, 0.0)) ==
        Approx(0.0).margin(1e-15));  // touching
  // A diamond (square rotated 45 deg) whose corner points at a's right side from 0.3 away.
  const double h = std::sqrt(0.5);  // half diagonal of a unit square
  CHECK(rectangle_rectangle_signed_distance(a, rect(0.5 + 0.3 + h, 0.0, 1.0, 1.0, kPi / 4)) ==
        Approx(0.3));
  // Containment: a small square inside a big one, 0.1 from the big one's right side: the
  // shortest separating move pushes it out through that side, by 0.1 + its width 0.2.
  const auto big = rect(0.0, 0.0, 2.0, 2.0, 0.0);
  const auto small = rect(0.8, 0.0, 0.2, 0.2, 0.0);  // right edge at 0.9
  CHECK(rectangle_rectangle_signed_distance(big, small) == Approx(-0.3));
  CHECK(rectangle_rectangle_signed_distance(small, big) == Approx(-0.3));
}

TEST_CASE("rectangle-rectangle signed distance matches brute force, random poses", "[geometry]") {
  auto g = pathmpc_test::rng(12);
  int disjoint = 0, overlapping = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const auto a = random_rect(g, 0.8), b = random_rect(g, 0.8);
    const double got = rectangle_rectangle_signed_distance(a, b);
    const double sym = rectangle_rectangle_signed_distance(b, a);
    INFO("trial " << trial << " got " << got);
    CHECK(sym == Approx(got).margin(1e-12));
    const double depth = brute_depth(a, b, 200000);
    if (depth < 0) {  // a separating direction exists: disjoint
      ++disjoint;
      // Distance of densely sampled boundary points (corners included) of each to the other;
      // the minimum of disjoint convex polygons is at a corner of one of them, so the sampled
      // minimum is exact up to rounding; the samples only add points that must not be closer.
      double d = 1e300;
      for (const auto& p : boundary_samples(a, 500))
        d = std::min(d, point_rectangle_signed_distance(p, b));
      for (const auto& p : boundary_samples(b, 500))
        d = std::min(d, point_rectangle_signed_distance(p, a));
      CHECK(got == Approx(d).margin(1e-12));
      CHECK(got >= 0.0);
    } else {
      ++overlapping;
      CHECK(got == Approx(-depth).margin(5e-5));
    }
  }
  CHECK(disjoint > 20);
  CHECK(overlapping > 20);
}

TEST_CASE("rectangle-rectangle: translating by the penetration depth separates", "[geometry]") {
  auto g = pathmpc_test::rng(13);
  int tested = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const auto a = random_rect(g, 0.2), b = random_rect(g, 0.2);
    const double d = rectangle_rectangle_signed_distance(a, b);
    if (d >= 0) continue;
    ++tested;
    const double depth = -d;
    auto moved = [&](double dist, double th) {
      auto m = a;
      m.x = a.x + dist * std::cos(th);
      m.y = a.y + dist * std::sin(th);
      return m;
    };
    // Moved by depth + 1e-7 along one of the 8 edge normals (both signs), a no longer overlaps b.
    bool separated = false;
    for (int k = 0; k < 4; ++k)
      for (const double yaw : {a.yaw, b.yaw})
        if (rectangle_rectangle_signed_distance(moved(depth + 1e-7, yaw + k * kPi / 2), b) > 0)
          separated = true;
    CHECK(separated);
    // Moved by 0.999 depth along any of 3600 directions, it still overlaps.
    for (int k = 0; k < 3600; ++k)
      CHECK(rectangle_rectangle_signed_distance(moved(0.999 * depth, 2 * kPi * k / 3600), b) < 0);
  }
  CHECK(tested > 20);
}
