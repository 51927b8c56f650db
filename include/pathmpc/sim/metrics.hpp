// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file sim/metrics.hpp
/// The log of a closed-loop run (filled by run_closed_loop(), sim/closed_loop.hpp, or by hand)
/// and the figures of merit computed from it: the thesis's requirements (its §I-A: settling
/// distance, overshoot, obstacle clearance; no equation), collisions and road departures of the
/// vehicle's body (and of the rear-axle reference point the thesis measures), plus solver
/// statistics.
///
/// Definitions (s is the log's unwrapped arc length; "distance from the start" is s - s of the
/// first row; e_y is the true lateral offset of the rear-axle centre, positive left):
///  - influence zone of obstacle i: s in [s_min,i - Np ds - lookahead, s_max,i] of its inflated
///    interval (Np = horizon, ds = v Ts, lookahead = MetricsSettings::lookahead_m: how far beyond
///    its horizon the controller already reacts, controller_lookahead()); on a closed path modulo
///    the lap length. Intervals the controller ignores (relevant = false) have no zone.
///  - settling_distance_m: the distance from the start to the point after which |e_y| <=
///    settle_band (0.1 m) holds until the first row inside an influence zone (or the end of the
///    run). The point is interpolated linearly (in s) between the last row outside the band and
///    the next row. 0 when every row of that window is inside the band, or the window is empty;
///    empty (null) when its last row is outside the band (never settled).
///  - overshoot_m: the largest |e_y| reached after a sign change of e_y (between two rows of
///    opposite, non-zero sign; a zero keeps the previous sign) whose later row lies outside every
///    influence zone, up to the next sign change or the next row inside a zone. 0 when there is
///    no such sign change.
///  - the body: the vehicle's rectangle (VehicleParameters length x width, reaching
///    rear_overhang behind the rear axle) at a true pose (x, y, yaw of the rear-axle centre);
///    the reference point: the rear-axle centre itself.
///  - the motion: the true poses at all times of the run, not only at the rows. Each row's
///    pose is followed by the trace poses of its sample (SimulationLog::trace: the plant's
///    internal steps), and consecutive poses are joined by the circular arc that the plant drove
///    between them (detail/swept.hpp; exact up to RK4's error, as the plant holds the wheel
///    angle and the speed over an internal step). A log without a trace (built by hand) joins
///    consecutive rows by one such arc each: exact when the wheel angle and the speed were held
///    over the sample (an ideal servo at constant speed), an approximation otherwise. The motion
///    ends at the end of the last row's sample (with a trace) or at the last row (without).
///  - clearance_m of an obstacle: the minimum over the motion of the signed distance between
///    the body and the real (not inflated) obstacle rectangle; when they overlap it is minus the
///    separating-axis penetration depth (detail/geometry.hpp). It is found by branch and bound
///    (detail/swept.hpp: the signed distance is 1-Lipschitz in the largest displacement of a
///    body point) to within 1e-4 m of the minimum (never above it by more, never below it), so
///    a body that passes through a thin obstacle between two rows is a collision. collisions =
///    the number of obstacles with negative clearance_m: a collision is the body overlapping an
///    obstacle at any time. min_clearance_m / max_clearance_m: the smallest / largest
///    clearance_m over the obstacles.
///  - closest approach of an obstacle: where the motion attains its clearance_m: closest_t and
///    closest_pose; closest_row is the row whose sample holds it (its t <= closest_t <= the next
///    row's t); closest_s (and the e_y of side) are interpolated linearly in time between
///    closest_row's s (e_y) and the next row's, or closest_row's own after the last row.
///  - reference_point_clearance_m: the minimum over the rows (the samples, where the controller
///    constrains it; not between them) of the signed distance from the
///    reference point to the obstacle rectangle inflated by half the vehicle width only (not the
///    safety margin), taken exactly as the rounded rectangle (Minkowski sum with a disc of radius
///    width/2); negative inside. This is the thesis's measure (the controller keeps this point
///    out of the inflated obstacle). reference_point_collisions counts the negative ones;
///    reference_point_min/max_clearance_m are its extremes over the obstacles.
///  - side: "left" / "right" of the obstacle, relative to the path direction: the sign of e_y -
///    ey_center of its interval at the body's closest approach (e_y interpolated as closest_s).
///  - road margin of a point: min(left(s) - e_y, e_y + right(s)) of its path-frame coordinates
///    (s, e_y), where left / right are the road edges: MetricsSettings::road_left / road_right
///    when set, else the path's width_left(s) / width_right(s) (as run_closed_loop() bounds the
///    run); positive inside the road, negative outside. A body corner's (s, e_y) is the exact
///    projection of the world corner onto the path (FrenetProjector, warm-started at the row's
///    s); a corner that cannot be projected (non-finite pose) has margin -inf.
///  - min_road_margin_m: the smallest road margin of the four body corners at the rows and at
///    the trace poses (each internal step of the plant; the margin is smooth along the motion,
///    so these resolve its minimum to about the square of an internal step's travel times the
///    corner path's curvature). A sample's trace poses are skipped when its rows' margins, less
///    twice its body points' largest displacement (a margin that changes by at most 2 m per
///    metre of displacement: a road whose width changes by at most 1 m per metre), bound them
///    above the smallest margin found. road_departure = min_road_margin_m < 0: leaving the road
///    is a body corner crossing a road edge at any internal step.
///    reference_point_min_road_margin_m / reference_point_road_departure: the same for the
///    reference point, from the row's logged (s, e_y), at the rows only. run_closed_loop() ends a
///    run before logging a row whose reference point is off the road, so that departure shows in
///    the log's termination rather than here; the body's is measured on the motion it did log
///    (the last sample included). Both margins
///    are null (departure false) for an empty log, or when there is no road: the path has no
///    widths and neither edge is set.
///  - median, p99: percentile(values, 0.5) and percentile(values, 0.99), linear interpolation
///    between order statistics (see percentile()); the median of an even count is therefore the
///    mean of the two middle values.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/detail/geometry.hpp>
#include <pathmpc/detail/swept.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/path.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iomanip>
#include <limits>
#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace pathmpc {
namespace sim {

/// One sample of a closed-loop run: the state at time t and what the controller did with it.
template <typename Scalar>
struct SimulationRow {
  Scalar t{0};                 ///< [s] time of the sample
  Scalar s{0};                 ///< [m] arc length of the true pose, unwrapped over laps
  Scalar x{0};                 ///< [m] true pose of the rear-axle centre
  Scalar y{0};                 ///< [m]
  Scalar yaw{0};               ///< [rad]
  Scalar e_y{0};               ///< [m] true lateral offset, positive left
  Scalar e_psi{0};             ///< [rad] true heading error
  Scalar e_y_measured{0};      ///< [m] the controller's e_y (from the measured pose)
  Scalar steering_command{0};  ///< [rad] the controller's command at t
  Scalar steering_actual{0};   ///< [rad] the wheel angle at the end of the sample
  std::string status;          ///< to_string of the controller's status
  int qp_iterations{0};        ///< QP working-set changes of the step (0 when none was solved)
  double solve_time_us{0};     ///< [us] QP solve
  double step_time_us{0};      ///< [us] the whole controller step
  Scalar max_slack{0};         ///< [m or rad]
  Scalar speed{0};             ///< [m/s] true speed at t
  Scalar accel_command{0};     ///< [m/s^2] the controller's acceleration command (0 without)
  Scalar accel_actual{0};      ///< [m/s^2] the plant's acceleration at the end of the sample
  std::string motion;          ///< to_string of the controller's MotionStatus
  /// [rad/s] the plant's yaw rate at the end of the sample (PlantModel::single_track: its own;
  /// kinematic: v tan(delta) / l)
  Scalar yaw_rate{0};
  Scalar lateral_velocity{0};  ///< [m/s] the rear-axle centre's, at the end of the sample
  Scalar grip_usage{0};        ///< the largest |F_y| / (mu F_z) of an axle over the sample
};

/// A true pose between two samples of a run (SimulationLog::trace).
template <typename Scalar>
struct TracePose {
  Scalar t{0};    ///< [s] its time
  Scalar x{0};    ///< [m] true pose of the rear-axle centre
  Scalar y{0};    ///< [m]
  Scalar yaw{0};  ///< [rad]
  Index row{0};   ///< the row whose sample, from its t to the next row's, holds this pose
};

/// All rows of a run and how it ended.
template <typename Scalar>
struct SimulationLog {
  std::vector<SimulationRow<Scalar>> rows;  ///< one per controller step, in time order
  /// The true motion between the rows: the plant's pose at the end of each of its internal steps
  /// (Plant::substep_poses()), in time order, each with the row of its sample; the last of row
  /// k's is the pose of row k + 1 (or where the run ended, after the last row). Consecutive
  /// poses, from the row's pose on, are joined by the arcs that the plant drove
  /// (detail/swept.hpp). With more than 100 internal steps per sample run_closed_loop() keeps
  /// every m-th (and the last), at most 100: the arcs between them then approximate the motion
  /// (to the third order of their spacing where the wheel angle or the speed changes). Empty for a
  /// log built by hand: compute_metrics() then joins consecutive rows by one arc each (file
  /// comment). Not part of write_csv().
  std::vector<TracePose<Scalar>> trace;
  bool completed{false};  ///< the distance was travelled
  /// the run ended with the vehicle stopped before a closed corridor (longitudinal control)
  bool stopped{false};
  Scalar end_time{0};       ///< [s] when the run ended (the distance travelled, the stop, ...)
  std::string termination;  ///< why the run ended, in words
  Scalar path_length{0};    ///< [m] of the reference path (one lap if closed)
  bool closed_path{false};  ///< s wraps modulo path_length
  /// The plant was the single-track model: write_csv() adds the yaw rate, lateral velocity and
  /// grip usage columns, and the lateral acceleration metrics use v r
  bool single_track_plant{false};
  /// [rad] the plant's steering offset (PlantSettings::steer_offset): the road wheels stood at
  /// steering_actual + this, which the kinematic plant's lateral acceleration metrics use
  Scalar steer_offset{0};

