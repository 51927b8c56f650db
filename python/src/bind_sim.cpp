// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The simulator: Plant, SimulationSettings, run_closed_loop with the log as numpy arrays and the
// metrics as a dict (docs/python.md, "Simulation").

#include "in_use.hpp"
#include "sim_convert.hpp"

#include <pathmpc/controller.hpp>
#include <pathmpc/sim.hpp>

#include "runner.hpp"

namespace pathmpc {
namespace python {

namespace {

using Plant = PyPlant;

void bind_plant(py::module_& m) {
  py::enum_<sim::PlantModel> e_plantmodel(m, "PlantModel", "The simulated plant's vehicle model.");
  e_plantmodel.value("kinematic", sim::PlantModel::kinematic, "the kinematic bicycle")
      .value("single_track", sim::PlantModel::single_track,
             "the dynamic single-track vehicle (load transfer, tyres)");
  strict_enum(e_plantmodel);
  py::enum_<sim::TyreModel> e_tyremodel(m, "TyreModel",
                                        "The single-track plant's lateral tyre force.");
  e_tyremodel.value("linear", sim::TyreModel::linear, "cornering stiffness (CommonRoad's)")
      .value("magic_formula", sim::TyreModel::magic_formula,
             "Pacejka's magic formula, saturating at mu F_z");
  strict_enum(e_tyremodel);
  using PS = sim::PlantSettings<Real>;
  SettingsClass<PS>(m, "PlantSettings", "The simulated vehicle (its own, true parameters).")
      .fields_from_table();
  auto idle = [](const Plant& p) { p.require_idle("Plant"); };
  py::class_<Plant>(m, "Plant", "The simulated vehicle: true state, actuator, noisy measurement.")
      .def(py::init<const PS&>(), "settings"_a = PS{})
      .def(
          "reset",
          [idle](Plant& p, const py::handle& pose, Real steering, Real speed) {
            idle(p);
            p.reset(pose_from(pose), steering, speed);
          },
          "pose"_a, "steering"_a = 0.0, "speed"_a = 0.0,
          "Puts the vehicle at pose with the wheels at steering [rad] and the speed [m/s].")
      .def(
          "step",
          [idle](Plant& p, Real command, Real speed, Real dt) {
            idle(p);
            p.step(command, speed, dt);
          },
          "command"_a, "speed"_a, "dt"_a,
          "Advances by dt [s] at a constant speed with the steering command [rad].")
      .def(
          "drive",
          [idle](Plant& p, Real command, Real accel, Real dt) {
            idle(p);
            p.drive(command, accel, dt);
          },
          "command"_a, "accel_command"_a, "dt"_a,
          "Advances by dt [s] with the steering [rad] and acceleration [m/s^2] commands.")
      // Every read too: a run in another thread writes the plant without the GIL.
      .def_property_readonly(
          "settings", [idle](const Plant& p) { return (idle(p), p.settings()); },
          "A copy of the settings.")
      .def_property_readonly("true_pose",
                             [idle](const Plant& p) { return (idle(p), p.true_pose()); })
      .def_property_readonly(
          "substep_poses", [idle](const Plant& p) { return (idle(p), p.substep_poses()); },
          "The true poses at the ends of the last step's internal steps (a list of Pose2; the "
          "last is true_pose): the motion within the sample, on one circular arc between "
          "consecutive ones.")
      .def_property_readonly("measured_pose",
                             [idle](const Plant& p) { return (idle(p), p.measured_pose()); })
      .def_property_readonly(
          "steering", [idle](const Plant& p) { return (idle(p), p.steering()); },
          "[rad] the actuator's wheel angle (what a steering sensor reports)")
      .def_property_readonly(
          "road_wheel_angle", [idle](const Plant& p) { return (idle(p), p.road_wheel_angle()); },
          "[rad] the road wheels' angle: steering + PlantSettings.steer_offset")
      .def_property_readonly("applied_command",
                             [idle](const Plant& p) { return (idle(p), p.applied_command()); })
      .def_property_readonly(
          "speed", [idle](const Plant& p) { return (idle(p), p.speed()); }, "[m/s] true speed")
      .def_property_readonly("measured_speed",
                             [idle](const Plant& p) { return (idle(p), p.measured_speed()); })
      .def_property_readonly("acceleration",
                             [idle](const Plant& p) { return (idle(p), p.acceleration()); })
      .def_property_readonly(
          "yaw_rate", [idle](const Plant& p) { return (idle(p), p.yaw_rate()); },
          "[rad/s] the true yaw rate")
      .def_property_readonly(
          "lateral_velocity", [idle](const Plant& p) { return (idle(p), p.lateral_velocity()); },
          "[m/s] the true lateral velocity of the rear-axle centre in the body frame (left "
          "positive; 0 for the kinematic model)")
      .def_property_readonly(
          "measured_yaw_rate", [idle](const Plant& p) { return (idle(p), p.measured_yaw_rate()); },
          "[rad/s] the measured yaw rate (with noise_yaw_rate)")
      .def_property_readonly(
          "measured_lateral_velocity",
          [idle](const Plant& p) { return (idle(p), p.measured_lateral_velocity()); },
          "[m/s] the measured lateral velocity of the rear-axle centre (with "
          "noise_lateral_velocity)")
      .def_property_readonly(
          "grip_usage", [idle](const Plant& p) { return (idle(p), p.grip_usage()); },
          "the largest |F_y| / (mu F_z) of an axle over the last step (< 1: within the grip)")
      .def_property_readonly("time", [idle](const Plant& p) { return (idle(p), p.time()); })
      .def_property_readonly("distance_travelled",
                             [idle](const Plant& p) { return (idle(p), p.distance_travelled()); })
      .def(
          "copy", [idle](const Plant& p) { return (idle(p), Plant(p)); },
          "An independent copy (state too).");
}

void bind_simulation_settings(py::module_& m) {
  using SS = sim::SimulationSettings<Real>;
  SettingsClass<SS>(m, "SimulationSettings", "How long a closed-loop run lasts, what ends it.")
      .fields_from_table();
}

/// run_closed_loop() without the GIL (controller and plant flagged as in use, the path copied),
/// then the metrics as pathmpc-sim measures a run (tools::run_metrics()).
py::dict run(PyController& controller, PyPlant& plant, ReferencePath<Real> path,
             sim::SimulationSettings<Real> settings, const py::object& progress) {
  RunLock controller_lock(controller, "MpcController");
  RunLock plant_lock(plant, "Plant");
  settings.progress = row_callback(progress);
  sim::SimulationLog<Real> log;
  sim::Metrics<Real> metrics;
  {
    py::gil_scoped_release release;
    log = sim::run_closed_loop(controller, plant, path, settings);
    metrics = tools::run_metrics(log, controller, path, plant.settings().vehicle, settings.speed,
                                 settings.road_left, settings.road_right);
  }
  settings.progress = nullptr;  // its Python references go with the GIL held
  py::dict out = log_dict(log);
  out["metrics"] = metrics_dict(metrics);
  return out;
}

}  // namespace

void bind_sim(py::module_& m) {
  bind_plant(m);
  bind_simulation_settings(m);
  m.def("run_closed_loop", &run, "controller"_a, "plant"_a, "path"_a,
        "settings"_a = sim::SimulationSettings<Real>{}, "progress"_a = py::none(),
        "Runs controller and plant in closed loop along path (the GIL is released). Returns a "
        "dict: 'log' (a dict of numpy arrays, one per column), 'completed', 'stopped', "
        "'termination', 'end_time', and 'metrics' (a dict). progress(row_dict) is called with "
        "every row.");
}

}  // namespace python
}  // namespace pathmpc
