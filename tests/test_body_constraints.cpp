// Tests of the body constraints (docs/formulation.md §12, "Body constraints"): the side points,
// the bulge of a straight side on a curve, the corridor over an arc-length span, and closed loops
// in which the body, measured by exact rectangle geometry, keeps clear of obstacles.
#include "controller_fixture.hpp"
#include "test_helpers.hpp"

#include <pathmpc/bicycle.hpp>
#include <pathmpc/controller.hpp>
#include <pathmpc/detail/geometry.hpp>
#include <pathmpc/footprint.hpp>

#include <cmath>
#include <vector>

using namespace pathmpc;

namespace {

// The body's signed distance to the (real, not inflated) obstacle: exact rectangle geometry.
double body_obstacle_distance(const Pose2<double>& pose, const VehicleParameters<double>& v,
                              const Obstacle<double>& o) {
  const auto body = detail::vehicle_footprint(pose, v.length, v.width, v.rear_overhang);
  const detail::OrientedRectangle<double> box{o.x, o.y, o.length, o.width, o.yaw};
  return detail::rectangle_rectangle_signed_distance(body, box);
}

struct BodyLoopResult {
  double min_distance{1e9};  // smallest body-obstacle distance over the run and the obstacles
  int steps{0};
  int usable_steps{0};
};

// Drives the controller with an exact kinematic bicycle (RK4, 10 substeps) from `start` until
// x passes x_end, recording the body's distance to every obstacle at every step.
BodyLoopResult drive_body_loop(MpcController<double>& mpc, const std::vector<Obstacle<double>>& obs,
                               Pose2<double> start, double speed, double x_end) {
  const KinematicBicycle<double> car(mpc.vehicle());
  BodyLoopResult out;
  Pose2<double> pose = start;
  const double ts = mpc.settings().sample_time;
  while (pose.x < x_end && out.steps < 2000) {
    for (const auto& o : obs)
      out.min_distance = std::min(out.min_distance, body_obstacle_distance(pose, mpc.vehicle(), o));
    const StepResult<double>& r = mpc.step(pose, speed);
    if (usable(r.status)) ++out.usable_steps;
    for (int i = 0; i < 10; ++i) pose = car.rk4_step(pose, r.steering, speed, ts / 10);
    ++out.steps;
  }
  return out;
}

}  // namespace

TEST_CASE("body side points are evenly spaced along both long sides, rear to front", "[body]") {
  const VehicleParameters<double> v;  // length 0.45, width 0.2, rear overhang 0.065
  const auto corners = body_side_points(v, 2);
  REQUIRE(corners.size() == 4);
  // Right side rear, right side front, left side rear, left side front.
  CHECK(corners[0].ahead == Approx(-0.065));
  CHECK(corners[1].ahead == Approx(0.385));
  CHECK(corners[0].left == Approx(-0.1));
  CHECK(corners[3].left == Approx(0.1));
  const auto five = body_side_points(v, 5);
  REQUIRE(five.size() == 10);
  for (std::size_t i = 0; i + 1 < 5; ++i) {
    CHECK(five[i + 1].ahead - five[i].ahead == Approx(0.45 / 4));
    CHECK(five[5 + i].ahead == five[i].ahead);
  }
  CHECK_THROWS_WITH(body_side_points(v, 1), Catch::Matchers::Contains("points_per_side"));
}

TEST_CASE("side_bulge is the sagitta of a straight side whose ends are at the bound", "[body]") {
  // A chord of length L with both ends at lateral offset e on a circle of curvature kappa turning
  // toward them: sample it densely in the plane, measure each sample's exact lateral offset
  // (radius minus distance from the centre) and compare the largest with e + side_bulge.
  for (const double kappa : {0.05, 0.5, 1.0, 2.0}) {
    for (const double e : {-0.2, 0.0, 0.15, 0.3}) {
      for (const double L : {0.1, 0.45}) {
        const double radius = 1 / kappa, rho = radius - e;  // ends' distance from the centre
        if (rho < L / 2) continue;
        double largest = -1e9;
        for (int i = 0; i <= 2000; ++i) {
          const double t = -L / 2 + L * i / 2000.0;
          const double d = std::hypot(t, std::sqrt(rho * rho - L * L / 4));
          largest = std::max(largest, radius - d);
        }
        INFO("kappa " << kappa << ", e " << e << ", L " << L);
        CHECK(e + side_bulge(L, kappa, e) == Approx(largest).margin(1e-9));
      }
    }
  }
  CHECK(side_bulge(0.45, 0.0, 0.3) == 0.0);   // straight path: no bulge
  CHECK(side_bulge(0.45, -1.0, 0.3) == 0.0);  // bending away: the corners are the extremes
  CHECK(side_bulge(0.45, 1.0, infinity<double>()) == Approx(0.225));  // no bound: harmless
  // Small curvature: no cancellation, tends to L^2 kappa / 8.
  CHECK(side_bulge(0.45, 1e-9, 0.3) == Approx(0.45 * 0.45 * 1e-9 / 8).epsilon(1e-6));
}

