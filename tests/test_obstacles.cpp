// Tests of obstacles -> path-frame intervals -> corridor bounds and side selection
// (docs/formulation.md §12).
#include "test_helpers.hpp"

#include <pathmpc/obstacles.hpp>

using namespace pathmpc;
using Catch::Matchers::Contains;

namespace {

ReferencePath<double> straight_path() {
  MatrixX<double> wp(2, 2);
  wp << -1.0, 0.0, 10.0, 0.0;
  return ReferencePath<double>(wp);
}

// Half of the thesis's 0.20 m vehicle width, no margin: obstacles grow and the road shrinks by it.
const CorridorInflation<double> kHalfWidth{0.1, 0.1};

CorridorSettings<double> thesis_corridor() {
  CorridorSettings<double> c;
  c.road_left = 1.0;
  c.road_right = 1.0;
  return c;
}

std::vector<Obstacle<double>> thesis_obstacles() {
  return {{2.0, 0.03, 0.14, 0.14, 0.0}, {4.0, -0.03, 0.14, 0.14, 0.0}, {6.0, 0.0, 0.14, 0.14, 0.0}};
}

// A counter-clockwise circle of radius R about the origin, closed: s = R angle, e_y = R - |p|.
ReferencePath<double> circle_path(double R) {
  const int m = 200;
  MatrixX<double> wp(m, 2);
  for (int i = 0; i < m; ++i) {
    const double a = 2 * pi<double>() * i / m;
    wp.row(i) << R * std::cos(a), R * std::sin(a);
  }
  return ReferencePath<double>(wp, true);
}

}  // namespace

TEST_CASE("axis-aligned obstacles on a straight path map to their inflated boxes", "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  planner.set_obstacles(thesis_obstacles());
  REQUIRE(planner.intervals().size() == 3);
  const double x[3] = {2.0, 4.0, 6.0}, y[3] = {0.03, -0.03, 0.0};
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& iv = planner.intervals()[i];
    CHECK(iv.relevant);
    // The path starts at x = -1, so s = x + 1; the box grows by 0.07 + 0.1 on each side.
    CHECK(iv.s_min == Approx(x[i] + 1 - 0.17).margin(1e-9));
    CHECK(iv.s_max == Approx(x[i] + 1 + 0.17).margin(1e-9));
    CHECK(iv.ey_min == Approx(y[i] - 0.17).margin(1e-9));
    CHECK(iv.ey_max == Approx(y[i] + 0.17).margin(1e-9));
    CHECK(iv.ey_center == Approx(y[i]).margin(1e-12));
  }
}

TEST_CASE("Obstacle::box: length along the heading, width across it", "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  // 0.4 m long and 0.1 m wide; the second is turned by 90 degrees; yaw defaults to 0.
  planner.set_obstacles({Obstacle<double>::box(3.0, 0.2, 0.4, 0.1),
                         Obstacle<double>::box(6.0, -0.2, 0.4, 0.1, pi<double>() / 2)});
  REQUIRE(planner.intervals().size() == 2);
  const double half_s[2] = {0.2, 0.05}, half_ey[2] = {0.05, 0.2}, x[2] = {3.0, 6.0},
               y[2] = {0.2, -0.2};
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& iv = planner.intervals()[i];
    // s = x + 1 on this path; each side grows by the 0.1 m inflation.
    CHECK(iv.s_min == Approx(x[i] + 1 - half_s[i] - 0.1).margin(1e-9));
    CHECK(iv.s_max == Approx(x[i] + 1 + half_s[i] + 0.1).margin(1e-9));
    CHECK(iv.ey_min == Approx(y[i] - half_ey[i] - 0.1).margin(1e-9));
    CHECK(iv.ey_max == Approx(y[i] + half_ey[i] + 0.1).margin(1e-9));
  }
}

