// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The C++ side of test_controller.py's comparison: the controller of the README example (its
// path and obstacle; `longitudinal` as argv[1] turns on longitudinal control at 1 m/s cruise)
// steps through the poses read from stdin, one "x y yaw speed [wheel_angle]" per line, and prints
// per step: status, motion, qp_iterations, steering, acceleration; the N predicted e_y, e_psi, u
// and speed; the measured Frenet state and ds; per stage x, y, yaw, the corridor's lower and
// upper bound, the wheel angle and the violation; the body bounds (column-major), all with 17
// significant digits. The Python test builds the same controller
// through the bindings, feeds it the same poses and expects the same numbers, bit for bit.

#include <pathmpc/pathmpc.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  using namespace pathmpc;
  const bool longitudinal = argc > 1 && std::strcmp(argv[1], "longitudinal") == 0;
  MatrixX<double> waypoints(3, 2);
  waypoints << -1.0, 0.0, 5.0, 0.0, 12.0, 1.5;
  const ReferencePath<double> path(waypoints);
  ControllerSettings<double> settings;
  settings.longitudinal.enabled = longitudinal;
  VehicleParameters<double> vehicle;
  vehicle.steer_time_constant = 0.05;
  MpcController<double> mpc(vehicle, path, settings);
  mpc.set_obstacles({{3.0, 0.02, 0.14, 0.14, 0.0}, {6.0, -0.05, 0.2, 0.1, 0.3}});
  std::string line;
  while (std::getline(std::cin, line)) {
    // strtod, not operator>>, which does not read "nan" and "inf".
    std::istringstream in(line);
    std::vector<double> v;
    for (std::string token; in >> token;) v.push_back(std::strtod(token.c_str(), nullptr));
    if (v.size() < 4) return 2;
    const Pose2<double> pose{v[0], v[1], v[2]};
    const double speed = v[3];
    const bool measured = v.size() > 4;
    const double wheel = measured ? v[4] : 0.0;
    const StepResult<double>& r = measured ? mpc.step(pose, speed, wheel) : mpc.step(pose, speed);
    std::printf("%d %d %d %.17g %.17g", static_cast<int>(r.status), static_cast<int>(r.motion),
                r.qp_iterations, r.steering, r.acceleration);
    for (Index k = 0; k < r.predicted_frenet.cols(); ++k)
      std::printf(" %.17g %.17g %.17g %.17g", r.predicted_frenet(0, k), r.predicted_frenet(1, k),
                  r.predicted_frenet(2, k), r.predicted_speed(k));
    std::printf(" %.17g %.17g %.17g %.17g", r.frenet.s, r.frenet.e_y, r.frenet.e_psi, r.ds);
    for (Index k = 0; k < r.predicted_world.cols(); ++k)
      std::printf(" %.17g %.17g %.17g %.17g %.17g %.17g %.17g", r.predicted_world(0, k),
                  r.predicted_world(1, k), r.predicted_world(2, k), r.corridor_lower(k),
                  r.corridor_upper(k), r.predicted_wheel_angle(k), r.stage_violation(k));
    for (Index i = 0; i < r.body_bound.size(); ++i) std::printf(" %.17g", r.body_bound.data()[i]);
    std::printf("\n");
  }
  return 0;
}
