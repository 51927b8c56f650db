// Tests of sim/metrics.hpp on hand-built logs whose right answers are worked out by hand in the
// comments.
#include <pathmpc/sim/metrics.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

using pathmpc::MatrixX;
using pathmpc::Obstacle;
using pathmpc::ObstacleInterval;
using pathmpc::ReferencePath;
using pathmpc::VectorX;
using pathmpc::VehicleParameters;
using pathmpc::sim::compute_metrics;
using pathmpc::sim::SimulationLog;
using pathmpc::sim::SimulationRow;

namespace {

// A log along the x axis (straight path: s = x, e_y = y) with the given e_y at s = s0 + k ds.
SimulationLog<double> straight_log(const std::vector<double>& e_y, double s0 = 0.0,
                                   double ds = 0.1) {
  SimulationLog<double> log;
  log.path_length = 100;
  for (std::size_t k = 0; k < e_y.size(); ++k) {
    SimulationRow<double> r;
    r.t = 0.05 * static_cast<double>(k);
    r.s = s0 + ds * static_cast<double>(k);
    r.x = r.s;
    r.y = e_y[k];
    r.e_y = e_y[k];
    r.status = "optimal";
    log.rows.push_back(r);
  }
  log.completed = true;
  log.termination = "distance travelled";
  return log;
}

ObstacleInterval<double> interval(double s_min, double s_max, double ey_min, double ey_max) {
  ObstacleInterval<double> iv;
  iv.s_min = s_min;
  iv.s_max = s_max;
  iv.ey_min = ey_min;
  iv.ey_max = ey_max;
  iv.s_center = 0.5 * (s_min + s_max);
  iv.ey_center = 0.5 * (ey_min + ey_max);
  iv.relevant = true;
  return iv;
}

const VehicleParameters<double> kCar{};  // width 0.2, length 0.45, rear overhang 0.065

// The x axis from (-1, 0) without road widths: no road, so no road metrics (the logs above are
// not measured against it).
const ReferencePath<double> kMetricsNoRoad = [] {
  MatrixX<double> w(2, 2);
  w << -1.0, 0.0, 110.0, 0.0;
  return ReferencePath<double>(w);
}();

}  // namespace

TEST_CASE("metrics: settling distance and overshoot without obstacles", "[sim][metrics]") {
  // Rows at s = 1.0, 1.1, ...: last row outside the 0.1 band is k = 3 (0.15 at s = 1.3); the
  // next is 0.05 at s = 1.4; the crossing of 0.1 is half-way: s = 1.35 -> 0.35 from the start.
  // Sign changes: k = 5 (to -), k = 9 (to +), k = 11 (to -). Largest |e_y| after them: 0.05
  // (k = 6); the zero at k = 8 keeps the sign.
  const auto log =
      straight_log({0.4, 0.3, 0.2, 0.15, 0.05, -0.02, -0.05, -0.03, 0.0, 0.01, 0.02, -0.01}, 1.0);
  const auto m = compute_metrics(log, kMetricsNoRoad, {}, {}, kCar, 25, 0.025);
  REQUIRE(m.settling_distance_m);
  CHECK(*m.settling_distance_m == Approx(0.35));
  CHECK(m.overshoot_m == Approx(0.05));
  CHECK(m.max_abs_e_y_m == Approx(0.4));
  CHECK(m.distance_m == Approx(1.1));
  CHECK(m.steps == 12);
  CHECK(m.completed);
  CHECK(m.collisions == 0);
  CHECK_FALSE(m.min_clearance_m);
  CHECK_FALSE(m.max_clearance_m);
  CHECK(m.status_counts.at("optimal") == 12);
}

TEST_CASE("metrics: settled from the start, never settled, no sign change", "[sim][metrics]") {
  const auto inside =
      compute_metrics(straight_log({0.05, 0.04, 0.02}), kMetricsNoRoad, {}, {}, kCar, 25, 0.025);
  REQUIRE(inside.settling_distance_m);
  CHECK(*inside.settling_distance_m == 0.0);
  CHECK(inside.overshoot_m == 0.0);  // no sign change
  const auto never =
      compute_metrics(straight_log({0.4, 0.3, 0.2}), kMetricsNoRoad, {}, {}, kCar, 25, 0.025);
  CHECK_FALSE(never.settling_distance_m);
  // Leaves the band again later: the last exit counts (0.3 -> 0.0 between s = 0.3 and 0.4:
  // crossing 0.1 at 2/3 of the way).
  const auto again = compute_metrics(straight_log({0.05, 0.2, 0.05, 0.3, 0.0, 0.0}), kMetricsNoRoad,
                                     {}, {}, kCar, 25, 0.025);
  REQUIRE(again.settling_distance_m);
  CHECK(*again.settling_distance_m == Approx(0.3 + 0.1 * (0.2 / 0.3)));
  const auto empty =
      compute_metrics(SimulationLog<double>{}, kMetricsNoRoad, {}, {}, kCar, 25, 0.025);
  CHECK(empty.steps == 0);
  CHECK_FALSE(empty.settling_distance_m);
}

