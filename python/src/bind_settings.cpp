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

void bind_vehicle(py::module_& m) {
  using V = VehicleParameters<Real>;
  SettingsClass<V>(m, "VehicleParameters",
                   "Geometry and actuator limits of the vehicle (SI units, radians). Defaults: "
                   "the thesis's 1:10 R/C car.")
      .field("wheelbase", &V::wheelbase, "l [m], rear axle to front axle, > 0")
      .field("width", &V::width, "[m], > 0")
      .field("length", &V::length, "[m] overall length, > 0")
      .field("rear_overhang", &V::rear_overhang, "[m] rear bumper behind the rear axle, >= 0")
      .field("max_steer", &V::max_steer, "[rad], in (0, pi/2)")
      .field("max_steer_rate", &V::max_steer_rate, "[rad/s], > 0")
      .field("steer_time_constant", &V::steer_time_constant,
             "tau [s] of the steering actuator's first-order lag, >= 0 (0: none)")
      .field("max_accel", &V::max_accel, "[m/s^2], > 0 (longitudinal control)")
      .field("max_decel", &V::max_decel, "[m/s^2], > 0 (longitudinal control)")
      .field("max_lat_accel", &V::max_lat_accel, "[m/s^2], > 0; inf: no limit");
}

void bind_weights(py::module_& m) {
  using W = CostWeights<Real>;
  SettingsClass<W>(m, "CostWeights", "Weights of the MPC cost (docs/formulation.md §10-11).")
      .field("e_y", &W::e_y, "Q1, lateral offset")
      .field("e_psi", &W::e_psi, "Q2, heading error")
      .field("steer", &W::steer, "Q4, steering relative to the reference steering")
      .field("steer_rate", &W::steer_rate, "R, steering increment per step, > 0")
      .field("terminal_e_y", &W::terminal_e_y, "extra weight on e_y at the last stage")
      .field("terminal_e_psi", &W::terminal_e_psi, "extra weight on e_psi at the last stage")
      .field("slack_linear", &W::slack_linear, "rho, exact-penalty weight of each slack")
      .field("slack_quadratic", &W::slack_quadratic, "q_eps, quadratic weight of each slack")
      .field("speed", &W::speed, "Qv on the speed's deviation from the profile (longitudinal)")
      .field("accel", &W::accel, "Qa on the acceleration (longitudinal)")
      .field("accel_rate", &W::accel_rate, "Ra on its change per stage (longitudinal), > 0");
}

void bind_projection_and_corridor(py::module_& m) {
  using P = ProjectionSettings<Real>;
  SettingsClass<P>(m, "ProjectionSettings", "Projection of a pose onto the path.")
      .field("max_distance", &P::max_distance, "[m] farther -> too_far_from_path, > 0")
      .field("search_window", &P::search_window, "[m] half-width of the local search, > 0")
      .field("max_iterations", &P::max_iterations,
             "Newton iterations per refinement, 1..limits.max_projection_iterations (100)")
      .field("global_fallback", &P::global_fallback, "scan the whole path when the local fails");
  using C = CorridorSettings<Real>;
  SettingsClass<C>(m, "CorridorSettings", "The corridor planner (docs/formulation.md §12).")
      .field("road_left", &C::road_left, "[m] centre line to the left road edge, > 0 (inf: none)")
      .field("road_right", &C::road_right, "[m] to the right road edge, > 0 (inf: none)")
      .field("use_path_widths", &C::use_path_widths, "take the edges from the path's widths")
      .field("center_tolerance", &C::center_tolerance, "[m] |ey_center| below: on the path")
      .field("turn_weight", &C::turn_weight, "w_turn of the side-selection cost, >= 0")
      .field("relevance_distance", &C::relevance_distance, "[m] farther obstacles are ignored")
      .field("boundary_samples", &C::boundary_samples,
             "samples per rectangle edge, 1..limits.max_boundary_samples (50)")
      .field("match_tolerance", &C::match_tolerance, "[m] a re-sent obstacle keeps its side")
      .field("preview_distance", &C::preview_distance, "[m] obstacle preview beyond the body")
      .field("preview_clearance", &C::preview_clearance, "[m] preview offset inside the bound");
}

