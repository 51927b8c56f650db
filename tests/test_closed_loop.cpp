// Closed-loop tests: MpcController driving sim::Plant, judged by sim::compute_metrics against the
// thesis's requirements (their thresholds: tools/thesis_requirements.hpp, shared with the
// pathmpc-sim ctests; the specification shared/docs/formulation.md, "Reference scenario"):
// straight path along x, v = 0.5 m/s, Ts = 0.05 s, l = 0.32 m, width 0.20 m, u_max = 30 deg,
// du_max = pi/60, Np = 25, Q1 0.8, Q2 0.03, Q4 0.0015, R 0.1 (the ControllerSettings defaults).
// Every run prints its metrics as one JSON line ("[closed_loop] <label>: {...}") so that the
// figures can be quoted.
#include <pathmpc/path_csv.hpp>
#include <pathmpc/sim.hpp>

#include "controller_fixture.hpp"
#include "test_helpers.hpp"
#include "thesis_requirements.hpp"

#include <algorithm>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

using pathmpc::ControllerSettings;
using pathmpc::Linearisation;
using pathmpc::MatrixX;
using pathmpc::MpcController;
using pathmpc::Obstacle;
using pathmpc::Pose2;
using pathmpc::ReferencePath;
using pathmpc::VectorX;
using pathmpc::VehicleParameters;
using pathmpc::sim::Metrics;
using pathmpc::sim::MetricsSettings;
using pathmpc::sim::Plant;
using pathmpc::sim::PlantSettings;
using pathmpc::sim::SimulationLog;
using pathmpc::sim::SimulationSettings;
namespace thesis = pathmpc::tools::thesis;

namespace {

template <typename S>
ReferencePath<S> straight_path() {
  MatrixX<S> wp(2, 2);
  wp << S(-1), S(0), S(10), S(0);
  return ReferencePath<S>(wp);
}

using pathmpc_test::thesis_obstacles;  // the thesis's three obstacles (controller_fixture.hpp)

// A closed oval: straights of length L along y = -R and y = +R, joined by semicircles of radius R
// centred at (0, 0) and (L, 0); driven counter-clockwise, road half-width w on both sides.
ReferencePath<double> oval(double R, double L, double w) {
  const double pi = pathmpc::pi<double>();
  std::vector<std::pair<double, double>> pts;
  const int ns = 8, nc = 24;
  for (int i = 0; i < ns; ++i) pts.emplace_back(L * i / ns, -R);
  for (int i = 0; i < nc; ++i) {
    const double a = -pi / 2 + pi * i / nc;
    pts.emplace_back(L + R * std::cos(a), R * std::sin(a));
  }
  for (int i = 0; i < ns; ++i) pts.emplace_back(L - L * i / ns, R);
  for (int i = 0; i < nc; ++i) {
    const double a = pi / 2 + pi * i / nc;
    pts.emplace_back(R * std::cos(a), R * std::sin(a));
  }
  MatrixX<double> m(static_cast<pathmpc::Index>(pts.size()), 2);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    m(static_cast<pathmpc::Index>(i), 0) = pts[i].first;
    m(static_cast<pathmpc::Index>(i), 1) = pts[i].second;
  }
  const VectorX<double> wr = VectorX<double>::Constant(m.rows(), w);
  return ReferencePath<double>(m, wr, wr, true);
}

struct Run {
  Metrics<double> metrics;
  std::size_t rows{0};
  std::string termination;
};

