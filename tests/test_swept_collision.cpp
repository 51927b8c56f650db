// The body's collisions and road margin measured over the whole motion, not only at the logged
// samples: compute_metrics() on closed-loop runs against a brute force, an
// independent replay of the plant's motion at many poses per sample.
#include <pathmpc/controller.hpp>
#include <pathmpc/detail/geometry.hpp>
#include <pathmpc/sim/closed_loop.hpp>
#include <pathmpc/sim/metrics.hpp>
#include <pathmpc/sim/plant.hpp>

#include "test_helpers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>
#include <vector>

using pathmpc::ControllerSettings;
using pathmpc::MatrixX;
using pathmpc::MpcController;
using pathmpc::Obstacle;
using pathmpc::ObstacleInterval;
using pathmpc::Pose2;
using pathmpc::ReferencePath;
using pathmpc::VectorX;
using pathmpc::VehicleParameters;
using pathmpc::sim::Metrics;
using pathmpc::sim::Plant;
using pathmpc::sim::PlantSettings;
using pathmpc::sim::SimulationLog;
using pathmpc::sim::SimulationSettings;

namespace {

// The x axis from (-1, 0) to (length, 0) with road edges at +-half_width: s = x, e_y = y.
template <typename S>
ReferencePath<S> swept_straight_road(S length, S half_width) {
  MatrixX<S> wp(2, 2);
  wp << S(-1), S(0), length, S(0);
  const VectorX<S> w = VectorX<S>::Constant(2, half_width);
  return ReferencePath<S>(wp, w, w);
}

// One closed-loop run of the scenarios below. The obstacles are not the controller's: it drives
// as if the road were free, and the metrics measure the body against them afterwards.
template <typename S>
struct SweptRun {
  SimulationLog<S> log;
  PlantSettings<S> plant;
  S ts{0};
  S speed{0};  // [m/s] the run's speed (the start speed with longitudinal control)
  bool longitudinal{false};
  ControllerSettings<S> controller;
};

template <typename S>
SweptRun<S> swept_run(const ReferencePath<S>& path, ControllerSettings<S> cs,
                      const PlantSettings<S>& ps, const Pose2<S>& start, S speed, S distance) {
  SweptRun<S> r;
  r.plant = ps;
  r.ts = cs.sample_time;
  r.speed = speed;
  r.longitudinal = cs.longitudinal.enabled;
  r.controller = cs;
  MpcController<S> controller(ps.vehicle, path, cs);
  Plant<S> plant(ps);
  plant.reset(start, S(0), r.longitudinal ? speed : S(0));
  controller.reset(S(0));
  SimulationSettings<S> ss;
  ss.speed = speed;
  ss.distance = distance;
  ss.max_time = S(100);
  r.log = pathmpc::sim::run_closed_loop(controller, plant, path, ss);
  return r;
}

// The wheel-angle actuator of sim/plant.hpp written out again: towards `command` (exponential
// lag tau, or at once for tau = 0), by at most max_rate h.
double replay_actuator(double wheel, double command, double tau, double max_rate, double h) {
  const double goal = tau > 0 ? command + (wheel - command) * std::exp(-h / tau) : command;
  return wheel + std::min(max_rate * h, std::max(-max_rate * h, goal - wheel));
}

// The kinematic bicycle with wheel angle delta and speed v held for time dt, in closed form
// (a circular arc of curvature tan(delta) / l, or a straight line), not by RK4.
Pose2<double> replay_arc(const Pose2<double>& p, double delta, double v, double wheelbase,
                         double dt) {
  const double kappa = std::tan(delta) / wheelbase;
  const double turn = v * dt * kappa;
  if (std::abs(turn) < 1e-12)
    return {p.x + v * dt * std::cos(p.yaw), p.y + v * dt * std::sin(p.yaw), p.yaw};
  return {p.x + (std::sin(p.yaw + turn) - std::sin(p.yaw)) / kappa,
          p.y + (std::cos(p.yaw) - std::cos(p.yaw + turn)) / kappa, p.yaw + turn};
}

// The brute force's poses: the run replayed from its first row with the logged commands through
// the plant's model written out again (delay line, saturation, actuator per internal step, the
// speed's response to the acceleration command), integrated in closed form at `per_sample`
// evenly spaced poses per sample (a multiple of the plant's internal steps). Every pose of the
// motion, the last row's sample included.
template <typename S>
std::vector<Pose2<double>> replay(const SweptRun<S>& run, int per_sample) {
  const auto& rows = run.log.rows;
  const VehicleParameters<S>& veh = run.plant.vehicle;
  const double ts = double(run.ts), tau = double(veh.steer_time_constant);
  const double rate = double(veh.max_steer_rate), limit = double(veh.max_steer);
  const double l = double(veh.wheelbase);
  const double h_max = run.plant.internal_step > 0 ? double(run.plant.internal_step) : ts / 10;
  const int n = std::max(1, static_cast<int>(std::ceil(ts / h_max - 1e-9)));
  REQUIRE(per_sample % n == 0);
  const int sub = per_sample / n;
  const double h = ts / n;
  Pose2<double> pose{double(rows[0].x), double(rows[0].y), double(rows[0].yaw)};
  double wheel = 0, speed = double(run.speed), accel = 0;
  const std::size_t delay = static_cast<std::size_t>(run.plant.delay_steps);
  std::vector<Pose2<double>> out{pose};
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const double acting = k >= delay ? double(rows[k - delay].steering_command) : 0.0;
    const double target = std::min(limit, std::max(-limit, acting));
    if (tau <= 0) wheel = replay_actuator(wheel, target, 0.0, rate, ts);
    for (int i = 0; i < n; ++i) {
      double delta = wheel;
      if (tau > 0) {
        const double next = replay_actuator(wheel, target, tau, rate, h);
        delta = 0.5 * (wheel + next);
        wheel = next;
      }
      const double v0 = speed;
      if (run.longitudinal) {
        // The acceleration command goes through the same delay line (0 before the first).
        const double a_command = k >= delay ? double(rows[k - delay].accel_command) : 0.0;
        const double a_target =
            std::max(-double(veh.max_decel), std::min(double(veh.max_accel), a_command));
        const double ta = double(run.plant.vehicle.accel_time_constant);
        accel = ta > 0 ? a_target + (accel - a_target) * std::exp(-h / ta) : a_target;
        speed = std::max(0.0, speed + accel * h);
      }
      const double v = 0.5 * (v0 + speed);
      const Pose2<double> from = pose;
      for (int j = 1; j <= sub; ++j) out.push_back(replay_arc(from, delta, v, l, h * j / sub));
      pose = out.back();
    }
    // The replay follows the logged motion (a check of the replay itself).
    if (k + 1 < rows.size()) {
      REQUIRE(std::abs(pose.x - double(rows[k + 1].x)) < pathmpc_test::tol<S>(1e-7, 2e-4));
      REQUIRE(std::abs(pose.y - double(rows[k + 1].y)) < pathmpc_test::tol<S>(1e-7, 2e-4));
    }
  }
  return out;
}