TEST_CASE("intervals on a curved path contain the inflated rectangle (brute force)",
          "[obstacles]") {
  // Counter-clockwise circle of radius R about the origin: s = R angle, e_y = R - |p|.
  const double R = 2.0;
  const ReferencePath<double> path = circle_path(R);
  CorridorPlanner<double> planner(path, CorridorSettings<double>{}, kHalfWidth);
  auto g = pathmpc_test::rng(40);
  for (int trial = 0; trial < 20; ++trial) {
    const double ang = pathmpc_test::uniform(g, 0.5, 5.5),
                 rad = R + pathmpc_test::uniform(g, -0.3, 0.3);
    const Obstacle<double> o{rad * std::cos(ang), rad * std::sin(ang),
                             pathmpc_test::uniform(g, 0.05, 0.4),
                             pathmpc_test::uniform(g, 0.05, 0.3), pathmpc_test::uniform(g, -3, 3)};
    planner.set_obstacles({o});
    const auto& iv = planner.intervals()[0];
    // Dense sampling of the inflated rectangle's boundary, mapped in closed form.
    double smin = 1e9, smax = -1e9, emin = 1e9, emax = -1e9;
    const double a = o.length / 2 + 0.1, b = o.width / 2 + 0.1;
    for (int k = 0; k < 4000; ++k) {
      const double t = 4.0 * k / 4000.0;
      double lx, ly;
      if (t < 1) {
        lx = -a + 2 * a * t;
        ly = -b;
      } else if (t < 2) {
        lx = a;
        ly = -b + 2 * b * (t - 1);
      } else if (t < 3) {
        lx = a - 2 * a * (t - 2);
        ly = b;
      } else {
        lx = -a;
        ly = b - 2 * b * (t - 3);
      }
      const double px = o.x + std::cos(o.yaw) * lx - std::sin(o.yaw) * ly;
      const double py = o.y + std::sin(o.yaw) * lx + std::cos(o.yaw) * ly;
      double angle = std::atan2(py, px);
      if (angle < 0) angle += 2 * pi<double>();
      smin = std::min(smin, R * angle);
      smax = std::max(smax, R * angle);
      emin = std::min(emin, R - std::hypot(px, py));
      emax = std::max(emax, R - std::hypot(px, py));
    }
    INFO("trial " << trial);
    CHECK(iv.s_min == Approx(smin).margin(2e-3));
    CHECK(iv.s_max == Approx(smax).margin(2e-3));
    CHECK(iv.ey_min == Approx(emin).margin(2e-3));
    CHECK(iv.ey_max == Approx(emax).margin(2e-3));
  }
}

TEST_CASE("the near face of an obstacle on a curved path, in a lateral band (brute force)",
          "[obstacles]") {
  // The circle of the test above (s = R angle, e_y = R - |p|); obstacles across the path as a
  // closure is, turned a little, and bands of the body's width at random offsets.
  const double R = 2.0;
  const ReferencePath<double> path = circle_path(R);
  const double r = 0.02;  // the inflation
  CorridorPlanner<double> planner(path, CorridorSettings<double>{},
                                  CorridorInflation<double>{r, 0, 0.2});
  auto g = pathmpc_test::rng(41);
  double largest_gain = 0;  // how much nearer s_min lies than the band's face
  for (int trial = 0; trial < 40; ++trial) {
    const double ang = pathmpc_test::uniform(g, 0.5, 5.5), ey = pathmpc_test::uniform(g, -0.1, 0.1);
    const double yaw = ang + pi<double>() / 2 + pathmpc_test::uniform(g, -0.2, 0.2);
    const Obstacle<double> o{(R - ey) * std::cos(ang), (R - ey) * std::sin(ang), 0.3,
                             pathmpc_test::uniform(g, 0.3, 1.2), yaw};
    planner.set_obstacles({o});
    const auto& iv = planner.intervals()[0];
    const double bins = ObstacleInterval<double>::near_face_bins;
    const double part = (iv.ey_max - iv.ey_min) / bins;
    // The band's nearest boundary point, in closed form on a dense sampling of the inflated
    // rectangle; [low, high] as given and widened by one part each side.
    const double a = o.length / 2 + r, b = o.width / 2 + r;
    const auto nearest = [&](double low, double high) {
      double s_near = 1e9;
      for (int k = 0; k < 8000; ++k) {
        const double t = 4.0 * k / 8000.0;
        const int e = int(t);
        const double f = t - e;
        const double lx = e == 0 ? -a + 2 * a * f : e == 1 ? a : e == 2 ? a - 2 * a * f : -a;
        const double ly = e == 0 ? -b : e == 1 ? -b + 2 * b * f : e == 2 ? b : b - 2 * b * f;
        const double px = o.x + std::cos(o.yaw) * lx - std::sin(o.yaw) * ly;
        const double py = o.y + std::sin(o.yaw) * lx + std::cos(o.yaw) * ly;
        const double e_y = R - std::hypot(px, py);
        if (e_y < low || e_y > high) continue;
        double angle = std::atan2(py, px);
        if (angle < 0) angle += 2 * pi<double>();
        s_near = std::min(s_near, R * angle);
      }
      return s_near;
    };
    for (int band = 0; band < 5; ++band) {
      const double centre = pathmpc_test::uniform(g, -0.15, 0.15);
      const double low = centre - 0.1, high = centre + 0.1;
      const double face = CorridorPlanner<double>::near_face_in(iv, low, high);
      INFO("trial " << trial << ", band [" << low << ", " << high << "]");
      // Never behind the band's true face; never nearer than the face of the band widened by
      // the one part that the binning may add on each side.
      CHECK(face <= nearest(low, high) + 2e-3);
      CHECK(face >= nearest(low - part, high + part) - 2e-3);
      largest_gain = std::max(largest_gain, face - iv.s_min);
    }
    // A band beside the obstacle meets none of it.
    CHECK(std::isinf(CorridorPlanner<double>::near_face_in(iv, iv.ey_max + 0.01, iv.ey_max + 0.2)));
  }
  // The point of the face: on this 2 m radius a straight face's ends lie centimetres nearer.
  CHECK(largest_gain > 0.02);
}