// Runs one closed loop and prints its metrics.
// `controller_vehicle` is the controller's model of the car (the plant's is ps.vehicle).
template <typename S>
Run run(const char* label, const ReferencePath<S>& path, const ControllerSettings<S>& cs,
        const PlantSettings<S>& ps, const Pose2<S>& start, const std::vector<Obstacle<S>>& obs,
        S speed, S distance, const VehicleParameters<S>& controller_vehicle = {}) {
  MpcController<S> controller(controller_vehicle, path, cs);
  controller.set_obstacles(obs);
  Plant<S> plant(ps);
  plant.reset(start, S(0));
  controller.reset(S(0));
  SimulationSettings<S> ss;
  ss.speed = speed;
  ss.distance = distance;
  ss.max_time = S(1000);
  const SimulationLog<S> log = pathmpc::sim::run_closed_loop(controller, plant, path, ss);
  MetricsSettings<S> ms;
  ms.lookahead_m = pathmpc::sim::controller_lookahead(controller_vehicle, speed * cs.sample_time,
                                                      cs.corridor.preview_distance);
  const Metrics<S> m =
      pathmpc::sim::compute_metrics(log, path, obs, controller.obstacle_intervals(), ps.vehicle,
                                    cs.horizon, speed * cs.sample_time, ms);
  std::ostringstream os;
  m.write_json(os);
  std::printf("[closed_loop] %s%s: %s\n", label, std::is_same<S, float>::value ? " (float)" : "",
              os.str().c_str());
  // Hand the figures back in double for uniform checks.
  Run r;
  r.rows = log.rows.size();
  r.termination = log.termination;
  auto& d = r.metrics;
  d.steps = m.steps;
  d.completed = m.completed;
  d.termination = m.termination;
  d.distance_m = double(m.distance_m);
  if (m.settling_distance_m) d.settling_distance_m = double(*m.settling_distance_m);
  d.overshoot_m = double(m.overshoot_m);
  d.max_abs_e_y_m = double(m.max_abs_e_y_m);
  d.collisions = m.collisions;
  d.reference_point_collisions = m.reference_point_collisions;
  for (const auto& o : m.obstacles) {
    pathmpc::sim::ObstacleMetrics<double> od;
    od.clearance_m = double(o.clearance_m);
    od.reference_point_clearance_m = double(o.reference_point_clearance_m);
    od.side = o.side;
    d.obstacles.push_back(od);
  }
  auto to_double = [](const std::optional<S>& v) {
    return v ? std::optional<double>(double(*v)) : std::nullopt;
  };
  d.min_clearance_m = to_double(m.min_clearance_m);
  d.max_clearance_m = to_double(m.max_clearance_m);
  d.reference_point_min_clearance_m = to_double(m.reference_point_min_clearance_m);
  d.reference_point_max_clearance_m = to_double(m.reference_point_max_clearance_m);
  d.road_departure = m.road_departure;
  d.min_road_margin_m = to_double(m.min_road_margin_m);
  d.reference_point_road_departure = m.reference_point_road_departure;
  d.reference_point_min_road_margin_m = to_double(m.reference_point_min_road_margin_m);
  d.max_slack = double(m.max_slack);
  d.status_counts = m.status_counts;
  return r;
}

// The controller settings of the obstacle runs: the thesis's defaults with the documented safety
// margin of 0.01 m (docs/tuning.md, "Safety margin"). The body is bounded exactly in the
// controller's model; the margin absorbs the prediction's error (Euler steps, the linearisation),
// without which the body would graze obstacles by tenths of a millimetre.
template <typename S>
ControllerSettings<S> obstacle_settings(Linearisation lin = Linearisation::fixed) {
  ControllerSettings<S> cs;
  cs.safety_margin = S(0.01);
  cs.linearisation = lin;
  return cs;
}

// One CHECK per requirement, each with its measured value.
void check_all(const std::vector<thesis::Check>& checks) {
  for (const auto& c : checks) {
    INFO(c.requirement << ": " << c.value);
    CHECK(c.met);
  }
}

// Requirement (1): settling within 2 x 0.4 m, overshoot <= 0.07 m.
void check_recovery(const Run& r) { check_all(thesis::recovery_checks(r.metrics)); }

// Requirement (2): no collision, clearance in [0, 0.07] m for each obstacle, overshoot <= 0.07.
void check_obstacles(const Run& r) {
  REQUIRE(r.metrics.obstacles.size() == 3);
  check_all(thesis::obstacle_checks(r.metrics));
}

}  // namespace

TEMPLATE_TEST_CASE("closed loop (1): recovery from an initial offset of +-0.4 m",
                   "[sim][closed_loop]", float, double) {
  using S = TestType;
  const auto path = straight_path<S>();
  for (const S ey0 : {S(0.4), S(-0.4)}) {
    INFO("e_y0 = " << ey0);
    const Run r = run<S>(ey0 > 0 ? "(1) e_y0 = +0.4" : "(1) e_y0 = -0.4", path, {}, {},
                         Pose2<S>{S(0), ey0, S(0)}, {}, S(0.5), S(8));
    check_recovery(r);
  }
}

