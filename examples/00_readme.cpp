// The README's first example: a path, a controller, and step() in a 20 Hz loop.
#include <pathmpc/pathmpc.hpp>

#include <cstdio>

int main() {
  using namespace pathmpc;
  Eigen::MatrixXd waypoints(3, 2);
  waypoints << -1.0, 0.0, 5.0, 0.0, 12.0, 1.5;  // [m]; a smooth curve is fitted through them
  const ReferencePathd path(waypoints);
  ControllerSettingsd settings;  // thesis defaults: Ts 0.05 s, Np 25
  MpcControllerd mpc(VehicleParametersd{}, path, settings);
  mpc.set_obstacles({Obstacled::box(3.0, 0.02, 0.14, 0.14)});  // centre x, y, length, width [m]
  const KinematicBicycled car;                                 // stands in for the real vehicle
  Pose2d pose{0.0, 0.3, 0.0};                                  // 0.3 m left of the path
  for (int k = 0; k < 300; ++k) {
    const StepResultd& r = mpc.step(pose, 0.5);  // measured pose, speed [m/s]
    if (k % 50 == 0)
      std::printf("s %5.2f  e_y %+.3f m  steer %+.3f rad  %s\n", r.frenet.s, r.frenet.e_y,
                  r.steering, to_string(r.status));
    pose = car.rk4_step(pose, r.steering, 0.5, settings.sample_time);
  }
  return std::abs(mpc.result().frenet.e_y) < 0.02 ? 0 : 1;  // back on the path
}
