// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// MpcController and StepResult (docs/python.md, "The controller").

#include "in_use.hpp"

#include <pathmpc/controller.hpp>

namespace pathmpc {
namespace python {

namespace {

using Controller = PyController;
using Result = StepResult<Real>;

/// A list of Obstacle, or a (K, 5) array of x, y, length, width, yaw.
std::vector<Obstacle<Real>> obstacles_from(const py::handle& h) {
  std::vector<Obstacle<Real>> out;
  if (py::isinstance<py::array>(h)) {
    const py::array a = py::reinterpret_borrow<py::array>(h);
    if (a.ndim() != 2 || (a.shape(0) > 0 && a.shape(1) != 5))
      throw py::value_error(
          "obstacles: expected a (K, 5) array (x, y, length, width, yaw), got "
          "shape " +
          std::string(py::str(h.attr("shape"))));
    const MatrixX<Real> m = h.cast<MatrixX<Real>>();
    for (Index i = 0; i < m.rows(); ++i)
      out.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3), m(i, 4)});
    return out;
  }
  if (!py::isinstance<py::iterable>(h))
    throw py::type_error("obstacles: expected a list of Obstacle or a (K, 5) array");
  for (const py::handle& o : h) {
    if (!py::isinstance<Obstacle<Real>>(o))
      throw py::type_error("obstacles: expected Obstacle items, got " + std::string(py::repr(o)));
    out.push_back(o.cast<Obstacle<Real>>());
  }
  return out;
}