TEMPLATE_TEST_CASE("closed loop (2): three 0.14 m obstacles passed within 0.07 m",
                   "[sim][closed_loop]", float, double) {
  using S = TestType;
  const Run r = run<S>("(2) three obstacles", straight_path<S>(), obstacle_settings<S>(), {},
                       Pose2<S>{}, thesis_obstacles<S>(), S(0.5), S(8));
  check_obstacles(r);
  // The thesis's side rule: left obstacle passed on the right, right one on the left.
  CHECK(r.metrics.obstacles[0].side == "right");
  CHECK(r.metrics.obstacles[1].side == "left");
}

TEST_CASE("closed loop (3): model mismatch, delay and noise, several seeds", "[sim][closed_loop]") {
  ControllerSettings<double> cs;
  cs.horizon = 35;
  cs.delay_steps = 1;  // compensates the plant's one-step delay
  cs.safety_margin = 0.02;
  PlantSettings<double> ps;
  ps.vehicle.wheelbase = 1.1 * 0.32;  // +10 %
  ps.delay_steps = 1;
  ps.noise_lateral = 0.005;
  ps.noise_yaw = 0.5 * pathmpc::pi<double>() / 180;
  const auto path = straight_path<double>();
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    ps.seed = seed;
    INFO("seed " << seed);
    const std::string tag = " seed " + std::to_string(seed);
    const Run rec = run<double>(("(3) e_y0 = +0.4" + tag).c_str(), path, cs, ps,
                                Pose2<double>{0, 0.4, 0}, {}, 0.5, 8.0);
    CHECK(rec.metrics.completed);
    const Run neg = run<double>(("(3) e_y0 = -0.4" + tag).c_str(), path, cs, ps,
                                Pose2<double>{0, -0.4, 0}, {}, 0.5, 8.0);
    CHECK(neg.metrics.completed);
    const Run obs = run<double>(("(3) three obstacles" + tag).c_str(), path, cs, ps,
                                Pose2<double>{}, thesis_obstacles<double>(), 0.5, 8.0);
    CHECK(obs.metrics.completed);
    CHECK(obs.metrics.collisions == 0);
  }
}

TEST_CASE("closed loop (4): fixed and moving linearisation", "[sim][closed_loop]") {
  const auto path = straight_path<double>();
  ControllerSettings<double> fixed = obstacle_settings<double>(Linearisation::fixed);
  ControllerSettings<double> moving = obstacle_settings<double>(Linearisation::moving);
  SECTION("du_max = pi/60: both meet requirement (2)") {
    check_obstacles(run<double>("(4) pi/60 fixed, obstacles", path, fixed, {}, Pose2<double>{},
                                thesis_obstacles<double>(), 0.5, 8.0));
    check_obstacles(run<double>("(4) pi/60 moving, obstacles", path, moving, {}, Pose2<double>{},
                                thesis_obstacles<double>(), 0.5, 8.0));
  }
  SECTION("du_max = pi/30: moving meets every requirement that fixed meets") {
    // The plant's servo must allow the faster rate too: pi/30 per 0.05 s = 120 deg/s.
    PlantSettings<double> ps;
    ps.vehicle.max_steer_rate = 2 * pathmpc::pi<double>() / 3;
    fixed.max_steer_increment = moving.max_steer_increment = pathmpc::pi<double>() / 30;
    for (const double ey0 : {0.4, -0.4}) {
      INFO("e_y0 = " << ey0);
      const std::string tag = ey0 > 0 ? ", e_y0 = +0.4" : ", e_y0 = -0.4";
      const Run f = run<double>(("(4) pi/30 fixed" + tag).c_str(), path, fixed, ps,
                                Pose2<double>{0, ey0, 0}, {}, 0.5, 8.0);
      const Run m = run<double>(("(4) pi/30 moving" + tag).c_str(), path, moving, ps,
                                Pose2<double>{0, ey0, 0}, {}, 0.5, 8.0);
      CHECK(
          thesis::no_worse(thesis::recovery_checks(f.metrics), thesis::recovery_checks(m.metrics)));
    }
    const Run f = run<double>("(4) pi/30 fixed, obstacles", path, fixed, ps, Pose2<double>{},
                              thesis_obstacles<double>(), 0.5, 8.0);
    const Run m = run<double>("(4) pi/30 moving, obstacles", path, moving, ps, Pose2<double>{},
                              thesis_obstacles<double>(), 0.5, 8.0);
    CHECK(thesis::no_worse(thesis::obstacle_checks(f.metrics), thesis::obstacle_checks(m.metrics)));
    CHECK(m.metrics.collisions <= f.metrics.collisions);
  }
}