TEST_CASE("bounds_over narrows the corridor by every decided obstacle meeting the span", "[body]") {
  MatrixX<double> wp(2, 2);
  wp << 0.0, 0.0, 10.0, 0.0;
  const VectorX<double> right = VectorX<double>::Constant(2, 0.6);
  VectorX<double> left(2);
  left << 1.0, 0.5;  // the left edge narrows linearly from 1.0 to 0.5 m along the 10 m
  const ReferencePath<double> path(wp, right, left);
  CorridorSettings<double> cs;
  CorridorPlanner<double> planner(path, cs, CorridorInflation<double>{0.01, 0.0, 0.2});
  planner.set_obstacles({{3.0, 0.1, 0.2, 0.2, 0.0}, {5.0, -0.1, 0.2, 0.2, 0.0}});
  planner.decide_sides(0.0, 10.0, 0.0);
  REQUIRE(planner.side(0) == PassSide::right);
  REQUIRE(planner.side(1) == PassSide::left);
  // Free span: the narrowest road in it (the left edge at the span's far end).
  CorridorBounds<double> b = planner.bounds_over(0.5, 1.5);
  CHECK(b.upper == Approx(1.0 - 0.05 * 1.5));
  CHECK(b.lower == Approx(-0.6));
  // A span that ends inside the first obstacle's interval [2.89, 3.11]: its lower edge - margin.
  b = planner.bounds_over(2.0, 2.9);
  CHECK(b.upper == Approx(0.1 - 0.1 - 0.01));
  // One that ends just before it does not see it.
  b = planner.bounds_over(2.0, 2.88);
  CHECK(b.upper == Approx(1.0 - 0.05 * 2.88));
  // A span over both: narrowed from both sides.
  b = planner.bounds_over(3.0, 5.0);
  CHECK(b.upper == Approx(-0.01));
  CHECK(b.lower == Approx(0.01));
}

TEST_CASE("a heading toward an obstacle: only a front body point's row binds, and the body clears",
          "[body][closed_loop]") {
  // Straight path along x; the car starts 0.25 m right of it heading 0.2 rad back toward it; an
  // obstacle centred just left of the path (passed on its right) lies beside the car's front
  // half, its lower edge 0.026 m above the front-left corner. The tracking cost pulls the car
  // left, into the obstacle: a front body point's row binds while the rear-axle point is still
  // well inside its old bound (ey_min - width/2: the thesis's inflated rear-axle corridor),
  // which would have let the front of the body into the obstacle. The simulated rectangle must
  // stay clear. No preview clearance: its reference would keep the body 0.02 m off the bound,
  // and this case is about the rows.
  const VehicleParameters<double> v;
  ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
  s.safety_margin = 0.01;
  s.horizon = 35;
  s.corridor.preview_clearance = 0;
  MatrixX<double> wp(2, 2);
  wp << -1.0, 0.0, 10.0, 0.0;
  MpcController<double> mpc(v, ReferencePath<double>(wp), s);
  const std::vector<Obstacle<double>> obs = {{0.3, 0.02, 0.14, 0.14, 0.0}};
  mpc.set_obstacles(obs);
  const Pose2<double> start{0.0, -0.25, 0.2};
  const StepResult<double>& r = mpc.step(start, 0.5);
  REQUIRE(usable(r.status));
  REQUIRE(mpc.corridor().side(0) == PassSide::right);
  const auto points = body_side_points(v, s.body_points_per_side);
  const double ey_min = 0.02 - 0.07 - 0.01;  // the obstacle's lower edge, inflated by the margin
  Index binding_stages = 0;
  for (Index k = 0; k < s.horizon; ++k) {
    const FrenetState<double> x{r.predicted_s(k), r.predicted_frenet(0, k),
                                r.predicted_frenet(1, k)};
    bool front_binds = false;
    for (std::size_t q = points.size() / 2; q < points.size(); ++q) {
      // The linearised row is conservative: the exact offset is at most the bound; within
      // 1 mm of it counts as binding.
      const double e = body_point_offset(x, points[q], 0.0).e_y;
      const double bound = r.body_bound(Index(q), k);
      CHECK(e <= bound + 1e-9);
      if (points[q].ahead > 0 && bound < 1 && e > bound - 1e-3) front_binds = true;
    }
    if (!front_binds) continue;
    ++binding_stages;
    CHECK(x.e_y < ey_min - v.width / 2 - 0.005);
  }
  CHECK(binding_stages > 0);
  mpc.reset();
  const BodyLoopResult loop = drive_body_loop(mpc, obs, start, 0.5, 2.0);
  CHECK(loop.usable_steps == loop.steps);
  INFO("smallest body distance " << loop.min_distance);
  CHECK(loop.min_distance >= 0.0);
  CHECK(loop.min_distance < 0.03);  // close: the margin (0.01 m) and the conservative rows
}