TEST_CASE("thesis obstacles: right of the first, left of the second, third follows",
          "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  planner.set_obstacles(thesis_obstacles());
  const Index n = 25;
  const double ds = 0.025;
  VectorX<double> lo(n), hi(n);
  // Drive along the path; bounds at every step are consistent with the sides chosen.
  for (double s0 = 1.0; s0 < 8.0; s0 += ds) {
    planner.update(s0, ds, 0.0, lo, hi);
    for (Index k = 0; k < n; ++k) {
      const double s = s0 + double(k + 1) * ds;
      CHECK(lo(k) >= -0.9 - 1e-12);
      CHECK(hi(k) <= 0.9 + 1e-12);
      for (std::size_t i = 0; i < 3; ++i) {
        const auto& iv = planner.intervals()[i];
        if (s < iv.s_min || s > iv.s_max) continue;
        if (planner.side(Index(i)) == PassSide::right) CHECK(hi(k) <= iv.ey_min + 1e-12);
        if (planner.side(Index(i)) == PassSide::left) CHECK(lo(k) >= iv.ey_max - 1e-12);
      }
    }
  }
  CHECK(planner.side(0) == PassSide::right);
  CHECK(planner.side(1) == PassSide::left);
  CHECK(planner.side(2) == PassSide::left);  // on the path: stay on the side of the previous pass
  // Road edges alone far from obstacles: [-(1 - 0.1), 1 - 0.1].
  planner.update(8.0, ds, 0.0, lo, hi);
  CHECK(lo(0) == Approx(-0.9));
  CHECK(hi(0) == Approx(0.9));
}

TEST_CASE("a side choice is kept once the obstacle is in the horizon (hysteresis)", "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  planner.set_obstacles({{3.0, 0.0, 0.14, 0.14, 0.0}});  // centred on the path: either side
  VectorX<double> lo(25), hi(25);
  planner.update(3.5, 0.025, 0.3, lo, hi);  // vehicle left of the path when it comes in view
  const PassSide first = planner.side(0);
  CHECK(first == PassSide::left);
  planner.update(3.6, 0.025, -0.3, lo, hi);  // a disturbance to the right must not flip it
  CHECK(planner.side(0) == first);
  planner.reset_sides();
  planner.update(3.5, 0.025, -0.3, lo, hi);
  CHECK(planner.side(0) == PassSide::right);
}

TEST_CASE("re-sending the obstacles every sample keeps the side choices", "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  planner.set_obstacles({{3.0, 0.0, 0.14, 0.14, 0.0}});
  VectorX<double> lo(25), hi(25);
  planner.update(3.5, 0.025, 0.3, lo, hi);  // decided (left) and frozen
  REQUIRE(planner.side(0) == PassSide::left);
  // A perception update: the same obstacle measured 1 cm off, plus a new one.
  planner.set_obstacles({{5.0, 0.0, 0.14, 0.14, 0.0}, {3.01, -0.01, 0.14, 0.14, 0.0}});
  CHECK(planner.side(0) == PassSide::undecided);
  CHECK(planner.side(1) == PassSide::left);
  planner.update(3.6, 0.025, -0.3, lo, hi);  // pulled right: the old obstacle must not flip
  CHECK(planner.side(1) == PassSide::left);
  // Moved by more than the match tolerance: a new obstacle, decided afresh.
  planner.set_obstacles({{3.2, 0.0, 0.14, 0.14, 0.0}});
  CHECK(planner.side(0) == PassSide::undecided);
}