  /// Writes a header line and one comma-separated line per row (full precision).
  void write_csv(std::ostream& os) const {
    os << "t,s,x,y,yaw,e_y,e_psi,e_y_measured,steering_command,steering_actual,status,"
          "qp_iterations,solve_time_us,step_time_us,max_slack,speed,accel_command,accel_actual,"
          "motion"
       << (single_track_plant ? ",yaw_rate,lateral_velocity,grip_usage\n" : "\n");
    const auto flags = os.flags();
    const auto precision = os.precision();
    os << std::setprecision(std::numeric_limits<Scalar>::max_digits10);
    for (const auto& r : rows) {
      os << r.t << ',' << r.s << ',' << r.x << ',' << r.y << ',' << r.yaw << ',' << r.e_y << ','
         << r.e_psi << ',' << r.e_y_measured << ',' << r.steering_command << ','
         << r.steering_actual << ',' << r.status << ',' << r.qp_iterations << ',' << r.solve_time_us
         << ',' << r.step_time_us << ',' << r.max_slack << ',' << r.speed << ',' << r.accel_command
         << ',' << r.accel_actual << ',' << r.motion;
      if (single_track_plant)
        os << ',' << r.yaw_rate << ',' << r.lateral_velocity << ',' << r.grip_usage;
      os << '\n';
    }
    os.flags(flags);
    os.precision(precision);
  }
};

/// Figures for one obstacle (definitions in the file comment).
template <typename Scalar>
struct ObstacleMetrics {
  Scalar clearance_m{infinity<Scalar>()};  ///< [m] body to the real rectangle; < 0: collision
  /// [m] reference point to the rectangle inflated by half the vehicle width (rounded corners)
  Scalar reference_point_clearance_m{infinity<Scalar>()};
  std::string side{"none"};  ///< "left" / "right" at closest_row; "none" for an empty log
  /// the row whose sample holds the body's closest approach (minimum clearance_m); -1: none
  Index closest_row{-1};
  Scalar closest_s{0};           ///< [m] s of closest_row
  Scalar closest_t{0};           ///< [s] the time of the closest approach (between the rows)
  Pose2<Scalar> closest_pose{};  ///< the true pose of the rear-axle centre at closest_t
};

/// Options of compute_metrics().
template <typename Scalar>
struct MetricsSettings {
  Scalar settle_band{Scalar(0.1)};  ///< [m] |e_y| band of the settling distance, > 0
  /// [m] the road's left edge from the centre line, > 0 when set; unset: the path's
  /// width_left(s) (+inf without widths). As SimulationSettings::road_left, so that the metrics
  /// measure the road that run_closed_loop() was given.
  std::optional<Scalar> road_left{};
  /// [m] the right edge, as road_left (SimulationSettings::road_right).
  std::optional<Scalar> road_right{};
  /// [m] how far beyond its horizon (Np ds) the controller reacts to an obstacle, >= 0: an
  /// influence zone starts this much earlier. 0: at the horizon (a controller that bounds its
  /// reference point only); MpcController: controller_lookahead().
  Scalar lookahead_m{0};
};

/// How far beyond its horizon an MpcController reacts to an obstacle (docs/formulation.md §12):
/// the body's front, length - rear_overhang ahead of the rear axle, the stage window ds and the
/// preview distance (CorridorSettings::preview_distance).
template <typename Scalar>
Scalar controller_lookahead(const VehicleParameters<Scalar>& vehicle, Scalar ds,
                            Scalar preview_distance) {
  return vehicle.length - vehicle.rear_overhang + ds + preview_distance;
}

/// Everything compute_metrics() measures (null = std::nullopt; see the file comment).
template <typename Scalar>
struct Metrics {
  Index steps{0};           ///< number of rows (controller steps) in the log
  bool completed{false};    ///< SimulationLog::completed: the distance was travelled
  std::string termination;  ///< SimulationLog::termination: why the run ended
  Scalar distance_m{0};     ///< [m] along the path, last row's s minus the first's
  /// [m] settling distance from the start; null when never settled, or for an empty log
  std::optional<Scalar> settling_distance_m;
  Scalar overshoot_m{0};    ///< [m] largest |e_y| after a sign change outside the zones, or 0
  Scalar max_abs_e_y_m{0};  ///< [m] largest |e_y| over all rows
  std::vector<ObstacleMetrics<Scalar>> obstacles;  ///< in the order of the obstacle list
  Index collisions{0};                  ///< obstacles the body overlaps (clearance_m < 0)
  Index reference_point_collisions{0};  ///< obstacles with reference_point_clearance_m < 0
  /// [m] smallest clearance_m over the obstacles; null when there are none or the log is empty
  std::optional<Scalar> min_clearance_m;
  /// [m] largest clearance_m over the obstacles; null when there are none or the log is empty
  std::optional<Scalar> max_clearance_m;
  /// [m] smallest reference_point_clearance_m over the obstacles; null as min_clearance_m
  std::optional<Scalar> reference_point_min_clearance_m;
  /// [m] largest reference_point_clearance_m over the obstacles; null as max_clearance_m
  std::optional<Scalar> reference_point_max_clearance_m;
  bool road_departure{false};  ///< a body corner crossed a road edge (min_road_margin_m < 0)
  /// [m] smallest road margin of a body corner, negative outside; null without a road or rows
  std::optional<Scalar> min_road_margin_m;
  bool reference_point_road_departure{false};  ///< a logged reference point was off the road
  /// [m] smallest road margin of the reference point; null as min_road_margin_m
  std::optional<Scalar> reference_point_min_road_margin_m;
  double solve_time_median_us{0};              ///< [us] median of the rows' solve_time_us
  double solve_time_p99_us{0};                 ///< [us] percentile(solve_time_us, 0.99)
  double solve_time_max_us{0};                 ///< [us] largest solve_time_us
  double step_time_median_us{0};               ///< [us] median of the rows' step_time_us
  double step_time_p99_us{0};                  ///< [us] percentile(step_time_us, 0.99)
  double step_time_max_us{0};                  ///< [us] largest step_time_us
  double qp_iterations_median{0};              ///< median of the rows' qp_iterations
  int qp_iterations_max{0};                    ///< largest qp_iterations of a row
  std::map<std::string, Index> status_counts;  ///< number of rows per controller status name
  Scalar max_slack{0};                         ///< [m or rad] largest max_slack of a row
  /// How the run ended: "completed", "stopped" (before a closed corridor), "collision" (the
  /// body met an obstacle), "left_road" (a body corner crossed an edge), "lost_path" (the pose
  /// left the path) or "timeout" (max_time); the first that applies in this order: collision,
  /// left_road, completed, stopped, lost_path, timeout
  std::string outcome;
  Scalar time_s{0};  ///< [s] SimulationLog::end_time
  /// [m/s^2] largest lateral acceleration of the rows: |v^2 tan(delta) / l|, with the
  /// single-track plant |v r|
  Scalar peak_lat_accel_m_s2{0};
  Scalar peak_lat_jerk_m_s3{0};  ///< [m/s^3] largest |change of it| per sample time
  Scalar min_speed_m_s{0};       ///< [m/s] smallest speed of the rows
  Scalar max_speed_m_s{0};       ///< [m/s] largest
  /// [m] with outcome "stopped": the body's distance to the nearest obstacle at the end
  std::optional<Scalar> stop_clearance_m;
  /// the largest share of its grip an axle used, |F_y| / (mu F_z) (Plant::grip_usage(); above 1
  /// the kinematic plant's motion needs more than the tyres give)
  Scalar peak_grip_usage{0};

