// Longitudinal control (docs/formulation.md §17): the acceleration as a second input of the QP,
// the speed profile, safe stops, standstill, and laps at the lateral-acceleration limit. The
// closed loops drive sim::Plant through sim::run_closed_loop and are judged by compute_metrics;
// the lap times are compared with a point-mass bound computed here, independently of the
// controller. The laps carry the hidden tag [.lap] and run as their own ctest (label "lap",
// skipped by the sanitizer preset for their length).
#include <pathmpc/path_csv.hpp>
#include <pathmpc/sim.hpp>

#include "controller_fixture.hpp"
#include "lap_bound.hpp"
#include "test_helpers.hpp"

#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace pathmpc;

namespace {

using LongitudinalLog = sim::SimulationLog<double>;

ReferencePath<double> straight_road(double length, double half_width) {
  MatrixX<double> wp(2, 2);
  wp << -1.0, 0.0, length, 0.0;
  const VectorX<double> w = VectorX<double>::Constant(2, half_width);
  return ReferencePath<double>(wp, w, w);
}

ControllerSettings<double> longitudinal_settings(double cruise) {
  ControllerSettings<double> cs;
  cs.horizon = 35;
  cs.safety_margin = 0.01;
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = cruise;
  return cs;
}

struct LongitudinalRun {
  LongitudinalLog log;
  sim::Metrics<double> metrics;
};

// One closed loop from `start` at speed v0 (the plant's), metrics with the body.
LongitudinalRun drive(MpcController<double>& c, const std::vector<Obstacle<double>>& obstacles,
                      const Pose2<double>& start, double v0, sim::SimulationSettings<double> ss,
                      const char* label) {
  sim::PlantSettings<double> ps;
  ps.vehicle = c.vehicle();
  sim::Plant<double> plant(ps);
  plant.reset(start, 0.0, v0);
  c.reset(0.0);
  c.set_obstacles(obstacles);
  const std::vector<ObstacleInterval<double>> intervals = c.obstacle_intervals();  // before any
                                                                                   // change
  LongitudinalRun r;
  r.log = sim::run_closed_loop(c, plant, c.path(), ss);
  const double ds = c.settings().stage_length();
  r.metrics = sim::compute_metrics(r.log, c.path(), obstacles, intervals, c.vehicle(),
                                   c.settings().horizon, ds);
  std::ostringstream os;
  r.metrics.write_json(os);
  std::printf("[longitudinal] %s: %s\n", label, os.str().c_str());
  return r;
}

}  // namespace

TEST_CASE("longitudinal: the energy state and the acceleration extend the stage models",
          "[longitudinal][model]") {
  const SpatialBicycle<double> model(0.32, 0.05);
  VectorX<double> kappa(3);
  kappa << 0.0, 0.4, -0.3;
  LinearModelSequence<double> lateral(3, 3, 1), full(3, 4, 2);
  linearise_fixed(model, kappa, 0.04, 0.8, Discretisation::exact, lateral);
  append_energy_state(lateral, 0.04, full);
  for (std::size_t k = 0; k < 3; ++k) {
    // The lateral blocks unchanged, E integrates the acceleration over ds, nothing couples.
    CHECK(full.A[k].topLeftCorner(3, 3) == lateral.A[k]);
    CHECK(full.B[k].topLeftCorner(3, 1) == lateral.B[k]);
    CHECK(full.c[k].head(3) == lateral.c[k]);
    CHECK(full.A[k](3, 3) == 1.0);
    CHECK(full.A[k].row(3).head(3).isZero());
    CHECK(full.A[k].col(3).head(3).isZero());
    CHECK(full.B[k](3, 1) == 0.04);
    CHECK(full.B[k](3, 0) == 0.0);
    CHECK(full.B[k].col(1).head(3).isZero());
    CHECK(full.c[k](3) == 0.0);
  }
}

