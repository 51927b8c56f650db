// Proves that MpcController::step() allocates no heap memory after construction: every heap
// allocation of the process is counted (heap_counter.hpp), including those of Eigen (std::malloc)
// and of the controller's precompiled instances.
#include "controller_fixture.hpp"
#include "heap_counter.hpp"
#include "test_helpers.hpp"

using namespace pathmpc;
using namespace pathmpc_test;

TEMPLATE_TEST_CASE("step() allocates nothing after construction", "[controller][nomalloc]", float,
                   double) {
  using S = TestType;
  // The default horizon for the whole run; long horizons for a few steps, so that the blocked
  // products of the QP solver's normals (row panels sized to stay on the stack) are covered (the
  // longest horizon with the most body points: the most rows limits.hpp accepts).
  struct Case {
    Linearisation lin;
    Index horizon;
    int steps;
    S tau{0};                  // the actuator's lag: with it the model has a third state
    bool longitudinal{false};  // the acceleration as a second input
    Index body_points{3};      // body_points_per_side
    ModelKind model{ModelKind::kinematic};  // dynamic: v_y and r as two more states
    S accel_tau{0};           // the acceleration's lag: with longitudinal control alpha is a state
    bool disturbance{false};  // the disturbance estimator on
  };
  const Index default_horizon = thesis_settings<S>().horizon;
  for (const Case& cs :
       {Case{Linearisation::fixed, default_horizon, 300},
        Case{Linearisation::moving, default_horizon, 300}, Case{Linearisation::fixed, 100, 40},
        Case{Linearisation::moving, 100, 40},
        Case{Linearisation::moving, limits::max_horizon, 20, S(0), false,
             limits::max_body_points_per_side},
        Case{Linearisation::fixed, default_horizon, 200, S(0.08)},
        Case{Linearisation::moving, default_horizon, 200, S(0.08)},
        Case{Linearisation::fixed, 40, 200, S(0), true},
        Case{Linearisation::moving, 40, 200, S(0.08), true},
        Case{Linearisation::fixed, default_horizon, 200, S(0), false, 3, ModelKind::dynamic},
        Case{Linearisation::moving, default_horizon, 200, S(0.08), false, 3, ModelKind::dynamic},
        Case{Linearisation::moving, 40, 200, S(0), true, 3, ModelKind::dynamic},
        Case{Linearisation::moving, 40, 200, S(0.08), true, 3, ModelKind::dynamic},
        Case{Linearisation::fixed, 40, 200, S(0), true, 3, ModelKind::kinematic, S(0.3)},
        Case{Linearisation::moving, 40, 200, S(0.08), true, 3, ModelKind::kinematic, S(0.3)},
        Case{Linearisation::moving, 40, 200, S(0.08), true, 3, ModelKind::dynamic, S(0.3)},
        Case{Linearisation::fixed, default_horizon, 200, S(0), false, 3, ModelKind::kinematic, S(0),
             true},
        Case{Linearisation::moving, 40, 200, S(0.08), true, 3, ModelKind::dynamic, S(0.3), true}}) {
    const Linearisation lin = cs.lin;
    ControllerSettings<S> s = thesis_settings<S>();
    s.horizon = cs.horizon;
    s.body_points_per_side = cs.body_points;
    s.linearisation = lin;
    s.discretisation = lin == Linearisation::fixed ? Discretisation::euler : Discretisation::exact;
    s.delay_steps = 2;
    s.longitudinal.enabled = cs.longitudinal;
    s.longitudinal.cruise_speed = S(0.5);
    s.model = cs.model;
    s.disturbance.enabled = cs.disturbance;
    s.dynamic_blend_speed = S(0.3);  // the dynamic model's tyres at the loop's 0.5 m/s
    VehicleParameters<S> vehicle;
    vehicle.steer_time_constant = cs.tau;
    vehicle.accel_time_constant = cs.accel_tau;
    vehicle.max_lat_accel = S(2);
    MpcController<S> c(vehicle, thesis_path<S>(), s);
    c.set_obstacles(thesis_obstacles<S>());
    SimpleLoop<S> loop(Pose2<S>{S(0), S(-0.4), S(0)});
    for (int i = 0; i < cs.steps; ++i) {
      const long before = heap_allocations();
      // Every third step with a measured wheel angle (the last command's, as a stand-in).
      // Every fifth with the yaw rate and lateral velocity measured (the last estimates).
      Measurement<S> m;
      m.pose = loop.pose;
      m.speed = loop.speed;
      m.lateral_velocity = c.result().lateral_motion.lateral_velocity;
      m.yaw_rate = c.result().lateral_motion.yaw_rate;
      const StepResult<S>* r = i % 3 == 2   ? &c.step(loop.pose, loop.speed, c.result().steering)
                               : i % 5 == 4 ? &c.step(m)
                                            : &c.step(loop.pose, loop.speed);
      const long allocations = heap_allocations() - before;
      // (No CAPTURE/INFO in this loop: Catch allocates for them at every assertion.)
      if (allocations != 0)
        FAIL(allocations << " heap allocations in step() at horizon " << cs.horizon
                         << ", linearisation " << static_cast<int>(lin) << ", step " << i);
      if (!usable(r->status))
        FAIL("status " << to_string(r->status) << " at step " << i << ", case horizon "
                       << cs.horizon << " tau " << cs.tau << " longitudinal " << cs.longitudinal
                       << " accel tau " << cs.accel_tau << " model " << to_string(cs.model));
      loop.advance(r->steering, s.sample_time);
    }
    // The failure paths too.
    const long before = heap_allocations();
    c.step(Pose2<S>{std::numeric_limits<S>::quiet_NaN(), S(0), S(0)}, S(0.5));
    c.step(Pose2<S>{S(3), S(9), S(0)}, S(0.5));
    c.step(loop.pose, S(0));
    const long allocations = heap_allocations() - before;
    CHECK(allocations == 0);
  }
}

// Hardening: more obstacles than ControllerSettings::max_obstacles. set_obstacles() may allocate
// (configuration time) but must size every buffer, so that step() still allocates nothing (the
// side-selection buffers used to grow inside step()).
TEMPLATE_TEST_CASE("step() allocates nothing with more obstacles than max_obstacles",
                   "[controller][nomalloc]", float, double) {
  using S = TestType;
  ControllerSettings<S> s = thesis_settings<S>();
  s.max_obstacles = 2;
  MpcController<S> c(VehicleParameters<S>{}, thesis_path<S>(), s);
  // 12 small obstacles ahead, alternating sides, all within reach of the horizon early on.
  std::vector<Obstacle<S>> obstacles;
  for (int i = 0; i < 12; ++i)
    obstacles.push_back({S(1.0 + 0.5 * i), S(i % 2 == 0 ? 0.3 : -0.3), S(0.05), S(0.05), S(0)});
  c.set_obstacles(obstacles);
  SimpleLoop<S> loop(Pose2<S>{S(0), S(0), S(0)});
  long grew = 0;
  for (int i = 0; i < 120; ++i) {
    const long before = heap_allocations();
    const StepResult<S>* r = &c.step(loop.pose, loop.speed);
    grew += heap_allocations() - before;
    loop.advance(r->steering, s.sample_time);
  }
  CHECK(grew == 0);
  // Every obstacle was seen: its side was decided while it was ahead.
  for (Index i = 0; i < Index(obstacles.size()); ++i)
    CHECK(c.corridor().side(i) != PassSide::undecided);
}
