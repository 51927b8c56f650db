// Tests of pathmpc::ReferencePath: closed forms (circle, straight lines, spline error bounds),
// finite differences (arc length, heading, curvature), continuity, wrapping and bad input.
#include <pathmpc/path.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <type_traits>
#include <vector>

using Catch::Matchers::Contains;
using pathmpc::Index;
using pathmpc::MatrixX;
using pathmpc::ReferencePath;
using pathmpc::VectorX;

namespace {

using pathmpc_test::kPi;
using pathmpc_test::tol;

/// N points on a circle of radius R about (cx, cy), from angle a0 over the angle span (closed:
/// span = 2 pi, the end point is not repeated; open: N points including both ends).
template <typename T>
MatrixX<T> circle_points(int N, double R, double cx, double cy, double a0, double span,
                         bool closed) {
  MatrixX<T> w(N, 2);
  for (int i = 0; i < N; ++i) {
    const double a = a0 + span * i / (closed ? N : N - 1);
    w(i, 0) = T(cx + R * std::cos(a));
    w(i, 1) = T(cy + R * std::sin(a));
  }
  return w;
}

/// The sinusoid y = A sin(x / lambda), x in [0, X], waypoints every dx (max curvature A/lambda^2).
template <typename T>
MatrixX<T> sinusoid_points(double A, double lambda, double X, double dx) {
  const int N = static_cast<int>(std::lround(X / dx)) + 1;
  MatrixX<T> w(N, 2);
  for (int i = 0; i < N; ++i) {
    const double x = dx * i;
    w(i, 0) = T(x);
    w(i, 1) = T(A * std::sin(x / lambda));
  }
  return w;
}

/// An ellipse with semi-axes a, b, N points by the parameter angle, counter-clockwise.
template <typename T>
MatrixX<T> ellipse_points(int N, double a, double b) {
  MatrixX<T> w(N, 2);
  for (int i = 0; i < N; ++i) {
    const double t = 2.0 * kPi * i / N;
    w(i, 0) = T(a * std::cos(t));
    w(i, 1) = T(b * std::sin(t));
  }
  return w;
}

}  // namespace

TEMPLATE_TEST_CASE("circle, closed: length, curvature 1/R, position and heading", "[path]", float,
                   double) {
  using T = TestType;
  const double R = 10.0, cx = 3.0, cy = -2.0;
  const int N = 100;
  const ReferencePath<T> path(circle_points<T>(N, R, cx, cy, 0.3, 2.0 * kPi, true), true);
  REQUIRE(path.closed());
  REQUIRE(path.num_waypoints() == N);
  REQUIRE(path.num_segments() == N);
  // Classic error bounds of cubic spline interpolation of f(s) = R cos(s / R) with |f''''| =
  // 1/R^3 and spacing h: |f - S| <= 5/384 h^4 |f''''|, |f'' - S''| <= 3/8 h^2 |f''''|.
  const double h = 2.0 * R * std::sin(kPi / N);  // chord = knot spacing ~ arc spacing
  const double pos_bound = 5.0 / 384.0 * std::pow(h, 4) / std::pow(R, 3);
  const double curv_bound = 3.0 / 8.0 * h * h / std::pow(R, 3);
  const double rel_len = std::pow(h / R, 4);
  CHECK(std::abs(double(path.length()) - 2.0 * kPi * R) <=
        2.0 * kPi * R * (rel_len + tol<T>(1e-14, 1e-6)));
  double worst_r = 0, worst_k = 0, worst_h = 0;
  for (int k = 0; k < 2000; ++k) {
    const T s = T(double(path.length()) * k / 2000.0);
    const auto p = path.evaluate(s);
    const double dx = double(p.x) - cx, dy = double(p.y) - cy;
    worst_r = std::max(worst_r, std::abs(std::hypot(dx, dy) - R));
    worst_k = std::max(worst_k, std::abs(double(p.curvature) - 1.0 / R));
    // Counter-clockwise circle: the tangent is the radius direction turned by +90 degrees.
    const double expect = std::atan2(dy, dx) + 0.5 * kPi;
    worst_h = std::max(worst_h, std::abs(pathmpc::wrap_angle(double(p.heading) - expect)));
    REQUIRE(p.heading > T(-kPi));
    REQUIRE(p.heading <= T(kPi));
  }
  CHECK(worst_r <= pos_bound + tol<T>(1e-12, 2e-5));
  CHECK(worst_k <= curv_bound + tol<T>(1e-12, 1e-4));
  CHECK(worst_h <= std::pow(h / R, 3) + tol<T>(1e-12, 1e-5));
  // First waypoint at s = 0.
  CHECK(std::abs(double(path.position(T(0)).x()) - (cx + R * std::cos(0.3))) <=
        tol<T>(1e-12, 1e-5));
}