TEST_CASE("longitudinal: the QP's speed, acceleration and lateral rows equal their definitions",
          "[longitudinal][condense]") {
  // Random stage data, random increments: each longitudinal row of A z plus the free part of
  // its bound must equal the row's definition evaluated on the predicted states (the condenser's
  // forward recursion, independent of A).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const Index n = 6;
  for (const Index nx : {Index(2), Index(3)}) {
    const SpatialBicycle<double> model(0.32, nx == 3 ? 0.06 : 0.0);
    VectorX<double> kappa(n);
    for (Index k = 0; k < n; ++k) kappa(k) = 0.5 * u(rng);
    LinearModelSequence<double> lateral(n, nx, 1), full(n, nx + 1, 2);
    linearise_fixed(model, kappa, 0.05, 1.0, Discretisation::euler, lateral);
    append_energy_state(lateral, 0.05, full);
    Condenser<double> cond(n, 2, nx + 1, 2);
    StageData<double> data(n, 2);
    for (Index k = 0; k < n; ++k) {
      data.lat_upper_gain_energy(k) = u(rng);
      data.lat_lower_gain_energy(k) = u(rng);
      data.lat_gain_wheel(k) = 2 + u(rng);
      data.lat_upper_constant(k) = u(rng);
      data.lat_lower_constant(k) = u(rng);
      data.energy_max(k) = 1 + u(rng);
      data.energy_accel_gain(k) = k == 3 ? 0.02 : 0.0;
    }
    data.max_lat_accel = 3;
    QpProblem<double> qp(cond.num_variables(), cond.num_constraints());
    Condenser<double>::AugmentedVector xa0(nx + 3);
    for (Index i = 0; i < xa0.size(); ++i) xa0(i) = 0.1 * u(rng);
    xa0(nx) = 0.3;  // E >= 0
    cond.condense(full, xa0, data, CostWeights<double>{}, qp);
    VectorX<double> z = VectorX<double>::Zero(cond.num_variables());
    for (Index i = 0; i < 2 * n; ++i) z(i) = 0.1 * u(rng);
    MatrixX<double> states(nx + 3, n);
    cond.predict(z, states);
    const VectorX<double> az = qp.A * z;
    const OcpLayout& L = cond.layout();
    const Index e = nx, steer = nx + 1, accel = nx + 2, wheel = nx == 3 ? 2 : steer;
    for (Index k = 0; k < n; ++k) {
      using G = LongitudinalGroup;
      // rows: value - (bound - free part) = the row's value at z minus its value at z = 0;
      // check through the upper bound: ubA = limit - free, so az + (limit - ubA) = value.
      const double a_row = az(L.longitudinal_row(G::accel, k)) +
                           (data.max_accel - qp.ubA(L.longitudinal_row(G::accel, k)));
      CHECK(a_row == Approx(states(accel, k)).margin(1e-12));
      const double s_row = az(L.longitudinal_row(G::speed, k)) +
                           (data.energy_max(k) - qp.ubA(L.longitudinal_row(G::speed, k)));
      CHECK(s_row ==
            Approx(states(e, k) - data.energy_accel_gain(k) * states(accel, k)).margin(1e-12));
      const double w = data.lat_gain_wheel(k) * states(wheel, k);
      const double l_upper = az(L.longitudinal_row(G::lat_upper, k)) +
                             (data.max_lat_accel - qp.ubA(L.longitudinal_row(G::lat_upper, k)));
      CHECK(l_upper ==
            Approx(data.lat_upper_constant(k) + data.lat_upper_gain_energy(k) * states(e, k) + w)
                .margin(1e-12));
      const double l_lower = az(L.longitudinal_row(G::lat_lower, k)) +
                             (-data.max_lat_accel - qp.lbA(L.longitudinal_row(G::lat_lower, k)));
      CHECK(l_lower ==
            Approx(data.lat_lower_constant(k) + data.lat_lower_gain_energy(k) * states(e, k) + w)
                .margin(1e-12));
      // The slacks relax the soft rows outwards only: eps_speed lowers the speed row, eps_lat
      // pulls the two lateral rows towards each other's side; the acceleration row has none.
      CHECK(qp.A(L.longitudinal_row(G::speed, k), L.speed_slack()) == -1.0);
      CHECK(qp.A(L.longitudinal_row(G::lat_upper, k), L.lat_slack()) == -1.0);
      CHECK(qp.A(L.longitudinal_row(G::lat_lower, k), L.lat_slack()) == 1.0);
      for (Index e2 = L.steer_slack(); e2 < L.num_variables(); ++e2)
        CHECK(qp.A(L.longitudinal_row(G::accel, k), e2) == 0.0);
      // E integrates the acceleration: E_k+1 = E_k + ds a_k.
      const double e_prev = k == 0 ? xa0(e) : states(e, k - 1);
      CHECK(states(e, k) == Approx(e_prev + 0.05 * states(accel, k)).margin(1e-12));
    }
  }
}

