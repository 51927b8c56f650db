// Tests of the receding-horizon controller: statuses, limits, warm start, delay compensation.
#include "controller_fixture.hpp"
#include "test_helpers.hpp"

using namespace pathmpc;
using namespace pathmpc_test;
using Catch::Matchers::Contains;

namespace {
template <typename S>
void check_command_is_safe(const MpcController<S>& c, const StepResult<S>& r, S previous) {
  REQUIRE(std::isfinite(r.steering));
  CHECK(std::abs(r.steering) <= c.vehicle().max_steer + S(1e-6));
  CHECK(std::abs(r.steering - previous) <= c.settings().max_steer_increment * S(1.0001));
}
}  // namespace

TEST_CASE("controller settings are validated by name", "[controller]") {
  const VehicleParameters<double> car;
  const ReferencePath<double> path = thesis_path<double>();
  auto expect = [&](auto mutate, const char* field) {
    ControllerSettings<double> s = thesis_settings<double>();
    mutate(s);
    CHECK_THROWS_WITH((MpcController<double>(car, path, s)), Contains(field));
  };
  // One message format everywhere: "Owner.field: must be RULE, got VALUE", the value printed
  // exactly (std::to_string used to print -1e-9 as "-0.000000").
  expect([](auto& s) { s.sample_time = 0; },
         "ControllerSettings.sample_time: must be finite and >= 0.001 (limits::min_sample_time), "
         "got 0");
  expect([](auto& s) { s.horizon = 0; },
         "ControllerSettings.horizon: must be in [1, 100] (limits::max_horizon), got 0");
  expect([](auto& s) { s.max_steer_increment = -1; }, "max_steer_increment");
  expect([](auto& s) { s.delay_steps = -1; }, "delay_steps");
  expect([](auto& s) { s.min_speed = 0; }, "min_speed");
  expect([](auto& s) { s.weights.steer_rate = 0; },
         "CostWeights.steer_rate: must be finite and > 0, got 0");
  expect([](auto& s) { s.qp.max_iterations = 0; },
         "QpSettings.max_iterations: must be >= 1, got 0");
  expect([](auto& s) { s.qp.primal_tol = -1e-9; },
         "QpSettings.primal_tol: must be finite and > 0, got -1e-09");
  expect([](auto& s) { s.safety_margin = std::nan(""); },
         "ControllerSettings.safety_margin: must be finite and >= 0, got nan");
  expect([](auto& s) { s.safety_margin = -0.1; },
         "ControllerSettings.safety_margin: must be finite and >= 0, got -0.1");
  expect([](auto& s) { s.projection.max_distance = 0; },
         "ProjectionSettings.max_distance: must be > 0 (inf: no check), got 0");
  expect([](auto& s) { s.corridor.road_left = 0; },
         "CorridorSettings.road_left: must be > 0 (inf: none), got 0");
  expect([](auto& s) { s.corridor.relevance_distance = -1; },
         "CorridorSettings.relevance_distance: must be > 0, got -1");
  VehicleParameters<double> bad;
  bad.wheelbase = -1;
  CHECK_THROWS_WITH((MpcController<double>(bad, path, thesis_settings<double>())),
                    Contains("wheelbase"));
  CHECK_THROWS_WITH(
      (MpcController<double>(car, ReferencePath<double>(), thesis_settings<double>())),
      Contains("empty"));
}

TEST_CASE("the corridor settings nested in ControllerSettings reach the corridor planner",
          "[controller]") {
  // The road edge comes from settings.corridor alone: the corridor bounds the body's corners, so
  // on the straight path its upper bound is the road's left edge, its lower bound the right one.
  const VehicleParameters<double> car;  // width 0.2 m
  ControllerSettings<double> s = thesis_settings<double>();
  s.corridor.road_left = 0.4;
  s.corridor.road_right = 0.3;
  s.corridor.relevance_distance = 0.5;
  MpcController<double> mpc(car, thesis_path<double>(), s);
  CHECK(mpc.corridor().settings().relevance_distance == 0.5);
  CHECK(mpc.corridor().inflation().obstacle == s.safety_margin);
  CHECK(mpc.corridor().inflation().road_edge == 0.0);
  CHECK(mpc.corridor().inflation().gap_width == car.width);
  // An obstacle 0.8 m beside the path is farther than relevance_distance: it must not bound.
  mpc.set_obstacles({{1.0, -0.8, 0.1, 0.1, 0.0}});
  const StepResult<double>& r = mpc.step(Pose2<double>{0.0, 0.0, 0.0}, 0.5);
  REQUIRE(usable(r.status));
  for (Index k = 0; k < s.horizon; ++k) {
    CHECK(r.corridor_upper(k) == Approx(0.4));
    CHECK(r.corridor_lower(k) == Approx(-0.3));
  }
}