TEST_CASE("circle: spline error falls with the fourth power of the spacing", "[path]") {
  double err[2];
  const double R = 5.0;
  int idx = 0;
  for (int N : {24, 48}) {
    const ReferencePath<double> path(circle_points<double>(N, R, 0, 0, 0, 2 * kPi, true), true);
    double e = 0;
    for (int k = 0; k < 4000; ++k) {
      e = std::max(e, std::abs(path.position(path.length() * k / 4000.0).norm() - R));
    }
    err[idx++] = e;
  }
  // Order 4: halving h divides the error by ~16.
  CHECK(err[0] / err[1] > 12.0);
  CHECK(err[0] / err[1] < 20.0);
}

TEMPLATE_TEST_CASE("circle, open arc: curvature 1/R away from the ends, 0 at the ends", "[path]",
                   float, double) {
  using T = TestType;
  const double R = 4.0;
  const int N = 91;  // 3/4 of a turn, 90 pieces
  const ReferencePath<T> path(circle_points<T>(N, R, 1, 1, -1.0, 1.5 * kPi, false), false);
  REQUIRE_FALSE(path.closed());
  const double h = 2.0 * R * std::sin(1.5 * kPi / (N - 1) / 2.0);
  CHECK(std::abs(double(path.length()) - 1.5 * kPi * R) <= 1.5 * kPi * R * 1e-3);
  // Natural spline: zero second derivative, so zero curvature, at both ends.
  CHECK(path.curvature(T(0)) == T(0));
  CHECK(std::abs(double(path.curvature(path.length()))) <= tol<T>(1e-12, 1e-5));
  // The end effect decays by a factor 2 - sqrt(3) per piece; 12 pieces in it is below 1e-7 / R.
  const T a = path.waypoint_s(12), b = path.waypoint_s(N - 1 - 12);
  const double curv_bound = 3.0 / 8.0 * h * h / std::pow(R, 3) + 1e-7 / R;
  double worst = 0;
  for (int k = 0; k <= 1000; ++k) {
    const T s = a + (b - a) * T(k) / T(1000);
    worst = std::max(worst, std::abs(double(path.curvature(s)) - 1.0 / R));
    const auto p = path.position(s);
    CHECK(std::abs(std::hypot(double(p.x()) - 1, double(p.y()) - 1) - R) <= tol<T>(1e-5, 1e-4));
  }
  CHECK(worst <= curv_bound + tol<T>(0, 1e-4));
}

TEMPLATE_TEST_CASE("straight line of two points: exactly straight, exact length", "[path]", float,
                   double) {
  using T = TestType;
  MatrixX<T> w(2, 2);
  w << T(1), T(2), T(4), T(6);
  const ReferencePath<T> path(w);
  REQUIRE(path.length() == T(5));
  REQUIRE(path.num_segments() == 1);
  const T heading = std::atan2(T(4), T(3));
  for (int k = -10; k <= 60; ++k) {  // including beyond both ends
    const T s = T(k) / T(10);
    const auto p = path.evaluate(s);
    REQUIRE(p.curvature == T(0));
    REQUIRE(p.curvature_derivative == T(0));
    CHECK(std::abs(p.heading - heading) <= T(4) * std::numeric_limits<T>::epsilon());
    CHECK(std::abs(double(p.x) - (1.0 + 0.6 * double(s))) <= tol<T>(1e-14, 1e-6));
    CHECK(std::abs(double(p.y) - (2.0 + 0.8 * double(s))) <= tol<T>(1e-14, 1e-6));
  }
}

