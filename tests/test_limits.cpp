// The bounds of the size-like and time-like settings (pathmpc/limits.hpp):
// each is enforced by validate() with a message naming the field, the bound itself is accepted,
// and the worst accepted combination still steps in bounded time.
#include <pathmpc/sim.hpp>

#include "controller_fixture.hpp"
#include "test_helpers.hpp"

#include <chrono>
#include <cstdio>
#include <vector>

using namespace pathmpc;
using namespace pathmpc_test;
using Catch::Matchers::Contains;

namespace {
template <typename Mutate>
void check_bound(Mutate set, long long at_limit, const char* message) {
  ControllerSettings<double> s = thesis_settings<double>();
  set(s, at_limit);
  CHECK_NOTHROW(s.validate());
  set(s, at_limit + 1);
  CHECK_THROWS_WITH(s.validate(), Contains(message));
}
}  // namespace

TEST_CASE("size-like controller settings have an upper bound", "[limits][controller]") {
  check_bound([](auto& s, long long v) { s.horizon = Index(v); }, limits::max_horizon,
              "ControllerSettings.horizon: must be in [1, 100] (limits::max_horizon), got 101");
  check_bound([](auto& s, long long v) { s.body_points_per_side = Index(v); },
              limits::max_body_points_per_side,
              "ControllerSettings.body_points_per_side: must be in [2, 10] "
              "(limits::max_body_points_per_side), got 11");
  check_bound(
      [](auto& s, long long v) { s.delay_steps = Index(v); }, limits::max_delay_steps,
      "ControllerSettings.delay_steps: must be in [0, 100] (limits::max_delay_steps), got 101");
  check_bound(
      [](auto& s, long long v) { s.max_obstacles = Index(v); }, limits::max_obstacles,
      "ControllerSettings.max_obstacles: must be in [0, 1000] (limits::max_obstacles), got 1001");
  check_bound([](auto& s, long long v) { s.qp.max_iterations = int(v); },
              limits::max_controller_qp_iterations,
              "ControllerSettings.qp.max_iterations: must be <= 1000 "
              "(limits::max_controller_qp_iterations), got 1001");
  check_bound([](auto& s, long long v) { s.corridor.boundary_samples = Index(v); },
              limits::max_boundary_samples,
              "CorridorSettings.boundary_samples: must be in [1, 50] "
              "(limits::max_boundary_samples), got 51");
  check_bound([](auto& s, long long v) { s.projection.max_iterations = int(v); },
              limits::max_projection_iterations,
              "ProjectionSettings.max_iterations: must be in [1, 100] "
              "(limits::max_projection_iterations), got 101");
  // The values of the report: 10^9 boundary samples took ~7 minutes per set_obstacles().
  ControllerSettings<double> s = thesis_settings<double>();
  s.corridor.boundary_samples = 1000000000;
  CHECK_THROWS_WITH(s.validate(), Contains("CorridorSettings.boundary_samples"));
  CHECK_THROWS_AS((CorridorPlanner<double>(thesis_path<double>(), s.corridor)),
                  std::invalid_argument);
  s = thesis_settings<double>();
  s.delay_steps = 1000000000;
  CHECK_THROWS_WITH(s.validate(), Contains("ControllerSettings.delay_steps"));
  s = thesis_settings<double>();
  s.body_points_per_side = 1000000;
  CHECK_THROWS_WITH(s.validate(), Contains("ControllerSettings.body_points_per_side"));
  // A QpSettings of its own (outside a controller) keeps its larger budget.
  QpSettings<double> qp;
  qp.max_iterations = 100000;
  CHECK_NOTHROW(qp.validate());
}

TEST_CASE("the sample time has a lower bound", "[limits][controller]") {
  ControllerSettings<double> s = thesis_settings<double>();
  s.sample_time = 1e-3;
  CHECK_NOTHROW(s.validate());
  s.sample_time = 1e-7;
  CHECK_THROWS_WITH(s.validate(),
                    Contains("ControllerSettings.sample_time: must be finite and >= 0.001 "
                             "(limits::min_sample_time)") &&
                        Contains("got 1e-07"));
  ControllerSettings<float> f;
  f.sample_time = 1e-3f;
  CHECK_NOTHROW(f.validate());
}

