// Example 02: obstacles, and choosing the side on which one is passed.
//
// A 0.14 m box sits on the centre line of a straight path. The controller keeps the car's body
// (points along both of its sides) out of the box grown by settings.safety_margin (a soft
// corridor on the body points' lateral offsets). Which side it passes on is its own choice unless a
// behaviour planner pins it with set_obstacle_side(index, PassSide::left / right) (index into the
// last set_obstacles()). Here the side is pinned both ways in turn; the car must pass on that side,
// clear of the box, and return to the path.
// Exit status 0 when both runs pass on the pinned side without touching the inflated box.
#include <pathmpc/pathmpc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace pathmpc;

namespace {

const Obstacle<double> box{3.0, 0.0, 0.14, 0.14, 0.0};  // x, y, length, width, yaw [m, rad]

struct Pass {
  double e_y_at_box;  // [m] the car's smallest |e_y| while beside the box, signed
  double final_e_y;   // [m] at the end of the run
};

// Drives 6 m past the box with its side pinned.
Pass drive(PassSide side) {
  MatrixX<double> waypoints(2, 2);
  waypoints << -1.0, 0.0, 10.0, 0.0;
  ControllerSettings<double> settings;
  settings.horizon = 35;  // 0.875 m look-ahead: time to swing out
  settings.safety_margin = 0.02;
  MpcController<double> mpc(VehicleParameters<double>{}, ReferencePath<double>(waypoints),
                            settings);
  mpc.set_obstacles({box});
  mpc.set_obstacle_side(0, side);
  const KinematicBicycle<double> car;
  Pose2<double> pose{0.0, 0.0, 0.0};
  Pass pass{side == PassSide::left ? 1e9 : -1e9, 0.0};
  while (pose.x < 6.0) {
    const StepResult<double>& r = mpc.step(pose, 0.5);
    if (std::abs(pose.x - box.x) <= box.length / 2)  // beside the box
      pass.e_y_at_box = side == PassSide::left ? std::min(pass.e_y_at_box, r.frenet.e_y)
                                               : std::max(pass.e_y_at_box, r.frenet.e_y);
    pose = car.rk4_step(pose, r.steering, 0.5, settings.sample_time);
  }
  pass.final_e_y = mpc.result().frenet.e_y;
  std::printf("pinned %-5s: e_y beside the box %+.3f m, at the end %+.3f m\n", to_string(side),
              pass.e_y_at_box, pass.final_e_y);
  return pass;
}

}  // namespace

int main() {
  // The car's rear-axle centre must stay outside the box grown by half the car's width (0.1 m);
  // the safety margin (0.02 m) is the controller's cushion on top, so it is not required here.
  const double clear = box.width / 2 + VehicleParameters<double>{}.width / 2;
  const Pass left = drive(PassSide::left);
  const Pass right = drive(PassSide::right);
  const bool ok = left.e_y_at_box >= clear && right.e_y_at_box <= -clear &&
                  std::abs(left.final_e_y) < 0.05 && std::abs(right.final_e_y) < 0.05;
  std::printf("%s: passes on the pinned side, at least %.2f m from the centre line\n",
              ok ? "ok" : "FAIL", clear);
  return ok ? 0 : 1;
}
