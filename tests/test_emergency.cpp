// Obstacles that appear late (docs/formulation.md §17, "Safe stop"; docs/reliability.md,
// "Defects"): a stop before them whenever braking at max_decel can make one, resolved to within
// a centimetre whatever the stage length; closures made by several obstacles together; and,
// where no stop and no pass exists, emergency braking at max_decel with an honest status. The
// motion is judged independently of the controller: the plant is driven in 20 sub-samples per
// sample and the body's signed distance to every obstacle (separating axes) is taken at each, and
// the braking bounds are the kinematics of constant deceleration, v^2 = v0^2 - 2 a d.
#include <pathmpc/sim.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

using namespace pathmpc;

namespace {

ReferencePath<double> emergency_road(double half_width) {
  MatrixX<double> wp(2, 2);
  wp << -1.0, 0.0, 30.0, 0.0;
  const VectorX<double> w = VectorX<double>::Constant(2, half_width);
  return ReferencePath<double>(wp, w, w);
}

ControllerSettings<double> emergency_settings(double cruise, double stage_length) {
  ControllerSettings<double> cs;
  cs.horizon = 35;
  cs.safety_margin = 0.01;
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = cruise;
  cs.longitudinal.stage_length = stage_length;
  return cs;
}

struct SurpriseRun {
  double min_clearance{std::numeric_limits<double>::infinity()};  // [m] body to the obstacles
  double impact_speed{-1};  // [m/s] the true speed at first contact, -1: none
  double max_abs_y{0};      // [m] largest |y| of a body corner
  double final_speed{0};
  std::vector<ControllerStatus> statuses;  // of the steps from the obstacles' appearance on
  std::vector<MotionStatus> motions;
  std::vector<double> accelerations;
};

// Cruises at v from x = 0 on the straight road; after 10 steps the obstacles appear, placed
// relative to the body's front (x offsets are added to the front's x); 400 steps in all.
SurpriseRun surprise(const ControllerSettings<double>& cs, double v,
                     std::vector<Obstacle<double>> obstacles, double half_width = 1.0) {
  const ReferencePath<double> road = emergency_road(half_width);
  const VehicleParameters<double> car;
  MpcController<double> c(car, road, cs);
  sim::PlantSettings<double> ps;
  ps.vehicle = car;
  sim::Plant<double> plant(ps);
  plant.reset(Pose2<double>{0.0, 0.0, 0.0}, 0.0, v);
  const double front = car.length - car.rear_overhang;
  const int substeps = 20;
  SurpriseRun run;
  for (int k = 0; k < 400; ++k) {
    if (k == 10) {
      for (Obstacle<double>& o : obstacles) o.x += plant.true_pose().x + front;
      c.set_obstacles(obstacles);
    }
    const StepResult<double>& r = c.step(plant.measured_pose(), plant.measured_speed());
    if (k >= 10) {
      run.statuses.push_back(r.status);
      run.motions.push_back(r.motion);
      run.accelerations.push_back(r.acceleration);
    }
    for (int j = 0; j < substeps; ++j) {
      plant.drive(r.steering, r.acceleration, cs.sample_time / substeps);
      const auto body =
          detail::vehicle_footprint(plant.true_pose(), car.length, car.width, car.rear_overhang);
      for (const auto& corner : detail::rectangle_corners(body))
        run.max_abs_y = std::max(run.max_abs_y, std::abs(corner.y()));
      if (k < 10) continue;
      for (const Obstacle<double>& o : obstacles) {
        const detail::OrientedRectangle<double> box{o.x, o.y, o.length, o.width, o.yaw};
        const double d = detail::rectangle_rectangle_signed_distance(body, box);
        if (d < 0 && run.impact_speed < 0) run.impact_speed = plant.speed();
        run.min_clearance = std::min(run.min_clearance, d);
      }
    }
  }
  run.final_speed = plant.speed();
  return run;
}

// A wall across the 2 m road whose face lies `gap` ahead of the body's front.
std::vector<Obstacle<double>> wall(double gap) { return {{gap + 0.15, 0.0, 0.3, 2.4, 0.0}}; }

int count(const std::vector<ControllerStatus>& v, ControllerStatus s) {
  return int(std::count(v.begin(), v.end(), s));
}

}  // namespace

