// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file python/src/sim_convert.hpp
/// The simulator's log and metrics as Python objects: the log as one numpy array per column
/// (the columns of SimulationLog::write_csv, in its order), the metrics as a dict with the names
/// and in the order of sim::for_each_field() (full precision; None where C++ has std::nullopt).

#include "bind_common.hpp"

#include <pathmpc/sim/metrics.hpp>

#include <memory>
#include <optional>
#include <vector>

namespace pathmpc {
namespace python {

/// The columns of log.csv in its order (SimulationLog::write_csv), as NUMBER(member) or
/// TEXT(member): one list for the row dict and the column arrays.
// clang-format off
#define PATHMPC_PY_LOG_COLUMNS(NUMBER, TEXT)                                                  \
  NUMBER(t) NUMBER(s) NUMBER(x) NUMBER(y) NUMBER(yaw) NUMBER(e_y) NUMBER(e_psi)                \
  NUMBER(e_y_measured) NUMBER(steering_command) NUMBER(steering_actual) TEXT(status)           \
  NUMBER(qp_iterations) NUMBER(solve_time_us) NUMBER(step_time_us) NUMBER(max_slack)           \
  NUMBER(speed) NUMBER(accel_command) NUMBER(accel_actual) TEXT(motion) NUMBER(yaw_rate)       \
  NUMBER(lateral_velocity) NUMBER(grip_usage)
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

/// The visitor of metrics_dict(): each field of sim::Metrics (sim::for_each_field()) as a Python
/// value under its name; numbers at full precision, None for std::nullopt, closest_pose as a
/// tuple (x, y, yaw), the status counts as a dict and the obstacles as a list of dicts.
class MetricsDictWriter {
 public:
  explicit MetricsDictWriter(py::dict& d) : d_(d) {}

  template <typename T>
  void operator()(const char* key, const T& value, sim::MetricUnit /*unit*/) {
    d_[key] = to_python(value);
  }

 private:
  template <typename T>
  static py::object to_python(const T& v) {
    return py::cast(v);  // bool, int, Index, Real, std::string, std::map<std::string, Index>
  }
  static py::object to_python(const std::optional<Real>& v) {
    return v ? py::object(py::float_(*v)) : py::object(py::none());
  }
  static py::object to_python(const Pose2<Real>& p) { return py::make_tuple(p.x, p.y, p.yaw); }
  static py::object to_python(const std::vector<sim::ObstacleMetrics<Real>>& obstacles) {
    py::list list;
    for (const auto& o : obstacles) {
      py::dict e;
      sim::for_each_field(o, MetricsDictWriter(e));
      list.append(e);
    }
    return list;
  }

  py::dict& d_;
};

/// The metrics as a dict: the keys of sim::for_each_field(), in its order (those of
/// Metrics::write_json() and of pathmpc-sim's summary.json).
inline py::dict metrics_dict(const sim::Metrics<Real>& m) {
  py::dict d;
  sim::for_each_field(m, MetricsDictWriter(d));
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