TEST_CASE("metrics: influence zones bound settling and hide overshoot", "[sim][metrics]") {
  // One obstacle with interval s in [1.0, 1.4]; Np ds = 4 x 0.1 -> zone [0.6, 1.4].
  // Rows at s = 0.0 .. 2.2 (step 0.1).
  const std::vector<double> e_y = {
      0.3,    0.2,   0.05, -0.04, -0.02, 0.01,    // s 0.0..0.5: settles at 0.2 + 0.1*(0.1/0.15)
      0.05,   -0.1,  -0.2, -0.25, -0.2,  -0.15,   // s 0.6..1.1: in the zone (ignored)
      0.1,    -0.2,  -0.2,                        // s 1.2..1.4: in the zone (ignored)
      -0.1,   0.03,  0.06, 0.02,  -0.01, -0.005,  // s 1.5..2.0: change at 1.6 -> 0.06; at 1.9
      -0.004, -0.003};
  const auto log = straight_log(e_y);
  const Obstacle<double> obs{1.2, 0.0, 0.14, 0.14, 0.0};
  const auto iv = interval(1.0, 1.4, -0.17, 0.17);
  const auto m = compute_metrics(log, kMetricsNoRoad, {obs}, {iv}, kCar, 4, 0.1);
  REQUIRE(m.settling_distance_m);
  CHECK(*m.settling_distance_m == Approx(0.1 + 0.1 * (0.1 / 0.15)));
  // Before the zone: change at s = 0.3 (|0.04|) and 0.5 (|0.01|); after: 0.06.
  CHECK(m.overshoot_m == Approx(0.06));
  CHECK(m.max_abs_e_y_m == Approx(0.3));

  // The same log with the zone ignored (relevant = false): the sign changes inside count too.
  auto ignored = iv;
  ignored.relevant = false;
  const auto m2 = compute_metrics(log, kMetricsNoRoad, {obs}, {ignored}, kCar, 4, 0.1);
  CHECK(m2.overshoot_m == Approx(0.25));

  // Still outside the band at the last row before the zone: never settled.
  auto late = log;
  late.rows[5].e_y = 0.2;
  CHECK_FALSE(compute_metrics(late, kMetricsNoRoad, {obs}, {iv}, kCar, 4, 0.1).settling_distance_m);
}

TEST_CASE("metrics: zones on a closed path wrap modulo the lap", "[sim][metrics]") {
  CHECK(pathmpc::sim::in_s_range(9.8, -0.3, 0.5, 10.0, true));
  CHECK(pathmpc::sim::in_s_range(10.3, -0.3, 0.5, 10.0, true));
  CHECK(pathmpc::sim::in_s_range(20.45, -0.3, 0.5, 10.0, true));
  CHECK_FALSE(pathmpc::sim::in_s_range(10.6, -0.3, 0.5, 10.0, true));
  CHECK_FALSE(pathmpc::sim::in_s_range(9.8, -0.3, 0.5, 10.0, false));
  // Second lap: rows at s = 10.0 .. 10.8 with the interval [0.2, 0.55] and Np ds = 0.5: rows
  // 10.0 .. 10.5 in the zone, so the window for settling is empty (settled: 0) and the sign
  // change at s = 10.2 is hidden; the one at 10.7 counts.
  auto log = straight_log({0.2, -0.3, 0.3, -0.2, 0.1, -0.1, -0.05, 0.02, 0.04}, 10.0);
  log.closed_path = true;
  log.path_length = 10.0;
  const Obstacle<double> obs{0.35, 0.0, 0.14, 0.14, 0.0};
  const auto m =
      compute_metrics(log, kMetricsNoRoad, {obs}, {interval(0.2, 0.55, -0.17, 0.17)}, kCar, 5, 0.1);
  REQUIRE(m.settling_distance_m);
  CHECK(*m.settling_distance_m == 0.0);
  CHECK(m.overshoot_m == Approx(0.04));
}