TEST_CASE("emergency: a wall nearer than the braking distance is met at max_decel",
          "[emergency][longitudinal][closed_loop]") {
  // Three cases (1:10 car, max_decel 4 m/s^2): the old controller braked for two steps,
  // then crept into the wall with status optimal (0.33 m, 0.61 m and 9.6 m past its face).
  const double a = VehicleParameters<double>{}.max_decel;
  for (const auto& [v, gap] : {std::pair{1.0, 0.1}, std::pair{2.0, 0.45}, std::pair{3.0, 1.0}}) {
    CAPTURE(v, gap);
    const SurpriseRun run = surprise(emergency_settings(v, 0.0), v, wall(gap));
    // Braking at max_decel from the first step after the wall appeared: v^2/(2a) - gap past
    // its face, at sqrt(v^2 - 2 a gap).
    const double depth = v * v / (2 * a) - gap;
    CHECK(run.min_clearance == Approx(-depth).margin(0.003));
    CHECK(run.impact_speed <= std::sqrt(v * v - 2 * a * gap) + 0.05);
    CHECK(run.final_speed == 0.0);
    // Every step from the wall's appearance on says so, brakes fully and is usable.
    CHECK(count(run.statuses, ControllerStatus::emergency_braking) == int(run.statuses.size()));
    for (std::size_t k = 0; k < run.statuses.size(); ++k) {
      CHECK(usable(run.statuses[k]));
      CHECK(run.accelerations[k] == -a);
      CHECK(run.motions[k] != MotionStatus::driving);
    }
    CHECK(run.motions.front() == MotionStatus::stopping);
    CHECK(run.motions.back() == MotionStatus::stopped);
  }
}

TEST_CASE("emergency: the stop before a wall is resolved to within 1 cm at any stage length",
          "[emergency][longitudinal][closed_loop]") {
  // The old stop point lay a quarter stage before the wall and its energy reference pulled the
  // plan past it: with 0.5 m stages a wall 0.2 m ahead at 1 m/s was driven through, with 4.5 m
  // stages the vehicle crept into it. A stop needs 0.125 m at 1 m/s.
  for (const double stage : {0.0, 0.5, 2.0, 4.5}) {
    for (const double gap : {0.2, 0.3, 1.0, 3.0}) {
      CAPTURE(stage, gap);
      const ControllerSettings<double> cs = emergency_settings(1.0, stage);
      const SurpriseRun run = surprise(cs, 1.0, wall(gap));
      CHECK(run.min_clearance >= cs.safety_margin - 1e-3);
      CHECK(run.min_clearance <= cs.safety_margin + 0.01);
      CHECK(run.final_speed == 0.0);
      CHECK(count(run.statuses, ControllerStatus::emergency_braking) == 0);
      CHECK(run.motions.back() == MotionStatus::stopped);
      CHECK(count(run.statuses, ControllerStatus::optimal) > int(run.statuses.size()) * 9 / 10);
    }
  }
}

TEST_CASE("emergency: obstacles side by side that close the road together stop the vehicle",
          "[emergency][longitudinal][closed_loop]") {
  // Gaps narrower than the 0.2 m car (and two touching boxes, the one-piece wall of
  // examples/scenarios/longitudinal_blocked_road.json): the old controller chose a side per
  // obstacle, swerved to the road edge and left the road by 0.08 m.
  for (const double g : {0.0, 0.05, 0.1, 0.19}) {
    CAPTURE(g);
    const double c = 0.05;  // the gap's centre, a little left of the path
    const std::vector<Obstacle<double>> pair = {{2.15, c + g / 2 + 0.6, 0.3, 1.2, 0.0},
                                                {2.15, c - g / 2 - 0.6, 0.3, 1.2, 0.0}};
    const ControllerSettings<double> cs = emergency_settings(1.0, 0.0);
    const SurpriseRun run = surprise(cs, 1.0, pair);
    CHECK(run.min_clearance >= cs.safety_margin - 1e-3);
    CHECK(run.max_abs_y < 0.2);  // in lane: the body's corners are at +-0.1 m on the path
    CHECK(run.final_speed == 0.0);
    CHECK(count(run.statuses, ControllerStatus::emergency_braking) == 0);
    // The planner marks both as closing the road, which neither does alone.
    const ReferencePath<double> road = emergency_road(1.0);
    MpcController<double> ctl(VehicleParameters<double>{}, road, cs);
    ctl.set_obstacles(pair);
    CHECK(ctl.obstacle_intervals()[0].closes_road);
    CHECK(ctl.obstacle_intervals()[1].closes_road);
    ctl.set_obstacles({pair[0]});
    CHECK_FALSE(ctl.obstacle_intervals()[0].closes_road);
  }
}

