// The thesis scenario shared by the controller tests: straight path along x from -1 to 10 m.
#pragma once

#include <pathmpc/bicycle.hpp>
#include <pathmpc/controller.hpp>

#include <vector>

namespace pathmpc_test {

template <typename S>
pathmpc::ReferencePath<S> thesis_path() {
  pathmpc::MatrixX<S> wp(2, 2);
  wp << S(-1), S(0), S(10), S(0);
  return pathmpc::ReferencePath<S>(wp);
}

template <typename S>
std::vector<pathmpc::Obstacle<S>> thesis_obstacles() {
  return {{S(2.0), S(0.03), S(0.14), S(0.14), S(0)},
          {S(4.0), S(-0.03), S(0.14), S(0.14), S(0)},
          {S(6.0), S(0.0), S(0.14), S(0.14), S(0)}};
}

template <typename S>
pathmpc::ControllerSettings<S> thesis_settings() {
  pathmpc::ControllerSettings<S> s;  // defaults are the thesis scenario
  s.corridor.road_left = S(1);
  s.corridor.road_right = S(1);
  return s;
}

/// Drives the nonlinear bicycle (RK4, 10 substeps) with the controller's commands.
template <typename S>
struct SimpleLoop {
  pathmpc::KinematicBicycle<S> car;
  pathmpc::Pose2<S> pose;
  S speed{S(0.5)};
  explicit SimpleLoop(const pathmpc::Pose2<S>& start)
      : car(pathmpc::VehicleParameters<S>{}), pose(start) {}
  void advance(S steering, S dt) {
    for (int i = 0; i < 10; ++i) pose = car.rk4_step(pose, steering, speed, dt / S(10));
  }
};

}  // namespace pathmpc_test