TEMPLATE_TEST_CASE("heading is wrapped: a path along -x has heading +pi, not -pi", "[path]", float,
                   double) {
  using T = TestType;
  MatrixX<T> w(2, 2);
  w << T(10), T(0), T(0), -T(0);  // dy = -0: atan2(-0, -1) would be -pi
  const ReferencePath<T> path(w);
  CHECK(path.heading(T(3)) == pathmpc::pi<T>());
  CHECK(path.evaluate(T(-1)).heading == pathmpc::pi<T>());
}

TEMPLATE_TEST_CASE("collinear waypoints: exactly straight, exact length", "[path]", float, double) {
  using T = TestType;
  MatrixX<T> w(4, 2);
  w << T(0), T(0), T(3), T(4), T(9), T(12), T(12), T(16);  // uneven spacing along (0.6, 0.8)
  const ReferencePath<T> path(w);
  REQUIRE(path.length() == T(20));
  CHECK(path.num_waypoints() == 4);
  CHECK(std::abs(double(path.waypoint_s(1)) - 5.0) <= tol<T>(1e-14, 1e-6));
  CHECK(std::abs(double(path.waypoint_s(2)) - 15.0) <= tol<T>(1e-14, 1e-6));
  for (int k = 0; k <= 200; ++k) {
    const T s = T(k) / T(10);
    REQUIRE(path.curvature(s) == T(0));
    REQUIRE(path.curvature_derivative(s) == T(0));
  }
  // A line in a direction that is not exact in binary: the points are collinear up to rounding.
  const double c = std::cos(0.3), sn = std::sin(0.3);
  const double t[5] = {0.0, 1.1, 2.7, 3.0, 5.0};
  MatrixX<T> v(5, 2);
  for (int i = 0; i < 5; ++i) {
    v(i, 0) = T(-2.0 + t[i] * c);
    v(i, 1) = T(7.0 + t[i] * sn);
  }
  const ReferencePath<T> line(v);
  CHECK(std::abs(double(line.length()) - 5.0) <= tol<T>(1e-14, 1e-5));
  for (int k = 0; k <= 50; ++k) REQUIRE(line.curvature(T(k) / T(10)) == T(0));
}

TEMPLATE_TEST_CASE("arc-length parameterisation: |dr/ds| = 1 and chord sums give the length",
                   "[path]", float, double) {
  using T = TestType;
  const ReferencePath<T> sine(sinusoid_points<T>(1.0, 2.0, 20.0, 0.25));
  const ReferencePath<T> ellipse(ellipse_points<T>(60, 6.0, 3.0), true);
  const ReferencePath<T> coarse(ellipse_points<T>(12, 6.0, 2.0), true);  // ~2.7 m spacing
  for (const ReferencePath<T>* p : {&sine, &ellipse, &coarse}) {
    CHECK(p->arc_length_error() <= 1e-10);  // the construction's own check (in double)
    const double L = double(p->length());
    // Central difference of the position: |r(s+d) - r(s-d)| / 2d = 1 - kappa^2 d^2 / 6 + O(d^3)
    // for a unit-speed curve (the chord of an arc); the kappa term is corrected for.
    const double d = tol<T>(1e-4, 2e-2);
    double worst = 0;
    for (int k = 1; k < 3000; ++k) {
      const double s = L * k / 3000.0;
      const auto a = p->position(T(s - d)), b = p->position(T(s + d));
      const double speed =
          std::hypot(double(b.x()) - double(a.x()), double(b.y()) - double(a.y())) / (2 * d);
      const double kap = double(p->curvature(T(s)));
      worst = std::max(worst, std::abs(speed - (1.0 - kap * kap * d * d / 6.0)));
    }
    CHECK(worst <= tol<T>(1e-9, 2e-4));
    // The sum of many short chords of the curve converges to its arc length.
    const int M = 200000;
    double sum = 0;
    auto prev = p->position(T(0));
    for (int k = 1; k <= M; ++k) {
      const auto q = p->position(T(L * k / M));
      sum += std::hypot(double(q.x()) - double(prev.x()), double(q.y()) - double(prev.y()));
      prev = q;
    }
    CHECK(std::abs(sum - L) <= L * tol<T>(1e-9, 1e-4));
  }
}