  /// Writes the metrics as one JSON object on one line: the keys of for_each_field() in its
  /// order, numbers with 6 significant digits, null for empty optionals and non-finite numbers,
  /// closest_pose as [x, y, yaw].
  void write_json(std::ostream& os) const;
};

/// What a number of the metrics is measured in (for_each_field()), so that a serialiser may
/// format by quantity (pathmpc-sim rounds lengths to 1 um and times to 10 ns).
enum class MetricUnit {
  none,               ///< a count, a flag, a text, the status counts, the obstacle list
  metre,              ///< [m]
  second,             ///< [s]
  microsecond,        ///< [us] computation time
  metre_per_second,   ///< [m/s]
  metre_per_second2,  ///< [m/s^2]
  metre_per_second3,  ///< [m/s^3]
  slack,              ///< [m or rad] a QP slack (the unit of its constraint)
  pose,               ///< a Pose2: [m], [m], [rad]
  iterations,         ///< QP iterations (a median may be a half-integer)
};

/// The one description of ObstacleMetrics' fields for its serialisers (write_json(), the Python
/// dict, pathmpc-sim's summary.json): calls visit(key, value, unit) for each field, in
/// declaration order, with the field's name as key. value: const Scalar&, const std::string&,
/// const Index& or const Pose2<Scalar>&.
template <typename Scalar, typename Visitor>
void for_each_field(const ObstacleMetrics<Scalar>& o, Visitor&& visit) {
  visit("clearance_m", o.clearance_m, MetricUnit::metre);
  visit("reference_point_clearance_m", o.reference_point_clearance_m, MetricUnit::metre);
  visit("side", o.side, MetricUnit::none);
  visit("closest_row", o.closest_row, MetricUnit::none);
  visit("closest_s", o.closest_s, MetricUnit::metre);
  visit("closest_t", o.closest_t, MetricUnit::second);
  visit("closest_pose", o.closest_pose, MetricUnit::pose);
}

/// The one description of Metrics' fields for its serialisers (write_json(), the Python dict,
/// pathmpc-sim's summary.json): calls visit(key, value, unit) for each field, in declaration
/// order, with the field's name as key. value: const Index&, const bool&, const std::string&,
/// const Scalar&, const std::optional<Scalar>& (std::nullopt: null), const double&, const int&,
/// the status counts (const std::map<std::string, Index>&) or the obstacles (const
/// std::vector<ObstacleMetrics<Scalar>>&, each described by the other for_each_field()).
template <typename Scalar, typename Visitor>
void for_each_field(const Metrics<Scalar>& m, Visitor&& visit) {
  using U = MetricUnit;
  visit("steps", m.steps, U::none);
  visit("completed", m.completed, U::none);
  visit("termination", m.termination, U::none);
  visit("distance_m", m.distance_m, U::metre);
  visit("settling_distance_m", m.settling_distance_m, U::metre);
  visit("overshoot_m", m.overshoot_m, U::metre);
  visit("max_abs_e_y_m", m.max_abs_e_y_m, U::metre);
  visit("obstacles", m.obstacles, U::none);
  visit("collisions", m.collisions, U::none);
  visit("reference_point_collisions", m.reference_point_collisions, U::none);
  visit("min_clearance_m", m.min_clearance_m, U::metre);
  visit("max_clearance_m", m.max_clearance_m, U::metre);
  visit("reference_point_min_clearance_m", m.reference_point_min_clearance_m, U::metre);
  visit("reference_point_max_clearance_m", m.reference_point_max_clearance_m, U::metre);
  visit("road_departure", m.road_departure, U::none);
  visit("min_road_margin_m", m.min_road_margin_m, U::metre);
  visit("reference_point_road_departure", m.reference_point_road_departure, U::none);
  visit("reference_point_min_road_margin_m", m.reference_point_min_road_margin_m, U::metre);
  visit("solve_time_median_us", m.solve_time_median_us, U::microsecond);
  visit("solve_time_p99_us", m.solve_time_p99_us, U::microsecond);
  visit("solve_time_max_us", m.solve_time_max_us, U::microsecond);
  visit("step_time_median_us", m.step_time_median_us, U::microsecond);
  visit("step_time_p99_us", m.step_time_p99_us, U::microsecond);
  visit("step_time_max_us", m.step_time_max_us, U::microsecond);
  visit("qp_iterations_median", m.qp_iterations_median, U::iterations);
  visit("qp_iterations_max", m.qp_iterations_max, U::iterations);
  visit("status_counts", m.status_counts, U::none);
  visit("max_slack", m.max_slack, U::slack);
  visit("outcome", m.outcome, U::none);
  visit("time_s", m.time_s, U::second);
  visit("peak_lat_accel_m_s2", m.peak_lat_accel_m_s2, U::metre_per_second2);
  visit("peak_lat_jerk_m_s3", m.peak_lat_jerk_m_s3, U::metre_per_second3);
  visit("min_speed_m_s", m.min_speed_m_s, U::metre_per_second);
  visit("max_speed_m_s", m.max_speed_m_s, U::metre_per_second);
  visit("stop_clearance_m", m.stop_clearance_m, U::metre);
  visit("peak_grip_usage", m.peak_grip_usage, U::none);
}

namespace detail {

/// text as a JSON string: quoted, with '"', '\\' and control characters escaped.
inline void write_json_string(std::ostream& os, const std::string& text) {
  static constexpr char kHex[] = "0123456789abcdef";
  os << '"';
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\')
      os << '\\' << c;
    else if (u < 0x20)
      os << "\\u00" << kHex[u >> 4] << kHex[u & 0xf];
    else
      os << c;
  }
  os << '"';
}

/// The visitor of Metrics::write_json(): one JSON value per field (its doc comment).
template <typename Scalar>
class MetricsJsonWriter {
 public:
  /// Writes to `os`.
  explicit MetricsJsonWriter(std::ostream& os) : os_(os) {}