TEST_CASE("metrics: body and reference-point clearance of a pass at a known distance",
          "[sim][metrics]") {
  // Drive along y = -0.3 from x = 0 to 4 past a 0.14 m square at (2, 0). The body's left side is
  // at y = -0.2: 0.2 - 0.07 = 0.13 from the obstacle's lower edge while the body (x0 - 0.065 to
  // x0 + 0.385 for the rear axle at x0) spans some of the square's x in [1.93, 2.07], i.e. for
  // x0 in [1.545, 2.135]. The reference point comes within 0.3 - 0.07 = 0.23 of the edge; minus
  // half the width 0.1: 0.13 too.
  std::vector<double> e_y(401, -0.3);
  const auto log = straight_log(e_y, 0.0, 0.01);
  const Obstacle<double> obs{2.0, 0.0, 0.14, 0.14, 0.0};
  const auto m = compute_metrics(log, kMetricsNoRoad, {obs}, {interval(1.83, 2.17, -0.17, 0.17)},
                                 kCar, 25, 0.025);
  REQUIRE(m.obstacles.size() == 1);
  CHECK(m.obstacles[0].clearance_m == Approx(0.13));
  CHECK(m.obstacles[0].reference_point_clearance_m == Approx(0.13));
  CHECK(m.obstacles[0].side == "right");
  // The closest approach lies on that stretch, up to the 1e-4 m to which the swept minimum is
  // refined: hypot(0.005, 0.13) - 0.13 < 1e-4 allows 0.005 m before it.
  CHECK(m.obstacles[0].closest_s >= 1.545 - 0.005);
  CHECK(m.obstacles[0].closest_s <= 2.135 + 0.005);
  CHECK(m.collisions == 0);
  CHECK(m.reference_point_collisions == 0);
  REQUIRE(m.min_clearance_m);
  CHECK(*m.min_clearance_m == Approx(0.13));
  REQUIRE(m.reference_point_min_clearance_m);
  CHECK(*m.reference_point_min_clearance_m == Approx(0.13));

  // Past a rounded corner: a single row at (2.07 + 0.09, 0.07 + 0.12) is 0.15 from the corner,
  // 0.05 from the rounded rectangle; it is left of the obstacle's centre. The body's rear right
  // corner (2.16 - 0.065, 0.19 - 0.1) = (2.095, 0.09) is (0.025, 0.02) from that corner.
  auto corner = straight_log({0.07 + 0.12});
  corner.rows[0].x = 2.07 + 0.09;
  const auto mc = compute_metrics(corner, kMetricsNoRoad, {obs},
                                  {interval(1.83, 2.17, -0.17, 0.17)}, kCar, 25, 0.025);
  CHECK(mc.obstacles[0].reference_point_clearance_m == Approx(0.05));
  CHECK(mc.obstacles[0].clearance_m == Approx(std::hypot(0.025, 0.02)));
  CHECK(mc.obstacles[0].side == "left");
}

TEST_CASE("metrics: a collision is counted, per obstacle", "[sim][metrics]") {
  // y = -0.1 past the square at (2, 0): the body (y in [-0.2, 0]) overlaps it by 0.07 across;
  // the separating-axis depth is min(0.07, 0.235 along x at its deepest) = 0.07. The reference
  // point is 0.03 from its edge, -0.07 from the rounded rectangle. The second square at
  // (3, -0.5) has its top edge at -0.43: 0.23 below the body, 0.33 - 0.1 from the point.
  std::vector<double> e_y(401, -0.1);
  const auto log = straight_log(e_y, 0.0, 0.01);
  const std::vector<Obstacle<double>> obs = {{2.0, 0.0, 0.14, 0.14, 0.0},
                                             {3.0, -0.5, 0.14, 0.14, 0.0}};
  const std::vector<ObstacleInterval<double>> ivs = {interval(1.83, 2.17, -0.17, 0.17),
                                                     interval(2.83, 3.17, -0.67, -0.33)};
  const auto m = compute_metrics(log, kMetricsNoRoad, obs, ivs, kCar, 25, 0.025);
  CHECK(m.obstacles[0].clearance_m == Approx(-0.07));
  CHECK(m.obstacles[1].clearance_m == Approx(0.23));
  CHECK(m.obstacles[0].side == "right");
  CHECK(m.obstacles[1].side == "left");
  CHECK(m.collisions == 1);
  REQUIRE(m.min_clearance_m);
  REQUIRE(m.max_clearance_m);
  CHECK(*m.min_clearance_m == Approx(-0.07));
  CHECK(*m.max_clearance_m == Approx(0.23));
  CHECK(m.obstacles[0].reference_point_clearance_m == Approx(-0.07));
  CHECK(m.obstacles[1].reference_point_clearance_m == Approx(0.23));
  CHECK(m.reference_point_collisions == 1);
  REQUIRE(m.reference_point_min_clearance_m);
  REQUIRE(m.reference_point_max_clearance_m);
  CHECK(*m.reference_point_min_clearance_m == Approx(-0.07));
  CHECK(*m.reference_point_max_clearance_m == Approx(0.23));
  CHECK_THROWS_AS(compute_metrics(log, kMetricsNoRoad, obs, {ivs[0]}, kCar, 25, 0.025),
                  std::invalid_argument);
}

namespace {

// A log of single rows at the given rear-axle poses (s = x, e_y = y, e_psi = yaw: the x axis).
SimulationLog<double> metrics_pose_log(const std::vector<pathmpc::Pose2<double>>& poses) {
  SimulationLog<double> log;
  log.path_length = 100;
  for (const auto& p : poses) {
    SimulationRow<double> r;
    r.s = r.x = p.x;
    r.e_y = r.y = p.y;
    r.e_psi = r.yaw = p.yaw;
    r.status = "optimal";
    log.rows.push_back(r);
  }
  log.completed = true;
  return log;
}

}  // namespace