TEST_CASE("closed loop (6): steering lag of 0.1 s, modelled and not",
          "[sim][closed_loop][actuator]") {
  // The plant's steering lags the command with tau = 0.1 s. Modelled: the controller's vehicle
  // declares it (docs/formulation.md §9, "Steering actuator"); not: the thesis's model, whose
  // wheels follow the command at once.
  const auto path = straight_path<double>();
  PlantSettings<double> ps;
  ps.vehicle.steer_time_constant = 0.1;
  VehicleParameters<double> modelled;
  modelled.steer_time_constant = 0.1;
  const VehicleParameters<double> unmodelled{};
  {  // (the run from -0.4 m mirrors this one)
    const Run m = run<double>("(6) lag modelled, e_y0 = +0.4", path, {}, ps,
                              Pose2<double>{0, 0.4, 0}, {}, 0.5, 8.0, modelled);
    const Run u = run<double>("(6) lag not modelled, e_y0 = +0.4", path, {}, ps,
                              Pose2<double>{0, 0.4, 0}, {}, 0.5, 8.0, unmodelled);
    check_recovery(m);
    CHECK(m.metrics.overshoot_m <= u.metrics.overshoot_m);
  }
  const Run m = run<double>("(6) lag modelled, obstacles", path, obstacle_settings<double>(), ps,
                            Pose2<double>{}, thesis_obstacles<double>(), 0.5, 8.0, modelled);
  const Run u = run<double>("(6) lag not modelled, obstacles", path, obstacle_settings<double>(),
                            ps, Pose2<double>{}, thesis_obstacles<double>(), 0.5, 8.0, unmodelled);
  check_obstacles(m);
  CHECK(m.metrics.collisions <= u.metrics.collisions);
  REQUIRE(m.metrics.min_clearance_m);
  REQUIRE(u.metrics.min_clearance_m);
  CHECK(*m.metrics.min_clearance_m >= *u.metrics.min_clearance_m);
  // The lagged model with the moving linearisation and the exact discretisation (5 x 5 ZOH).
  ControllerSettings<double> me = obstacle_settings<double>(Linearisation::moving);
  me.discretisation = pathmpc::Discretisation::exact;
  check_obstacles(run<double>("(6) lag modelled, moving, exact, obstacles", path, me, ps,
                              Pose2<double>{}, thesis_obstacles<double>(), 0.5, 8.0, modelled));
}

TEST_CASE("closed loop (5): a lap of a closed oval at 1 m/s with road edges and obstacles",
          "[sim][closed_loop]") {
  const auto path = oval(2.0, 4.0, 0.5);  // 20.57 m lap, road 0.5 m either side
  const auto p0 = path.evaluate(0);
  const Pose2<double> start{p0.x, p0.y, p0.heading};
  const Run free = run<double>("(5) oval, no obstacles", path, {}, {}, start, {}, 1.0, 0.0);
  CHECK(free.metrics.completed);
  CHECK(free.metrics.distance_m == Approx(path.length()).margin(0.06));
  CHECK(free.metrics.max_abs_e_y_m < 0.01);
  // Right of the path on the first straight, outside the right-hand bend, left on the top
  // straight (rotated): passed inside the corridor.
  const std::vector<Obstacle<double>> obs = {
      {2.0, -2.05, 0.14, 0.14, 0.0}, {6.05, 0.0, 0.14, 0.14, 0.0}, {1.0, 2.1, 0.14, 0.14, 0.3}};
  // The bend is where the body matters: the rear-axle point clears obstacle 2 by 0.01 m while a
  // corridor on that point alone let the body overlap it by 0.007 m.
  const Run r = run<double>("(5) oval, three obstacles", path, obstacle_settings<double>(), {},
                            start, obs, 1.0, 0.0);
  CHECK(r.metrics.completed);
  CHECK(r.metrics.collisions == 0);
  CHECK_FALSE(r.metrics.road_departure);       // every body corner inside the 0.5 m road
  CHECK(r.metrics.max_abs_e_y_m < 0.5 - 0.1);  // stays inside the road minus half the width
  CHECK(r.metrics.max_abs_e_y_m < 0.25);
  for (const auto& o : r.metrics.obstacles) CHECK(o.clearance_m <= thesis::kMaxClearance_m);
}

