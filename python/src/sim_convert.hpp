// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file python/src/sim_convert.hpp
/// The simulator's log and metrics as Python objects: the log as one numpy array per column
/// (the columns of SimulationLog::write_csv, in its order), the metrics as a dict with the names
/// of sim::Metrics (full precision; None where C++ has std::nullopt).

#include "bind_common.hpp"

#include <pathmpc/sim/metrics.hpp>

#include <memory>

namespace pathmpc {
namespace python {

inline py::dict row_dict(const sim::SimulationRow<Real>& r) {
  py::dict d;
  d["t"] = r.t;
  d["s"] = r.s;
  d["x"] = r.x;
  d["y"] = r.y;
  d["yaw"] = r.yaw;
  d["e_y"] = r.e_y;
  d["e_psi"] = r.e_psi;
  d["e_y_measured"] = r.e_y_measured;
  d["steering_command"] = r.steering_command;
  d["steering_actual"] = r.steering_actual;
  d["status"] = r.status;
  d["qp_iterations"] = r.qp_iterations;
  d["solve_time_us"] = r.solve_time_us;
  d["step_time_us"] = r.step_time_us;
  d["max_slack"] = r.max_slack;
  d["speed"] = r.speed;
  d["accel_command"] = r.accel_command;
  d["accel_actual"] = r.accel_actual;
  d["motion"] = r.motion;
  return d;
}

/// One column of the rows as a numpy array of T.
template <typename T, typename F>
py::array_t<T> column(const std::vector<sim::SimulationRow<Real>>& rows, F get) {
  py::array_t<T> a(static_cast<py::ssize_t>(rows.size()));
  auto v = a.template mutable_unchecked<1>();
  for (std::size_t i = 0; i < rows.size(); ++i) v(py::ssize_t(i)) = get(rows[i]);
  return a;
}

inline py::dict log_columns_dict(const std::vector<sim::SimulationRow<Real>>& rows) {
  using Row = sim::SimulationRow<Real>;
  py::dict d;
#define PATHMPC_PY_COLUMN(name, type) \
  d[#name] = column<type>(rows, [](const Row& r) { return r.name; })
  PATHMPC_PY_COLUMN(t, Real);
  PATHMPC_PY_COLUMN(s, Real);
  PATHMPC_PY_COLUMN(x, Real);
  PATHMPC_PY_COLUMN(y, Real);
  PATHMPC_PY_COLUMN(yaw, Real);
  PATHMPC_PY_COLUMN(e_y, Real);
  PATHMPC_PY_COLUMN(e_psi, Real);
  PATHMPC_PY_COLUMN(e_y_measured, Real);
  PATHMPC_PY_COLUMN(steering_command, Real);
  PATHMPC_PY_COLUMN(steering_actual, Real);
  std::vector<std::string> status, motion;
  for (const Row& r : rows) {
    status.push_back(r.status);
    motion.push_back(r.motion);
  }
  d["status"] = string_array(status);
  PATHMPC_PY_COLUMN(qp_iterations, int);
  PATHMPC_PY_COLUMN(solve_time_us, double);
  PATHMPC_PY_COLUMN(step_time_us, double);
  PATHMPC_PY_COLUMN(max_slack, Real);
  PATHMPC_PY_COLUMN(speed, Real);
  PATHMPC_PY_COLUMN(accel_command, Real);
  PATHMPC_PY_COLUMN(accel_actual, Real);
#undef PATHMPC_PY_COLUMN
  d["motion"] = string_array(motion);
  return d;
}

/// {"log": columns, "completed", "stopped", "termination", "end_time", "path_length",
/// "closed_path"}.
inline py::dict log_dict(const sim::SimulationLog<Real>& log) {
  py::dict d;
  d["log"] = log_columns_dict(log.rows);
  d["completed"] = log.completed;
  d["stopped"] = log.stopped;
  d["termination"] = log.termination;
  d["end_time"] = log.end_time;
  d["path_length"] = log.path_length;
  d["closed_path"] = log.closed_path;
  return d;
}

inline py::object optional_value(const std::optional<Real>& v) {
  return v ? py::object(py::float_(*v)) : py::object(py::none());
}

inline py::dict metrics_dict(const sim::Metrics<Real>& m) {
  py::dict d;
  d["steps"] = m.steps;
  d["completed"] = m.completed;
  d["termination"] = m.termination;
  d["outcome"] = m.outcome;
  d["time_s"] = m.time_s;
  d["distance_m"] = m.distance_m;
  d["settling_distance_m"] = optional_value(m.settling_distance_m);
  d["overshoot_m"] = m.overshoot_m;
  d["max_abs_e_y_m"] = m.max_abs_e_y_m;
  py::list obstacles;
  for (const auto& o : m.obstacles) {
    py::dict e;
    e["clearance_m"] = o.clearance_m;
    e["reference_point_clearance_m"] = o.reference_point_clearance_m;
    e["side"] = o.side;
    e["closest_row"] = o.closest_row;
    e["closest_s"] = o.closest_s;
    obstacles.append(e);
  }
  d["obstacles"] = obstacles;
  d["collisions"] = m.collisions;
  d["reference_point_collisions"] = m.reference_point_collisions;
  d["min_clearance_m"] = optional_value(m.min_clearance_m);
  d["max_clearance_m"] = optional_value(m.max_clearance_m);
  d["reference_point_min_clearance_m"] = optional_value(m.reference_point_min_clearance_m);
  d["reference_point_max_clearance_m"] = optional_value(m.reference_point_max_clearance_m);
  d["road_departure"] = m.road_departure;
  d["min_road_margin_m"] = optional_value(m.min_road_margin_m);
  d["reference_point_road_departure"] = m.reference_point_road_departure;
  d["reference_point_min_road_margin_m"] = optional_value(m.reference_point_min_road_margin_m);
  d["solve_time_median_us"] = m.solve_time_median_us;
  d["solve_time_p99_us"] = m.solve_time_p99_us;
  d["solve_time_max_us"] = m.solve_time_max_us;
  d["step_time_median_us"] = m.step_time_median_us;
  d["step_time_p99_us"] = m.step_time_p99_us;
  d["step_time_max_us"] = m.step_time_max_us;
  d["qp_iterations_median"] = m.qp_iterations_median;
  d["qp_iterations_max"] = m.qp_iterations_max;
  d["status_counts"] = m.status_counts;
  d["max_slack"] = m.max_slack;
  d["peak_lat_accel_m_s2"] = m.peak_lat_accel_m_s2;
  d["peak_lat_jerk_m_s3"] = m.peak_lat_jerk_m_s3;
  d["min_speed_m_s"] = m.min_speed_m_s;
  d["max_speed_m_s"] = m.max_speed_m_s;
  d["stop_clearance_m"] = optional_value(m.stop_clearance_m);
  return d;
}

/// Every this many rows a run takes the GIL back to see whether Ctrl-C was pressed.
inline constexpr int kSignalCheckRows = 64;

/// The row callback of a run without the GIL: the user's progress(row_dict), if any, and every
/// kSignalCheckRows rows a check for signals (KeyboardInterrupt), both with the GIL. A Python
/// exception ends the run and reaches the caller.
inline std::function<void(const sim::SimulationRow<Real>&)> row_callback(
    const py::object& progress) {
  auto rows = std::make_shared<int>(0);
  return [progress, rows](const sim::SimulationRow<Real>& row) {
    const bool check = ++*rows % kSignalCheckRows == 0;
    if (progress.is_none() && !check) return;
    py::gil_scoped_acquire gil;
    if (check && PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!progress.is_none()) progress(row_dict(row));
  };
}

}  // namespace python
}  // namespace pathmpc