TEMPLATE_TEST_CASE("bad input gives its status and a finite, held command", "[controller]", float,
                   double) {
  using S = TestType;
  MpcController<S> c(VehicleParameters<S>{}, thesis_path<S>(), thesis_settings<S>());
  const Pose2<S> ok{S(0), S(0.2), S(0)};
  const StepResult<S>& first = c.step(ok, S(0.5));
  REQUIRE(usable(first.status));
  const S held = first.steering;
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  struct Case {
    Pose2<S> pose;
    S speed;
    ControllerStatus expected;
  };
  const Case cases[] = {
      {{nan, S(0), S(0)}, S(0.5), ControllerStatus::invalid_input},
      {{S(0), inf, S(0)}, S(0.5), ControllerStatus::invalid_input},
      {{S(0), S(0), nan}, S(0.5), ControllerStatus::invalid_input},
      {ok, nan, ControllerStatus::invalid_input},
      {ok, inf, ControllerStatus::invalid_input},
      {ok, S(0), ControllerStatus::invalid_input},
      {ok, S(-1), ControllerStatus::invalid_input},
      {ok, S(0.01), ControllerStatus::invalid_input},                     // below min_speed
      {{S(3), S(5), S(0)}, S(0.5), ControllerStatus::projection_failed},  // 5 m off the path
  };
  for (const Case& k : cases) {
    const StepResult<S>& r = c.step(k.pose, k.speed);
    CHECK(r.status == k.expected);
    CHECK_FALSE(usable(r.status));
    CHECK(r.steering == held);
    check_command_is_safe(c, r, held);
  }
  // And it recovers on good input.
  CHECK(usable(c.step(ok, S(0.5)).status));
}

// Hardening: reset(NaN) used to clamp NaN to +max_steer (std::max/min pass NaN through in the
// order used), so the next step commanded full left lock while reporting invalid_input.
TEMPLATE_TEST_CASE("reset() rejects a steering that is not finite and keeps the old reference",
                   "[controller]", float, double) {
  using S = TestType;
  MpcController<S> c(VehicleParameters<S>{}, thesis_path<S>(), thesis_settings<S>());
  c.reset(S(0.1));
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  for (const S bad : {nan, inf, -inf})
    CHECK_THROWS_WITH(c.reset(bad), Contains("MpcController::reset: the steering must be finite"));
  // The rate-limit reference is still 0.1 rad: a bad step holds it, a good one moves from it by
  // at most one increment.
  const StepResult<S>& held = c.step(Pose2<S>{S(0), S(0), S(0)}, nan);
  CHECK(held.status == ControllerStatus::invalid_input);
  CHECK(held.steering == S(0.1));
  const StepResult<S>& r = c.step(Pose2<S>{S(0), S(0), S(0)}, S(0.5));
  CHECK(usable(r.status));
  CHECK(std::abs(r.steering - S(0.1)) <= c.settings().max_steer_increment * S(1.0001));
}

TEMPLATE_TEST_CASE("commands respect the steering and rate limits from any start", "[controller]",
                   float, double) {
  using S = TestType;
  MpcController<S> c(VehicleParameters<S>{}, thesis_path<S>(), thesis_settings<S>());
  c.reset(S(2));  // beyond the 30 deg limit: clamped so that the rate constraint stays feasible
  S prev = c.vehicle().max_steer;
  for (int i = 0; i < 40; ++i) {
    const StepResult<S>& r = c.step(Pose2<S>{S(0.025) * S(i), S(-0.4), S(0)}, S(0.5));
    CHECK(usable(r.status));
    check_command_is_safe(c, r, prev);
    prev = r.steering;
  }
}