  /// Writes one field as `"key": value` (null for an empty optional or a non-finite number).
  template <typename T>
  void operator()(const char* key, const T& value, MetricUnit /*unit*/) {
    os_ << (first_ ? "" : ", ");
    first_ = false;
    write_json_string(os_, key);
    os_ << ": ";
    write(value);
  }

 private:
  void write(bool b) { os_ << (b ? "true" : "false"); }
  void write(const std::string& text) { write_json_string(os_, text); }
  template <typename T>
  void write(const T& v) {
    static_assert(std::is_arithmetic<T>::value, "a field type without a JSON form");
    if constexpr (std::is_floating_point<T>::value) {
      if (std::isfinite(v))
        os_ << static_cast<double>(v);
      else
        os_ << "null";
    } else {
      os_ << v;
    }
  }
  void write(const std::optional<Scalar>& v) {
    if (v)
      write(*v);
    else
      os_ << "null";
  }
  void write(const Pose2<Scalar>& p) {
    os_ << '[';
    write(p.x);
    os_ << ", ";
    write(p.y);
    os_ << ", ";
    write(p.yaw);
    os_ << ']';
  }
  void write(const std::map<std::string, Index>& counts) {
    os_ << '{';
    MetricsJsonWriter inner(os_);
    for (const auto& kv : counts) inner(kv.first.c_str(), kv.second, MetricUnit::none);
    os_ << '}';
  }
  void write(const std::vector<ObstacleMetrics<Scalar>>& obstacles) {
    os_ << '[';
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      os_ << (i ? ", {" : "{");
      for_each_field(obstacles[i], MetricsJsonWriter(os_));
      os_ << '}';
    }
    os_ << ']';
  }

  std::ostream& os_;
  bool first_{true};
};

}  // namespace detail

template <typename Scalar>
void Metrics<Scalar>::write_json(std::ostream& os) const {
  const auto flags = os.flags();
  const auto precision = os.precision();
  os << std::setprecision(6);
  os << '{';
  for_each_field(*this, detail::MetricsJsonWriter<Scalar>(os));
  os << '}';
  os.flags(flags);
  os.precision(precision);
}

/// The q-quantile of values that are already sorted ascending, by linear interpolation between
/// order statistics (Hyndman and Fan's definition 7, numpy's and R's default): with h = (n - 1) q
/// and i = floor(h), x_i + (h - i) (x_(i+1) - x_i), or x_(n-1) when i = n - 1. q = 0 gives the
/// smallest value, q = 1 the largest, q = 0.5 the median (the mean of the two middle values for
/// an even count); 0 for no values. The one definition of "median", "p90" and "p99" wherever
/// pathmpc reports them (summary.json, pathmpc-montecarlo, the benchmarks).
/// @throws std::invalid_argument when q is not in [0, 1].
inline double percentile_sorted(const std::vector<double>& sorted, double q) {
  if (!(q >= 0 && q <= 1))
    throw std::invalid_argument("percentile: q must be in [0, 1], got " +
                                pathmpc::detail::format_number(q));
  if (sorted.empty()) return 0.0;
  const double h = (static_cast<double>(sorted.size()) - 1.0) * q;
  const auto i = static_cast<std::size_t>(std::floor(h));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (h - static_cast<double>(i)) * (sorted[i + 1] - sorted[i]);
}

