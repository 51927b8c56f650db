// Example 01: what step() returns when things go wrong, and the fallback ladder.
//
// Every step returns a finite command within the steering and rate limits, and a status that
// says how it was obtained (docs/integration.md, "What to do on each status"):
//  - a speed below settings.min_speed          -> invalid_input      (steering held)
//  - a pose farther than projection.max_distance -> projection_failed (steering held)
//  - a QP that runs out of iterations          -> fallback_shifted (the last plan, shifted), and
//    with no plan left                         -> fallback_hold (towards the steady-state angle)
// The QP is starved on purpose (qp.max_iterations = 1): too little for the first, cold solve;
// then enough on a free straight road, because a starved solve keeps the working set it reached
// and the next step continues from it; too little again when an obstacle appears ahead.
// Exit status 0 when each status appears where expected and every command is within the limits.
#include <pathmpc/pathmpc.hpp>

#include <cmath>
#include <cstdio>

using namespace pathmpc;

namespace {

int failures = 0;

void expect(bool ok, const char* what) {
  std::printf("  [%s] %s\n", ok ? " ok " : "FAIL", what);
  if (!ok) ++failures;
}

// The command of every step, whatever its status, must respect the actuator's limits.
bool within_limits(const StepResult<double>& r, const MpcController<double>& mpc) {
  return std::isfinite(r.steering) && std::abs(r.steering) <= mpc.vehicle().max_steer &&
         std::abs(r.steering_increment) <= mpc.settings().max_steer_increment + 1e-12;
}

}  // namespace

int main() {
  MatrixX<double> waypoints(2, 2);
  waypoints << -1.0, 0.0, 20.0, 0.0;
  ControllerSettings<double> settings;
  settings.qp.max_iterations = 1;  // starved: see the file comment
  MpcController<double> mpc(VehicleParameters<double>{}, ReferencePath<double>(waypoints),
                            settings);
  const KinematicBicycle<double> car;
  const double v = 0.5;
  Pose2<double> pose{0.0, 0.0, 0.0};
  bool limits_ok = true, shifted = false, hold = false;  // over every step driven
  auto drive = [&](int steps) {
    for (int k = 0; k < steps; ++k) {
      const StepResult<double>& r = mpc.step(pose, v);
      limits_ok = limits_ok && within_limits(r, mpc);
      shifted = shifted || r.status == ControllerStatus::fallback_shifted;
      hold = hold || r.status == ControllerStatus::fallback_hold;
      pose = car.rk4_step(pose, r.steering, v, settings.sample_time);
    }
    std::printf("x %5.2f  e_y %+.3f  %s (qp: %s, %d iterations)\n", pose.x, mpc.result().frenet.e_y,
                to_string(mpc.result().status), to_string(mpc.result().qp_status),
                mpc.result().qp_iterations);
  };

  // The cold solve adds the bound eps >= 0 of each of the three slacks, one working-set change
  // per step here: the first two steps run out of iterations with no plan yet.
  drive(2);
  expect(mpc.result().status == ControllerStatus::fallback_hold,
         "first steps, cold QP out of iterations, no plan yet: fallback_hold");
  hold = false;
  drive(18);  // on the path, nothing in the way
  expect(usable(mpc.result().status) && !shifted && !hold,
         "free road, warm-started: the starved QP solves every step");

  const double before = mpc.result().steering;
  expect(mpc.step(pose, 0.0).status == ControllerStatus::invalid_input &&
             mpc.result().steering == before,
         "speed 0: invalid_input, steering held");
  expect(
      mpc.step(Pose2<double>{pose.x, 5.0, 0.0}, v).status == ControllerStatus::projection_failed &&
          !usable(mpc.result().status) && mpc.result().steering == before,
      "5 m beside the path: projection_failed, steering held");
  limits_ok = limits_ok && within_limits(mpc.result(), mpc);

  // An obstacle appears on the path 0.8 m ahead: the QP needs more than one iteration.
  mpc.set_obstacles({{pose.x + 0.8, 0.0, 0.14, 0.14, 0.0}});
  drive(3);
  expect(shifted, "obstacle ahead: fallback_shifted (the last good plan, shifted)");
  mpc.reset(mpc.result().steering);  // forgets the plan: nothing left to shift
  drive(1);
  expect(mpc.result().status == ControllerStatus::fallback_hold,
         "after reset(), no plan: fallback_hold");
  expect(limits_ok, "every command finite and within the steering and rate limits");
  return failures == 0 ? 0 : 1;
}