TEST_CASE("emergency: closures are decided on the obstacles together, against brute force",
          "[emergency][obstacles]") {
  // Random boxes on a straight 2 m road: an obstacle closes the road exactly when the group of
  // obstacles chained to it by overlapping s-intervals leaves no e_y gap of the body's width
  // (plus the margins). The reference sweeps e_y on a 1 mm grid over the union of the group's
  // inflated extents, with the groups found by a union-find of its own.
  auto g = pathmpc_test::rng(27);
  const ReferencePath<double> road = emergency_road(1.0);
  CorridorSettings<double> cs;
  const double margin = 0.01, width = 0.2;
  const CorridorInflation<double> inflation{margin, 0.0, width};
  int closed = 0, open = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Obstacle<double>> obs;
    const int n = 1 + int(pathmpc_test::uniform(g, 0, 4));
    for (int i = 0; i < n; ++i)
      obs.push_back({pathmpc_test::uniform(g, 3, 5), pathmpc_test::uniform(g, -1, 1),
                     pathmpc_test::uniform(g, 0.1, 0.6), pathmpc_test::uniform(g, 0.2, 1.2), 0});
    CorridorPlanner<double> planner(road, cs, inflation, 8);
    planner.set_obstacles(obs);
    const auto& iv = planner.intervals();
    std::vector<int> parent(obs.size());
    for (std::size_t i = 0; i < obs.size(); ++i) parent[i] = int(i);
    auto root = [&](int i) {
      while (parent[std::size_t(i)] != i) i = parent[std::size_t(i)];
      return i;
    };
    for (std::size_t i = 0; i < obs.size(); ++i)
      for (std::size_t j = 0; j < obs.size(); ++j)
        if (iv[i].relevant && iv[j].relevant && iv[i].s_min <= iv[j].s_max &&
            iv[j].s_min <= iv[i].s_max)
          parent[std::size_t(root(int(i)))] = root(int(j));
    for (std::size_t i = 0; i < obs.size(); ++i) {
      if (!iv[i].relevant) continue;
      // The widest free run of 1 mm cells across [-1, 1] not covered by a member.
      double widest = 0, run = 0;
      for (double y = -1.0 + 0.0005; y < 1.0; y += 0.001) {
        bool covered = false;
        for (std::size_t j = 0; j < obs.size(); ++j)
          covered = covered || (iv[j].relevant && root(int(j)) == root(int(i)) &&
                                y > iv[j].ey_min && y < iv[j].ey_max);
        run = covered ? 0 : run + 0.001;
        widest = std::max(widest, run);
      }
      if (std::abs(widest - width) < 0.003) continue;  // too close to call on the grid
      CHECK(iv[i].closes_road == (widest < width));
      (iv[i].closes_road ? closed : open)++;
    }
  }
  CHECK(closed > 20);
  CHECK(open > 50);
}

TEST_CASE("emergency: a late obstacle in the lane: a stop where one exists, else max_decel",
          "[emergency][longitudinal][closed_loop]") {
  const double a = VehicleParameters<double>{}.max_decel;
  // A 0.3 m box in the lane at 1 m/s, 0.2 m and 0.6 m ahead (a stop needs 0.125 m; no swerve
  // fits): the plan that drives into it is not taken, the vehicle stops before it.
  for (const double gap : {0.2, 0.6}) {
    CAPTURE(gap);
    const ControllerSettings<double> cs = emergency_settings(1.0, 0.0);
    const SurpriseRun run = surprise(cs, 1.0, {{gap + 0.15, 0.0, 0.3, 0.3, 0.0}});
    CHECK(run.min_clearance > 0);
    CHECK(run.final_speed == 0.0);
    CHECK(count(run.statuses, ControllerStatus::emergency_braking) == 0);
    CHECK(run.max_abs_y < 1.0);
  }
  // At 3 m/s 0.5 m ahead neither a stop (1.125 m) nor a pass exists: it brakes at max_decel
  // from the first step and says so.
  const ControllerSettings<double> cs = emergency_settings(3.0, 0.0);
  const SurpriseRun run = surprise(cs, 3.0, {{0.5 + 0.15, 0.1, 0.3, 0.3, 0.0}});
  CHECK(run.statuses.front() == ControllerStatus::emergency_braking);
  CHECK(run.accelerations.front() == -a);
  if (run.impact_speed >= 0) CHECK(run.impact_speed <= std::sqrt(9 - 2 * a * 0.5) + 0.05);
  CHECK(run.max_abs_y < 1.0);
}