template <typename S>
pathmpc::detail::OrientedRectangle<double> body_at(const Pose2<double>& p,
                                                   const VehicleParameters<S>& v) {
  return pathmpc::detail::vehicle_footprint(p, double(v.length), double(v.width),
                                            double(v.rear_overhang));
}

// The smallest signed distance between the body and the obstacle over the poses.
template <typename S>
double brute_clearance(const std::vector<Pose2<double>>& poses, const VehicleParameters<S>& v,
                       const Obstacle<S>& o) {
  const pathmpc::detail::OrientedRectangle<double> rect{double(o.x), double(o.y), double(o.length),
                                                        double(o.width), double(o.yaw)};
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : poses)
    best =
        std::min(best, pathmpc::detail::rectangle_rectangle_signed_distance(body_at(p, v), rect));
  return best;
}

// The smallest road margin of a body corner over the poses, on the straight road of
// swept_straight_road() (a corner's e_y is its y).
template <typename S>
double brute_road_margin(const std::vector<Pose2<double>>& poses, const VehicleParameters<S>& v,
                         double half_width) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : poses)
    for (const auto& c : pathmpc::detail::rectangle_corners(body_at(p, v)))
      best = std::min(best, half_width - std::abs(c.y()));
  return best;
}

// The clearance at the logged rows alone (what compute_metrics() once measured).
template <typename S>
double row_clearance(const SimulationLog<S>& log, const VehicleParameters<S>& v,
                     const Obstacle<S>& o) {
  std::vector<Pose2<double>> poses;
  for (const auto& r : log.rows) poses.push_back({double(r.x), double(r.y), double(r.yaw)});
  return brute_clearance(poses, v, o);
}

