// Example 04: compensating an input delay.
//
// On a real car the wheels reach a commanded angle some time after the pose was measured
// (measurement age, computation, transport, the actuator). Here the plant applies every command
// kDelay samples late (a small queue stands in for the actuator). With settings.delay_steps =
// kDelay the controller starts its plan at the state predicted after the commands still in the
// queue (StepResult::predicted_start); without it, it plans from a state that is already stale,
// and the car overshoots the path after recovering from a 0.4 m offset.
// Exit status 0 when the compensated run overshoots less and settles on the path.
#include <pathmpc/pathmpc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

using namespace pathmpc;

namespace {

constexpr int kDelay = 4;  // samples (0.2 s at Ts = 0.05 s)

struct Recovery {
  double overshoot;  // [m] largest e_y on the far side of the path (the start is on the left)
  double final_e_y;  // [m]
};

Recovery drive(Index delay_steps) {
  MatrixX<double> waypoints(2, 2);
  waypoints << -1.0, 0.0, 12.0, 0.0;
  ControllerSettings<double> settings;
  settings.delay_steps = delay_steps;
  MpcController<double> mpc(VehicleParameters<double>{}, ReferencePath<double>(waypoints),
                            settings);
  const KinematicBicycle<double> car;
  std::deque<double> actuator(kDelay, 0.0);  // commands on their way to the wheels
  Pose2<double> pose{0.0, 0.4, 0.0};
  Recovery rec{0.0, 0.0};
  for (int k = 0; k < 400; ++k) {
    const StepResult<double>& r = mpc.step(pose, 0.5);
    rec.overshoot = std::max(rec.overshoot, -r.frenet.e_y);
    actuator.push_back(r.steering);
    pose = car.rk4_step(pose, actuator.front(), 0.5, settings.sample_time);
    actuator.pop_front();
  }
  rec.final_e_y = mpc.result().frenet.e_y;
  std::printf("delay_steps %ld: overshoot %.4f m, final e_y %+.4f m\n",
              static_cast<long>(delay_steps), rec.overshoot, rec.final_e_y);
  return rec;
}

}  // namespace

int main() {
  std::printf("plant delay: %d samples\n", kDelay);
  const Recovery naive = drive(0);
  const Recovery compensated = drive(kDelay);
  const bool ok = compensated.overshoot < naive.overshoot && std::abs(compensated.final_e_y) < 0.01;
  std::printf("%s: compensation overshoots less (%.4f < %.4f m) and ends on the path\n",
              ok ? "ok" : "FAIL", compensated.overshoot, naive.overshoot);
  return ok ? 0 : 1;
}