TEST_CASE("longitudinal: step() works at standstill and rejects a negative speed",
          "[longitudinal][controller]") {
  const ReferencePath<double> path = straight_road(10, 1);
  MpcController<double> c(VehicleParameters<double>{}, path, longitudinal_settings(1.0));
  const StepResult<double>& r = c.step(Pose2<double>{0, 0, 0}, 0.0);
  CHECK(usable(r.status));
  CHECK(r.motion == MotionStatus::driving);
  CHECK(r.acceleration > 0);  // it starts from rest
  CHECK(r.acceleration <= c.vehicle().max_accel);
  CHECK(c.step(Pose2<double>{0, 0, 0}, -0.1).status == ControllerStatus::invalid_input);
  // Without a usable plan the vehicle brakes.
  CHECK(c.result().acceleration == -c.vehicle().max_decel);
  // Without longitudinal control standstill is still refused (ds = v Ts).
  MpcController<double> lateral(VehicleParameters<double>{}, path, ControllerSettings<double>{});
  CHECK(lateral.step(Pose2<double>{0, 0, 0}, 0.0).status == ControllerStatus::invalid_input);
  CHECK(lateral.result().motion == MotionStatus::constant_speed);
}

TEST_CASE(
    "longitudinal: a road blocked across its width ends in a safe stop, and the vehicle "
    "drives on when it is cleared",
    "[longitudinal][closed_loop]") {
  const ReferencePath<double> path = straight_road(12, 1);
  const ControllerSettings<double> cs = longitudinal_settings(1.0);
  MpcController<double> c(VehicleParameters<double>{}, path, cs);
  // 2.4 m wide across a 2 m road: no side passes.
  const std::vector<Obstacle<double>> wall = {{5.0, 0.0, 0.3, 2.4, 0.0}};
  sim::SimulationSettings<double> ss;
  ss.distance = 9;
  ss.max_time = 40;
  SECTION("it stops, and stays stopped") {
    const LongitudinalRun r = drive(c, wall, Pose2<double>{0, 0, 0}, 1.0, ss, "blocked road");
    CHECK(r.metrics.outcome == "stopped");
    CHECK(r.metrics.collisions == 0);
    REQUIRE(r.metrics.stop_clearance_m);
    CHECK(*r.metrics.stop_clearance_m >= cs.safety_margin);
    CHECK(*r.metrics.stop_clearance_m < cs.safety_margin + 0.1);  // it does not stop far away
    CHECK(r.metrics.max_abs_e_y_m < 0.01);                        // no swerve at the wall
    bool stopping = false;
    for (const auto& row : r.log.rows) stopping = stopping || row.motion == "stopping";
    CHECK(stopping);
    CHECK(r.log.rows.back().motion == "stopped");
    CHECK(r.log.rows.back().speed <= cs.longitudinal.standstill_speed);
  }
  SECTION("cleared after it stopped, it completes the run") {
    ss.stop_time = 0;  // wait for the road to open
    bool cleared = false;
    double stopped_since = -1;
    ss.progress = [&](const sim::SimulationRow<double>& row) {
      if (row.motion == "stopped" && stopped_since < 0) stopped_since = row.t;
      if (!cleared && stopped_since >= 0 && row.t > stopped_since + 3) {
        c.set_obstacles({});
        cleared = true;
      }
    };
    double cleared_at_s = 0;
    const auto stop_watch = ss.progress;
    ss.progress = [&](const sim::SimulationRow<double>& row) {
      const bool before = cleared;
      stop_watch(row);
      if (cleared && !before) cleared_at_s = row.s;
    };
    const LongitudinalRun r = drive(c, wall, Pose2<double>{0, 0, 0}, 1.0, ss, "cleared road");
    CHECK(cleared);
    // Stopped before the wall (its near face at s = 5.85 with the path starting at x = -1; the
    // body's front is 0.385 m ahead of the rear axle) until it was removed, then on to the end.
    CHECK(cleared_at_s + 0.385 < 5.85 - cs.safety_margin);
    const sim::Metrics<double> m =
        sim::compute_metrics(r.log, path, {}, {}, c.vehicle(), cs.horizon, cs.stage_length());
    CHECK(m.outcome == "completed");
    CHECK(m.min_speed_m_s <= cs.longitudinal.standstill_speed);
  }
}