TEST_CASE("thesis scenario with shifted obstacles: the body clears each at the 0.01 m margin",
          "[body][closed_loop]") {
  // The thesis's three obstacles moved sideways and along the road; a rear-axle-only corridor
  // lets the body overlap such obstacles while the point clears them.
  const VehicleParameters<double> v;
  for (const Linearisation lin : {Linearisation::fixed, Linearisation::moving}) {
    ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
    s.safety_margin = 0.01;
    s.horizon = 35;
    s.linearisation = lin;
    MpcController<double> mpc(v, pathmpc_test::thesis_path<double>(), s);
    const std::vector<Obstacle<double>> obs = {
        {2.2, 0.06, 0.14, 0.14, 0.0}, {3.9, -0.08, 0.14, 0.14, 0.0}, {5.7, 0.04, 0.14, 0.14, 0.3}};
    mpc.set_obstacles(obs);
    const BodyLoopResult loop = drive_body_loop(mpc, obs, Pose2<double>{0.0, 0.0, 0.0}, 0.5, 7.0);
    INFO("linearisation " << (lin == Linearisation::fixed ? "fixed" : "moving")
                          << ", smallest body distance " << loop.min_distance);
    CHECK(loop.min_distance >= 0.0);
    CHECK(loop.min_distance <= 0.07);  // the thesis's clearance requirement, on the body
    CHECK(loop.usable_steps == loop.steps);
  }
}

TEST_CASE("preview_offset ramps each obstacle ahead in over the preview distance", "[body]") {
  MatrixX<double> wp(2, 2);
  wp << 0.0, 0.0, 20.0, 0.0;
  const ReferencePath<double> path(wp);
  CorridorSettings<double> cs;
  cs.preview_clearance = 0.01;
  // No inflation, a 0.2 m wide body, 0.01 m to spare: passing on the right of an obstacle whose
  // lower edge is at e = 0.05 needs the centre line at 0.05 - 0.1 - 0.01 = -0.06.
  CorridorPlanner<double> planner(path, cs, CorridorInflation<double>{0.0, 0.0, 0.2});
  planner.set_obstacles({{5.1, 0.15, 0.2, 0.2, 0.0}});  // s in [5.0, 5.2], e in [0.05, 0.25]
  planner.decide_sides(0.0, 20.0, 0.0);
  REQUIRE(planner.side(0) == PassSide::right);
  const double far = planner.intervals()[0].s_min;
  REQUIRE(far == Approx(5.0));
  // Beside the body: full effect. Ahead of the body's front (s_to) by a quarter of the preview:
  // three quarters of it. Beyond the preview: none. Behind the body: none.
  CHECK(planner.preview_offset(4.5, 5.1, 1.0, 9.0) == Approx(-0.06));
  CHECK(planner.preview_offset(4.0, 4.75, 1.0, 9.0) == Approx(0.75 * -0.06));
  CHECK(planner.preview_offset(3.0, 3.99, 1.0, 9.0) == 0.0);
  CHECK(planner.preview_offset(5.3, 5.8, 1.0, 9.0) == 0.0);
  // Without preview only what is beside the body counts.
  CHECK(planner.preview_offset(4.0, 4.75, 0.0, 9.0) == 0.0);
  // An obstacle that leaves the path free needs nothing.
  planner.set_obstacles({{5.1, 0.35, 0.2, 0.2, 0.0}});  // lower edge 0.25: centre line 0.14
  planner.decide_sides(0.0, 20.0, 0.0);
  CHECK(planner.preview_offset(4.5, 5.1, 1.0, 9.0) == 0.0);
  // Two obstacles pulling apart (one passed left, one right, both in the window): the fallback.
  planner.set_obstacles({{5.1, 0.15, 0.2, 0.2, 0.0}, {5.6, -0.15, 0.2, 0.2, 0.0}});
  planner.decide_sides(0.0, 20.0, 0.0);
  REQUIRE(planner.side(0) == PassSide::right);
  REQUIRE(planner.side(1) == PassSide::left);
  CHECK(planner.preview_offset(4.5, 5.1, 1.0, 9.0) == 9.0);
}