TEST_CASE("closed loop (5): a lap of Norisring scaled 0.1 at 1 m/s with obstacles",
          "[sim][closed_loop]") {
  const auto path = pathmpc::load_path_csv<double>(
      std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/Norisring.csv", true, 0.1);
  const auto p0 = path.evaluate(0);
  const Pose2<double> start{p0.x, p0.y, p0.heading};
  // Four obstacles 0.05 m left of the centre line, aligned with it.
  std::vector<Obstacle<double>> obs;
  for (const double s : {20.0, 60.0, 100.0, 150.0}) {
    const auto p = path.evaluate(s);
    obs.push_back({p.x - 0.05 * std::sin(p.heading), p.y + 0.05 * std::cos(p.heading), 0.14, 0.14,
                   p.heading});
  }
  const Run r = run<double>("(5) Norisring x0.1, four obstacles", path, obstacle_settings<double>(),
                            {}, start, obs, 1.0, 0.0);
  CHECK(r.metrics.completed);
  CHECK(r.metrics.distance_m == Approx(path.length()).margin(0.06));
  CHECK(r.metrics.collisions == 0);
  CHECK(r.metrics.max_abs_e_y_m < 0.25);
  for (const auto& o : r.metrics.obstacles) {
    CHECK(o.side == "right");
    CHECK(o.clearance_m <= thesis::kMaxClearance_m);
  }
}

TEST_CASE("run_closed_loop: laps, time limit, leaving the road, progress, CSV",
          "[sim][closed_loop]") {
  const auto path = oval(2.0, 4.0, 0.5);
  const auto p0 = path.evaluate(0);
  VehicleParameters<double> vehicle;
  ControllerSettings<double> cs;
  SECTION("two laps are counted through the seam") {
    MpcController<double> c(vehicle, path, cs);
    Plant<double> plant;
    plant.reset(Pose2<double>{p0.x, p0.y, p0.heading});
    SimulationSettings<double> ss;
    ss.speed = 1.0;
    ss.distance = 2 * path.length();
    std::size_t calls = 0;
    ss.progress = [&calls](const pathmpc::sim::SimulationRow<double>&) { ++calls; };
    const auto log = pathmpc::sim::run_closed_loop(c, plant, path, ss);
    CHECK(log.completed);
    CHECK(log.termination == "distance travelled");
    CHECK(log.closed_path);
    CHECK(calls == log.rows.size());
    CHECK(log.rows.back().s - log.rows.front().s == Approx(2 * path.length()).margin(0.06));
    CHECK(static_cast<double>(log.rows.size()) == Approx(2 * path.length() / 0.05).margin(3));
    std::ostringstream csv;
    log.write_csv(csv);
    const std::string text = csv.str();
    CHECK(static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) ==
          log.rows.size() + 1);
  }
  SECTION("max_time ends the run, not completed") {
    MpcController<double> c(vehicle, path, cs);
    Plant<double> plant;
    plant.reset(Pose2<double>{p0.x, p0.y, p0.heading});
    SimulationSettings<double> ss;
    ss.max_time = 1.0;
    const auto log = pathmpc::sim::run_closed_loop(c, plant, path, ss);
    CHECK_FALSE(log.completed);
    CHECK(log.termination == "max_time reached");
    CHECK(log.rows.size() == 20);
    CHECK(log.rows.back().t == Approx(0.95));
  }
  SECTION("leaving the road ends the run") {
    const auto straight = straight_path<double>();
    MpcController<double> c(vehicle, straight, cs);
    Plant<double> plant;
    plant.reset(Pose2<double>{0, 0, -0.3});  // heading 0.3 rad towards the right edge
    SimulationSettings<double> ss;
    ss.road_right = 0.05;
    const auto log = pathmpc::sim::run_closed_loop(c, plant, straight, ss);
    CHECK_FALSE(log.completed);
    CHECK_THAT(log.termination, Catch::StartsWith("left the road on the right"));
    REQUIRE_FALSE(log.rows.empty());
    CHECK(log.rows.back().e_y >= -0.05);
    // The body's right corners (0.1 m right of the rear axle) are beyond the 0.05 m edge from the
    // first row; the rear-axle centre of every logged row is inside.
    pathmpc::sim::MetricsSettings<double> ms;
    ms.road_right = 0.05;
    const auto m = pathmpc::sim::compute_metrics(log, straight, {}, {}, vehicle, cs.horizon,
                                                 ss.speed * cs.sample_time, ms);
    CHECK(m.road_departure);
    REQUIRE(m.min_road_margin_m);
    CHECK(*m.min_road_margin_m < -0.05);
    CHECK_FALSE(m.reference_point_road_departure);
  }
  SECTION("settings are validated") {
    MpcController<double> c(vehicle, path, cs);
    Plant<double> plant;
    SimulationSettings<double> ss;
    ss.speed = 0;
    CHECK_THROWS_WITH(pathmpc::sim::run_closed_loop(c, plant, path, ss),
                      Catch::Contains("SimulationSettings.speed"));
    ss = {};
    ss.road_left = -1.0;
    CHECK_THROWS_WITH(pathmpc::sim::run_closed_loop(c, plant, path, ss),
                      Catch::Contains("SimulationSettings.road_left"));
  }
}