TEST_CASE("longitudinal: a wall across a curve stops the body at the safety margin",
          "[longitudinal][closed_loop]") {
  // An arc of radius 3 m turning left, the road +/-0.6 m; a wall 0.3 m deep across it (1.6 m
  // wide, past both edges), aligned with the path at its centre. Its straight rear face's inner
  // end lies about 5.5 cm nearer in arc length than its part ahead of the car: a stop from the
  // whole face's nearest point would stop that much short. The clearance is the exact distance
  // between the body's and the wall's rectangles at the end (compute_metrics).
  const double R = 3.0;
  const int n = 120;
  MatrixX<double> wp(n, 2);
  for (int i = 0; i < n; ++i) {
    const double a = -pi<double>() / 2 + 1.2 * pi<double>() * i / (n - 1);
    wp.row(i) << R * std::cos(a), R + R * std::sin(a);
  }
  const VectorX<double> w = VectorX<double>::Constant(n, 0.6);
  const ReferencePath<double> path(wp, w, w);
  const ControllerSettings<double> cs = longitudinal_settings(1.0);
  MpcController<double> c(VehicleParameters<double>{}, path, cs);
  const double face_s = 5.0;
  const Pose2<double> centre = frenet_to_pose(path, FrenetState<double>{face_s + 0.15, 0, 0});
  const std::vector<Obstacle<double>> wall = {{centre.x, centre.y, 0.3, 1.6, centre.yaw}};
  c.set_obstacles(wall);
  REQUIRE(c.obstacle_intervals()[0].closes_road);
  REQUIRE(face_s - c.obstacle_intervals()[0].s_min > 0.05);  // the inflated face's inner end
  sim::SimulationSettings<double> ss;
  ss.distance = 7;
  ss.max_time = 20;
  const LongitudinalRun r = drive(c, wall, frenet_to_pose(path, FrenetState<double>{0.5, 0, 0}),
                                  1.0, ss, "wall across a curve");
  CHECK(r.metrics.outcome == "stopped");
  CHECK(r.metrics.collisions == 0);
  REQUIRE(r.metrics.stop_clearance_m);
  CHECK(*r.metrics.stop_clearance_m >= cs.safety_margin);
  CHECK(std::abs(*r.metrics.stop_clearance_m - cs.safety_margin) <= 0.02);
}

TEST_CASE("longitudinal: from rest to 1 m/s through the thesis obstacles",
          "[longitudinal][closed_loop]") {
  const ReferencePath<double> path = straight_road(10, 1);
  ControllerSettings<double> cs = longitudinal_settings(1.0);
  MpcController<double> c(VehicleParameters<double>{}, path, cs);
  sim::SimulationSettings<double> ss;
  ss.distance = 7;
  ss.max_time = 30;
  const LongitudinalRun r = drive(c, pathmpc_test::thesis_obstacles<double>(),
                                  Pose2<double>{0, 0, 0}, 0.0, ss, "from rest");
  CHECK(r.metrics.outcome == "completed");
  CHECK(r.metrics.collisions == 0);
  CHECK_FALSE(r.metrics.road_departure);
  CHECK(r.metrics.min_speed_m_s == 0.0);
  CHECK(r.metrics.max_speed_m_s == Approx(1.0).margin(0.02));
  // The acceleration command stays within its limits on every step.
  for (const auto& row : r.log.rows) {
    CHECK(row.accel_command <= c.vehicle().max_accel);
    CHECK(row.accel_command >= -c.vehicle().max_decel);
  }
}