void bind_step_result(py::module_& m) {
  using D = Disturbance<Real>;
  py::class_<D>(m, "Disturbance",
                "The constant disturbances of the lateral dynamics (formulation §20).")
      .def(py::init([](Real steer_offset, Real lateral_drift) {
             return D{steer_offset, lateral_drift};
           }),
           "steer_offset"_a = 0.0, "lateral_drift"_a = 0.0)
      .def_readwrite("steer_offset", &D::steer_offset,
                     "[rad] the road wheels steer at the wheel angle plus this")
      .def_readwrite("lateral_drift", &D::lateral_drift,
                     "[rad] e_y grows by this per metre of path beyond the model's rate")
      .def("__repr__", [](const D& d) {
        return "Disturbance(steer_offset=" + std::to_string(d.steer_offset) +
               ", lateral_drift=" + std::to_string(d.lateral_drift) + ")";
      });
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
      .def_readonly("actual_acceleration", &Result::actual_acceleration,
                    "[m/s^2] the estimated actual acceleration at the measurement")
      .def_property_readonly(
          "lateral_velocity", [](const Result& r) { return r.lateral_motion.lateral_velocity; },
          "[m/s] the rear-axle centre's lateral velocity at the measurement (measured or "
          "estimated)")
      .def_property_readonly(
          "yaw_rate", [](const Result& r) { return r.lateral_motion.yaw_rate; },
          "[rad/s] the yaw rate at the measurement (measured or estimated)")
      .def_readonly("disturbance", &Result::disturbance,
                    "the disturbances this step predicted with (Disturbance)")
      .def_readonly("disturbance_status", &Result::disturbance_status)
      .def_readonly("predicted_lateral_velocity", &Result::predicted_lateral_velocity, "(N,) [m/s]")
      .def_readonly("predicted_yaw_rate", &Result::predicted_yaw_rate, "(N,) [rad/s]")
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

Result step(Controller& c, const py::handle& pose, Real speed, std::optional<Real> wheel,
            std::optional<Real> lateral_velocity, std::optional<Real> yaw_rate) {
  c.require_idle("MpcController");
  Measurement<Real> m;
  m.pose = pose_from(pose);
  m.speed = speed;
  m.wheel_angle = wheel;
  m.lateral_velocity = lateral_velocity;
  m.yaw_rate = yaw_rate;
  return c.step(m);
}

/// Index i checked against the obstacles (IndexError rather than C++'s std::out_of_range).
Index obstacle_index(const Controller& c, Index i) {
  if (i < 0 || i >= Index(c.corridor().obstacles().size()))
    throw py::index_error("no obstacle " + std::to_string(i) + " (there are " +
                          std::to_string(c.corridor().obstacles().size()) + ")");
  return i;
}

void bind_mpc_controller(py::module_& m) {
  using VP = VehicleParameters<Real>;
  using CS = ControllerSettings<Real>;
  py::class_<Controller>(m, "MpcController",
                         "Receding-horizon MPC for path tracking and obstacle avoidance. It keeps "
                         "its own copy of the path.")
      .def(py::init<const VP&, const ReferencePath<Real>&, const CS&>(), "vehicle"_a, "path"_a,
           "settings"_a = CS{},
           "Raises ValueError for bad parameters or settings, naming the field.")
      .def("step", &step, "pose"_a, "speed"_a, "wheel_angle"_a = py::none(),
           "lateral_velocity"_a = py::none(), "yaw_rate"_a = py::none(),
           "One control step for the measured rear-axle pose (Pose2 or (x, y, yaw)) and speed "
           "[m/s], optionally with the measured wheel angle [rad] and, for the dynamic model, the "
           "rear-axle centre's lateral velocity [m/s] and the yaw rate [rad/s] (None: "
           "estimated). Returns a new StepResult. Never raises for bad measurements: the status "
           "says what happened.")
      .def(
          "set_obstacles",
          [](Controller& c, const py::handle& obstacles) {
            c.require_idle("MpcController");
            c.set_obstacles(obstacles_from(obstacles));
          },
          "obstacles"_a, "A list of Obstacle or a (K, 5) array (x, y, length, width, yaw).")
      .def(
          "set_obstacle_side",
          [](Controller& c, Index i, PassSide side) {
            c.require_idle("MpcController");
            c.set_obstacle_side(obstacle_index(c, i), side);
          },
          "index"_a, "side"_a, "Pins the side on which obstacle i is passed (undecided: free).")
      .def(
          "obstacle_side",
          [](const Controller& c, Index i) {
            c.require_idle("MpcController");
            return c.corridor().side(obstacle_index(c, i));
          },
          "index"_a, "The side chosen (or pinned) for obstacle i.")
      .def(
          "set_path",
          [](Controller& c, const ReferencePath<Real>& path) {
            c.require_idle("MpcController");
            c.set_path(path);
          },
          "path"_a, "Replaces the path (a copy is kept).")
      .def(
          "reset",
          [](Controller& c, Real steering) {
            c.require_idle("MpcController");
            c.reset(steering);
          },
          "steering"_a = 0.0,
          "Forgets the warm start and the plan; the previous steering becomes `steering`.")
      // Copies: the controller is sized for its settings, so they must not change under it.
      // Every read too (a run in another thread uses the controller without the GIL).
      .def_property_readonly(
          "settings",
          [](const Controller& c) {
            c.require_idle("MpcController");
            return c.settings();
          },
          "A copy of the settings.")
      .def_property_readonly(
          "vehicle",
          [](const Controller& c) {
            c.require_idle("MpcController");
            return c.vehicle();
          },
          "A copy of the parameters.")
      .def_property_readonly(
          "path",
          [](const Controller& c) {
            c.require_idle("MpcController");
            return c.path();
          },
          "A copy of the controller's path.")
      .def_property_readonly(
          "result",
          [](const Controller& c) {
            c.require_idle("MpcController");
            return c.result();
          },
          "A copy of the last step's result.")
      .def_property_readonly("obstacle_intervals",
                             [](const Controller& c) {
                               c.require_idle("MpcController");
                               return c.obstacle_intervals();
                             })
      .def_property_readonly(
          "disturbance",
          [](const Controller& c) {
            c.require_idle("MpcController");
            return c.disturbance();
          },
          "The disturbance estimate (Disturbance; zero with the estimator off).")
      .def(
          "set_disturbance",
          [](Controller& c, const Disturbance<Real>& d) {
            c.require_idle("MpcController");
            c.set_disturbance(d);  // std::invalid_argument becomes ValueError
          },
          "disturbance"_a,
          "Sets the disturbance estimate (e.g. saved from an earlier drive). Raises ValueError "
          "when the estimator is off or a value is beyond its bound.")
      .def(
          "reset_disturbance",
          [](Controller& c) {
            c.require_idle("MpcController");
            c.reset_disturbance();
          },
          "The disturbance estimate becomes zero.")
      .def_property_readonly(
          "last_qp",
          [](const Controller& c) {
            c.require_idle("MpcController");
            return c.last_qp();
          },
          "A copy of the last step's QP (QpProblem).");
}

}  // namespace

void bind_controller(py::module_& m) {
  bind_step_result(m);
  bind_mpc_controller(m);
}

}  // namespace python
}  // namespace pathmpc