namespace {

// The steady lateral offset e* that a steering offset b leaves (docs/formulation.md §8-§10,
// transcribed here independently of Condenser): on a straight path the plant holds its heading
// only with the road wheels at 0, i.e. the command at u = -b. The loop is at rest when the
// unconstrained optimum of the cost of §10 from xa_0 = (e*, 0, u_prev = -b) keeps the steering,
// du_0 = 0. The model is the fixed point's Euler stage (§8: A = [1 ds; 0 1], B = [0; ds/l]),
// u_k = u_prev + du_0 + ... + du_k, and
//   J = sum_{k=1..N} Q1 e_y,k^2 + Q2 e_psi,k^2 + Q4 u_{k-1}^2 + R du_{k-1}^2.
// du_0 is linear in (e_y,0, u_prev): du_0 = alpha e_y,0 + beta u_prev, so e* = beta b / alpha.
double steady_offset_closed_form(const ControllerSettings<double>& cs, double wheelbase,
                                 double speed, double b) {
  const int N = cs.horizon;
  const double ds = speed * cs.sample_time;
  const auto& w = cs.weights;
  // States x_k (k = 1..N) as Phi x_0 + Gam u, u = (u_0..u_{N-1}) = 1 u_prev + L du.
  MatrixX<double> Phi = MatrixX<double>::Zero(2 * N, 2), Gam = MatrixX<double>::Zero(2 * N, N);
  Eigen::Matrix2d A;
  A << 1, ds, 0, 1;
  const Eigen::Vector2d B(0, ds / wheelbase);
  Eigen::Matrix2d Ak = Eigen::Matrix2d::Identity();
  for (int k = 0; k < N; ++k) {
    Ak = A * Ak;  // A^(k+1)
    Phi.block(2 * k, 0, 2, 2) = Ak;
    Eigen::Matrix2d Aj = Eigen::Matrix2d::Identity();
    for (int j = k; j >= 0; --j) {  // x_{k+1} gets A^(k-j) B u_j
      Gam.block(2 * k, j, 2, 1) = Aj * B;
      Aj = A * Aj;
    }
  }
  MatrixX<double> L = MatrixX<double>::Zero(N, N);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = 1;
  const VectorX<double> ones = VectorX<double>::Ones(N);
  VectorX<double> q(2 * N);
  for (int k = 0; k < N; ++k) {
    q(2 * k) = w.e_y + (k == N - 1 ? w.terminal_e_y : 0.0);
    q(2 * k + 1) = w.e_psi + (k == N - 1 ? w.terminal_e_psi : 0.0);
  }
  const MatrixX<double> Q = q.asDiagonal();
  const MatrixX<double> GL = Gam * L;
  const MatrixX<double> H = GL.transpose() * Q * GL + w.steer * L.transpose() * L +
                            w.steer_rate * MatrixX<double>::Identity(N, N);
  // du = -H^-1 (GL' Q (Phi x0 + Gam 1 u_prev) + Q4 L' 1 u_prev)
  auto du0 = [&](double e0, double u_prev) {
    const VectorX<double> free = Phi * Eigen::Vector2d(e0, 0) + Gam * ones * u_prev;
    const VectorX<double> g = GL.transpose() * Q * free + w.steer * L.transpose() * ones * u_prev;
    return VectorX<double>(-H.ldlt().solve(g))(0);
  };
  const double alpha = du0(1, 0), beta = du0(0, 1);
  return beta * b / alpha;
}

// The closed loop on a straight at `speed` with the plant's steering offset b (the controller's
// defaults, no estimator): the true e_y of the last rows of a 30 s run.
template <typename S>
std::vector<double> steady_rows(double b, double speed) {
  MatrixX<S> wp(2, 2);
  wp << S(-1), S(0), S(60), S(0);
  const ReferencePath<S> path(wp);
  ControllerSettings<S> cs;
  MpcController<S> controller(VehicleParameters<S>{}, path, cs);
  PlantSettings<S> ps;
  ps.steer_offset = S(b);
  Plant<S> plant(ps);
  plant.reset(Pose2<S>{}, S(0));
  controller.reset(S(0));
  SimulationSettings<S> ss;
  ss.speed = S(speed);
  ss.distance = S(30 * speed);
  ss.max_time = S(1000);
  const SimulationLog<S> log = pathmpc::sim::run_closed_loop(controller, plant, path, ss);
  std::vector<double> last;
  for (std::size_t k = log.rows.size() - 20; k < log.rows.size(); ++k)
    last.push_back(double(log.rows[k].e_y));
  return last;
}

}  // namespace