TEST_CASE("prediction is consistent: world = frenet_to_pose(frenet), body in the corridor",
          "[controller]") {
  // The corners of the predicted body, by exact geometry (body_point_offset), stay inside the
  // corridor of their stage: the linearised corner rows are conservative on the straight path.
  MpcController<double> c(VehicleParameters<double>{}, thesis_path<double>(),
                          thesis_settings<double>());
  c.set_obstacles(thesis_obstacles<double>());
  SimpleLoop<double> loop(Pose2<double>{0.0, -0.1, 0.0});
  for (int i = 0; i < 120; ++i) {
    const StepResult<double>& r = c.step(loop.pose, loop.speed);
    REQUIRE(usable(r.status));
    for (Index k = 0; k < c.settings().horizon; ++k) {
      const Pose2<double> p =
          frenet_to_pose(c.path(), FrenetState<double>{r.predicted_s(k), r.predicted_frenet(0, k),
                                                       r.predicted_frenet(1, k)});
      CHECK(std::abs(p.x - r.predicted_world(0, k)) <= 1e-12);
      CHECK(std::abs(p.y - r.predicted_world(1, k)) <= 1e-12);
      if (r.status == ControllerStatus::optimal) {
        const FrenetState<double> x{r.predicted_s(k), r.predicted_frenet(0, k),
                                    r.predicted_frenet(1, k)};
        const auto points = body_side_points(c.vehicle(), c.settings().body_points_per_side);
        for (std::size_t q = 0; q < points.size(); ++q) {
          const double e = body_point_offset(c.path(), x, points[q]).e_y;
          const double bound = r.body_bound(Index(q), k);
          if (points[q].left > 0) CHECK(e <= bound + 1e-5);  // the QP's primal tolerance
          if (points[q].left < 0) CHECK(e >= bound - 1e-5);
          if (points[q].left > 0) CHECK(bound >= r.corridor_upper(k));
          if (points[q].left < 0) CHECK(bound <= r.corridor_lower(k));
        }
        CHECK(std::abs(r.predicted_frenet(2, k)) <= c.vehicle().max_steer + 1e-6);
      }
    }
    CHECK(r.predicted_frenet(2, 0) == Approx(r.steering).margin(1e-9));
    loop.advance(r.steering, c.settings().sample_time);
  }
}

// The same QPs, warm and cold: each step's QP (last_qp()) is solved again by a new solver, so
// both solve exactly the same problem; the solutions must agree and the warm start must save work.
TEST_CASE("warm start takes fewer QP iterations than cold starts on the same QPs", "[controller]") {
  const ControllerSettings<double> settings = thesis_settings<double>();
  MpcController<double> warm(VehicleParameters<double>{}, thesis_path<double>(), settings);
  warm.set_obstacles(thesis_obstacles<double>());
  SimpleLoop<double> loop(Pose2<double>{0.0, -0.4, 0.0});
  const Index n = settings.horizon;
  long warm_iterations = 0, cold_iterations = 0;
  for (int i = 0; i < 200; ++i) {
    const StepResult<double>& r = warm.step(loop.pose, loop.speed);
    REQUIRE((r.status == ControllerStatus::optimal || r.status == ControllerStatus::relaxed));
    warm_iterations += r.qp_iterations;
    ActiveSetSolver<double> cold(warm.last_qp().num_variables(), warm.last_qp().num_constraints(),
                                 settings.qp);
    const QpResult<double>& q = cold.solve(warm.last_qp());
    REQUIRE(q.status == QpStatus::optimal);
    cold_iterations += q.iterations;
    // The cold solution's steering sequence u_k = u_prev + sum_{j <= k} du_j is the warm plan's.
    double u = r.steering - r.steering_increment;
    for (Index k = 0; k < n; ++k) {
      u += q.x(k);
      CHECK(u == Approx(r.predicted_frenet(2, k)).margin(1e-7));
    }
    loop.advance(r.steering, settings.sample_time);
  }
  INFO("warm " << warm_iterations << " cold " << cold_iterations);
  CHECK(warm_iterations < cold_iterations / 2);
}