TEST_CASE("metrics: body clearance at a diagonal gap and rotated", "[sim][metrics]") {
  const Obstacle<double> box{2.0, 0.0, 0.14, 0.14, 0.0};  // x in [1.93, 2.07], y in [-0.07, 0.07]
  const auto iv = interval(1.83, 2.17, -0.17, 0.17);
  SECTION("axis-aligned, corner to corner") {
    // Rear axle at (2.165, 0.21): the body spans x in [2.10, 2.55], y in [0.11, 0.31]; its rear
    // right corner (2.10, 0.11) is (0.03, 0.04) from the box's corner (2.07, 0.07): 0.05. The
    // reference point is (0.095, 0.14) from that corner, minus half the width.
    const auto m = compute_metrics(metrics_pose_log({{2.165, 0.21, 0.0}}), kMetricsNoRoad, {box},
                                   {iv}, kCar, 25, 0.025);
    CHECK(m.obstacles[0].clearance_m == Approx(0.05).margin(1e-12));
    CHECK(m.obstacles[0].reference_point_clearance_m ==
          Approx(std::hypot(0.095, 0.14) - 0.1).margin(1e-12));
    CHECK(m.obstacles[0].side == "left");
  }
  SECTION("the car turned 30 deg, its front left corner 0.05 below the box") {
    // For 0 < yaw < 90 deg the front left corner (0.385 ahead, 0.1 left) is the body's highest
    // point; placed at (2.0, -0.12), under the box's lower edge, it is the closest point: 0.05.
    const double yaw = 30.0 * pathmpc_test::kPi / 180.0;
    const double x0 = 2.0 - (0.385 * std::cos(yaw) - 0.1 * std::sin(yaw));
    const double y0 = -0.12 - (0.385 * std::sin(yaw) + 0.1 * std::cos(yaw));
    const auto m = compute_metrics(metrics_pose_log({{x0, y0, yaw}}), kMetricsNoRoad, {box}, {iv},
                                   kCar, 25, 0.025);
    CHECK(m.obstacles[0].clearance_m == Approx(0.05).margin(1e-12));
    // The rear axle is below and left of the box: its lower left corner (1.93, -0.07) is closest.
    CHECK(m.obstacles[0].reference_point_clearance_m ==
          Approx(std::hypot(1.93 - x0, -0.07 - y0) - 0.1).margin(1e-12));
    CHECK(m.obstacles[0].side == "right");
  }
  SECTION("the box turned 45 deg above an aligned car") {
    // The diamond's lowest vertex is (2, -d), d = 0.07 sqrt 2; the body's upper side at y = -0.2
    // spans x in [1.835, 2.285] (rear axle at (1.9, -0.3)): 0.2 - d. The reference point's
    // nearest point of the diamond is that vertex too (its foot on the lower left edge would lie
    // 0.2 / sqrt 2 > 0.07 along the edge from the edge's middle, beyond the vertex).
    const double d = 0.07 * std::sqrt(2.0);
    const Obstacle<double> diamond{2.0, 0.0, 0.14, 0.14, pathmpc_test::kPi / 4};
    const auto m = compute_metrics(metrics_pose_log({{1.9, -0.3, 0.0}}), kMetricsNoRoad, {diamond},
                                   {iv}, kCar, 25, 0.025);
    CHECK(m.obstacles[0].clearance_m == Approx(0.2 - d).margin(1e-12));
    CHECK(m.obstacles[0].reference_point_clearance_m ==
          Approx(std::hypot(0.1, 0.3 - d) - 0.1).margin(1e-12));
  }
}

TEST_CASE("metrics: a collision is the body's, not the reference point's", "[sim][metrics]") {
  const auto iv = interval(0.0, 3.0, -0.17, 0.17);
  // The rear axle at (2, 0), heading +x: the body spans x in [1.935, 2.385], y in [-0.1, 0.1].
  const auto log = metrics_pose_log({{2.0, 0.0, 0.0}});
  SECTION("the front bumper 0.02 into a box that the reference point clears") {
    // Box x in [2.365, 2.505]: overlap 0.02 along x (0.17 across): depth 0.02. The reference
    // point is 0.365 from it, 0.265 from the inflated box.
    const Obstacle<double> ahead{2.435, 0.0, 0.14, 0.14, 0.0};
    const auto m = compute_metrics(log, kMetricsNoRoad, {ahead}, {iv}, kCar, 25, 0.025);
    CHECK(m.obstacles[0].clearance_m == Approx(-0.02).margin(1e-12));
    CHECK(m.obstacles[0].reference_point_clearance_m == Approx(0.265).margin(1e-12));
    CHECK(m.collisions == 1);
    CHECK(m.reference_point_collisions == 0);
  }
  SECTION("a box 0.01 behind the rear bumper, inside the reference point's inflation") {
    // Box x in [1.785, 1.925]: 0.01 behind the body; 0.075 from the rear axle, so -0.025 from
    // the box inflated by half the width.
    const Obstacle<double> behind{1.855, 0.0, 0.14, 0.14, 0.0};
    const auto m = compute_metrics(log, kMetricsNoRoad, {behind}, {iv}, kCar, 25, 0.025);
    CHECK(m.obstacles[0].clearance_m == Approx(0.01).margin(1e-12));
    CHECK(m.obstacles[0].reference_point_clearance_m == Approx(-0.025).margin(1e-12));
    CHECK(m.collisions == 0);
    CHECK(m.reference_point_collisions == 1);
  }
}