// Intervals the controller would ignore: the metrics' zones and sides do not matter here.
template <typename S>
std::vector<ObstacleInterval<S>> no_intervals(std::size_t n) {
  return std::vector<ObstacleInterval<S>>(n);
}

template <typename S>
Metrics<S> swept_metrics(const SweptRun<S>& run, const ReferencePath<S>& path,
                         const std::vector<Obstacle<S>>& obstacles) {
  return pathmpc::sim::compute_metrics(run.log, path, obstacles, no_intervals<S>(obstacles.size()),
                                       run.plant.vehicle, run.controller.horizon,
                                       run.speed * run.ts);
}

// Obstacles around the run's motion: one on it (a deep overlap), one that the body's left side
// grazes (its lower edge `graze` above the motion's highest body point there, by the brute
// force) and one clear of it by `clear`, all near x = at.
template <typename S>
std::vector<Obstacle<S>> obstacles_around(const std::vector<Pose2<double>>& poses,
                                          const VehicleParameters<S>& v, double at, double graze,
                                          double clear) {
  double on_y = 0;
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : poses)
    if (std::abs(p.x - at) < best) {
      best = std::abs(p.x - at);
      on_y = p.y;
    }
  std::vector<Obstacle<S>> obs{Obstacle<S>{S(at), S(on_y), S(0.1), S(0.1), S(0)}};
  // Grazing: moved down by its brute-force clearance (the gap closes one for one while the
  // nearest features stay the box's lower edge and a body corner), twice to settle.
  Obstacle<S> g{S(at + 0.6), S(on_y + 1.0), S(0.3), S(0.1), S(0.2)};
  for (int i = 0; i < 3; ++i) g.y = S(double(g.y) - brute_clearance(poses, v, g) + graze);
  obs.push_back(g);
  Obstacle<S> c{S(at + 1.2), S(on_y - 1.0), S(0.2), S(0.2), S(-0.4)};
  c.y = S(double(c.y) + brute_clearance(poses, v, c) - clear);
  obs.push_back(c);
  return obs;
}

// compute_metrics()'s swept clearance against the brute force at `per_sample` poses per sample:
// never above it by more than `above` (the brute force's poses are poses of the motion) and
// below it by at most `below` (what the brute force's spacing can miss, and the 1e-4 m
// refinement); returns the largest difference.
template <typename S>
double check_against_brute_force(const SweptRun<S>& run, const ReferencePath<S>& path,
                                 const std::vector<Obstacle<S>>& obstacles,
                                 const std::vector<Pose2<double>>& poses, double above,
                                 double below) {
  const Metrics<S> m = swept_metrics(run, path, obstacles);
  double worst = 0;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const double swept = double(m.obstacles[i].clearance_m);
    const double brute = brute_clearance(poses, run.plant.vehicle, obstacles[i]);
    const double rows = row_clearance(run.log, run.plant.vehicle, obstacles[i]);
    std::printf("[swept] obstacle %zu: swept %.6f, brute force %.6f, rows only %.6f m\n", i, swept,
                brute, rows);
    CHECK(swept <= brute + above);
    CHECK(swept >= brute - below);
    CHECK((m.obstacles[i].clearance_m < 0) == (brute < 0));
    worst = std::max(worst, std::abs(swept - brute));
  }
  return worst;
}

}  // namespace

TEST_CASE("swept collision: a thin obstacle between two samples is a collision",
          "[sim][metrics][swept]") {
  // At 5 m/s and Ts = 0.1 s the rear axle moves 0.5 m per sample, longer than the
  // 0.45 m body. Rows at x = 0, 0.5, 1, ...: the body covers [x - 0.065, x + 0.385], so
  // (2.385, 2.435) is covered by no row's body, and a 0.02 m wall at x = 2.41 is 0.015 m ahead
  // of row 4's front and as far behind row 5's rear. Between them the body runs through it:
  // with the wall at the body's middle the overlap is (0.45 + 0.02) / 2 = 0.235 m along x
  // (0.3 m across it, for the 0.4 m wide wall).
  using S = double;
  const ReferencePath<S> path = swept_straight_road<S>(20, 1);
  ControllerSettings<S> cs;
  cs.sample_time = 0.1;
  const SweptRun<S> run = swept_run(path, cs, PlantSettings<S>{}, Pose2<S>{0, 0, 0}, S(5), S(6));
  const Obstacle<S> wall{2.41, 0.0, 0.02, 0.4, 0.0};
  REQUIRE(row_clearance(run.log, run.plant.vehicle, wall) == Approx(0.015).margin(1e-6));
  const Metrics<S> m = swept_metrics(run, path, {wall});
  CHECK(m.collisions == 1);
  CHECK(m.outcome == "collision");
  CHECK(m.obstacles[0].clearance_m == Approx(-0.235).margin(1e-4));
  // The closest approach: the body's middle on the wall, between rows 4 and 5.
  CHECK(m.obstacles[0].closest_row == 4);
  CHECK(m.obstacles[0].closest_pose.x + 0.16 == Approx(2.41).margin(2e-4));
  CHECK(m.obstacles[0].closest_t == Approx(2.25 / 5).margin(1e-4));
  // The brute force at 1000 poses per sample (0.5 mm apart: it misses the overlap's peak by at
  // most 0.25 mm).
  check_against_brute_force(run, path, {wall}, replay(run, 1000), 1e-4, 3e-4);
}

