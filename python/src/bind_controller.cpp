// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// MpcController and StepResult (docs/python.md, "The controller").

#include "bind_common.hpp"

#include <pathmpc/controller.hpp>

namespace pathmpc {
namespace python {

namespace {

using Controller = MpcController<Real>;
using Result = StepResult<Real>;

/// A Pose2, or any sequence of three numbers (x, y, yaw).
Pose2<Real> pose_from(const py::handle& h) {
  if (py::isinstance<Pose2<Real>>(h)) return h.cast<Pose2<Real>>();
  if (!py::isinstance<py::sequence>(h) || py::len(h) != 3)
    throw py::type_error("pose: expected a Pose2 or a sequence (x, y, yaw), got " +
                         std::string(py::repr(h)));
  const py::sequence s = py::reinterpret_borrow<py::sequence>(h);
  return Pose2<Real>{s[0].cast<Real>(), s[1].cast<Real>(), s[2].cast<Real>()};
}

/// A list of Obstacle, or a (K, 5) array of x, y, length, width, yaw.
std::vector<Obstacle<Real>> obstacles_from(const py::handle& h) {
  std::vector<Obstacle<Real>> out;
  if (py::isinstance<py::array>(h)) {
    const MatrixX<Real> a = h.cast<MatrixX<Real>>();
    if (a.size() > 0 && a.cols() != 5)
      throw py::value_error("obstacles: expected a (K, 5) array (x, y, length, width, yaw), got " +
                            std::to_string(a.rows()) + " x " + std::to_string(a.cols()));
    for (Index i = 0; i < (a.size() > 0 ? a.rows() : 0); ++i)
      out.push_back({a(i, 0), a(i, 1), a(i, 2), a(i, 3), a(i, 4)});
    return out;
  }
  for (const py::handle& o : h) out.push_back(o.cast<Obstacle<Real>>());
  return out;
}

void bind_step_result(py::module_& m) {
  // Arrays are read-only views into the result object (no copies); step() returns a new result
  // object each time, so a result kept from an earlier step does not change.
  py::class_<Result>(m, "StepResult", "Output of one MpcController.step().")
      .def_readonly("steering", &Result::steering, "command u_0 [rad]")
      .def_readonly("steering_increment", &Result::steering_increment, "u_0 - u_prev [rad]")
      .def_readonly("acceleration", &Result::acceleration, "a_0 [m/s^2] (longitudinal)")
      .def_readonly("status", &Result::status)
      .def_readonly("motion", &Result::motion)
      .def_readonly("qp_status", &Result::qp_status)
      .def_readonly("qp_iterations", &Result::qp_iterations)
      .def_readonly("max_slack", &Result::max_slack)
      .def_readonly("relaxed_stages", &Result::relaxed_stages)
      .def_readonly("first_relaxed_stage", &Result::first_relaxed_stage)
      .def_readonly("closed_stages", &Result::closed_stages)
      .def_readonly("projection_status", &Result::projection_status)
      .def_readonly("frenet", &Result::frenet, "the measured pose in path coordinates")
      .def_readonly("predicted_start", &Result::predicted_start, "after delay compensation")
      .def_readonly("ds", &Result::ds, "[m] the stages' spacing")
      .def_readonly("predicted_s", &Result::predicted_s, "(N,) s_0 + (k+1) ds")
      .def_readonly("predicted_frenet", &Result::predicted_frenet, "(3, N): e_y, e_psi, u_k")
      .def_readonly("predicted_wheel_angle", &Result::predicted_wheel_angle, "(N,) [rad]")
      .def_readonly("predicted_speed", &Result::predicted_speed, "(N,) [m/s]")
      .def_readonly("speed_limit", &Result::speed_limit, "(N,) [m/s] the speed profile")
      .def_readonly("wheel_angle", &Result::wheel_angle, "[rad] at the measurement")
      .def_readonly("predicted_world", &Result::predicted_world, "(3, N): x, y, yaw")
      .def_readonly("corridor_lower", &Result::corridor_lower, "(N,) [m]")
      .def_readonly("corridor_upper", &Result::corridor_upper, "(N,) [m]")
      .def_readonly("body_bound", &Result::body_bound, "(2P, N) [m]")
      .def_readonly("stage_violation", &Result::stage_violation, "(N,)")
      .def_readonly("time_project_linearise_us", &Result::time_project_linearise_us)
      .def_readonly("time_condense_us", &Result::time_condense_us)
      .def_readonly("time_solve_us", &Result::time_solve_us)
      .def_readonly("time_total_us", &Result::time_total_us)
      .def("__repr__", [](const Result& r) {
        return "StepResult(status=" + std::string(to_string(r.status)) +
               ", steering=" + std::to_string(r.steering) +
               ", acceleration=" + std::to_string(r.acceleration) + ")";
      });
  using I = ObstacleInterval<Real>;
  py::class_<I>(m, "ObstacleInterval", "An inflated obstacle in path coordinates.")
      .def_readonly("s_min", &I::s_min)
      .def_readonly("s_max", &I::s_max)
      .def_readonly("ey_min", &I::ey_min)
      .def_readonly("ey_max", &I::ey_max)
      .def_readonly("s_center", &I::s_center)
      .def_readonly("ey_center", &I::ey_center)
      .def_readonly("relevant", &I::relevant)
      .def_readonly("closes_road", &I::closes_road);
}

Result step(Controller& c, const py::handle& pose, Real speed, std::optional<Real> wheel) {
  const Pose2<Real> p = pose_from(pose);
  return wheel ? c.step(p, speed, *wheel) : c.step(p, speed);
}

void bind_mpc_controller(py::module_& m) {
  py::class_<Controller>(m, "MpcController",
                         "Receding-horizon MPC for path tracking and obstacle avoidance. It keeps "
                         "its own copy of the path.")
      .def(py::init<const VehicleParameters<Real>&, const ReferencePath<Real>&,
                    const ControllerSettings<Real>&>(),
           "vehicle"_a, "path"_a, "settings"_a = ControllerSettings<Real>{},
           "Raises ValueError for bad parameters or settings, naming the field.")
      .def("step", &step, "pose"_a, "speed"_a, "wheel_angle"_a = py::none(),
           "One control step for the measured rear-axle pose (Pose2 or (x, y, yaw)) and speed "
           "[m/s], optionally with the measured wheel angle [rad]. Returns a new StepResult. "
           "Never raises for bad measurements: the status says what happened.")
      .def(
          "set_obstacles",
          [](Controller& c, const py::handle& obstacles) {
            c.set_obstacles(obstacles_from(obstacles));
          },
          "obstacles"_a, "A list of Obstacle or a (K, 5) array (x, y, length, width, yaw).")
      .def(
          "set_obstacle_side",
          [](Controller& c, Index i, PassSide side) {
            if (i < 0 || i >= Index(c.corridor().obstacles().size()))
              throw py::index_error("set_obstacle_side: no obstacle " + std::to_string(i));
            c.set_obstacle_side(i, side);
          },
          "index"_a, "side"_a)
      .def(
          "obstacle_side",
          [](const Controller& c, Index i) {
            if (i < 0 || i >= Index(c.corridor().obstacles().size()))
              throw py::index_error("obstacle_side: no obstacle " + std::to_string(i));
            return c.corridor().side(i);
          },
          "index"_a, "The side chosen (or pinned) for obstacle i.")
      .def("set_path", &Controller::set_path, "path"_a, "Replaces the path (a copy is kept).")
      .def("reset", &Controller::reset, "steering"_a = 0.0,
           "Forgets the warm start and the plan; the previous steering becomes `steering`.")
      .def_property_readonly("settings", &Controller::settings)
      .def_property_readonly("vehicle", &Controller::vehicle)
      .def_property_readonly("path", &Controller::path, py::return_value_policy::reference_internal,
                             "The controller's own copy of the path.")
      .def_property_readonly("result", &Controller::result, py::return_value_policy::copy,
                             "A copy of the last step's result.")
      .def_property_readonly("obstacle_intervals", &Controller::obstacle_intervals)
      .def_property_readonly("last_qp", &Controller::last_qp, py::return_value_policy::copy,
                             "A copy of the last step's QP (QpProblem).");
}

}  // namespace

void bind_controller(py::module_& m) {
  bind_step_result(m);
  bind_mpc_controller(m);
}

}  // namespace python
}  // namespace pathmpc
