// Example 03: replacing the path while driving.
//
// set_path() (between two steps) copies the new path, re-maps the obstacles onto it and resets
// the warm starts, the plan and the side choices; the last command stays the rate-limit
// reference, so the steering stays continuous. Here the car follows a straight path, and after
// 2.5 m a planner hands over a new one that starts 0.3 m to the left and bends further left. The
// next step measures the pose against the new path (e_y jumps to about -0.3 m) and the car
// converges to it.
// Exit status 0 when e_y is measured against the new path right after the switch and the car
// ends on the new path, away from the old one.
#include <pathmpc/pathmpc.hpp>

#include <cmath>
#include <cstdio>

using namespace pathmpc;

int main() {
  MatrixX<double> straight(2, 2);
  straight << -1.0, 0.0, 12.0, 0.0;
  MatrixX<double> detour(5, 2);  // 0.3 m to the left, then bending left
  detour << -1.0, 0.3, 2.0, 0.3, 4.0, 0.3, 8.0, 0.8, 12.0, 2.0;
  const ControllerSettings<double> settings;
  MpcController<double> mpc(VehicleParameters<double>{}, ReferencePath<double>(straight), settings);
  const KinematicBicycle<double> car;
  const double v = 0.5;
  Pose2<double> pose{0.0, 0.0, 0.0};
  double e_y_after_switch = 0;
  for (int k = 0; k < 400; ++k) {
    if (k == 100) mpc.set_path(ReferencePath<double>(detour));  // allocates: not in step()
    const StepResult<double>& r = mpc.step(pose, v);
    if (k == 100) e_y_after_switch = r.frenet.e_y;
    if (k % 100 == 0 || k == 101)
      std::printf("k %3d  x %5.2f  y %+.3f  e_y %+.3f m  steer %+.3f rad  %s\n", k, pose.x, pose.y,
                  r.frenet.e_y, r.steering, to_string(r.status));
    pose = car.rk4_step(pose, r.steering, v, settings.sample_time);
  }
  const double final_e_y = mpc.result().frenet.e_y;
  const bool measured_on_new = std::abs(e_y_after_switch + 0.3) < 0.01;
  const bool on_new_path = std::abs(final_e_y) < 0.02 && std::abs(pose.y) > 0.3;
  std::printf("%s: e_y %+.3f m right after the switch (the new path is 0.3 m left)\n",
              measured_on_new ? "ok" : "FAIL", e_y_after_switch);
  std::printf("%s: e_y %+.3f m at the end, %.2f m from the old path\n", on_new_path ? "ok" : "FAIL",
              final_e_y, std::abs(pose.y));
  return measured_on_new && on_new_path ? 0 : 1;
}