/// The q-quantile of values in any order (sorts a copy; definition: percentile_sorted()).
/// @throws std::invalid_argument when q is not in [0, 1].
inline double percentile(std::vector<double> values, double q) {
  std::sort(values.begin(), values.end());
  return percentile_sorted(values, q);
}

/// True when arc length s lies in [lo, hi] (modulo lap on a closed path; hi - lo < lap assumed).
template <typename Scalar>
bool in_s_range(Scalar s, Scalar lo, Scalar hi, Scalar lap, bool closed) {
  if (!closed || !(lap > 0)) return s >= lo && s <= hi;
  Scalar rel = std::fmod(s - lo, lap);
  if (rel < 0) rel += lap;
  return rel <= hi - lo;
}

namespace detail {

/// Per row: 1 when its s lies in the influence zone of a relevant interval (file comment).
template <typename Scalar>
std::vector<char> influence_zones(const SimulationLog<Scalar>& log,
                                  const std::vector<ObstacleInterval<Scalar>>& intervals,
                                  Scalar lead) {
  std::vector<char> zone(log.rows.size(), 0);
  for (std::size_t k = 0; k < zone.size(); ++k)
    for (const auto& iv : intervals)
      if (iv.relevant &&
          in_s_range(log.rows[k].s, iv.s_min - lead, iv.s_max, log.path_length, log.closed_path)) {
        zone[k] = 1;
        break;
      }
  return zone;
}

/// The settling distance over the rows before the first zone (file comment); null when never
/// settled. rows is not empty.
template <typename Scalar>
std::optional<Scalar> settling_distance(const std::vector<SimulationRow<Scalar>>& rows,
                                        const std::vector<char>& zone, Scalar band) {
  const std::size_t n = rows.size();
  std::size_t window = 0;
  while (window < n && !zone[window]) ++window;
  std::size_t last_out = n;  // n = none
  for (std::size_t k = 0; k < window; ++k)
    if (std::abs(rows[k].e_y) > band) last_out = k;
  if (last_out == n) return Scalar(0);
  if (last_out + 1 >= window) return std::nullopt;  // still outside the band at the window's end
  const auto& a = rows[last_out];
  const auto& b = rows[last_out + 1];
  const Scalar ea = std::abs(a.e_y), eb = std::abs(b.e_y);
  const Scalar f = (ea - band) / (ea - eb);  // ea > band >= eb
  return a.s + f * (b.s - a.s) - rows.front().s;
}

/// The overshoot: the largest |e_y| of the segments that start at a sign change outside the
/// zones (file comment).
template <typename Scalar>
Scalar overshoot(const std::vector<SimulationRow<Scalar>>& rows, const std::vector<char>& zone) {
  Scalar result{0};
  int sign = 0;
  bool tracking = false;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Scalar e = rows[k].e_y;
    const int sk = e > 0 ? 1 : (e < 0 ? -1 : 0);
    const bool change = sk != 0 && sign != 0 && sk != sign;
    if (sk != 0) sign = sk;
    if (zone[k]) {
      tracking = false;
      continue;
    }
    if (change) tracking = true;
    if (tracking) result = std::max(result, std::abs(e));
  }
  return result;
}

/// The body rectangle at every row's true pose (file comment).
template <typename Scalar>
std::vector<pathmpc::detail::OrientedRectangle<Scalar>> body_rectangles(
    const std::vector<SimulationRow<Scalar>>& rows, const VehicleParameters<Scalar>& vehicle) {
  std::vector<pathmpc::detail::OrientedRectangle<Scalar>> bodies(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k)
    bodies[k] =
        pathmpc::detail::vehicle_footprint(Pose2<Scalar>{rows[k].x, rows[k].y, rows[k].yaw},
                                           vehicle.length, vehicle.width, vehicle.rear_overhang);
  return bodies;
}

/// The true motion of a run as knots (known poses) joined by arcs (detail/swept.hpp): each
/// row's pose followed by its trace poses, or the rows alone without a trace (file comment).
template <typename Scalar>
struct SweptMotion {
  std::vector<Pose2<Scalar>> knots;                       ///< in time order
  std::vector<Scalar> knot_t;                             ///< [s] their times
  std::vector<Index> knot_row;                            ///< the row whose sample holds each knot
  std::vector<pathmpc::detail::ArcPiece<Scalar>> pieces;  ///< knots[j] -> knots[j + 1]
  /// [m] per piece: arc + reach |dpsi|, the most a body point moves along it (detail/swept.hpp)
  std::vector<Scalar> rates;
  std::vector<std::size_t> sample_start;       ///< per row its knot, then the last knot
  std::vector<Scalar> sample_sweep;            ///< [m] per row: the sum of the rates of its pieces
  std::vector<Vector2<Scalar>> sample_centre;  ///< [m] per row: the body's centre at its knot
  Scalar reach{0};  ///< [m] the farthest body point from the rear-axle centre
};

/// The knots of the run: each row's pose, then the trace poses of its sample, but not the last
/// one when it is the next row's pose (kept once, as that row's).
/// @throws std::invalid_argument when the trace is not in row order or names a row not logged.
template <typename Scalar>
void add_knots(const SimulationLog<Scalar>& log, SweptMotion<Scalar>& m) {
  const auto& rows = log.rows;
  const auto& trace = log.trace;
  auto add = [&](Scalar x, Scalar y, Scalar yaw, Scalar t, std::size_t row) {
    m.knots.push_back(Pose2<Scalar>{x, y, yaw});
    m.knot_t.push_back(t);
    m.knot_row.push_back(static_cast<Index>(row));
  };
  std::size_t next = 0;  // the first trace pose not yet taken
  for (std::size_t k = 0; k < rows.size(); ++k) {
    m.sample_start.push_back(m.knots.size());
    add(rows[k].x, rows[k].y, rows[k].yaw, rows[k].t, k);
    for (; next < trace.size() && trace[next].row == static_cast<Index>(k); ++next) {
      const TracePose<Scalar>& p = trace[next];
      const bool last = next + 1 == trace.size() || trace[next + 1].row != p.row;
      const bool is_next_row = last && k + 1 < rows.size() && p.x == rows[k + 1].x &&
                               p.y == rows[k + 1].y && p.yaw == rows[k + 1].yaw;
      if (!is_next_row) add(p.x, p.y, p.yaw, p.t, k);
    }
  }
  if (next < trace.size())
    throw std::invalid_argument("compute_metrics: SimulationLog.trace[" + std::to_string(next) +
                                "].row = " + std::to_string(trace[next].row) +
                                " is out of order or not a row of the log (" +
                                std::to_string(rows.size()) + " rows)");
  m.sample_start.push_back(m.knots.size() - 1);
}