TEMPLATE_TEST_CASE("curvature = d heading / ds, curvature_derivative = d curvature / ds", "[path]",
                   float, double) {
  using T = TestType;
  auto g = pathmpc_test::rng(11);
  const ReferencePath<T> sine(sinusoid_points<T>(1.0, 2.0, 20.0, 0.25));
  const ReferencePath<T> ellipse(ellipse_points<T>(40, 6.0, 3.0), true);
  for (const ReferencePath<T>* p : {&sine, &ellipse}) {
    const double d = tol<T>(1e-5, 1e-2);
    for (int k = 0; k < 300; ++k) {
      // Random s inside a piece, at least 2 d away from its knots (d kappa / ds jumps there).
      const Index i =
          static_cast<Index>(pathmpc_test::uniform(g, 0, double(p->num_segments()) - 1e-9));
      const double a = double(p->waypoint_s(i)) + 2 * d, b = double(p->waypoint_s(i + 1)) - 2 * d;
      const double s = pathmpc_test::uniform(g, a, b);
      const auto e = p->evaluate(T(s));
      const double dh =
          pathmpc::wrap_angle(double(p->heading(T(s + d))) - double(p->heading(T(s - d))));
      CHECK(std::abs(dh / (2 * d) - double(e.curvature)) <= tol<T>(1e-7, 2e-3));
      const double dk = (double(p->curvature(T(s + d))) - double(p->curvature(T(s - d)))) / (2 * d);
      CHECK(std::abs(dk - double(e.curvature_derivative)) <=
            tol<T>(1e-6, 2e-2) * (1.0 + std::abs(dk)));
    }
  }
}

TEMPLATE_TEST_CASE("position, heading and curvature are continuous across the knots", "[path]",
                   float, double) {
  using T = TestType;
  const ReferencePath<T> sine(sinusoid_points<T>(1.0, 2.0, 20.0, 0.25));
  const ReferencePath<T> ellipse(ellipse_points<T>(40, 6.0, 3.0), true);
  for (const ReferencePath<T>* p : {&sine, &ellipse}) {
    const double eps = tol<T>(1e-7, 1e-3);
    // Bounds on |kappa| and |d kappa / ds| from dense sampling, for the change over 2 eps.
    double dk_max = 0, k_max = 0;
    for (int k = 0; k <= 20000; ++k) {
      k_max = std::max(k_max, std::abs(double(p->curvature(p->length() * T(k) / T(20000)))));
      dk_max = std::max(dk_max,
                        std::abs(double(p->curvature_derivative(p->length() * T(k) / T(20000)))));
    }
    for (Index i = 1; i < p->num_segments(); ++i) {
      const double s = double(p->waypoint_s(i));
      const auto a = p->evaluate(T(s - eps)), b = p->evaluate(T(s + eps));
      CHECK(std::hypot(double(b.x) - double(a.x), double(b.y) - double(a.y)) <=
            2 * eps * 1.001 + tol<T>(1e-12, 1e-5));
      CHECK(std::abs(pathmpc::wrap_angle(double(b.heading) - double(a.heading))) <=
            2 * eps * k_max * 1.01 + tol<T>(1e-12, 1e-5));
      CHECK(std::abs(double(b.curvature) - double(a.curvature)) <=
            2 * eps * dk_max + tol<T>(1e-10, 1e-4));
    }
  }
}

