// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The settings structs and enums: VehicleParameters, ControllerSettings and what it nests,
// Obstacle, Pose2 (docs/python.md, "Settings").

#include "bind_common.hpp"

#include <pathmpc/controller.hpp>

namespace pathmpc {
namespace python {

namespace {

void bind_enums(py::module_& m) {
  py::enum_<Linearisation> e_linearisation(m, "Linearisation", "Where each stage is linearised.");
  e_linearisation.value("fixed", Linearisation::fixed, "the path's steady state")
      .value("moving", Linearisation::moving, "the previous prediction, shifted (LTV)");
  strict_enum(e_linearisation);
  py::enum_<Discretisation> e_discretisation(m, "Discretisation",
                                             "How each stage is discretised over ds.");
  e_discretisation.value("euler", Discretisation::euler, "forward Euler (the thesis)")
      .value("exact", Discretisation::exact, "zero-order hold (matrix exponential)");
  strict_enum(e_discretisation);
  py::enum_<ModelKind> e_modelkind(m, "ModelKind", "The prediction model.");
  e_modelkind.value("kinematic", ModelKind::kinematic, "the kinematic bicycle (no tyre slip)")
      .value("dynamic", ModelKind::dynamic, "the dynamic single-track model (linear tyres)");
  strict_enum(e_modelkind);
  py::enum_<PassSide> e_passside(m, "PassSide", "The side on which an obstacle is passed.");
  e_passside.value("undecided", PassSide::undecided)
      .value("left", PassSide::left)
      .value("right", PassSide::right);
  strict_enum(e_passside);
  py::enum_<ControllerStatus> e_controllerstatus(m, "ControllerStatus",
                                                 "How step() obtained its command.");
  e_controllerstatus.value("optimal", ControllerStatus::optimal)
      .value("relaxed", ControllerStatus::relaxed)
      .value("suboptimal", ControllerStatus::suboptimal)
      .value("fallback_shifted", ControllerStatus::fallback_shifted)
      .value("fallback_hold", ControllerStatus::fallback_hold)
      .value("invalid_input", ControllerStatus::invalid_input)
      .value("projection_failed", ControllerStatus::projection_failed)
      .value("emergency_braking", ControllerStatus::emergency_braking)
      .def_property_readonly(
          "usable", [](ControllerStatus s) { return usable(s); },
          "True when the command came from this step's optimisation.");
  strict_enum(e_controllerstatus);
  py::enum_<MotionStatus> e_motionstatus(m, "MotionStatus", "What the longitudinal plan does.");
  e_motionstatus.value("constant_speed", MotionStatus::constant_speed)
      .value("driving", MotionStatus::driving)
      .value("stopping", MotionStatus::stopping)
      .value("stopped", MotionStatus::stopped);
  strict_enum(e_motionstatus);
  py::enum_<DisturbanceStatus> e_disturbancestatus(m, "DisturbanceStatus",
                                                   "What the disturbance estimator did at a step.");
  for (const DisturbanceStatus s : EnumValues<DisturbanceStatus>::values)
    e_disturbancestatus.value(to_string(s), s);
  strict_enum(e_disturbancestatus);
  py::enum_<ProjectionStatus> e_projectionstatus(m, "ProjectionStatus",
                                                 "Outcome of a projection onto the path.");
  e_projectionstatus.value("ok", ProjectionStatus::ok)
      .value("too_far_from_path", ProjectionStatus::too_far_from_path)
      .value("before_start", ProjectionStatus::before_start)
      .value("beyond_end", ProjectionStatus::beyond_end)
      .value("invalid_input", ProjectionStatus::invalid_input)
      .def_property_readonly(
          "usable", [](ProjectionStatus s) { return usable(s); },
          "True when the state can be used (ok, before_start, beyond_end).");
  strict_enum(e_projectionstatus);
  py::enum_<QpStatus> e_qpstatus(m, "QpStatus", "Why the QP solver stopped.");
  e_qpstatus.value("optimal", QpStatus::optimal)
      .value("iteration_limit", QpStatus::iteration_limit)
      .value("time_limit", QpStatus::time_limit)
      .value("infeasible", QpStatus::infeasible)
      .value("nonconvex", QpStatus::nonconvex)
      .value("invalid_input", QpStatus::invalid_input)
      .value("cycling", QpStatus::cycling);
  strict_enum(e_qpstatus);
}

/// The settings structs: their fields, docstrings and rules from their settings tables.
void bind_setting_structs(py::module_& m) {
  SettingsClass<VehicleParameters<Real>>(m, "VehicleParameters",
                                         "Geometry and actuator limits of the vehicle (SI units, "
                                         "radians). Defaults: the thesis's 1:10 R/C car.")
      .fields_from_table();
  SettingsClass<CostWeights<Real>>(m, "CostWeights",
                                   "Weights of the MPC cost (docs/formulation.md §10-11).")
      .fields_from_table();
  SettingsClass<ProjectionSettings<Real>>(m, "ProjectionSettings",
                                          "Projection of a pose onto the path.")
      .fields_from_table();
  SettingsClass<CorridorSettings<Real>>(m, "CorridorSettings",
                                        "The corridor planner (docs/formulation.md §12).")
      .fields_from_table();
  SettingsClass<QpSettings<Real>>(m, "QpSettings",
                                  "Settings of the active-set QP solver (relative tolerances).")
      .fields_from_table();
  SettingsClass<LongitudinalSettings<Real>>(
      m, "LongitudinalSettings",
      "Longitudinal control: the acceleration in the same QP (formulation §17).")
      .fields_from_table();
  SettingsClass<DisturbanceSettings<Real>>(
      m, "DisturbanceSettings",
      "Offset-free tracking: the steering offset and lateral drift estimated (formulation §20).")
      .fields_from_table();
  using S = ControllerSettings<Real>;
  SettingsClass<S> s(m, "ControllerSettings",
                     "Everything the controller needs besides the vehicle and the path. Defaults: "
                     "the thesis's reference scenario.");
  s.fields_from_table();
  s.cls().def("stage_length", &S::stage_length,
              "[m] the stages' spacing with longitudinal control.");
}

void bind_obstacle_and_pose(py::module_& m) {
  using O = Obstacle<Real>;
  SettingsClass<O> o(m, "Obstacle", "An oriented rectangle in global coordinates [m, rad].");
  o.field("x", &O::x, "centre [m]")
      .field("y", &O::y, "centre [m]")
      .field("length", &O::length, "along its heading [m], >= 0")
      .field("width", &O::width, "across its heading [m], >= 0")
      .field("yaw", &O::yaw, "heading [rad]");
  o.cls().def_static("circle", &O::circle, "cx"_a, "cy"_a, "r"_a,
                     "A circle of radius r as the square that contains it.");

  using P = Pose2<Real>;
  py::class_<P>(m, "Pose2", "A planar pose: rear-axle centre [m] and heading [rad].")
      .def(py::init([](Real x, Real y, Real yaw) {
             return P{x, y, yaw};
           }),
           "x"_a = 0.0, "y"_a = 0.0, "yaw"_a = 0.0)
      .def_readwrite("x", &P::x)
      .def_readwrite("y", &P::y)
      .def_readwrite("yaw", &P::yaw)
      .def("to_tuple", [](const P& p) { return py::make_tuple(p.x, p.y, p.yaw); })
      .def("__iter__", [](const P& p) { return py::iter(py::make_tuple(p.x, p.y, p.yaw)); })
      .def("__repr__", [](const P& p) {
        return "Pose2(x=" + std::string(py::repr(py::float_(p.x))) +
               ", y=" + std::string(py::repr(py::float_(p.y))) +
               ", yaw=" + std::string(py::repr(py::float_(p.yaw))) + ")";
      });
}

}  // namespace

void bind_limits(py::module_& m) {
  py::module_ l = m.def_submodule(
      "limits", "The bounds of the size-like and time-like settings (C++: pathmpc/limits.hpp).");
  l.attr("max_horizon") = limits::max_horizon;
  l.attr("max_body_points_per_side") = limits::max_body_points_per_side;
  l.attr("max_delay_steps") = limits::max_delay_steps;
  l.attr("max_obstacles") = limits::max_obstacles;
  l.attr("max_boundary_samples") = limits::max_boundary_samples;
  l.attr("max_controller_qp_iterations") = limits::max_controller_qp_iterations;
  l.attr("max_projection_iterations") = limits::max_projection_iterations;
  l.attr("min_sample_time") = limits::min_sample_time;
  l.attr("max_run_steps") = limits::max_run_steps;
  l.attr("max_plant_internal_steps") = limits::max_plant_internal_steps;
}

void bind_settings(py::module_& m) {
  bind_limits(m);
  bind_enums(m);
  bind_setting_structs(m);
  bind_obstacle_and_pose(m);
}

}  // namespace python
}  // namespace pathmpc
