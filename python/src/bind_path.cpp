// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// ReferencePath, Frenet coordinates and the projection (docs/python.md, "Paths").

#include "bind_common.hpp"

#include <pathmpc/frenet.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/path_csv.hpp>

#include <fstream>

namespace pathmpc {
namespace python {

namespace {

using Path = ReferencePath<Real>;
using Waypoints = Eigen::Matrix<Real, Eigen::Dynamic, 2, Eigen::RowMajor>;

/// The C++ library evaluates a path only at finite s (a precondition); Python gets a ValueError.
Real checked_s(Real s) {
  if (!std::isfinite(s)) throw py::value_error("s must be finite, got " + std::to_string(s));
  return s;
}

Path make_path(const Eigen::Ref<const MatrixX<Real>>& waypoints, bool closed,
               const std::optional<VectorX<Real>>& width_right,
               const std::optional<VectorX<Real>>& width_left) {
  if (waypoints.cols() != 2)
    throw py::value_error("waypoints: expected an (N, 2) array, got " +
                          std::to_string(waypoints.rows()) + " x " +
                          std::to_string(waypoints.cols()));
  if (width_right.has_value() != width_left.has_value())
    throw py::value_error("width_right and width_left: give both or neither");
  const MatrixX<Real> wp = waypoints;
  if (width_right) return Path(wp, *width_right, *width_left, closed);
  return Path(wp, closed);
}

Path load_csv(const std::string& file, bool closed, Real scale) {
  if (!std::ifstream(file)) throw py::value_error("cannot open path file '" + file + "'");
  try {
    return load_path_csv<Real>(file, closed, scale);
  } catch (const std::invalid_argument&) {
    throw;
  } catch (const std::runtime_error& e) {  // malformed content: bad input, not a crash
    throw py::value_error(e.what());
  }
}

/// (M, 5) array of x, y, heading, curvature, curvature_derivative at each s.
py::array_t<Real> sample(const Path& p, const Eigen::Ref<const VectorX<Real>>& s) {
  py::array_t<Real> out({s.size(), Index(5)});
  auto o = out.mutable_unchecked<2>();
  for (Index i = 0; i < s.size(); ++i) {
    const PathPoint<Real> q = p.evaluate(checked_s(s(i)));
    o(i, 0) = q.x;
    o(i, 1) = q.y;
    o(i, 2) = q.heading;
    o(i, 3) = q.curvature;
    o(i, 4) = q.curvature_derivative;
  }
  return out;
}

Waypoints waypoints_of(const Path& p) {
  Waypoints w(p.num_waypoints(), 2);
  for (Index i = 0; i < p.num_waypoints(); ++i) w.row(i) = p.waypoint(i).transpose();
  return w;
}

void bind_points(py::module_& m) {
  using PP = PathPoint<Real>;
  py::class_<PP>(m, "PathPoint", "The path at one arc length.")
      .def_readonly("x", &PP::x)
      .def_readonly("y", &PP::y)
      .def_readonly("heading", &PP::heading)
      .def_readonly("curvature", &PP::curvature)
      .def_readonly("curvature_derivative", &PP::curvature_derivative)
      .def("__repr__", [](const PP& q) {
        return "PathPoint(x=" + std::to_string(q.x) + ", y=" + std::to_string(q.y) +
               ", heading=" + std::to_string(q.heading) +
               ", curvature=" + std::to_string(q.curvature) + ")";
      });
  using F = FrenetState<Real>;
  py::class_<F>(m, "FrenetState", "A pose in path coordinates: s [m], e_y [m], e_psi [rad].")
      .def(py::init([](Real s, Real e_y, Real e_psi) {
             return F{s, e_y, e_psi};
           }),
           "s"_a = 0.0, "e_y"_a = 0.0, "e_psi"_a = 0.0)
      .def_readwrite("s", &F::s)
      .def_readwrite("e_y", &F::e_y)
      .def_readwrite("e_psi", &F::e_psi)
      .def("__iter__", [](const F& f) { return py::iter(py::make_tuple(f.s, f.e_y, f.e_psi)); })
      .def("__repr__", [](const F& f) {
        return "FrenetState(s=" + std::to_string(f.s) + ", e_y=" + std::to_string(f.e_y) +
               ", e_psi=" + std::to_string(f.e_psi) + ")";
      });
  using R = ProjectionResult<Real>;
  py::class_<R>(m, "ProjectionResult", "Result of a projection onto the path.")
      .def_readonly("status", &R::status)
      .def_readonly("state", &R::state)
      .def_readonly("distance", &R::distance)
      .def_readonly("iterations", &R::iterations)
      .def_readonly("used_global_search", &R::used_global_search)
      .def("__repr__", [](const R& r) {
        return "ProjectionResult(status=" + std::string(to_string(r.status)) +
               ", s=" + std::to_string(r.state.s) + ", e_y=" + std::to_string(r.state.e_y) +
               ", e_psi=" + std::to_string(r.state.e_psi) + ")";
      });
}

void bind_reference_path(py::module_& m) {
  py::class_<Path>(m, "ReferencePath",
                   "A smooth reference path through waypoints, parameterised by arc length s [m]. "
                   "Its geometry is fixed at construction; set_speed_limits() is its only "
                   "change.")
      .def(py::init(&make_path), "waypoints"_a, "closed"_a = false, "width_right"_a = py::none(),
           "width_left"_a = py::none(),
           "Fits the path through an (N, 2) array of (x, y) [m]; optional road half-widths [m] "
           "per waypoint (both or neither). Raises ValueError for bad waypoints.")
      .def_static("from_csv", &load_csv, "file"_a, "closed"_a = false, "scale"_a = 1.0,
                  "Reads x,y[,width_right,width_left] rows from a CSV file and fits the path.")
      .def_property_readonly("length", &Path::length, "[m] total arc length (closed: one lap)")
      .def_property_readonly("closed", &Path::closed)
      .def_property_readonly("num_waypoints", &Path::num_waypoints)
      .def_property_readonly("has_widths", &Path::has_widths)
      .def_property_readonly("has_speed_limits", &Path::has_speed_limits)
      .def_property_readonly("waypoints", &waypoints_of, "(N, 2) array of the waypoints used")
      .def_property_readonly(
          "waypoint_s",
          [](const Path& p) {
            VectorX<Real> s(p.num_waypoints());
            for (Index i = 0; i < s.size(); ++i) s(i) = p.waypoint_s(i);
            return s;
          },
          "arc length at each waypoint [m]")
      .def(
          "evaluate", [](const Path& p, Real s) { return p.evaluate(checked_s(s)); }, "s"_a,
          "The PathPoint at arc length s.")
      .def("sample", &sample, "s"_a,
           "(M, 5) array: x, y, heading, curvature, curvature_derivative at each s.")
      .def(
          "wrap_s", [](const Path& p, Real s) { return p.wrap_s(checked_s(s)); }, "s"_a,
          "s wrapped to [0, length) on a closed path")
      .def("curvature", py::vectorize([](Path& p, Real s) { return p.curvature(checked_s(s)); }),
           "s"_a, "[1/m] at s (a float or an array)")
      .def("heading", py::vectorize([](Path& p, Real s) { return p.heading(checked_s(s)); }), "s"_a,
           "[rad] at s (a float or an array)")
      .def("width_left", py::vectorize([](Path& p, Real s) { return p.width_left(checked_s(s)); }),
           "s"_a)
      .def("width_right",
           py::vectorize([](Path& p, Real s) { return p.width_right(checked_s(s)); }), "s"_a)
      .def("speed_limit",
           py::vectorize([](Path& p, Real s) { return p.speed_limit(checked_s(s)); }), "s"_a,
           "[m/s] at s; inf without limits")
      .def("set_speed_limits", &Path::set_speed_limits, "limits"_a,
           "A speed limit [m/s] per waypoint (> 0, inf: none); an empty array removes them.")
      .def(
          "to_frenet",
          [](const Path& p, const py::handle& pose, const ProjectionSettings<Real>& settings) {
            FrenetProjector<Real> projector(p, settings);
            return projector.project(pose_from(pose));
          },
          "pose"_a, "settings"_a = ProjectionSettings<Real>{},
          "Projects a pose onto the path (a global search; FrenetProjector keeps a warm start).")
      .def(
          "to_pose",
          [](const Path& p, const FrenetState<Real>& f) {
            if (!(std::isfinite(f.s) && std::isfinite(f.e_y) && std::isfinite(f.e_psi)))
              throw py::value_error("to_pose: the Frenet state must be finite");
            return frenet_to_pose(p, f);
          },
          "state"_a, "The global pose of a Frenet state.")
      .def("__repr__", [](const Path& p) {
        return "ReferencePath(length=" + std::to_string(p.length()) +
               ", waypoints=" + std::to_string(p.num_waypoints()) +
               (p.closed() ? ", closed)" : ")");
      });
}

void bind_projector(py::module_& m) {
  using FP = FrenetProjector<Real>;
  py::class_<FP>(m, "FrenetProjector",
                 "Projects poses onto a path with a warm start from the last result. Keeps the "
                 "path alive.")
      .def(py::init<const Path&, ProjectionSettings<Real>>(), "path"_a,
           "settings"_a = ProjectionSettings<Real>{}, py::keep_alive<1, 2>())
      .def(
          "project",
          [](FP& p, const py::handle& pose, std::optional<Real> s_guess) {
            return s_guess ? p.project(pose_from(pose), *s_guess) : p.project(pose_from(pose));
          },
          "pose"_a, "s_guess"_a = py::none(),
          "Projects a pose (Pose2 or (x, y, yaw)), from s_guess or the last result's warm start.")
      .def("reset", &FP::reset, "Forget the warm start.")
      .def_property_readonly("path", &FP::path, py::return_value_policy::copy,
                             "A copy of the path.")
      .def_property_readonly("settings", &FP::settings, py::return_value_policy::copy)
      .def_property_readonly("has_warm_start", &FP::has_warm_start)
      .def_property_readonly("warm_start", &FP::warm_start);
}

}  // namespace

void bind_path(py::module_& m) {
  bind_points(m);
  bind_reference_path(m);
  bind_projector(m);
}

}  // namespace python
}  // namespace pathmpc