TEMPLATE_TEST_CASE("closed loop: a steering offset leaves the steady lateral offset of the cost",
                   "[sim][closed_loop][steer_offset]", float, double) {
  // The 1:10 car at 1 m/s on a straight, the controller's defaults (no disturbance estimator):
  // the steady e_y against the closed form above, its sign (the car rests on the side the
  // offset steers to, where the cost's pull back balances Q4's pull of u = -b towards 0) and
  // its proportionality to b.
  using S = TestType;
  const double deg = pathmpc::pi<double>() / 180, v = 1.0;
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-7;
  double e1 = 0;
  for (const double b_deg : {1.0, 2.0, -2.0}) {
    const double b = b_deg * deg;
    const double expected = steady_offset_closed_form(ControllerSettings<double>{},
                                                      VehicleParameters<double>{}.wheelbase, v, b);
    const std::vector<double> rows = steady_rows<S>(b, v);
    INFO("b = " << b_deg << " deg: closed form " << expected << " m, last row " << rows.back());
    std::printf(
        "[closed_loop] steering offset %g deg at %g m/s%s: steady e_y %.6f m (closed "
        "form %.6f m)\n",
        b_deg, v, std::is_same<S, float>::value ? " (float)" : "", rows.back(), expected);
    for (const double e : rows) CHECK(e == Approx(expected).margin(tol));  // at rest
    CHECK((expected > 0) == (b > 0));
    if (b_deg == 1.0) e1 = rows.back();
    if (b_deg == 2.0) CHECK(rows.back() == Approx(2 * e1).epsilon(1e-3));
    if (b_deg == -2.0) CHECK(rows.back() == Approx(-2 * e1).epsilon(1e-3));
  }
}