/// The swept motion of a log with rows (file comment).
/// @throws std::invalid_argument as add_knots().
template <typename Scalar>
SweptMotion<Scalar> swept_motion(const SimulationLog<Scalar>& log,
                                 const VehicleParameters<Scalar>& vehicle) {
  SweptMotion<Scalar> m;
  const std::size_t n = log.rows.size() + log.trace.size();
  m.knots.reserve(n);
  m.knot_t.reserve(n);
  m.knot_row.reserve(n);
  add_knots(log, m);
  // The farthest body point from the rear-axle centre: a front or a rear corner.
  const Scalar reach = m.reach =
      std::hypot(std::max(vehicle.length - vehicle.rear_overhang, vehicle.rear_overhang),
                 Scalar(0.5) * vehicle.width);
  const std::size_t pieces = m.knots.size() - 1;
  m.pieces.resize(pieces);
  m.rates.resize(pieces);
  for (std::size_t j = 0; j < pieces; ++j) {
    m.pieces[j] = pathmpc::detail::arc_piece(m.knots[j], m.knots[j + 1]);
    m.rates[j] = m.pieces[j].arc + reach * std::abs(m.pieces[j].dpsi);
  }
  const std::size_t samples = log.rows.size();
  m.sample_sweep.assign(samples, Scalar(0));
  m.sample_centre.resize(samples);
  const Scalar ahead = Scalar(0.5) * vehicle.length - vehicle.rear_overhang;
  for (std::size_t k = 0; k < samples; ++k) {
    for (std::size_t j = m.sample_start[k]; j < m.sample_start[k + 1]; ++j)
      m.sample_sweep[k] += m.rates[j];
    const Pose2<Scalar>& p = m.knots[m.sample_start[k]];
    m.sample_centre[k] =
        Vector2<Scalar>(p.x + ahead * std::cos(p.yaw), p.y + ahead * std::sin(p.yaw));
  }
  return m;
}

/// [m] How close to the minimum over the motion the body's clearance is computed.
template <typename Scalar>
inline constexpr Scalar kSweptTolerance = Scalar(1e-4);

/// The body's clearance of one obstacle over the swept motion, and where it is smallest (file
/// comment), into om. A sample is skipped while its circles bound says it cannot come closer:
/// the body's centre moves at most the sample's sweep, and the rectangles lie in their
/// circumscribed circles (a bound that holds for the penetration depth too).
template <typename Scalar>
void swept_clearance(const std::vector<SimulationRow<Scalar>>& rows,
                     const SweptMotion<Scalar>& motion,
                     const pathmpc::detail::OrientedRectangle<Scalar>& rect,
                     const VehicleParameters<Scalar>& vehicle,
                     std::vector<pathmpc::detail::SweptCandidate<Scalar>>& heap,
                     ObstacleMetrics<Scalar>& om) {
  const Scalar radii = std::hypot(Scalar(0.5) * vehicle.length, Scalar(0.5) * vehicle.width) +
                       std::hypot(Scalar(0.5) * rect.length, Scalar(0.5) * rect.width);
  auto bound = [&](std::size_t k) {
    const Vector2<Scalar>& c = motion.sample_centre[k];
    return std::hypot(c.x() - rect.x, c.y() - rect.y) - radii - motion.sample_sweep[k];
  };
  auto clearance = [&](const Pose2<Scalar>& pose) {
    pathmpc::detail::SweptValue<Scalar> v;
    v.value = pathmpc::detail::rectangle_rectangle_signed_distance(
        pathmpc::detail::vehicle_footprint(pose, vehicle.length, vehicle.width,
                                           vehicle.rear_overhang),
        rect, v.direction);
    return v;
  };
  const pathmpc::detail::SweptMinimum<Scalar> best =
      pathmpc::detail::swept_minimum(motion.knots, motion.pieces, motion.rates, motion.sample_start,
                                     bound, clearance, motion.reach, kSweptTolerance<Scalar>, heap);
  if (!best.found) return;  // no finite clearance (e.g. NaN poses): no closest row
  const std::size_t j = best.knot;
  const Scalar f = best.fraction;
  om.clearance_m = best.value;
  om.closest_row = motion.knot_row[j];
  om.closest_s = rows[static_cast<std::size_t>(om.closest_row)].s;
  om.closest_pose = f > 0 ? motion.pieces[j].at(f) : motion.knots[j];
  om.closest_t =
      f > 0 ? motion.knot_t[j] + f * (motion.knot_t[j + 1] - motion.knot_t[j]) : motion.knot_t[j];
}

/// Sets v to x when it is unset, else to min(*v, x).
template <typename Scalar>
void keep_min(std::optional<Scalar>& v, Scalar x) {
  v = v ? std::min(*v, x) : x;
}
/// Sets v to x when it is unset, else to max(*v, x).
template <typename Scalar>
void keep_max(std::optional<Scalar>& v, Scalar x) {
  v = v ? std::max(*v, x) : x;
}

/// Body and reference-point clearance, the body's closest approach and the side of one obstacle.
/// The closest approach's s and e_y are interpolated linearly in time between its row's and the
/// next row's (its row's own after the last row).
template <typename Scalar>
ObstacleMetrics<Scalar> obstacle_metrics(
    const std::vector<SimulationRow<Scalar>>& rows, const SweptMotion<Scalar>& motion,
    const Obstacle<Scalar>& o, const ObstacleInterval<Scalar>& interval,
    const VehicleParameters<Scalar>& vehicle,
    std::vector<pathmpc::detail::SweptCandidate<Scalar>>& heap) {
  const pathmpc::detail::OrientedRectangle<Scalar> rect{o.x, o.y, o.length, o.width, o.yaw};
  const Scalar radius = Scalar(0.5) * vehicle.width;
  ObstacleMetrics<Scalar> om;
  for (const auto& r : rows)  // the thesis's measure, at the samples
    om.reference_point_clearance_m = std::min(
        om.reference_point_clearance_m, pathmpc::detail::point_rounded_rectangle_signed_distance(
                                            Vector2<Scalar>(r.x, r.y), rect, radius));
  swept_clearance(rows, motion, rect, vehicle, heap, om);
  if (om.closest_row < 0) return om;
  const std::size_t k = static_cast<std::size_t>(om.closest_row);
  Scalar e_y = rows[k].e_y;
  om.closest_s = rows[k].s;
  if (k + 1 < rows.size() && rows[k + 1].t > rows[k].t) {
    const Scalar f = std::min(
        Scalar(1), std::max(Scalar(0), (om.closest_t - rows[k].t) / (rows[k + 1].t - rows[k].t)));
    om.closest_s += f * (rows[k + 1].s - rows[k].s);
    e_y += f * (rows[k + 1].e_y - rows[k].e_y);
  }
  om.side = e_y - interval.ey_center >= 0 ? "left" : "right";
  return om;
}