TEST_CASE("metrics: side and closest row follow the body's closest approach", "[sim][metrics]") {
  // Row 0 passes left of the box (rear axle at (2, 0.3)): body and reference point 0.13 from it.
  // Row 1 passes right (rear axle 0.33 below and 0.34 behind, turned 0.3 rad left): the
  // reference point is farther than 0.13 from the inflated box, but the front left corner, the
  // body's highest point, is 0.33 - 0.385 sin 0.3 - 0.1 cos 0.3 - 0.07 below the box's lower
  // edge, right under it.
  const double yaw = 0.3;
  const double x1 = 2.0 - (0.385 * std::cos(yaw) - 0.1 * std::sin(yaw));
  const double gap = 0.33 - 0.385 * std::sin(yaw) - 0.1 * std::cos(yaw) - 0.07;
  REQUIRE(gap < 0.13);
  // The motion between the rows goes round the box: row 0's sample leaves it upwards and comes
  // down far behind it (the trace), to row 1 at x = -1.3; row 1's sample moves straight ahead
  // (joined by an arc without a trace) to row 2 at x1 + 0.5, the corner keeping the gap while
  // it is under the box, from x1 - 0.07 to x1 + 0.07.
  auto log = metrics_pose_log({{2.0, 0.3, 0.0}, {-1.3, -0.33, yaw}, {x1 + 0.5, -0.33, yaw}});
  for (std::size_t k = 0; k < log.rows.size(); ++k) log.rows[k].t = 0.1 * static_cast<double>(k);
  log.trace = {{0.03, 2.0, 3.0, 0.0, 0}, {0.06, -1.3, 3.0, yaw, 0}};
  const Obstacle<double> box{2.0, 0.0, 0.14, 0.14, 0.0};
  const auto m = compute_metrics(log, kMetricsNoRoad, {box}, {interval(1.83, 2.17, -0.17, 0.17)},
                                 kCar, 25, 0.025);
  CHECK(m.obstacles[0].clearance_m == Approx(gap).margin(1e-12));
  CHECK(m.obstacles[0].reference_point_clearance_m == Approx(0.13).margin(1e-12));
  CHECK(m.obstacles[0].closest_row == 1);
  CHECK(m.obstacles[0].closest_pose.y == Approx(-0.33).margin(1e-12));
  CHECK(m.obstacles[0].closest_s >= x1 - 0.07 - 1e-9);  // s = x in this log
  CHECK(m.obstacles[0].closest_s <= x1 + 0.07 + 1e-9);
  CHECK(m.obstacles[0].side == "right");
}

namespace {

// The x axis from (0, 0) to (10, 0) (s = x) with road edges `left` and `right`.
ReferencePath<double> metrics_straight_road(double left, double right) {
  MatrixX<double> w(2, 2);
  w << 0.0, 0.0, 10.0, 0.0;
  return ReferencePath<double>(w, VectorX<double>::Constant(2, right),
                               VectorX<double>::Constant(2, left));
}

}  // namespace