TEST_CASE("delay compensation predicts through the queued commands", "[controller]") {
  ControllerSettings<double> s = thesis_settings<double>();
  s.delay_steps = 3;
  MpcController<double> c(VehicleParameters<double>{}, thesis_path<double>(), s);
  const KinematicBicycle<double> car;
  SimpleLoop<double> loop(Pose2<double>{0.0, 0.3, 0.05});
  std::vector<double> queue(3, 0.0);  // the plant applies the command issued 3 steps earlier
  double max_drift = 0;               // how wrong the uncompensated (measured) state would be
  for (int i = 0; i < 30; ++i) {
    const StepResult<double>& r = c.step(loop.pose, loop.speed);
    REQUIRE(usable(r.status));
    // Independent prediction: drive the time-domain bicycle through the queue, then project.
    Pose2<double> p = loop.pose;
    for (double u : queue)
      for (int j = 0; j < 100; ++j) p = car.rk4_step(p, u, loop.speed, 0.0005);
    FrenetProjector<double> proj(c.path());
    const ProjectionResult<double> pr = proj.project(p);
    CHECK(std::abs(pr.state.s - r.predicted_start.s) < 1e-6);
    CHECK(std::abs(pr.state.e_y - r.predicted_start.e_y) < 1e-6);
    CHECK(std::abs(pr.state.e_psi - r.predicted_start.e_psi) < 1e-6);
    max_drift = std::max(max_drift, std::abs(pr.state.e_psi - r.frenet.e_psi));
    const double applied = queue.front();  // issued 3 steps ago
    queue.erase(queue.begin());
    queue.push_back(r.steering);
    loop.advance(applied, s.sample_time);
  }
  CHECK(max_drift > 1e-2);  // so the 1e-6 agreement above is meaningful
}

TEST_CASE("a starved QP still gives a safe command and says how it was obtained", "[controller]") {
  ControllerSettings<double> s = thesis_settings<double>();
  s.qp.max_iterations = 1;
  MpcController<double> c(VehicleParameters<double>{}, thesis_path<double>(), s);
  c.set_obstacles(thesis_obstacles<double>());
  SimpleLoop<double> loop(Pose2<double>{0.0, -0.4, 0.0});
  double prev = 0;
  int fallbacks = 0;
  for (int i = 0; i < 150; ++i) {
    const StepResult<double>& r = c.step(loop.pose, loop.speed);
    check_command_is_safe(c, r, prev);
    CHECK(r.status != ControllerStatus::invalid_input);
    CHECK(r.status != ControllerStatus::projection_failed);
    if (!usable(r.status)) ++fallbacks;
    if (r.status == ControllerStatus::suboptimal) CHECK(r.qp_status == QpStatus::iteration_limit);
    prev = r.steering;
    loop.advance(r.steering, s.sample_time);
  }
  INFO("fallback steps: " << fallbacks);
  CHECK(fallbacks > 0);
}

TEST_CASE("moving linearisation and exact discretisation run and track", "[controller]") {
  for (auto lin : {Linearisation::fixed, Linearisation::moving}) {
    for (auto disc : {Discretisation::euler, Discretisation::exact}) {
      ControllerSettings<double> s = thesis_settings<double>();
      s.linearisation = lin;
      s.discretisation = disc;
      MpcController<double> c(VehicleParameters<double>{}, thesis_path<double>(), s);
      SimpleLoop<double> loop(Pose2<double>{0.0, 0.4, 0.0});
      for (int i = 0; i < 200; ++i) {
        const StepResult<double>& r = c.step(loop.pose, loop.speed);
        REQUIRE(usable(r.status));
        loop.advance(r.steering, s.sample_time);
      }
      INFO(to_string(lin) << " " << to_string(disc));
      CHECK(std::abs(loop.pose.y) < 0.02);
    }
  }
}

TEST_CASE("obstacles and path can be replaced between steps", "[controller]") {
  MpcController<double> c(VehicleParameters<double>{}, thesis_path<double>(),
                          thesis_settings<double>());
  SimpleLoop<double> loop(Pose2<double>{0.0, 0.0, 0.0});
  for (int i = 0; i < 20; ++i) loop.advance(c.step(loop.pose, loop.speed).steering, 0.05);
  c.set_obstacles({{1.6, 0.0, 0.14, 0.14, 0.0}});
  REQUIRE(c.obstacle_intervals().size() == 1);
  for (int i = 0; i < 60; ++i) {
    const StepResult<double>& r = c.step(loop.pose, loop.speed);
    REQUIRE(usable(r.status));
    loop.advance(r.steering, 0.05);
  }
  CHECK(std::abs(loop.pose.y) > 0.1);  // it swerved around the new obstacle
  MatrixX<double> wp(3, 2);
  wp << -1, 0, 5, 0, 12, 1;
  c.set_path(ReferencePath<double>(wp));
  CHECK(usable(c.step(loop.pose, loop.speed).status));
}