TEMPLATE_TEST_CASE("closed path: wrap_s for negative s and several laps, seam continuity", "[path]",
                   float, double) {
  using T = TestType;
  const ReferencePath<T> p(ellipse_points<T>(48, 5.0, 2.5), true);
  const T L = p.length();
  // Ramanujan's approximation of the ellipse perimeter (relative error ~1e-5 for b/a = 1/2 is
  // far smaller: ~4e-10), the spline is within its interpolation error of it.
  const double a = 5.0, b = 2.5, hh = std::pow((a - b) / (a + b), 2);
  const double perimeter = kPi * (a + b) * (1 + 3 * hh / (10 + std::sqrt(4 - 3 * hh)));
  CHECK(std::abs(double(L) - perimeter) <= 1e-4 * perimeter);
  const double tw = tol<T>(1e-12, 1e-4) * double(L);
  CHECK(std::abs(double(p.wrap_s(T(-0.5))) - (double(L) - 0.5)) <= tw);
  CHECK(std::abs(double(p.wrap_s(T(3) * L + T(1.25))) - 1.25) <= tw);
  CHECK(std::abs(double(p.wrap_s(T(-5) * L + T(0.3))) - 0.3) <= tw);
  CHECK(p.wrap_s(L) == T(0));
  CHECK(p.wrap_s(T(0)) == T(0));
  auto g = pathmpc_test::rng(5);
  for (int k = 0; k < 200; ++k) {
    const double s = pathmpc_test::uniform(g, -100.0, 100.0);
    const T w = p.wrap_s(T(s));
    REQUIRE(w >= T(0));
    REQUIRE(w < L);
    // Same point of the loop: evaluate agrees with the evaluation at the wrapped s.
    const auto e1 = p.evaluate(T(s)), e2 = p.evaluate(w);
    CHECK(std::abs(double(e1.x) - double(e2.x)) <= tol<T>(1e-12, 1e-5));
    CHECK(std::abs(double(e1.curvature) - double(e2.curvature)) <= tol<T>(1e-12, 1e-5));
  }
  // Across the seam: s = L - eps and s = eps are 2 eps apart on the curve.
  const double eps = tol<T>(1e-7, 1e-3);
  const auto before = p.evaluate(L - T(eps)), after = p.evaluate(T(eps)), at = p.evaluate(T(0));
  CHECK(std::hypot(double(after.x) - double(before.x), double(after.y) - double(before.y)) ==
        Approx(2 * eps).epsilon(tol<T>(1e-3, 5e-2)));
  CHECK(std::abs(pathmpc::wrap_angle(double(after.heading) - double(before.heading)) -
                 2 * eps * double(at.curvature)) <= tol<T>(1e-10, 1e-5));
  CHECK(std::abs(double(after.curvature) - double(before.curvature)) <= tol<T>(1e-7, 1e-3));
  CHECK(std::abs(double(p.evaluate(L).x) - double(at.x)) <= tol<T>(1e-12, 1e-5));
  // First waypoint (5, 0) at s = 0, heading +y.
  CHECK(std::abs(double(at.x) - 5.0) <= tol<T>(1e-14, 1e-6));
  CHECK(std::abs(double(at.heading) - 0.5 * kPi) <= tol<T>(1e-12, 1e-5));
}

TEMPLATE_TEST_CASE("open path: straight continuation beyond both ends", "[path]", float, double) {
  using T = TestType;
  const ReferencePath<T> p(sinusoid_points<T>(1.0, 2.0, 10.0, 0.25));
  const T L = p.length();
  const auto s0 = p.evaluate(T(0)), s1 = p.evaluate(L);
  for (double d : {0.5, 3.0}) {
    const auto a = p.evaluate(T(-d));
    CHECK(std::abs(double(a.x) - (double(s0.x) - d * std::cos(double(s0.heading)))) <=
          tol<T>(1e-12, 1e-5));
    CHECK(std::abs(double(a.y) - (double(s0.y) - d * std::sin(double(s0.heading)))) <=
          tol<T>(1e-12, 1e-5));
    CHECK(a.heading == s0.heading);
    CHECK(a.curvature == T(0));
    CHECK(a.curvature_derivative == T(0));
    const auto b = p.evaluate(L + T(d));
    CHECK(std::abs(double(b.x) - (double(s1.x) + d * std::cos(double(s1.heading)))) <=
          tol<T>(1e-12, 1e-5));
    CHECK(std::abs(double(b.y) - (double(s1.y) + d * std::sin(double(s1.heading)))) <=
          tol<T>(1e-12, 1e-5));
    CHECK(b.heading == s1.heading);
    CHECK(b.curvature == T(0));
  }
  // Waypoints are interpolated: the last waypoint is the end of the path.
  CHECK(std::abs(double(s1.x) - 10.0) <= tol<T>(1e-12, 1e-5));
  CHECK(std::abs(double(s1.y) - std::sin(5.0)) <= tol<T>(1e-12, 1e-5));
}