TEMPLATE_TEST_CASE("swept collision: clearance matches a brute force over the motion",
                   "[sim][metrics][swept]", float, double) {
  // Closed loops that steer and brake: a lane change back to the centre line (ideal servo; with
  // a steering lag and a delay; with longitudinal control, the speed changing), each against a
  // deep overlap, a grazing pass and a clear pass, measured at 100 poses per sample by an
  // independent replay. At 2 m/s and 0.05 s a body point moves about 1 mm between the replay's
  // poses, so the brute force misses a kinked minimum by at most about 0.5 mm.
  using S = TestType;
  const ReferencePath<S> path = swept_straight_road<S>(30, 1);
  ControllerSettings<S> cs;
  PlantSettings<S> ps;
  bool longitudinal = false;
  const char* label = "ideal servo";
  SECTION("ideal servo") {}
  SECTION("steering lag and delay") {
    ps.vehicle.steer_time_constant = S(0.1);
    ps.delay_steps = 2;
    label = "steering lag and delay";
  }
  SECTION("longitudinal control") {
    cs.horizon = 35;
    cs.longitudinal.enabled = true;
    cs.longitudinal.cruise_speed = S(2.5);
    ps.vehicle.accel_time_constant = S(0.1);
    longitudinal = true;
    label = "longitudinal control";
  }
  std::printf("[swept] %s (%s)\n", label, std::is_same<S, float>::value ? "float" : "double");
  const SweptRun<S> run =
      swept_run(path, cs, ps, Pose2<S>{S(0), S(0.35), S(0)}, S(longitudinal ? 1 : 2), S(8));
  REQUIRE(run.log.completed);
  REQUIRE(run.log.trace.size() == 10 * run.log.rows.size());
  const std::vector<Pose2<double>> poses = replay(run, 100);
  const auto obstacles = obstacles_around<S>(poses, ps.vehicle, 1.6, 0.003, 0.3);
  const double worst = check_against_brute_force(run, path, obstacles, poses,
                                                 pathmpc_test::tol<S>(1e-4, 3e-4), 1e-3);
  std::printf("[swept] largest |swept - brute force| %.6f m\n", worst);
  if (longitudinal) {
    double lo = 1e9, hi = 0;
    for (const auto& r : run.log.rows) {
      lo = std::min(lo, double(r.speed));
      hi = std::max(hi, double(r.speed));
    }
    CHECK(hi - lo > 0.5);  // the speed changed
  }
  // The road margin over the motion: at every internal step, which resolves the corners' smooth
  // margin to well under 1 mm here.
  const Metrics<S> m = swept_metrics(run, path, obstacles);
  REQUIRE(m.min_road_margin_m);
  CHECK(double(*m.min_road_margin_m) ==
        Approx(brute_road_margin(poses, ps.vehicle, 1.0)).margin(1e-3));
}

