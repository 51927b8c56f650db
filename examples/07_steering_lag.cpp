// Example 07: a steering actuator that lags the command.
//
// Servos and steering racks follow a command roughly as a first-order lag. Here the simulated
// plant's wheels lag with a time constant of 0.12 s. Declared to the controller
// (VehicleParameters::steer_time_constant), the lag becomes part of its prediction: the wheel
// angle is a state, estimated from the commands sent (StepResult::wheel_angle) or taken from a
// steering-angle sensor (the step() overload with the measured angle). Not declared, the
// controller expects the wheels to follow at once and overshoots the path after recovering from a
// 0.4 m offset.
// Exit status 0 when both declared runs overshoot less than the undeclared one, by under 1 mm,
// and the estimate follows the real wheel angle.
#include <pathmpc/pathmpc.hpp>
#include <pathmpc/sim/plant.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace pathmpc;

namespace {

constexpr double kLag = 0.12;  // [s] the plant's steering time constant

struct Recovery {
  double overshoot;       // [m] largest e_y on the far side of the path (the start is on the left)
  double estimate_error;  // [rad] largest |wheel estimate - real wheel angle|
};

enum class Model { undeclared, declared, declared_and_measured };

Recovery drive(Model model) {
  MatrixX<double> waypoints(2, 2);
  waypoints << -1.0, 0.0, 12.0, 0.0;
  VehicleParameters<double> vehicle;  // the controller's model of the car
  if (model != Model::undeclared) vehicle.steer_time_constant = kLag;
  MpcController<double> mpc(vehicle, ReferencePath<double>(waypoints));
  sim::PlantSettings<double> plant_settings;
  plant_settings.vehicle.steer_time_constant = kLag;  // the real car lags either way
  sim::Plant<double> plant(plant_settings);
  plant.reset(Pose2<double>{0.0, 0.4, 0.0});
  Recovery rec{0.0, 0.0};
  for (int k = 0; k < 300; ++k) {
    const double wheel = plant.steering();  // what a steering-angle sensor would read
    const StepResult<double>& r = model == Model::declared_and_measured
                                      ? mpc.step(plant.measured_pose(), 0.5, wheel)
                                      : mpc.step(plant.measured_pose(), 0.5);
    rec.overshoot = std::max(rec.overshoot, -r.frenet.e_y);
    rec.estimate_error = std::max(rec.estimate_error, std::abs(r.wheel_angle - wheel));
    plant.step(r.steering, 0.5, mpc.settings().sample_time);
  }
  const char* names[] = {"lag not declared", "lag declared, estimated", "lag declared, measured"};
  std::printf("%-24s overshoot %.4f m, wheel estimate off by up to %.4f rad\n",
              names[static_cast<int>(model)], rec.overshoot, rec.estimate_error);
  return rec;
}

}  // namespace

int main() {
  std::printf("plant steering lag: %.2f s\n", kLag);
  const Recovery undeclared = drive(Model::undeclared);
  const Recovery estimated = drive(Model::declared);
  const Recovery measured = drive(Model::declared_and_measured);
  const bool ok = estimated.overshoot < undeclared.overshoot && estimated.overshoot < 1e-3 &&
                  measured.overshoot < undeclared.overshoot && measured.overshoot < 1e-3 &&
                  estimated.estimate_error < 1e-9;
  std::printf("%s: declaring the lag removes the overshoot (%.4f and %.4f against %.4f m)\n",
              ok ? "ok" : "FAIL", estimated.overshoot, measured.overshoot, undeclared.overshoot);
  return ok ? 0 : 1;
}