TEMPLATE_TEST_CASE("waypoints lie on the path at their arc lengths", "[path]", float, double) {
  using T = TestType;
  const MatrixX<T> w = ellipse_points<T>(30, 4.0, 1.5);
  const ReferencePath<T> p(w, true);
  for (Index i = 0; i < w.rows(); ++i) {
    const auto q = p.position(p.waypoint_s(i));
    CHECK(std::abs(double(q.x()) - double(w(i, 0))) <= tol<T>(1e-12, 1e-5));
    CHECK(std::abs(double(q.y()) - double(w(i, 1))) <= tol<T>(1e-12, 1e-5));
  }
  CHECK(p.waypoint_s(p.num_segments()) == p.length());
}

TEMPLATE_TEST_CASE("closed path: a last waypoint repeating the first is dropped", "[path]", float,
                   double) {
  using T = TestType;
  MatrixX<T> w = ellipse_points<T>(20, 3.0, 2.0);
  MatrixX<T> w2(21, 2);
  w2.topRows(20) = w;
  w2.row(20) = w.row(0);
  const ReferencePath<T> a(w, true), b(w2, true);
  CHECK(b.num_waypoints() == 20);
  CHECK(a.length() == b.length());
  CHECK(a.curvature(T(1.3)) == b.curvature(T(1.3)));
}

TEMPLATE_TEST_CASE("road widths: linear in s between waypoints, held beyond the ends", "[path]",
                   float, double) {
  using T = TestType;
  MatrixX<T> w(3, 2);
  w << T(0), T(0), T(2), T(0), T(4), T(1);
  VectorX<T> wr(3), wl(3);
  wr << T(1), T(2), T(4);
  wl << T(0.5), T(0.5), T(0);
  const ReferencePath<T> p(w, wr, wl);
  REQUIRE(p.has_widths());
  const T s1 = p.waypoint_s(1), s2 = p.waypoint_s(2);
  CHECK(std::abs(double(p.width_right(T(0))) - 1.0) <= 1e-6);
  CHECK(std::abs(double(p.width_right(s1)) - 2.0) <= 1e-6);
  CHECK(std::abs(double(p.width_right(T(0.25) * s1)) - 1.25) <= 1e-5);
  CHECK(std::abs(double(p.width_right(T(0.5) * (s1 + s2))) - 3.0) <= 1e-5);
  CHECK(std::abs(double(p.width_left(T(0.5) * (s1 + s2))) - 0.25) <= 1e-5);
  CHECK(p.width_right(T(-3)) == T(1));
  CHECK(p.width_left(s2 + T(3)) == T(0));
  const ReferencePath<T> q(w);
  CHECK_FALSE(q.has_widths());
  CHECK(q.width_left(T(1)) == pathmpc::infinity<T>());
  CHECK(q.width_right(T(1)) == pathmpc::infinity<T>());
  // Closed: the last piece interpolates back to the first waypoint's widths.
  MatrixX<T> tri(3, 2);
  tri << T(0), T(0), T(4), T(0), T(2), T(3);
  const ReferencePath<T> c(tri, wr, wl, true);
  const T mid = T(0.5) * (c.waypoint_s(2) + c.length());
  CHECK(std::abs(double(c.width_right(mid)) - 2.5) <= 1e-5);
  CHECK(std::abs(double(c.width_right(c.length() + T(1e-3) * c.length())) -
                 double(c.width_right(T(1e-3) * c.length()))) <= 1e-5);
}