TEST_CASE("reused body rows give bit for bit the QP of rows computed afresh", "[body]") {
  // The controller reuses the last body rows about the path at an unchanged curvature (a straight
  // or circular stretch). A controller that has stepped before and one that steps for the first
  // time at the same pose, with the same previous steering, must build the same QP: with the fixed
  // linearisation nothing else carries over into the QP's data (the warm start is not part of
  // it). H and A are compared bit for bit; g and the bounds to 1e-12, since the projection's warm
  // start can move the measured arc length in its last bits.
  const VehicleParameters<double> v;
  ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
  s.safety_margin = 0.01;
  s.horizon = 20;
  MatrixX<double> line(2, 2);
  line << -1.0, 0.0, 10.0, 0.0;
  const int n_arc = 60;
  MatrixX<double> arc(n_arc, 2);  // a circle of radius 3 m, anticlockwise from (3, 0)
  for (int i = 0; i < n_arc; ++i)
    arc.row(i) << 3 * std::cos(2 * pathmpc::pi<double>() * i / n_arc),
        3 * std::sin(2 * pathmpc::pi<double>() * i / n_arc);
  const std::vector<ReferencePath<double>> paths = {ReferencePath<double>(line),
                                                    ReferencePath<double>(arc, true)};
  for (const auto& path : paths) {
    const auto at = [&](double s_along, double e_y) {
      return frenet_to_pose(path, FrenetState<double>{s_along, e_y, 0.05});
    };
    const Pose2<double> o = at(2.0, 0.3);
    const std::vector<Obstacle<double>> obs = {{o.x, o.y, 0.14, 0.14, o.yaw}};
    MpcController<double> stepped(v, path, s), fresh(v, path, s);
    stepped.set_obstacles(obs);
    fresh.set_obstacles(obs);
    for (int i = 0; i < 5; ++i) stepped.step(at(1.0 + 0.02 * i, 0.02), 0.5);
    fresh.reset(stepped.result().steering);
    const Pose2<double> p = at(1.1, 0.02);
    stepped.step(p, 0.5);
    fresh.step(p, 0.5);
    const QpProblem<double>& a = stepped.last_qp();
    const QpProblem<double>& b = fresh.last_qp();
    CHECK(a.H == b.H);
    CHECK(a.A == b.A);
    const auto same = [](const VectorX<double>& x, const VectorX<double>& y) {
      for (Index i = 0; i < x.size(); ++i)
        if (std::isinf(x(i)) ? x(i) != y(i) : !(std::abs(x(i) - y(i)) <= 1e-12)) return false;
      return x.size() == y.size();
    };
    CHECK(same(a.g, b.g));
    CHECK(same(a.lbA, b.lbA));
    CHECK(same(a.ubA, b.ubA));
    // The points' bounds depend on their arc lengths (the windows), which the reuse keeps too.
    const MatrixX<double>& ba = stepped.result().body_bound;
    const MatrixX<double>& bb = fresh.result().body_bound;
    CHECK(same(Eigen::Map<const VectorX<double>>(ba.data(), ba.size()),
               Eigen::Map<const VectorX<double>>(bb.data(), bb.size())));
    CHECK((ba.array() < 1.0).any());  // the obstacle bounds some point: the windows matter
    if (path.closed()) continue;
    // On the straight path, independently: point i of stage k lies at s_k + a_i, its window
    // reaches its neighbours' arc lengths +- ds, and its upper bound is the obstacle's lower edge
    // (inflated by the margin) where the obstacle's interval meets the window, else the road.
    const auto points = body_side_points(v, s.body_points_per_side);
    const Index per_side = s.body_points_per_side;
    const ObstacleInterval<double>& iv = fresh.obstacle_intervals()[0];
    const double ds = fresh.result().ds;
    for (Index k = 0; k < s.horizon; ++k)
      for (Index i = 0; i < per_side; ++i) {
        const double sk = fresh.result().predicted_s(k);
        const double from = sk + points[std::size_t(std::max<Index>(i - 1, 0))].ahead - ds;
        const double to = sk + points[std::size_t(std::min<Index>(i + 1, per_side - 1))].ahead + ds;
        const bool meets = to >= iv.s_min && from <= iv.s_max;
        CHECK(bb(per_side + i, k) == Approx(meets ? iv.ey_min : 1.0).margin(1e-12));
      }
  }
}