TEST_CASE("swept collision: the road margin is measured between the samples too",
          "[sim][metrics][swept]") {
  // A lane change at 5 m/s and Ts = 0.1 s (0.5 m per sample): the body corners' smallest road
  // margin over the motion, against the brute force, is no larger than at the rows.
  using S = double;
  ControllerSettings<S> cs;
  cs.sample_time = 0.1;
  const ReferencePath<S> wide = swept_straight_road<S>(20, 1);
  const SweptRun<S> run = swept_run(wide, cs, PlantSettings<S>{}, Pose2<S>{0, 0.4, 0}, S(5), S(8));
  const std::vector<Pose2<double>> poses = replay(run, 100);
  std::vector<Pose2<double>> row_poses;
  for (const auto& r : run.log.rows) row_poses.push_back({r.x, r.y, r.yaw});
  const double brute = brute_road_margin(poses, run.plant.vehicle, 1.0);
  const double rows = brute_road_margin(row_poses, run.plant.vehicle, 1.0);
  std::printf("[swept] road margin: brute force %.6f, rows only %.6f m\n", brute, rows);
  const Metrics<S> m = swept_metrics(run, wide, {});
  REQUIRE(m.min_road_margin_m);
  CHECK(*m.min_road_margin_m <= rows);
  CHECK(*m.min_road_margin_m == Approx(brute).margin(1e-3));
}

TEST_CASE("swept collision: the plant keeps its internal steps' poses", "[sim][plant][swept]") {
  PlantSettings<double> ps;
  ps.internal_step = 0.02;
  Plant<double> plant(ps);
  plant.reset(Pose2<double>{1, 2, 0.3}, 0.1);
  CHECK(plant.substep_poses().empty());
  CHECK(plant.internal_steps(0.05) == 3);
  plant.step(0.2, 2.0, 0.05);
  REQUIRE(plant.substep_poses().size() == 3);
  CHECK(plant.substep_poses().back().x == plant.true_pose().x);
  CHECK(plant.substep_poses().back().yaw == plant.true_pose().yaw);
  // Evenly spaced along the arc: each internal step turns by the same angle.
  const double d1 = plant.substep_poses()[1].yaw - plant.substep_poses()[0].yaw;
  const double d2 = plant.substep_poses()[2].yaw - plant.substep_poses()[1].yaw;
  CHECK(d1 == Approx(d2).epsilon(1e-12));
  plant.reset(Pose2<double>{0, 0, 0});
  CHECK(plant.substep_poses().empty());
}

TEST_CASE("swept collision: a log without a trace joins its rows by arcs",
          "[sim][metrics][swept]") {
  // Two rows 0.5 m apart on the x axis, no trace: the body passes through the wall between
  // them (as in the thin-obstacle case), measured along the straight line that joins them.
  SimulationLog<double> log;
  for (int k = 0; k < 2; ++k) {
    pathmpc::sim::SimulationRow<double> r;
    r.t = 0.1 * k;
    r.x = r.s = 2.0 + 0.5 * k;
    log.rows.push_back(r);
  }
  const Obstacle<double> wall{2.41, 0.0, 0.02, 0.4, 0.0};
  const ReferencePath<double> path = swept_straight_road<double>(20, 1);
  const auto m = pathmpc::sim::compute_metrics(log, path, {wall}, no_intervals<double>(1),
                                               VehicleParameters<double>{}, 25, 0.5);
  CHECK(m.obstacles[0].clearance_m == Approx(-0.235).margin(1e-4));
  // A trace out of row order is a clear error.
  log.trace.push_back({0.15, 2.25, 0.0, 0.0, 1});
  log.trace.push_back({0.05, 2.25, 0.0, 0.0, 0});
  CHECK_THROWS_WITH(pathmpc::sim::compute_metrics(log, path, {wall}, no_intervals<double>(1),
                                                  VehicleParameters<double>{}, 25, 0.5),
                    Catch::Contains("trace[1].row = 0"));
}

TEST_CASE("swept collision: the signed distance is attained along its direction",
          "[sim][metrics][swept]") {
  // The directional bound of detail/swept.hpp rests on this: along the returned unit direction
  // n, min over b of n.q - max over a of n.p is the signed distance, apart and overlapping.
  auto g = pathmpc_test::rng(27);
  using pathmpc_test::uniform;
  int apart = 0, overlapping = 0;
  for (int i = 0; i < 2000; ++i) {
    const pathmpc::detail::OrientedRectangle<double> a{uniform(g, -1, 1), uniform(g, -1, 1),
                                                       uniform(g, 0.05, 1), uniform(g, 0.05, 1),
                                                       uniform(g, -3, 3)};
    const pathmpc::detail::OrientedRectangle<double> b{uniform(g, -1, 1), uniform(g, -1, 1),
                                                       uniform(g, 0.05, 1), uniform(g, 0.05, 1),
                                                       uniform(g, -3, 3)};
    pathmpc::Vector2<double> n;
    const double d = pathmpc::detail::rectangle_rectangle_signed_distance(a, b, n);
    CHECK(d == pathmpc::detail::rectangle_rectangle_signed_distance(a, b));
    REQUIRE(n.norm() == Approx(1.0).margin(1e-12));
    double alo, ahi, blo, bhi;
    pathmpc::detail::project_rectangle(a, n, alo, ahi);
    pathmpc::detail::project_rectangle(b, n, blo, bhi);
    CHECK(blo - ahi == Approx(d).margin(1e-12));
    (d < 0 ? overlapping : apart)++;
  }
  CHECK(apart > 200);
  CHECK(overlapping > 200);
}