TEST_CASE("the plant's delay has an upper bound", "[limits][sim]") {
  sim::PlantSettings<double> ps;
  ps.delay_steps = int(limits::max_delay_steps);
  CHECK_NOTHROW(ps.validate());
  ps.delay_steps = 1000000000;
  CHECK_THROWS_WITH(ps.validate(), Contains("PlantSettings.delay_steps: must be in [0, 100]"));
}

TEST_CASE("a closed-loop run has a step cap", "[limits][sim]") {
  // Ts = 1 ms with the default max_time of 300 s is 3e5 steps: accepted; 1e4 s is 1e7 steps.
  ControllerSettings<double> cs = thesis_settings<double>();
  cs.sample_time = 1e-3;
  const ReferencePath<double> path = thesis_path<double>();
  MpcController<double> controller(VehicleParameters<double>{}, path, cs);
  sim::Plant<double> plant;
  plant.reset(Pose2<double>{0, 0, 0});
  sim::SimulationSettings<double> ss;
  ss.max_time = 1e4;
  CHECK_THROWS_WITH(
      sim::run_closed_loop(controller, plant, path, ss),
      Contains("SimulationSettings.max_time: must be <= 1000000 sample times = 1000 s") &&
          Contains("got 10000"));
  ss.max_time = 1000;  // exactly 1e6 steps: accepted (and ended early by the distance)
  ss.distance = 0.05;
  const sim::SimulationLog<double> log = sim::run_closed_loop(controller, plant, path, ss);
  CHECK(log.completed);
}

// The worst accepted combination (largest horizon and body-point count, longitudinal control,
// the most obstacles at the most boundary samples) steps and maps obstacles in bounded time; it
// prints its times (quoted in docs/reliability.md). The bound checked here is loose (1 s; the
// design target is 100 ms) so that a loaded machine does not fail it.
TEST_CASE("the worst accepted settings step in bounded time", "[limits][controller]") {
  MatrixX<double> wp(2, 2);
  wp << -1, 0, 400, 0;
  const ReferencePath<double> path(wp);
  ControllerSettings<double> s = thesis_settings<double>();
  s.horizon = Index(limits::max_horizon);
  s.body_points_per_side = Index(limits::max_body_points_per_side);
  s.max_obstacles = Index(limits::max_obstacles);
  s.corridor.boundary_samples = Index(limits::max_boundary_samples);
  s.qp.max_iterations = int(limits::max_controller_qp_iterations);
  s.delay_steps = Index(limits::max_delay_steps);
  s.longitudinal.enabled = true;
  s.linearisation = Linearisation::moving;
  MpcController<double> c(VehicleParameters<double>{}, path, s);
  std::vector<Obstacle<double>> obstacles;
  for (int i = 0; i < int(limits::max_obstacles); ++i)
    obstacles.push_back({1.0 + 0.35 * i, 0.03 * (i % 3 - 1), 0.14, 0.14, 0.0});
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  c.set_obstacles(obstacles);
  const double set_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  KinematicBicycle<double> car{VehicleParameters<double>{}};
  Pose2<double> pose{0, 0.2, 0};
  double worst_ms = 0;
  int worst_iterations = 0;
  for (int k = 0; k < 20; ++k) {
    const auto t = Clock::now();
    const StepResult<double>& r = c.step(pose, 0.5);
    worst_ms =
        std::max(worst_ms, std::chrono::duration<double, std::milli>(Clock::now() - t).count());
    worst_iterations = std::max(worst_iterations, r.qp_iterations);
    CHECK(std::isfinite(r.steering));
    for (int i = 0; i < 10; ++i) pose = car.rk4_step(pose, r.steering, 0.5, 0.005);
  }
  std::printf(
      "[limits] worst accepted settings: set_obstacles(%d) %.1f ms, step() max %.1f ms "
      "(%d QP iterations)\n",
      int(limits::max_obstacles), set_ms, worst_ms, worst_iterations);
  CHECK(set_ms < 1000);
  CHECK(worst_ms < 1000);
}