/// The obstacles' figures, their collision counts and the clearance extremes into m.
template <typename Scalar>
void add_obstacle_metrics(const std::vector<SimulationRow<Scalar>>& rows,
                          const SweptMotion<Scalar>& motion,
                          const std::vector<Obstacle<Scalar>>& obstacles,
                          const std::vector<ObstacleInterval<Scalar>>& intervals,
                          const VehicleParameters<Scalar>& vehicle, Metrics<Scalar>& m) {
  std::vector<pathmpc::detail::SweptCandidate<Scalar>> heap;
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    const ObstacleMetrics<Scalar>& om = m.obstacles[i] =
        obstacle_metrics(rows, motion, obstacles[i], intervals[i], vehicle, heap);
    if (om.clearance_m < 0) ++m.collisions;
    if (om.reference_point_clearance_m < 0) ++m.reference_point_collisions;
    keep_min(m.min_clearance_m, om.clearance_m);
    keep_max(m.max_clearance_m, om.clearance_m);
    keep_min(m.reference_point_min_clearance_m, om.reference_point_clearance_m);
    keep_max(m.reference_point_max_clearance_m, om.reference_point_clearance_m);
  }
}

/// The outcome, the run's time, the speed range, the lateral acceleration v^2 tan(delta) / l (the
/// wheel angle at the end of each sample with the speed there) and its change per sample, and the
/// body's clearance at the end of a stopped run.
template <typename Scalar>
void add_motion_metrics(const SimulationLog<Scalar>& log,
                        const std::vector<pathmpc::detail::OrientedRectangle<Scalar>>& bodies,
                        const std::vector<Obstacle<Scalar>>& obstacles,
                        const VehicleParameters<Scalar>& vehicle, Metrics<Scalar>& m) {
  const auto& rows = log.rows;
  m.time_s = log.end_time;
  m.min_speed_m_s = infinity<Scalar>();
  m.max_speed_m_s = Scalar(0);
  Scalar previous = std::numeric_limits<Scalar>::quiet_NaN();
  for (std::size_t k = 0; k < rows.size(); ++k) {
    m.min_speed_m_s = std::min(m.min_speed_m_s, rows[k].speed);
    m.max_speed_m_s = std::max(m.max_speed_m_s, rows[k].speed);
    const Scalar v = k + 1 < rows.size() ? rows[k + 1].speed : rows[k].speed;
    const Scalar lat = log.single_track_plant
                           ? v * rows[k].yaw_rate
                           : v * v *
                                 std::tan(log.steer_offset != Scalar(0)
                                              ? rows[k].steering_actual + log.steer_offset
                                              : rows[k].steering_actual) /
                                 vehicle.wheelbase;
    m.peak_grip_usage = std::max(m.peak_grip_usage, rows[k].grip_usage);
    m.peak_lat_accel_m_s2 = std::max(m.peak_lat_accel_m_s2, std::abs(lat));
    if (k > 0) {
      const Scalar dt = rows[k].t - rows[k - 1].t;
      if (dt > 0)
        m.peak_lat_jerk_m_s3 = std::max(m.peak_lat_jerk_m_s3, std::abs(lat - previous) / dt);
    }
    previous = lat;
  }
  if (rows.empty()) m.min_speed_m_s = Scalar(0);
  const bool lost = log.termination.rfind("true pose not on the path", 0) == 0 ||
                    log.termination == "controller: projection_failed";
  m.outcome = m.collisions > 0   ? "collision"
              : m.road_departure ? "left_road"
              : log.completed    ? "completed"
              : log.stopped      ? "stopped"
              : lost             ? "lost_path"
                                 : "timeout";
  if (log.stopped && !bodies.empty()) {
    for (const Obstacle<Scalar>& o : obstacles) {
      const pathmpc::detail::OrientedRectangle<Scalar> rect{o.x, o.y, o.length, o.width, o.yaw};
      keep_min(m.stop_clearance_m,
               pathmpc::detail::rectangle_rectangle_signed_distance(bodies.back(), rect));
    }
  }
}

/// The road margin of a point at path-frame (s, e_y) (file comment); -inf when e_y is not finite.
template <typename Scalar>
Scalar road_margin(const ReferencePath<Scalar>& path, const MetricsSettings<Scalar>& settings,
                   Scalar s, Scalar e_y) {
  if (!std::isfinite(e_y)) return -infinity<Scalar>();
  const Scalar left = settings.road_left ? *settings.road_left : path.width_left(s);
  const Scalar right = settings.road_right ? *settings.road_right : path.width_right(s);
  return std::min(left - e_y, e_y + right);
}

/// The smallest road margin of the body's corners at one pose (file comment), projected with
/// the warm start s_guess; -inf for a corner that cannot be projected.
template <typename Scalar>
Scalar body_road_margin(FrenetProjector<Scalar>& projector, const ReferencePath<Scalar>& path,
                        const MetricsSettings<Scalar>& settings,
                        const pathmpc::detail::OrientedRectangle<Scalar>& body, Scalar s_guess) {
  Scalar margin = infinity<Scalar>();
  for (const Vector2<Scalar>& c : pathmpc::detail::rectangle_corners(body)) {
    const ProjectionResult<Scalar> p = projector.project(Pose2<Scalar>{c.x(), c.y(), 0}, s_guess);
    margin = std::min(margin, p.status == ProjectionStatus::invalid_input
                                  ? -infinity<Scalar>()
                                  : road_margin(path, settings, p.state.s, p.state.e_y));
  }
  return margin;
}

/// [1] The assumed bound of how fast a corner's road margin changes with its displacement: 1
/// for a road of constant width (the distance to the centre line), up to 2 where a width
/// changes by up to 1 m per metre; a sample whose rows bound its margin above the smallest
/// found is not measured at its trace poses.
template <typename Scalar>
inline constexpr Scalar kRoadMarginRate = Scalar(2);