TEST_CASE("metrics: a body corner beyond the road edge is leaving the road", "[sim][metrics]") {
  // Rear axle at s = 2, e_y = 0.15, heading 0.2 rad left of the path, road 0.3 m either side.
  // Lateral offsets of the corners: e_y + ahead sin(yaw) + left cos(yaw); the front left one
  // (0.385, 0.1) is the leftmost, the rear right one (-0.065, -0.1) the rightmost.
  const double yaw = 0.2;
  const double front_left = 0.15 + 0.385 * std::sin(yaw) + 0.1 * std::cos(yaw);
  const double rear_right = 0.15 - 0.065 * std::sin(yaw) - 0.1 * std::cos(yaw);
  const auto log = metrics_pose_log({{2.0, 0.15, yaw}});
  const auto road = metrics_straight_road(0.3, 0.3);
  const auto m = compute_metrics(log, road, {}, {}, kCar, 25, 0.025);
  REQUIRE(m.min_road_margin_m);
  CHECK(*m.min_road_margin_m == Approx(0.3 - front_left).margin(1e-12));
  CHECK(*m.min_road_margin_m < 0);
  CHECK(m.road_departure);
  REQUIRE(m.reference_point_min_road_margin_m);
  CHECK(*m.reference_point_min_road_margin_m == Approx(0.15).margin(1e-12));
  CHECK_FALSE(m.reference_point_road_departure);

  // MetricsSettings' edges override the path's widths: with the left edge at 0.5 m the front
  // left corner is 0.5 - front_left inside, closer than the rear right one to the right edge.
  pathmpc::sim::MetricsSettings<double> wide;
  wide.road_left = 0.5;
  REQUIRE(0.5 - front_left < rear_right + 0.3);
  const auto mw = compute_metrics(log, road, {}, {}, kCar, 25, 0.025, wide);
  REQUIRE(mw.min_road_margin_m);
  CHECK(*mw.min_road_margin_m == Approx(0.5 - front_left).margin(1e-12));
  CHECK_FALSE(mw.road_departure);
  CHECK(*mw.reference_point_min_road_margin_m == Approx(0.5 - 0.15).margin(1e-12));

  // No road (no widths, no edges set) and no rows: not measured.
  const auto none = compute_metrics(log, kMetricsNoRoad, {}, {}, kCar, 25, 0.025);
  CHECK_FALSE(none.min_road_margin_m);
  CHECK_FALSE(none.reference_point_min_road_margin_m);
  CHECK_FALSE(none.road_departure);
  const auto empty = compute_metrics(SimulationLog<double>{}, road, {}, {}, kCar, 25, 0.025);
  CHECK_FALSE(empty.min_road_margin_m);
  CHECK_FALSE(empty.road_departure);

  // A pose that is not finite cannot be on the road; a road edge must be > 0.
  auto nan_log = log;
  nan_log.rows[0].yaw = std::numeric_limits<double>::quiet_NaN();
  CHECK(compute_metrics(nan_log, road, {}, {}, kCar, 25, 0.025).road_departure);
  pathmpc::sim::MetricsSettings<double> bad;
  bad.road_right = 0.0;
  CHECK_THROWS_AS(compute_metrics(log, road, {}, {}, kCar, 25, 0.025, bad), std::invalid_argument);
}

namespace {

// A circle of radius r through (0, 0), heading +x there, turning left (counter-clockwise): an
// open arc of `turn` rad or the closed circle. The left width grows linearly from 0.25 to 0.4 m
// over the waypoints (so that the edge at a corner's own arc length matters), the right one is
// 0.3 m.
ReferencePath<double> metrics_circle_road(double r, double turn, bool closed) {
  const int n = 200;
  MatrixX<double> w(n, 2);
  VectorX<double> left(n), right = VectorX<double>::Constant(n, 0.3);
  for (int i = 0; i < n; ++i) {
    const double t = turn * i / (closed ? n : n - 1);
    w(i, 0) = r * std::sin(t);
    w(i, 1) = r * (1.0 - std::cos(t));
    left(i) = 0.25 + 0.15 * i / (n - 1);
  }
  return ReferencePath<double>(w, right, left, closed);
}

// The road margin of world point p by brute force: the closest of the path's points sampled
// every 1 mm, refined by ternary search on the squared distance within 1 mm of it (unimodal
// there); e_y along the left normal at that point. A closed path is searched across the seam.
double metrics_brute_force_margin(const ReferencePath<double>& path, double px, double py) {
  auto d2 = [&](double s) {
    const auto q = path.evaluate(s);
    return (px - q.x) * (px - q.x) + (py - q.y) * (py - q.y);
  };
  double coarse = 0.0, best = d2(0.0);
  for (double s = 1e-3; s <= path.length(); s += 1e-3)
    if (d2(s) < best) {
      best = d2(s);
      coarse = s;
    }
  double lo = coarse - 1e-3, hi = coarse + 1e-3;
  if (!path.closed()) {
    lo = std::max(lo, 0.0);
    hi = std::min(hi, path.length());
  }
  for (int it = 0; it < 200 && hi - lo > 1e-13; ++it) {
    const double a = lo + (hi - lo) / 3, b = hi - (hi - lo) / 3;
    if (d2(a) < d2(b))
      hi = b;
    else
      lo = a;
  }
  const double s = 0.5 * (lo + hi);
  const auto q = path.evaluate(s);
  const double e = -(px - q.x) * std::sin(q.heading) + (py - q.y) * std::cos(q.heading);
  return std::min(path.width_left(s) - e, e + path.width_right(s));
}

// The smallest brute-force margin of the body corners (computed from the pose here, not by the
// metrics' footprint) over the rows.
double metrics_brute_force_body_margin(const ReferencePath<double>& path,
                                       const SimulationLog<double>& log) {
  const double ahead[4] = {-0.065, 0.385, 0.385, -0.065}, left[4] = {-0.1, -0.1, 0.1, 0.1};
  double worst = pathmpc_test::kInf;
  for (const auto& r : log.rows)
    for (int c = 0; c < 4; ++c) {
      const double cx = r.x + ahead[c] * std::cos(r.yaw) - left[c] * std::sin(r.yaw);
      const double cy = r.y + ahead[c] * std::sin(r.yaw) + left[c] * std::cos(r.yaw);
      worst = std::min(worst, metrics_brute_force_margin(path, cx, cy));
    }
  return worst;
}

// Rows along the path at the given (s, e_y, e_psi), their poses mapped to the world; s is kept
// as given (unwrapped on a closed path).
SimulationLog<double> metrics_frenet_log(const ReferencePath<double>& path,
                                         const std::vector<pathmpc::FrenetState<double>>& states) {
  SimulationLog<double> log;
  log.path_length = path.length();
  log.closed_path = path.closed();
  for (const auto& f : states) {
    const auto pose = pathmpc::frenet_to_pose(path, f);
    SimulationRow<double> r;
    r.s = f.s;
    r.e_y = f.e_y;
    r.e_psi = f.e_psi;
    r.x = pose.x;
    r.y = pose.y;
    r.yaw = pose.yaw;
    log.rows.push_back(r);
  }
  return log;
}

}  // namespace

