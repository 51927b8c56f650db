// Example 05: the controller in float.
//
// Every class is a template on the scalar type. float halves the memory and is faster where
// doubles are slow (many microcontrollers); the QP tolerances become 1e-5
// (QpDefaultTolerances<float>) and the path is fitted in double, then stored in float. Keep the
// coordinates local: a float resolves 0.06 mm at 1 km from the origin (docs/integration.md).
// Here the loop of examples/00_readme.cpp runs in float and in double.
// Exit status 0 when the two trajectories agree within 1 mm and the float car is back on the
// path.
#include <pathmpc/pathmpc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

using namespace pathmpc;

namespace {

struct Run {
  std::vector<double> y;  // [m] the lateral position after every step
  double final_e_y;       // [m]
};

// The loop of 00_readme.cpp in Scalar.
template <typename Scalar>
Run drive() {
  MatrixX<Scalar> waypoints(3, 2);
  waypoints << Scalar(-1), Scalar(0), Scalar(5), Scalar(0), Scalar(12), Scalar(1.5);
  const ReferencePath<Scalar> path(waypoints);
  ControllerSettings<Scalar> settings;
  MpcController<Scalar> mpc(VehicleParameters<Scalar>{}, path, settings);
  mpc.set_obstacles({{Scalar(3), Scalar(0.02), Scalar(0.14), Scalar(0.14), Scalar(0)}});
  const KinematicBicycle<Scalar> car;
  const Scalar v(0.5);
  Pose2<Scalar> pose{Scalar(0), Scalar(0.3), Scalar(0)};
  Run run{{}, 0.0};
  for (int k = 0; k < 300; ++k) {
    const StepResult<Scalar>& r = mpc.step(pose, v);
    pose = car.rk4_step(pose, r.steering, v, settings.sample_time);
    run.y.push_back(double(pose.y));
  }
  run.final_e_y = double(mpc.result().frenet.e_y);
  std::printf("%-6s: final e_y %+.5f m, %s\n", sizeof(Scalar) == 4 ? "float" : "double",
              run.final_e_y, to_string(mpc.result().status));
  return run;
}

}  // namespace

int main() {
  const Run in_float = drive<float>();
  const Run in_double = drive<double>();
  double largest = 0;  // [m] largest difference in y over the run
  for (std::size_t k = 0; k < in_float.y.size(); ++k)
    largest = std::max(largest, std::abs(in_float.y[k] - in_double.y[k]));
  const bool ok = largest < 1e-3 && std::abs(in_float.final_e_y) < 0.02;  // 00_readme's test
  std::printf("%s: float and double differ by at most %.2e m in y\n", ok ? "ok" : "FAIL", largest);
  return ok ? 0 : 1;
}