void bind_qp_settings(py::module_& m) {
  using Q = QpSettings<Real>;
  SettingsClass<Q>(m, "QpSettings", "Settings of the active-set QP solver (relative tolerances).")
      .field("primal_tol", &Q::primal_tol, "relative constraint violation, > 0")
      .field("dual_tol", &Q::dual_tol, "relative multiplier sign / stationarity, > 0")
      .field("zero_tol", &Q::zero_tol, "linear dependence and pivot threshold, in (0, 1)")
      .field("max_iterations", &Q::max_iterations, "working-set changes per solve, >= 1")
      .field("time_limit", &Q::time_limit, "[s] per solve, >= 0 (0: none)")
      .field("prox_eps", &Q::prox_eps, "first proximal weight (semidefinite H), relative")
      .field("prox_eps_min", &Q::prox_eps_min, "smallest proximal weight, <= prox_eps")
      .field("max_prox_iterations", &Q::max_prox_iterations, "proximal steps per solve, >= 1")
      .field("nonconvex_tol", &Q::nonconvex_tol, "eigenvalue bound of 'nonconvex', relative")
      .field("prox_eps_raise", &Q::prox_eps_raise, "factor raising eps, > 1")
      .field("prox_slow_ratio", &Q::prox_slow_ratio, "slow-step ratio, in (0, 1)")
      .field("prox_slow_steps", &Q::prox_slow_steps, "slow steps before eps shrinks, >= 1")
      .field("prox_eps_shrink", &Q::prox_eps_shrink, "factor shrinking eps, in (0, 1)");
}

void bind_controller_settings(py::module_& m) {
  using L = LongitudinalSettings<Real>;
  SettingsClass<L>(m, "LongitudinalSettings",
                   "Longitudinal control: the acceleration in the same QP (formulation §17).")
      .field("enabled", &L::enabled, "decide the acceleration too")
      .field("cruise_speed", &L::cruise_speed, "[m/s] desired speed, > 0")
      .field("stage_length", &L::stage_length, "[m] fixed stage spacing, >= 0 (0: cruise * Ts)")
      .field("max_accel_increment", &L::max_accel_increment,
             "[m/s^2] per stage, 0 (no limit) or >= max_decel")
      .field("standstill_speed", &L::standstill_speed, "[m/s] at or below: 'stopped'");
  using S = ControllerSettings<Real>;
  SettingsClass<S> s(m, "ControllerSettings",
                     "Everything the controller needs besides the vehicle and the path. Defaults: "
                     "the thesis's reference scenario.");
  s.field("sample_time", &S::sample_time, "Ts [s], >= limits.min_sample_time (0.001)")
      .field("horizon", &S::horizon, "Np, number of stages, 1..limits.max_horizon (100)")
      .field("weights", &S::weights, "CostWeights")
      .field("max_steer_increment", &S::max_steer_increment, "du_max [rad] per step, > 0")
      .field("linearisation", &S::linearisation, "Linearisation.fixed or .moving")
      .field("discretisation", &S::discretisation, "Discretisation.euler or .exact")
      .field("safety_margin", &S::safety_margin, "[m] body distance kept from obstacles, >= 0")
      .field("body_points_per_side", &S::body_points_per_side,
             "constrained points per side, 2..limits.max_body_points_per_side (10)")
      .field("delay_steps", &S::delay_steps,
             "input delay [samples] compensated, 0..limits.max_delay_steps (100)")
      .field("min_speed", &S::min_speed, "[m/s] > 0 (see the C++ documentation)")
      .field("steer_reference_from_curvature", &S::steer_reference_from_curvature,
             "Q4 penalises u - atan(l kappa), not u")
      .field("relaxed_threshold", &S::relaxed_threshold, "[m or rad] a larger slack: 'relaxed'")
      .field("max_obstacles", &S::max_obstacles,
             "obstacles storable without reallocation, 0..limits.max_obstacles (1000)")
      .field("projection", &S::projection, "ProjectionSettings")
      .field("corridor", &S::corridor, "CorridorSettings")
      .field("qp", &S::qp,
             "QpSettings (max_iterations 500; at most limits.max_controller_qp_iterations, 1000)")
      .field("longitudinal", &S::longitudinal, "LongitudinalSettings");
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
  bind_vehicle(m);
  bind_weights(m);
  bind_projection_and_corridor(m);
  bind_qp_settings(m);
  bind_controller_settings(m);
  bind_obstacle_and_pose(m);
}

}  // namespace python
}  // namespace pathmpc