TEST_CASE("metrics: road margin on a curved path against a brute-force projection",
          "[sim][metrics]") {
  SECTION("an open arc of radius 2 m turning left, the inner edge 0.25 to 0.4 m away") {
    const auto path = metrics_circle_road(2.0, 1.5 * pathmpc_test::kPi, false);
    // Towards the inner (left) edge and heading into it: the front left corners cross it.
    std::vector<pathmpc::FrenetState<double>> states;
    for (int k = 0; k < 12; ++k) states.push_back({0.5 + 0.3 * k, 0.02 * k - 0.1, 0.05 * k - 0.25});
    const auto log = metrics_frenet_log(path, states);
    const auto m = compute_metrics(log, path, {}, {}, kCar, 25, 0.025);
    const double expected = metrics_brute_force_body_margin(path, log);
    REQUIRE(expected < 0);
    REQUIRE(m.min_road_margin_m);
    CHECK(*m.min_road_margin_m == Approx(expected).margin(1e-8));
    CHECK(m.road_departure);
    double point = pathmpc_test::kInf;
    for (const auto& f : states)
      point = std::min({point, path.width_left(f.s) - f.e_y, f.e_y + path.width_right(f.s)});
    REQUIRE(m.reference_point_min_road_margin_m);
    CHECK(*m.reference_point_min_road_margin_m == Approx(point).margin(1e-12));
    CHECK(m.reference_point_road_departure == (point < 0));
  }
  SECTION("the closed circle on its second lap, s unwrapped across the seam") {
    const auto path = metrics_circle_road(2.0, 2 * pathmpc_test::kPi, true);
    const double lap = path.length();
    // Left of the path, turned towards the inner edge, around the seam on the second lap: the
    // left width falls from 0.4 back to 0.25 m over the closing segment, so the margin depends
    // on the corners' arc lengths being wrapped correctly.
    std::vector<pathmpc::FrenetState<double>> states;
    for (int k = 0; k < 8; ++k) states.push_back({lap + 0.1 * k - 0.35, 0.1, 0.2});
    REQUIRE(states.back().s > lap);
    const auto log = metrics_frenet_log(path, states);
    const auto m = compute_metrics(log, path, {}, {}, kCar, 25, 0.025);
    const double expected = metrics_brute_force_body_margin(path, log);
    REQUIRE(m.min_road_margin_m);
    CHECK(*m.min_road_margin_m == Approx(expected).margin(1e-8));
    CHECK(m.road_departure == (expected < 0));
  }
}

TEST_CASE("metrics: solver statistics, status counts, slack", "[sim][metrics]") {
  auto log = straight_log(std::vector<double>(100, 0.0));
  for (std::size_t k = 0; k < 100; ++k) {
    log.rows[k].solve_time_us = static_cast<double>(100 - k);  // 1..100 in reverse
    log.rows[k].step_time_us = 2.0 * static_cast<double>(k + 1);
    log.rows[k].qp_iterations = static_cast<int>(k % 7);
    log.rows[k].max_slack = k == 40 ? 0.003 : 0.0;
    if (k % 10 == 0) log.rows[k].status = "relaxed";
  }
  const auto m = compute_metrics(log, kMetricsNoRoad, {}, {}, kCar, 25, 0.025);
  CHECK(m.solve_time_median_us == Approx(50.5));
  // Linear interpolation: h = 99 * 0.99 = 98.01, between the 99th and 100th values (99, 100).
  CHECK(m.solve_time_p99_us == Approx(99.01));
  CHECK(m.solve_time_max_us == Approx(100.0));
  CHECK(m.step_time_median_us == Approx(101.0));
  CHECK(m.step_time_max_us == Approx(200.0));
  CHECK(m.qp_iterations_max == 6);
  // k % 7 over 100 rows: 15 zeros, 15 ones, 14 of each of 2..6; rows 50 and 51 sorted are 3.
  CHECK(m.qp_iterations_median == Approx(3.0));
  CHECK(m.status_counts.at("relaxed") == 10);
  CHECK(m.status_counts.at("optimal") == 90);
  CHECK(m.max_slack == Approx(0.003));
}

