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

/// The columns of log.csv in its order (SimulationLog::write_csv), as NUMBER(member) or
/// TEXT(member): one list for the row dict and the column arrays.
// clang-format off
#define PATHMPC_PY_LOG_COLUMNS(NUMBER, TEXT)                                                  \
  NUMBER(t) NUMBER(s) NUMBER(x) NUMBER(y) NUMBER(yaw) NUMBER(e_y) NUMBER(e_psi)                \
  NUMBER(e_y_measured) NUMBER(steering_command) NUMBER(steering_actual) TEXT(status)           \
  NUMBER(qp_iterations) NUMBER(solve_time_us) NUMBER(step_time_us) NUMBER(max_slack)           \
  NUMBER(speed) NUMBER(accel_command) NUMBER(accel_actual) TEXT(motion)
// clang-format on

using LogRow = sim::SimulationRow<Real>;

/// One row as a dict (what a progress callback gets).
inline py::dict row_dict(const LogRow& r) {
  py::dict d;
#define PATHMPC_PY_FIELD(name) d[#name] = r.name;
  PATHMPC_PY_LOG_COLUMNS(PATHMPC_PY_FIELD, PATHMPC_PY_FIELD)
#undef PATHMPC_PY_FIELD
  return d;
}

/// One numeric column of the rows as a numpy array of its type.
template <typename T, typename F>
py::array_t<T> number_column(const std::vector<LogRow>& rows, F get) {
  py::array_t<T> a(static_cast<py::ssize_t>(rows.size()));
  auto v = a.template mutable_unchecked<1>();
  for (std::size_t i = 0; i < rows.size(); ++i) v(py::ssize_t(i)) = get(rows[i]);
  return a;
}

/// One text column as a numpy array of strings.
template <typename F>
py::array text_column(const std::vector<LogRow>& rows, F get) {
  std::vector<std::string> values;
  values.reserve(rows.size());
  for (const LogRow& r : rows) values.push_back(get(r));
  return string_array(values);
}

/// The rows as one array per column.
inline py::dict log_columns_dict(const std::vector<LogRow>& rows) {
  py::dict d;
#define PATHMPC_PY_NUMBER(name) \
  d[#name] = number_column<decltype(LogRow::name)>(rows, [](const LogRow& r) { return r.name; });
#define PATHMPC_PY_TEXT(name) d[#name] = text_column(rows, [](const LogRow& r) { return r.name; });
  PATHMPC_PY_LOG_COLUMNS(PATHMPC_PY_NUMBER, PATHMPC_PY_TEXT)
#undef PATHMPC_PY_NUMBER
#undef PATHMPC_PY_TEXT
  return d;
}

/// The trace (SimulationLog::trace, the true motion between the rows) as one numpy array per
/// field: t, x, y, yaw, row.
inline py::dict trace_dict(const std::vector<sim::TracePose<Real>>& trace) {
  const auto n = static_cast<py::ssize_t>(trace.size());
  py::array_t<Real> t(n), x(n), y(n), yaw(n);
  py::array_t<Index> row(n);
  auto vt = t.mutable_unchecked<1>(), vx = x.mutable_unchecked<1>(), vy = y.mutable_unchecked<1>(),
       vyaw = yaw.mutable_unchecked<1>();
  auto vrow = row.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const auto& p = trace[static_cast<std::size_t>(i)];
    vt(i) = p.t;
    vx(i) = p.x;
    vy(i) = p.y;
    vyaw(i) = p.yaw;
    vrow(i) = p.row;
  }
  py::dict d;
  d["t"] = t;
  d["x"] = x;
  d["y"] = y;
  d["yaw"] = yaw;
  d["row"] = row;
  return d;
}

/// {"log": columns, "trace": the motion between the rows (trace_dict()), "completed", "stopped",
/// "termination", "end_time", "path_length", "closed_path"}.
inline py::dict log_dict(const sim::SimulationLog<Real>& log) {
  py::dict d;
  d["log"] = log_columns_dict(log.rows);
  d["trace"] = trace_dict(log.trace);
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
    e["closest_t"] = o.closest_t;
    e["closest_pose"] = py::make_tuple(o.closest_pose.x, o.closest_pose.y, o.closest_pose.yaw);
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