TEST_CASE("swept collision: branch and bound against dense sampling on random arcs",
          "[sim][metrics][swept]") {
  // Random motions of a few arcs (rows joined by arcs, no trace) past a random box: the swept
  // clearance is never above the minimum over 2000 poses per arc by more than the 1e-4 m
  // tolerance, nor below it by more than the tolerance and what the sampling can miss (half the
  // largest displacement of a body point between two of its poses).
  auto g = pathmpc_test::rng(2027);
  using pathmpc_test::uniform;
  const VehicleParameters<double> car{};
  MatrixX<double> wp(2, 2);
  wp << -10, 0, 10, 0;
  const ReferencePath<double> no_road(wp);
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    SimulationLog<double> log;
    Pose2<double> p{uniform(g, -1, 0), uniform(g, -0.3, 0.3), uniform(g, -0.5, 0.5)};
    for (int k = 0; k < 4; ++k) {
      pathmpc::sim::SimulationRow<double> r;
      r.t = 0.1 * k;
      r.x = p.x;
      r.y = p.y;
      r.yaw = p.yaw;
      log.rows.push_back(r);
      p = replay_arc(p, uniform(g, -0.5, 0.5), uniform(g, 0.5, 6), car.wheelbase, 0.1);
      p.yaw = pathmpc::wrap_angle(p.yaw);
    }
    const Obstacle<double> box{uniform(g, 0, 1.5), uniform(g, -0.5, 0.5), uniform(g, 0.01, 0.3),
                               uniform(g, 0.01, 0.3), uniform(g, -3, 3)};
    const auto m =
        pathmpc::sim::compute_metrics(log, no_road, {box}, no_intervals<double>(1), car, 25, 0.5);
    std::vector<Pose2<double>> poses;
    double miss = 0;
    for (std::size_t k = 0; k + 1 < log.rows.size(); ++k) {
      const auto arc = pathmpc::detail::arc_piece(
          Pose2<double>{log.rows[k].x, log.rows[k].y, log.rows[k].yaw},
          Pose2<double>{log.rows[k + 1].x, log.rows[k + 1].y, log.rows[k + 1].yaw});
      for (int j = 0; j <= 2000; ++j) poses.push_back(arc.at(j / 2000.0));
      miss = std::max(miss, 0.5 * (arc.arc + 0.4 * std::abs(arc.dpsi)) / 2000);
    }
    const double brute = brute_clearance(poses, car, box);
    const double swept = m.obstacles[0].clearance_m;
    CHECK(swept <= brute + 1e-4);
    CHECK(swept >= brute - 1e-4 - miss);
    worst = std::max(worst, std::abs(swept - brute));
  }
  std::printf("[swept] random arcs: largest |swept - dense sampling| %.6f m\n", worst);
}

TEST_CASE("swept collision: a fine internal step logs at most 100 trace poses per sample",
          "[sim][metrics][swept]") {
  // 250 internal steps per sample: every third is logged, and the last, 84 per sample; the last
  // of each sample is the next row's pose.
  using S = double;
  const ReferencePath<S> path = swept_straight_road<S>(10, 1);
  PlantSettings<S> ps;
  ps.internal_step = 0.05 / 250;
  const SweptRun<S> run =
      swept_run(path, ControllerSettings<S>{}, ps, Pose2<S>{0, 0.2, 0}, S(1), S(1));
  const auto& rows = run.log.rows;
  REQUIRE(rows.size() > 2);
  REQUIRE(run.log.trace.size() == 84 * rows.size());
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
    const auto& last = run.log.trace[84 * k + 83];
    CHECK(last.row == static_cast<pathmpc::Index>(k));
    CHECK(last.x == rows[k + 1].x);
    CHECK(last.yaw == rows[k + 1].yaw);
    CHECK(last.t == Approx(rows[k + 1].t).margin(1e-12));
  }
}