TEST_CASE("log CSV and metrics JSON are well formed", "[sim][metrics]") {
  const auto log = straight_log({0.4, 0.3});
  std::ostringstream csv;
  log.write_csv(csv);
  const std::string text = csv.str();
  CHECK(text.rfind("t,s,x,y,yaw,e_y,e_psi,e_y_measured,steering_command,steering_actual,status,"
                   "qp_iterations,solve_time_us,step_time_us,max_slack,speed,accel_command,"
                   "accel_actual,motion\n",
                   0) == 0);
  CHECK(std::count(text.begin(), text.end(), '\n') == 3);
  CHECK(text.find(",optimal,") != std::string::npos);
  std::ostringstream json;
  compute_metrics(log, kMetricsNoRoad, {}, {}, kCar, 25, 0.025).write_json(json);
  CHECK(json.str().find("\"settling_distance_m\": null") != std::string::npos);
  CHECK(json.str().find("\"min_clearance_m\": null") != std::string::npos);
  CHECK(json.str().find("\"collisions\": 0, \"reference_point_collisions\": 0") !=
        std::string::npos);
  CHECK(json.str().find("\"road_departure\": false, \"min_road_margin_m\": null") !=
        std::string::npos);
  // Non-finite numbers are written as null (an obstacle of an empty log has no clearance).
  std::ostringstream empty;
  const Obstacle<double> obs{2.0, 0.0, 0.14, 0.14, 0.0};
  compute_metrics(SimulationLog<double>{}, kMetricsNoRoad, {obs},
                  {interval(1.83, 2.17, -0.17, 0.17)}, kCar, 25, 0.025)
      .write_json(empty);
  CHECK(empty.str().find("{\"clearance_m\": null, \"reference_point_clearance_m\": null") !=
        std::string::npos);
  CHECK(empty.str().find("inf") == std::string::npos);
  CHECK(json.str().front() == '{');
  CHECK(json.str().back() == '}');
}

namespace {

// The definition of percentile() written out the other way round: the piecewise-linear function
// through the points (k / (n - 1), x_(k)) of the sorted values, evaluated at q by finding its
// piece with a linear scan.
double brute_force_percentile(std::vector<double> x, double q) {
  if (x.empty()) return 0.0;
  std::sort(x.begin(), x.end());
  if (x.size() == 1) return x[0];
  const double n1 = static_cast<double>(x.size() - 1);
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double a = static_cast<double>(k) / n1, b = static_cast<double>(k + 1) / n1;
    if (q >= a && q <= b) return x[k] + (q - a) / (b - a) * (x[k + 1] - x[k]);
  }
  return x.back();
}

}  // namespace

TEST_CASE("percentile: linear interpolation between order statistics", "[sim][metrics]") {
  using pathmpc::sim::percentile;
  using pathmpc::sim::percentile_sorted;
  // Worked by hand: the median of an even count is the mean of the middle two.
  CHECK(percentile({4, 1, 3, 2}, 0.5) == 2.5);
  CHECK(percentile({5, 1, 3}, 0.5) == 3.0);
  CHECK(percentile({4, 1, 3, 2}, 0.0) == 1.0);
  CHECK(percentile({4, 1, 3, 2}, 1.0) == 4.0);
  CHECK(percentile({7}, 0.99) == 7.0);
  CHECK(percentile({}, 0.99) == 0.0);
  CHECK(percentile({10, 20}, 0.25) == Approx(12.5));
  CHECK_THROWS_AS(percentile({1, 2}, 1.5), std::invalid_argument);
  CHECK_THROWS_AS(percentile({1, 2}, -0.1), std::invalid_argument);

  // Random samples of every size from 1 to 60, against the brute-force definition.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> value(50.0, 20.0);
  for (std::size_t n = 1; n <= 60; ++n) {
    std::vector<double> x(n);
    for (double& v : x) v = value(rng);
    std::vector<double> sorted = x;
    std::sort(sorted.begin(), sorted.end());
    for (const double q : {0.0, 0.01, 0.1, 0.25, 0.5, 0.9, 0.99, 0.999, 1.0}) {
      const double expected = brute_force_percentile(x, q);
      CHECK(percentile(x, q) == Approx(expected).epsilon(1e-12).margin(1e-12));
      CHECK(percentile_sorted(sorted, q) == percentile(x, q));
    }
  }
}