/// The road margins of the body corners (at every knot of the motion) and of the reference point
/// (at the rows), and whether they left the road, into m (file comment). rows is not empty and
/// there is a road.
template <typename Scalar>
void add_road_metrics(const std::vector<SimulationRow<Scalar>>& rows,
                      const std::vector<pathmpc::detail::OrientedRectangle<Scalar>>& bodies,
                      const SweptMotion<Scalar>& motion, const VehicleParameters<Scalar>& vehicle,
                      const ReferencePath<Scalar>& path, const MetricsSettings<Scalar>& settings,
                      Metrics<Scalar>& m) {
  ProjectionSettings<Scalar> ps;
  ps.max_distance = infinity<Scalar>();  // a corner far off the road is measured, not rejected
  // The warm start is the rear axle's s; the local search must reach the front corners, up to a
  // body length ahead, or every projection falls back to a scan of the whole path (a full-size
  // car with the default 2 m window: most of the metrics' cost on a race track).
  ps.search_window = std::max(ps.search_window, vehicle.length + vehicle.width);
  FrenetProjector<Scalar> projector(path, ps);
  Scalar point = infinity<Scalar>();
  std::vector<Scalar> at_row(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    point = std::min(point, road_margin(path, settings, rows[k].s, rows[k].e_y));
    at_row[k] = body_road_margin(projector, path, settings, bodies[k], rows[k].s);
  }
  Scalar body = infinity<Scalar>();
  for (const Scalar margin : at_row) body = std::min(body, margin);
  // The poses between the rows, where the margin may be smaller than the smaller of its rows'.
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const Scalar sweep = kRoadMarginRate<Scalar> * motion.sample_sweep[k];
    const Scalar bound =
        k + 1 < rows.size() ? Scalar(0.5) * (at_row[k] + at_row[k + 1] - sweep) : at_row[k] - sweep;
    if (!(bound < body)) continue;
    const std::size_t last =
        k + 1 < rows.size() ? motion.sample_start[k + 1] : motion.sample_start[k + 1] + 1;
    for (std::size_t j = motion.sample_start[k] + 1; j < last; ++j)
      body = std::min(body, body_road_margin(projector, path, settings,
                                             pathmpc::detail::vehicle_footprint(
                                                 motion.knots[j], vehicle.length, vehicle.width,
                                                 vehicle.rear_overhang),
                                             rows[k].s));
  }
  m.min_road_margin_m = body;
  m.road_departure = body < 0;
  m.reference_point_min_road_margin_m = point;
  m.reference_point_road_departure = point < 0;
}

/// Median, p99 and maximum of one column of the rows (percentile()).
template <typename Scalar, typename Field>
void column_statistics(const std::vector<SimulationRow<Scalar>>& rows, Field field, double& median,
                       double& p99, double& max) {
  std::vector<double> v(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) v[k] = static_cast<double>(field(rows[k]));
  std::sort(v.begin(), v.end());
  median = percentile_sorted(v, 0.5);
  p99 = percentile_sorted(v, 0.99);
  max = v.empty() ? 0.0 : v.back();
}

/// The largest |e_y| and slack, the status counts, the timing and iteration statistics into m.
template <typename Scalar>
void add_row_statistics(const std::vector<SimulationRow<Scalar>>& rows, Metrics<Scalar>& m) {
  for (const auto& r : rows) {
    m.max_abs_e_y_m = std::max(m.max_abs_e_y_m, std::abs(r.e_y));
    m.max_slack = std::max(m.max_slack, r.max_slack);
    ++m.status_counts[r.status];
  }
  using Row = SimulationRow<Scalar>;
  column_statistics(
      rows, [](const Row& r) { return r.solve_time_us; }, m.solve_time_median_us,
      m.solve_time_p99_us, m.solve_time_max_us);
  column_statistics(
      rows, [](const Row& r) { return r.step_time_us; }, m.step_time_median_us, m.step_time_p99_us,
      m.step_time_max_us);
  double unused_p99 = 0, max_it = 0;
  column_statistics(
      rows, [](const Row& r) { return r.qp_iterations; }, m.qp_iterations_median, unused_p99,
      max_it);
  m.qp_iterations_max = static_cast<int>(max_it);
}

}  // namespace detail

/// Computes the metrics of a run (definitions in the file comment).
/// @param log        the run; rows in time order
/// @param path       the path the run was driven along (run_closed_loop()'s): the frame of the
///                   rows' s and e_y, and, through its widths, the road edges unless
///                   settings.road_left / road_right set them
/// @param obstacles  the real obstacles of the run (global frame)
/// @param intervals  their inflated path-frame intervals as the controller used them
///                   (MpcController::obstacle_intervals(); same order and size as obstacles)
/// @param vehicle    the plant's true vehicle (its body; width for the reference point's inflation)
/// @param horizon    Np of the controller
/// @param ds         sampling distance v Ts [m] of the controller
/// @param settings   options (the settling band, road edges that override the path's widths)
/// @throws std::invalid_argument when intervals and obstacles differ in size, ds/horizon < 0,
///   settings.settle_band is not > 0, a set road edge is not > 0, vehicle.validate() fails, or
///   there is a road and rows to measure but the path is empty.
template <typename Scalar>
Metrics<Scalar> compute_metrics(const SimulationLog<Scalar>& log, const ReferencePath<Scalar>& path,
                                const std::vector<Obstacle<Scalar>>& obstacles,
                                const std::vector<ObstacleInterval<Scalar>>& intervals,
                                const VehicleParameters<Scalar>& vehicle, Index horizon, Scalar ds,
                                const MetricsSettings<Scalar>& settings = {}) {
  if (intervals.size() != obstacles.size())
    throw std::invalid_argument("compute_metrics: " + std::to_string(intervals.size()) +
                                " intervals for " + std::to_string(obstacles.size()) +
                                " obstacles");
  if (!(ds >= 0) || horizon < 0)
    throw std::invalid_argument("compute_metrics: ds and horizon must be >= 0");
  if (!(settings.settle_band > 0))
    throw std::invalid_argument("compute_metrics: MetricsSettings.settle_band must be > 0");
  if (!(settings.lookahead_m >= 0) || !std::isfinite(settings.lookahead_m))
    throw std::invalid_argument("compute_metrics: MetricsSettings.lookahead_m must be >= 0");
  if ((settings.road_left && !(*settings.road_left > 0)) ||
      (settings.road_right && !(*settings.road_right > 0)))
    throw std::invalid_argument("compute_metrics: MetricsSettings.road_left/right must be > 0");
  vehicle.validate();

  Metrics<Scalar> m;
  const auto& rows = log.rows;
  m.steps = static_cast<Index>(rows.size());
  m.completed = log.completed;
  m.termination = log.termination;
  m.obstacles.resize(obstacles.size());
  if (rows.empty()) return m;
  m.distance_m = rows.back().s - rows.front().s;
  const std::vector<char> zone = detail::influence_zones(
      log, intervals, static_cast<Scalar>(horizon) * ds + settings.lookahead_m);
  m.settling_distance_m = detail::settling_distance(rows, zone, settings.settle_band);
  m.overshoot_m = detail::overshoot(rows, zone);
  const auto bodies = detail::body_rectangles(rows, vehicle);
  const detail::SweptMotion<Scalar> motion = detail::swept_motion(log, vehicle);
  detail::add_obstacle_metrics(rows, motion, obstacles, intervals, vehicle, m);
  if (path.has_widths() || settings.road_left || settings.road_right)
    detail::add_road_metrics(rows, bodies, motion, vehicle, path, settings, m);
  detail::add_row_statistics(rows, m);
  detail::add_motion_metrics(log, bodies, obstacles, vehicle, m);
  return m;
}

}  // namespace sim
}  // namespace pathmpc