TEST_CASE("two overlapping obstacles that leave no gap are passed on the same side",
          "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  planner.set_obstacles({{3.0, 0.12, 0.14, 0.14, 0.0}, {3.05, -0.12, 0.14, 0.14, 0.0}});
  VectorX<double> lo(25), hi(25);
  const Index closed = planner.update(3.2, 0.025, 0.0, lo, hi);
  CHECK(planner.side(0) == planner.side(1));
  CHECK(closed == 0);
}

TEST_CASE("road edges force the side and a blocked road gives closed, soft stages", "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorSettings<double> cs = thesis_corridor();
  cs.road_left = 0.2;  // left edge at 0.2 - 0.1 = 0.1 < ey_max = -0.02 + 0.17: no room on the left
  {
    CorridorPlanner<double> planner(path, cs, kHalfWidth);
    planner.set_obstacles(
        {{3.0, -0.02, 0.14, 0.14, 0.0}});  // centred slightly right: rule says left
    VectorX<double> lo(25), hi(25);
    planner.update(3.3, 0.025, 0.0, lo, hi);
    CHECK(planner.side(0) == PassSide::right);
  }
  {
    CorridorPlanner<double> planner(path, cs, kHalfWidth);
    planner.set_obstacles({{3.0, 0.0, 0.14, 2.0, 0.0}});  // a wall across the whole road
    VectorX<double> lo(25), hi(25);
    const Index closed = planner.update(3.3, 0.025, 0.0, lo, hi);
    CHECK(closed > 0);
  }
}

/// Checks the corridor of a short obstacle passed on its right (upper bound lowered) for the
/// stage points s_k = s0 + (k + 1) ds: every stretch between consecutive points (s0 included)
/// that the obstacle's interval reaches has both its end stages narrowed, and a stage is
/// narrowed only when a stretch next to it is reached.
void check_between_stages(const ReferencePath<double>& path, double obstacle_x, double obstacle_y,
                          double s0, double ds) {
  CorridorPlanner<double> planner(path, thesis_corridor(), CorridorInflation<double>{0.0, 0.0});
  planner.set_obstacles({{obstacle_x, obstacle_y, 0.02, 0.2, 0.0}});
  const Index n = 30;
  VectorX<double> lo(n), hi(n);
  planner.update(s0, ds, 0.0, lo, hi);
  REQUIRE(planner.side(0) == PassSide::right);
  const auto& iv = planner.intervals()[0];
  REQUIRE(iv.s_max - iv.s_min < 0.5 * ds);  // shorter than a stage interval
  // Which stretches (s_{k-1}, s_k] the obstacle reaches, by a fine scan of its interval.
  std::vector<bool> reached(std::size_t(n + 1), false);  // stretch j ends at stage j
  for (int i = 0; i <= 200; ++i) {
    const double s = iv.s_min + (iv.s_max - iv.s_min) * i / 200.0;
    double rel = s - s0;
    if (path.closed()) rel -= path.length() * std::floor(rel / path.length());
    const auto j = std::size_t(std::floor(rel / ds));
    if (j < reached.size()) reached[j] = true;
  }
  int narrowed = 0;
  for (Index k = 0; k < n; ++k) {
    const bool near = reached[std::size_t(k)] || reached[std::size_t(k + 1)];
    INFO("stage " << k);
    if (near) CHECK(hi(k) == Approx(iv.ey_min).margin(1e-12));
    if (!near) CHECK(hi(k) == Approx(1.0).margin(1e-12));
    narrowed += hi(k) < 1.0 ? 1 : 0;
  }
  CHECK(narrowed == 2);  // a short obstacle strictly between two stage points
}