TEST_CASE("empty path has length 0 and no waypoints", "[path]") {
  const ReferencePath<double> p;
  CHECK(p.length() == 0.0);
  CHECK(p.num_waypoints() == 0);
  CHECK(p.num_segments() == 0);
  CHECK_FALSE(p.closed());
  CHECK_FALSE(p.has_widths());
}

TEST_CASE("bad waypoints are rejected with a specific message", "[path]") {
  using P = ReferencePath<double>;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  MatrixX<double> one(1, 2);
  one << 0, 0;
  CHECK_THROWS_WITH(P(one), Contains("at least 2 waypoints, got 1"));
  CHECK_THROWS_AS(P(one), std::invalid_argument);
  CHECK_THROWS_WITH(P(MatrixX<double>(0, 2)), Contains("at least 2 waypoints, got 0"));
  CHECK_THROWS_WITH(P(MatrixX<double>::Zero(4, 3)), Contains("N x 2 matrix") && Contains("4 x 3"));
  MatrixX<double> w(4, 2);
  w << 0, 0, 1, 0, 2, 1, 3, 1;
  MatrixX<double> bad = w;
  bad(2, 1) = nan;
  CHECK_THROWS_WITH(P(bad), Contains("waypoint 2 is not finite"));
  bad = w;
  bad(1, 0) = inf;
  CHECK_THROWS_WITH(P(bad), Contains("waypoint 1 is not finite"));
  bad = w;
  bad.row(2) = bad.row(1);
  CHECK_THROWS_WITH(P(bad), Contains("waypoints 1 and 2 are duplicates"));
  try {
    P{bad};
    FAIL("no exception");
  } catch (const pathmpc::InvalidPathError& e) {
    CHECK(e.waypoint() == 2);
  }
  MatrixX<double> two(2, 2);
  two << 0, 0, 1, 1;
  CHECK_THROWS_WITH(P(two, true),
                    Contains("closed path needs at least 3 distinct waypoints, got 2"));
  MatrixX<double> three(3, 2);
  three << 0, 0, 1, 1, 0, 0;  // closed: last repeats first -> 2 distinct
  CHECK_THROWS_WITH(P(three, true), Contains("at least 3 distinct waypoints, got 2"));
  MatrixX<double> back(3, 2);
  back << 0, 0, 2, 0, 1, 0;  // turns back on itself: the fitted curve would have a cusp
  CHECK_THROWS_WITH(P(back), Contains("cusp"));
  // Widths.
  VectorX<double> wr = VectorX<double>::Ones(4), wl = VectorX<double>::Ones(4);
  CHECK_NOTHROW(P(w, wr, wl));
  CHECK_THROWS_WITH(P(w, VectorX<double>::Ones(3), wl),
                    Contains("width_right has 3 entries but there are 4 waypoints"));
  CHECK_THROWS_WITH(P(w, wr, VectorX<double>::Ones(5)), Contains("width_left has 5 entries"));
  VectorX<double> neg = wr;
  neg(3) = -0.1;
  CHECK_THROWS_WITH(P(w, neg, wl), Contains("width_right[3] = -0.1 must be finite and >= 0"));
  VectorX<double> wnan = wl;
  wnan(0) = nan;
  CHECK_THROWS_WITH(P(w, wr, wnan), Contains("width_left[0] = nan"));
}

TEST_CASE("evaluate timing (informational)", "[.][timing]") {
  const ReferencePath<double> p(ellipse_points<double>(1000, 600.0, 300.0), true);
  const int M = 2000000;
  double acc = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < M; ++i) {
    const auto e = p.evaluate(0.00291 * i);
    acc += e.x + e.heading + e.curvature_derivative;
  }
  const auto t1 = std::chrono::steady_clock::now();
  std::printf("evaluate: %.1f ns per call (checksum %g)\n",
              std::chrono::duration<double, std::nano>(t1 - t0).count() / M, acc);
  SUCCEED();
}