namespace {

struct LapCase {
  const char* track;
  double scale;
  VehicleParameters<double> vehicle;
  double cruise;
  double margin;
};

// Two cars: a full-size one (wheelbase 2.7 m, width 1.8 m) at 20 m/s and the 1:10 car
// (the library's default vehicle) at 3 m/s on the track scaled by 0.1; both with a lateral limit
// of 4 m/s^2, accelerating at up to 2 and braking at up to 5 m/s^2.
std::vector<LapCase> lap_cases() {
  VehicleParameters<double> full;
  full.wheelbase = 2.7;
  full.width = 1.8;
  full.length = 4.5;
  full.rear_overhang = 0.9;
  VehicleParameters<double> small;  // the 1:10 car
  std::vector<LapCase> cases;
  for (const char* track : {"Monza", "Spielberg"}) {
    cases.push_back({track, 1.0, full, 20.0, 0.2});
    cases.push_back({track, 0.1, small, 3.0, 0.02});
  }
  for (LapCase& c : cases) {
    c.vehicle.max_lat_accel = 4;
    c.vehicle.max_accel = 2;
    c.vehicle.max_decel = 5;
  }
  return cases;
}

// Parked cars on the track, half on its left, half on its right, beside the centre line so that
// the vehicle must swerve past them: every `spacing` metres, the car's inner edge `reach` from
// the centre line.
std::vector<Obstacle<double>> parked_cars(const ReferencePath<double>& path, const LapCase& lc) {
  std::vector<Obstacle<double>> out;
  const double length = lc.vehicle.length, width = lc.vehicle.width;
  const double spacing = 600 * lc.scale, reach = 0.3 * width;
  int i = 0;
  for (double s = 300 * lc.scale; s < path.length() - 200 * lc.scale; s += spacing, ++i) {
    const auto p = path.evaluate(s);
    const double side = i % 2 == 0 ? 1.0 : -1.0;
    const double offset = side * (reach + width / 2);
    out.push_back({p.x - offset * std::sin(p.heading), p.y + offset * std::cos(p.heading), length,
                   width, p.heading});
  }
  return out;
}

void run_lap(const LapCase& lc, bool with_cars) {
  const ReferencePath<double> path = load_path_csv<double>(
      std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/" + lc.track + ".csv", true, lc.scale);
  ControllerSettings<double> cs;
  cs.horizon = 40;
  cs.safety_margin = lc.margin;
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = lc.cruise;
  cs.projection.max_distance = 10 * lc.scale * 10;  // across the widest track
  cs.projection.search_window = 4 * lc.cruise * cs.sample_time;
  cs.max_obstacles = 64;
  MpcController<double> c(lc.vehicle, path, cs);
  const auto p0 = path.evaluate(0);
  sim::SimulationSettings<double> ss;
  ss.max_time = 4 * path.length() / lc.cruise + 60;
  const std::vector<Obstacle<double>> cars =
      with_cars ? parked_cars(path, lc) : std::vector<Obstacle<double>>{};
  const std::string label = std::string(lc.track) + " x" + std::to_string(lc.scale) +
                            (with_cars ? " with parked cars" : "");
  const LongitudinalRun r =
      drive(c, cars, Pose2<double>{p0.x, p0.y, p0.heading}, 0.0, ss, label.c_str());
  const double bound = pathmpc_test::point_mass_lap_time(path, lc.cruise, 4, 2, 5, 0.0);
  std::printf("[longitudinal] %s: lap %.2f s, point-mass bound %.2f s, ratio %.3f\n", label.c_str(),
              double(r.metrics.time_s), bound, double(r.metrics.time_s) / bound);
  INFO(label);
  CHECK(r.metrics.outcome == "completed");
  CHECK(r.metrics.collisions == 0);
  CHECK_FALSE(r.metrics.road_departure);
  CHECK(r.metrics.peak_lat_accel_m_s2 <= 1.05 * 4);
  CHECK(r.metrics.time_s >= bound);  // a sanity check of the bound: nothing beats it
  if (!with_cars) CHECK(r.metrics.time_s <= 1.1 * bound);
}

}  // namespace

TEST_CASE("longitudinal: laps of Monza and Spielberg at the lateral-acceleration limit",
          "[.lap][longitudinal][closed_loop]") {
  for (const LapCase& lc : lap_cases()) run_lap(lc, false);
}

TEST_CASE("longitudinal: the same laps past parked cars", "[.lap][longitudinal][closed_loop]") {
  for (const LapCase& lc : lap_cases()) run_lap(lc, true);
}

TEMPLATE_TEST_CASE("longitudinal: float and double stop before the same wall",
                   "[longitudinal][closed_loop]", float, double) {
  using S = TestType;
  MatrixX<S> wp(2, 2);
  wp << S(-1), S(0), S(12), S(0);
  const VectorX<S> w = VectorX<S>::Constant(2, S(1));
  const ReferencePath<S> path(wp, w, w);
  ControllerSettings<S> cs;
  cs.safety_margin = S(0.01);
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = S(1);
  MpcController<S> c(VehicleParameters<S>{}, path, cs);
  c.set_obstacles({Obstacle<S>{S(5), S(0), S(0.3), S(2.4), S(0)}});
  sim::PlantSettings<S> ps;
  sim::Plant<S> plant(ps);
  plant.reset(Pose2<S>{S(0), S(0), S(0)}, S(0), S(1));
  sim::SimulationSettings<S> ss;
  ss.distance = S(9);
  ss.max_time = S(30);
  const sim::SimulationLog<S> log = sim::run_closed_loop(c, plant, c.path(), ss);
  CHECK(log.stopped);
  // The body's front stops between the margin and a stage and a half beyond it.
  const S front = plant.true_pose().x + c.vehicle().length - c.vehicle().rear_overhang;
  CHECK(front <= S(4.85) - cs.safety_margin);
  CHECK(front >= S(4.85) - cs.safety_margin - S(1.5) * cs.stage_length());
}

TEST_CASE("longitudinal: a swerve that would exceed the lateral limit at speed brakes",
          "[longitudinal][closed_loop]") {
  // A full-size car at 20 m/s, a parked car 0.5 m left of the lane's centre 150 m ahead and a
  // horizon of 12 m: swerving past it at 20 m/s takes ~38 m/s^2 (measured with longitudinal
  // control off); with it the plan brakes and the lateral limit of 4 m/s^2 holds.
  const ReferencePath<double> path = straight_road(300, 5);
  VehicleParameters<double> car;
  car.wheelbase = 2.7;
  car.width = 1.8;
  car.length = 4.5;
  car.rear_overhang = 0.9;
  car.max_accel = 2;
  car.max_decel = 5;
  car.max_lat_accel = 4;
  const std::vector<Obstacle<double>> parked = {{150.0, 0.5, 4.5, 1.8, 0.0}};
  sim::SimulationSettings<double> ss;
  ss.distance = 200;
  ss.max_time = 60;
  ss.speed = 20;
  for (const bool lon : {false, true}) {
    ControllerSettings<double> cs;
    cs.horizon = 12;
    cs.safety_margin = 0.2;
    cs.corridor.preview_distance = 0;
    cs.projection.max_distance = 10;
    cs.projection.search_window = 4;
    cs.longitudinal.enabled = lon;
    cs.longitudinal.cruise_speed = 20;
    MpcController<double> c(car, path, cs);
    const LongitudinalRun r = drive(c, parked, Pose2<double>{0, 0, 0}, 20.0, ss,
                                    lon ? "swerve, longitudinal" : "swerve, lateral only");
    CHECK(r.metrics.outcome == "completed");
    CHECK(r.metrics.collisions == 0);
    if (lon) {
      CHECK(r.metrics.peak_lat_accel_m_s2 <= 1.05 * 4);
      CHECK(r.metrics.min_speed_m_s < 19.0);  // it braked for the swerve
      REQUIRE(r.metrics.min_clearance_m);
      CHECK(*r.metrics.min_clearance_m >= 0.5 * cs.safety_margin);
    } else {
      CHECK(r.metrics.peak_lat_accel_m_s2 > 5 * 4);  // what braking avoids
    }
  }
}

TEST_CASE("longitudinal: review regressions (jerk limit, moved closures, closed paths, rest)",
          "[longitudinal][controller]") {
  const ReferencePath<double> road = straight_road(12, 1);
  SECTION("an acceleration increment below max_decel is refused") {
    ControllerSettings<double> cs = longitudinal_settings(1.0);
    cs.longitudinal.max_accel_increment = 1;  // < max_decel 4: braking at rest would be stuck
    CHECK_THROWS_AS(MpcController<double>(VehicleParameters<double>{}, road, cs),
                    std::invalid_argument);
    cs.longitudinal.max_accel_increment = 4;
    MpcController<double> c(VehicleParameters<double>{}, road, cs);
    c.step(Pose2<double>{0, 0, 0}, -1.0);  // invalid_input: brakes at max_decel
    for (int i = 0; i < 5; ++i) CHECK(usable(c.step(Pose2<double>{0, 0, 0}, 0.0).status));
  }
  SECTION("a closure made by two obstacles that moves away releases the stop point") {
    // Two 1.2 m wide obstacles side by side close the 2 m road together (neither alone does).
    auto pair = [](double x) {
      return std::vector<Obstacle<double>>{{x, 0.45, 0.3, 1.2, 0.0}, {x, -0.45, 0.3, 1.2, 0.0}};
    };
    MpcController<double> c(VehicleParameters<double>{}, road, longitudinal_settings(1.0));
    sim::SimulationSettings<double> ss;
    ss.distance = 10;
    ss.max_time = 12;
    ss.stop_time = 0;
    bool moved = false;
    double first_stop = -1;
    ss.progress = [&](const sim::SimulationRow<double>& row) {
      if (!moved && row.motion == "stopped") {
        first_stop = row.x;
        c.set_obstacles(pair(6.0));
        moved = true;
      }
    };
    const LongitudinalRun r = drive(c, pair(5.0), Pose2<double>{0, 0, 0}, 1.0, ss, "moved pair");
    REQUIRE(moved);
    CHECK(first_stop + 0.385 < 5.0 - 0.15);
    // It drove on towards the new position and stopped before it.
    CHECK(r.log.rows.back().x > first_stop + 0.5);
    CHECK(r.log.rows.back().x + 0.385 < 6.0 - 0.15);
  }
  SECTION("a blockage more than half a lap ahead on a closed path is far, not behind") {
    // A circle of radius 8 m (50.3 m lap), cruise 10 m/s: the horizon and the braking distance
    // reach 33 m; an obstacle across the road 27 m ahead must not stop the vehicle now.
    const Index m = 64;
    MatrixX<double> wp(m, 2);
    for (Index i = 0; i < m; ++i) {
      const double a = 2 * pi<double>() * double(i) / double(m);
      wp(i, 0) = 8 * std::cos(a);
      wp(i, 1) = 8 * std::sin(a);
    }
    const VectorX<double> w = VectorX<double>::Constant(m, 1.0);
    const ReferencePath<double> circle(wp, w, w, true);
    ControllerSettings<double> cs = longitudinal_settings(10.0);
    cs.horizon = 40;
    cs.projection.max_distance = 3;
    MpcController<double> c(VehicleParameters<double>{}, circle, cs);
    const auto p = circle.evaluate(27.0);
    c.set_obstacles({{p.x, p.y, 0.3, 2.4, p.heading}});
    const auto p0 = circle.evaluate(0.0);
    const StepResult<double>& r = c.step(Pose2<double>{p0.x, p0.y, p0.heading}, 10.0);
    CHECK(usable(r.status));
    CHECK(r.speed_limit(0) > 9.0);  // the stop is 27 m away: braking at 4 m/s^2 starts later
    CHECK(r.acceleration > -1.0);
  }
  SECTION("at rest far before a closed road the motion is stopping, not stopped") {
    MpcController<double> c(VehicleParameters<double>{}, road, longitudinal_settings(1.0));
    c.set_obstacles({{4.0, 0.0, 0.3, 2.4, 0.0}});
    const StepResult<double>& r = c.step(Pose2<double>{3.0, 0, 0}, 0.0);
    CHECK(r.motion == MotionStatus::stopping);
    CHECK(r.acceleration > 0);  // it drives up to the stop point
  }
}

TEST_CASE("longitudinal: a per-waypoint speed limit on the path holds from its waypoint on",
          "[longitudinal][closed_loop][path]") {
  // Waypoints every 2 m along x; 0.5 m/s from x = 3 to x = 7, 1 m/s elsewhere.
  MatrixX<double> wp(7, 2);
  for (Index i = 0; i < 7; ++i) wp.row(i) << -1.0 + 2.0 * double(i), 0.0;
  const VectorX<double> w = VectorX<double>::Constant(7, 1.0);
  ReferencePath<double> path(wp, w, w);
  VectorX<double> limits(7);
  limits << 1.0, 1.0, 0.5, 0.5, infinity<double>(), 1.0, 1.0;
  path.set_speed_limits(limits);
  // The path itself: the limit of the waypoint that starts the piece.
  CHECK(path.speed_limit(path.waypoint_s(2) + 0.01) == 0.5);
  CHECK(path.speed_limit(path.waypoint_s(2) - 0.01) == 1.0);
  CHECK(std::isinf(path.speed_limit(path.waypoint_s(4) + 0.5)));
  CHECK(path.speed_limit(-5.0) == 1.0);
  CHECK(path.speed_limit(path.length() + 5.0) == 1.0);
  CHECK_THROWS_AS(path.set_speed_limits(VectorX<double>::Ones(3)), InvalidPathError);
  VectorX<double> bad = limits;
  bad(1) = 0.0;
  CHECK_THROWS_AS(path.set_speed_limits(bad), InvalidPathError);
  // The closed loop keeps below it there (braking before x = 3) and accelerates after x = 7.
  MpcController<double> c(VehicleParameters<double>{}, path, longitudinal_settings(1.0));
  sim::SimulationSettings<double> ss;
  ss.distance = 10;
  ss.max_time = 30;
  const LongitudinalRun r = drive(c, {}, Pose2<double>{-1, 0, 0}, 1.0, ss, "speed limit");
  CHECK(r.metrics.outcome == "completed");
  double fastest_limited = 0, fastest_after = 0;
  for (const auto& row : r.log.rows) {
    if (row.x >= 3.0 && row.x < 7.0) fastest_limited = std::max(fastest_limited, row.speed);
    if (row.x > 8.0) fastest_after = std::max(fastest_after, row.speed);
  }
  CHECK(fastest_limited <= 0.5 + 1e-3);
  CHECK(fastest_after > 0.95);
}

TEST_CASE("longitudinal: which obstacles close the road, and how far ahead they start",
          "[longitudinal][obstacles]") {
  // A 2 m road (+/-1 m), the corridor of the body: obstacles grow by the margin 0.01 m and need
  // a gap of the car's width 0.2 m on one side.
  const ReferencePath<double> road = straight_road(12, 1);
  CorridorSettings<double> cs;
  CorridorPlanner<double> planner(road, cs, CorridorInflation<double>{0.01, 0.0, 0.2}, 8);
  planner.set_obstacles({{5.0, 0.0, 0.3, 2.4, 0.0},    // across the road
                         {3.0, 0.0, 0.3, 1.4, 0.0},    // 0.29 m free on each side: passable
                         {4.0, 0.35, 0.3, 1.4, 0.0},   // 0.64 m free on the right: passable
                         {7.0, 0.0, 0.3, 1.7, 0.0}});  // 0.14 m on each side: closed
  const auto& iv = planner.intervals();
  CHECK(iv[0].closes_road);
  CHECK_FALSE(iv[1].closes_road);
  CHECK_FALSE(iv[2].closes_road);
  CHECK(iv[3].closes_road);
  // The wall's inflated near face is at x = 5 - 0.15 - 0.01, s = x + 1 (the path starts at -1).
  CHECK(planner.distance_to_blockage(1.0, 10.0) == Approx(5.84 - 1.0).margin(1e-6));
  // Past the wall, the next closed one (at x = 7) is the nearest.
  CHECK(planner.distance_to_blockage(6.5, 10.0) == Approx(7.84 - 6.5).margin(1e-6));
  CHECK(std::isinf(planner.distance_to_blockage(1.0, 4.0)));  // beyond the reach
  CHECK(planner.distance_to_blockage(5.9, 1.0) == 0.0);       // inside the wall's interval
  // From the body's front edge (0.385 m ahead of the rear axle, +-0.1 m): the free distance.
  const FrontEdge<double> front{0.385, -0.1, 0.385, 0.1, 0.01};
  CHECK(planner.gap_to_blockage(1.0, 10.0, front) == Approx(5.84 - 1.0 - 0.385).margin(1e-6));
  // A front edge tilted (the left corner 2 cm ahead): the left corner meets the wall first.
  const FrontEdge<double> tilted{0.385, -0.1, 0.405, 0.1, 0.01};
  CHECK(planner.gap_to_blockage(1.0, 10.0, tilted) == Approx(5.84 - 1.0 - 0.405).margin(1e-6));
}