TEST_CASE("an obstacle between two stage points bounds the stages on both sides", "[obstacles]") {
  // Straight path (s = x + 1), ds = 0.1 m against a 0.02 m obstacle at s in (3.04, 3.06): the
  // stages at 3.0 and 3.1 (k = 19 and 20 from s0 = 1) both narrowed; with the stage points alone,
  // none was.
  check_between_stages(straight_path(), 2.05, 0.3, 1.0, 0.1);
  check_between_stages(straight_path(), 2.05, 0.3, 1.87, 0.1);
  // A closed path, the obstacle just after s = 0 and the horizon across the seam.
  MatrixX<double> w(360, 2);
  for (int i = 0; i < 360; ++i) {
    const double t = 2.0 * pathmpc_test::kPi * i / 360;
    w(i, 0) = 3.0 * std::sin(t);
    w(i, 1) = 3.0 * (1.0 - std::cos(t));
  }
  const ReferencePath<double> circle(w, true);
  check_between_stages(circle, 0.05, 0.3, circle.length() - 0.33, 0.1);
}

TEST_CASE("bounds_at: the corridor at any arc length with the sides decided so far",
          "[obstacles]") {
  // Straight path (s = x + 1), road 1 m each side shrunk by 0.1 m; the first thesis obstacle
  // (centre x = 2, y = 0.03, 0.14 m square) grown by 0.1 m covers s in [2.83, 3.17] and
  // e_y in [-0.14, 0.20]; it is passed on its right.
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  planner.set_obstacles(thesis_obstacles());
  auto before = planner.bounds_at(3.0, 0.0);  // undecided: the road alone
  CHECK(before.lower == Approx(-0.9));
  CHECK(before.upper == Approx(0.9));
  VectorX<double> lo(35), hi(35);
  planner.update(1.0, 0.05, 0.0, lo, hi);
  REQUIRE(planner.side(0) == PassSide::right);
  const auto at = planner.bounds_at(3.0, 0.0);
  CHECK(at.lower == Approx(-0.9));
  CHECK(at.upper == Approx(-0.14).margin(1e-9));
  CHECK(planner.bounds_at(3.25, 0.0).upper == Approx(0.9));                 // past s_max = 3.17
  CHECK(planner.bounds_at(3.25, 0.1).upper == Approx(-0.14).margin(1e-9));  // reach 0.1 meets it
  CHECK(planner.bounds_at(2.80, 0.0).upper == Approx(0.9));                 // before s_min = 2.83
  // The stage bounds of update() are bounds_at the stage points with reach ds.
  for (Index k = 0; k < 35; ++k) {
    const auto b = planner.bounds_at(1.0 + 0.05 * double(k + 1), 0.05);
    CHECK(lo(k) == b.lower);
    CHECK(hi(k) == b.upper);
  }
}

TEST_CASE("bad obstacles and corridor settings are rejected by name", "[obstacles]") {
  const ReferencePath<double> path = straight_path();
  CorridorPlanner<double> planner(path, thesis_corridor(), kHalfWidth);
  CHECK_THROWS_WITH(planner.set_obstacles({{std::nan(""), 0.0, 0.1, 0.1, 0.0}}),
                    Contains("Obstacle.x"));
  CHECK_THROWS_WITH(planner.set_obstacles({{0.0, 0.0, -0.1, 0.1, 0.0}}),
                    Contains("Obstacle.length"));
  CHECK_THROWS_WITH(CorridorPlanner<double>(path, {}, CorridorInflation<double>{-1, 0.1}),
                    Contains("CorridorInflation.obstacle: must be finite and >= 0, got -1"));
  CHECK_THROWS_WITH(CorridorPlanner<double>(path, {}, CorridorInflation<double>{0.1, -0.5}),
                    Contains("CorridorInflation.road_edge"));
  CorridorSettings<double> cs;
  cs.boundary_samples = 0;
  CHECK_THROWS_WITH(CorridorPlanner<double>(path, cs),
                    Contains("CorridorSettings.boundary_samples"));
}

TEST_CASE("corridor planner compiles and works in float", "[obstacles]") {
  MatrixX<float> wp(2, 2);
  wp << -1.0f, 0.0f, 10.0f, 0.0f;
  const ReferencePath<float> path(wp);
  CorridorSettings<float> cs;
  CorridorPlanner<float> planner(path, cs, CorridorInflation<float>{0.1f, 0.1f});
  planner.set_obstacles({{2.0f, 0.03f, 0.14f, 0.14f, 0.0f}});
  VectorX<float> lo(25), hi(25);
  planner.update(2.5f, 0.025f, 0.0f, lo, hi);
  CHECK(planner.side(0) == PassSide::right);
  CHECK(planner.intervals()[0].ey_min == Approx(-0.14f).margin(1e-5f));
}
