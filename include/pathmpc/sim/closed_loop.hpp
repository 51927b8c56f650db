// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file sim/closed_loop.hpp
/// Runs an MpcController against a Plant at the controller's sample time and logs every step
/// (the receding horizon of docs/formulation.md §15 in closed loop).
///
/// At each sample k (t_k = k Ts, Ts = controller.settings().sample_time), in this order:
///  1. the plant's true pose is projected onto the path (a projector of its own, with the
///     controller's projection settings); its arc length is unwrapped over laps of a closed path
///     (each step's change is taken in (-length/2, length/2]);
///  2. the run ends, before stepping, when the distance has been travelled along the path
///     (completed = true), when t_k >= max_time, when the true pose cannot be projected, or when
///     the rear-axle centre is off the road: e_y > road_left(s) or e_y < -road_right(s);
///  3. controller.step() with the measured pose and speed, with measure_steering also the plant's
///     wheel angle, with measure_motion also its yaw rate and rear-axle lateral velocity
///     (a Measurement);
///  4. plant.step(command, speed, Ts); a row is logged (the state at t_k, the command, the wheel
///     angle at t_k + Ts), and the plant's poses at the ends of its internal steps go to the
///     log's trace (Plant::substep_poses(), the motion over the sample); then, if the controller
///     reported projection_failed, the run ends.
/// The caller puts the plant at its start (Plant::reset) and prepares the controller (e.g.
/// set_obstacles, reset(plant.steering())); run_closed_loop() resets neither.

#include <pathmpc/controller.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/settings_table.hpp>
#include <pathmpc/sim/metrics.hpp>
#include <pathmpc/sim/plant.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <functional>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

namespace pathmpc {
namespace sim {

/// How long a run lasts and what ends it. Aggregate with defaults; call validate(). Each field's
/// rule: settings_table().
template <typename Scalar>
struct SimulationSettings {
  /// [m] along the path to travel; 0 = one lap of a closed path, or to the end of an open
  /// one (from the start's projection).
  Scalar distance{Scalar(0)};
  /// [s] the run stops (not completed) at this time; run_closed_loop() refuses a max_time
  /// of more than limits::max_run_steps (1e6) samples of the controller's sample time
  Scalar max_time{Scalar(300)};
  Scalar speed{Scalar(0.5)};  ///< [m/s] constant speed
  /// [m] the run stops when e_y > road_left; unset: the path's width_left(s) if it has widths,
  /// else +inf.
  std::optional<Scalar> road_left{};
  /// [m] the run stops when e_y < -road_right; unset as for road_left.
  std::optional<Scalar> road_right{};
  /// Give the controller the plant's wheel angle at every step (a steering-angle sensor); without
  /// it a controller that models the actuator's lag estimates the angle from its commands.
  bool measure_steering{false};
  /// Give the controller the plant's (measured) yaw rate and rear-axle lateral velocity at every
  /// step (an inertial sensor; the dynamic model's states); without it the controller estimates
  /// them
  bool measure_motion{false};
  /// [s]: with longitudinal control the run ends, as stopped, once the controller has
  /// reported MotionStatus::stopped for this long (0: it never ends so; the vehicle waits for
  /// the road to open, e.g. through set_obstacles() from `progress`)
  Scalar stop_time{Scalar(2)};
  /// Called with every logged row (optional).
  std::function<void(const SimulationRow<Scalar>&)> progress{};

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp); `progress` is a
  /// callback, not a setting.
  static auto settings_table() {
    using S = SimulationSettings;
    return make_settings_table(
        "SimulationSettings",
        setting("distance", &S::distance, Unit::metre,
                Rule::non_negative().note("0: a lap of a closed path, to the end of an open one"),
                "how far to travel along the path (from the start's projection)"),
        setting("max_time", &S::max_time, Unit::second, Rule::positive(),
                "the run stops, not completed, at this time (at most limits::max_run_steps "
                "sample times)"),
        setting("speed", &S::speed, Unit::metre_per_second, Rule::positive(),
                "the constant speed (without longitudinal control)"),
        setting("road_left", &S::road_left, Unit::metre, Rule().above(0).note("unset: the path's"),
                "the run stops when e_y > road_left"),
        setting("road_right", &S::road_right, Unit::metre,
                Rule().above(0).note("unset: the path's"), "the run stops when e_y < -road_right"),
        setting("measure_steering", &S::measure_steering,
                "give the controller the plant's wheel angle at every step (a steering-angle "
                "sensor)"),
        setting("measure_motion", &S::measure_motion,
                "give the controller the plant's yaw rate and rear-axle lateral velocity at every "
                "step (an inertial sensor)"),
        setting("stop_time", &S::stop_time, Unit::second, Rule::non_negative().note("0: never"),
                "with longitudinal control the run ends, stopped, once the controller has "
                "reported stopped this long"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first field that is out of range.
  void validate() const { validate_fields(*this, settings_table()); }
};

namespace detail {

/// Throws std::invalid_argument naming SimulationSettings.max_time when a run of max_time at the
/// sample time ts [s] could take more than limits::max_run_steps steps.
template <typename Scalar>
void validate_run_steps(const SimulationSettings<Scalar>& settings, Scalar ts) {
  const double limit = limits::max_run_steps * double(ts);
  if (double(settings.max_time) <= limit) return;
  using pathmpc::detail::format_number;
  const std::string rule =
      "<= " + format_number(limits::max_run_steps) + " sample times = " + format_number(limit) +
      " s (limits::max_run_steps; sample_time = " + format_number(double(ts)) + " s)";
  pathmpc::detail::require(false, "SimulationSettings", "max_time", double(settings.max_time),
                           rule.c_str());
}

/// Reserves the rows a run of `target` metres is expected to log (1.5 x the steps it needs, at
/// most the time limit's) and their trace (`substeps` poses per row), so that logging does not
/// reallocate in the loop.
template <typename Scalar>
void reserve_rows(SimulationLog<Scalar>& log, Scalar target,
                  const SimulationSettings<Scalar>& settings, Scalar ts, int substeps) {
  const Scalar steps_needed = target / (settings.speed * ts);
  const Scalar steps_time = settings.max_time / ts;
  const Scalar expected = std::min(Scalar(1.5) * steps_needed, steps_time) + Scalar(16);
  if (std::isfinite(expected) && expected < Scalar(1e7)) {
    log.rows.reserve(static_cast<std::size_t>(expected));
    if (expected * static_cast<Scalar>(substeps) < Scalar(1e7))
      log.trace.reserve(static_cast<std::size_t>(expected) * static_cast<std::size_t>(substeps));
  }
}

/// The most trace poses logged per sample (SimulationLog::trace): a plant with more internal
/// steps (PlantSettings::internal_step allows up to 1e6) has every m-th logged, so that the log
/// stays the size of a few rows per sample.
inline constexpr std::size_t kMaxTracePerSample = 100;

/// Appends the plant's poses over the sample that started at t (Plant::substep_poses(), evenly
/// spaced in time over ts) to the trace, as poses of row `row`: all of them, or every m-th and
/// the last where there are more than kMaxTracePerSample.
template <typename Scalar>
void append_trace(SimulationLog<Scalar>& log, const Plant<Scalar>& plant, Scalar t, Scalar ts,
                  Index row) {
  const auto& poses = plant.substep_poses();
  const std::size_t n = poses.size();
  const std::size_t stride = (n + kMaxTracePerSample - 1) / kMaxTracePerSample;
  const Scalar h = ts / static_cast<Scalar>(n);
  for (std::size_t i = 0; i < n; ++i)
    if ((i + 1) % stride == 0 || i + 1 == n)
      log.trace.push_back(TracePose<Scalar>{t + static_cast<Scalar>(i + 1) * h, poses[i].x,
                                            poses[i].y, poses[i].yaw, row});
}

/// The change of arc length from `previous` to `s`, taken in (-lap/2, lap/2] on a closed path
/// (so that crossing the start line continues the count).
template <typename Scalar>
Scalar arc_length_change(Scalar s, Scalar previous, Scalar lap, bool closed) {
  Scalar d = s - previous;
  if (closed) {
    if (d > lap / 2) d -= lap;
    if (d <= -lap / 2) d += lap;
  }
  return d;
}

/// Why an incomplete run ends before stepping at time t (the time limit or the road edges of
/// step 2 of the file comment), or "" to go on.
template <typename Scalar>
std::string stop_reason(const ReferencePath<Scalar>& path,
                        const SimulationSettings<Scalar>& settings, const FrenetState<Scalar>& f,
                        Scalar s_unwrapped, Scalar t, Scalar ts) {
  auto describe = [&](const char* what) {
    std::ostringstream os;
    os << what << " (e_y = " << f.e_y << " m at s = " << s_unwrapped << " m)";
    return os.str();
  };
  if (t >= settings.max_time - Scalar(1e-9) * ts) return "max_time reached";
  const Scalar left = settings.road_left ? *settings.road_left : path.width_left(f.s);
  const Scalar right = settings.road_right ? *settings.road_right : path.width_right(f.s);
  if (f.e_y > left) return describe("left the road on the left");
  if (f.e_y < -right) return describe("left the road on the right");
  return "";
}

/// The logged row of one sample: the true state at t, what the controller did, the wheel angle
/// after the plant's step.
template <typename Scalar>
SimulationRow<Scalar> make_row(Scalar t, Scalar s_unwrapped, const Pose2<Scalar>& pose,
                               const FrenetState<Scalar>& f, const StepResult<Scalar>& res,
                               Scalar steering_actual) {
  SimulationRow<Scalar> row;
  row.t = t;
  row.s = s_unwrapped;
  row.x = pose.x;
  row.y = pose.y;
  row.yaw = pose.yaw;
  row.e_y = f.e_y;
  row.e_psi = f.e_psi;
  row.e_y_measured = res.frenet.e_y;
  row.steering_command = res.steering;
  row.steering_actual = steering_actual;
  row.status = to_string(res.status);
  row.qp_iterations = res.qp_iterations;
  row.solve_time_us = res.time_solve_us;
  row.step_time_us = res.time_total_us;
  row.max_slack = res.max_slack;
  row.accel_command = res.acceleration;
  row.motion = to_string(res.motion);
  return row;
}

}  // namespace detail

/// Runs the closed loop (see the file comment) and returns its log.
/// @param controller  stepped once per sample with the plant's measured pose
/// @param plant       advanced by the controller's sample time per sample
/// @param path        the reference path (the one the controller tracks)
/// @param settings    the run's distance, time limit, speed, road edges and progress callback
/// @throws std::invalid_argument when settings.validate() does, when max_time is more than
///   limits::max_run_steps (1e6) sample times, or for an empty path.
template <typename Scalar>
SimulationLog<Scalar> run_closed_loop(MpcController<Scalar>& controller, Plant<Scalar>& plant,
                                      const ReferencePath<Scalar>& path,
                                      const SimulationSettings<Scalar>& settings) {
  settings.validate();
  if (!(path.length() > 0)) throw std::invalid_argument("run_closed_loop: the path is empty");
  const Scalar ts = controller.settings().sample_time;
  detail::validate_run_steps(settings, ts);
  plant.settings().validate(ts);  // before the first step: internal_step against Ts
  const Scalar lap = path.length();
  const bool closed = path.closed();

  SimulationLog<Scalar> log;
  log.path_length = lap;
  log.closed_path = closed;
  log.single_track_plant = plant.settings().model == PlantModel::single_track;
  log.steer_offset = plant.settings().steer_offset;

  FrenetProjector<Scalar> projector(path, controller.settings().projection);
  const ProjectionResult<Scalar> first = projector.project(plant.true_pose());
  if (!usable(first.status)) {
    log.termination = std::string("true pose not on the path: ") + to_string(first.status);
    return log;
  }
  const Scalar s_start = first.state.s;
  const Scalar target = settings.distance > 0 ? settings.distance
                                              : (closed ? lap : std::max(Scalar(0), lap - s_start));
  detail::reserve_rows(
      log, target, settings, ts,
      std::min<int>(plant.internal_steps(ts), static_cast<int>(detail::kMaxTracePerSample)));

  Scalar s_unwrapped = s_start;
  Scalar s_previous = s_start;
  const bool longitudinal = controller.settings().longitudinal.enabled;
  Scalar stopped_for = 0;  // [s] how long the controller has reported `stopped`
  for (Index k = 0;; ++k) {
    const Scalar t = static_cast<Scalar>(k) * ts;
    const Pose2<Scalar> pose = plant.true_pose();
    const ProjectionResult<Scalar> pr = k == 0 ? first : projector.project(pose, s_previous);
    if (!usable(pr.status)) {
      log.termination = std::string("true pose not on the path: ") + to_string(pr.status);
      break;
    }
    if (k > 0) s_unwrapped += detail::arc_length_change(pr.state.s, s_previous, lap, closed);
    s_previous = pr.state.s;
    if (s_unwrapped - s_start >= target) {
      log.completed = true;
      log.termination = "distance travelled";
      log.end_time = t;
      break;
    }
    log.termination = detail::stop_reason(path, settings, pr.state, s_unwrapped, t, ts);
    if (!log.termination.empty()) break;

    // With longitudinal control the plant's (measured) speed goes in and the acceleration
    // command comes out; else the speed is settings.speed throughout.
    const Scalar speed_in = longitudinal ? plant.measured_speed() : settings.speed;
    const Scalar speed_now = longitudinal ? plant.speed() : settings.speed;
    Measurement<Scalar> m;
    m.pose = plant.measured_pose();
    m.speed = speed_in;
    if (settings.measure_steering) m.wheel_angle = plant.steering();
    if (settings.measure_motion) {
      m.lateral_velocity = plant.measured_lateral_velocity();
      m.yaw_rate = plant.measured_yaw_rate();
    }
    const StepResult<Scalar>& res = controller.step(m);
    if (longitudinal)
      plant.drive(res.steering, res.acceleration, ts);
    else
      plant.step(res.steering, settings.speed, ts);
    log.rows.push_back(detail::make_row(t, s_unwrapped, pose, pr.state, res, plant.steering()));
    detail::append_trace(log, plant, t, ts, static_cast<Index>(log.rows.size() - 1));
    log.rows.back().speed = speed_now;
    log.rows.back().accel_actual = longitudinal ? plant.acceleration() : Scalar(0);
    log.rows.back().yaw_rate = plant.yaw_rate();
    log.rows.back().lateral_velocity = plant.lateral_velocity();
    log.rows.back().grip_usage = plant.grip_usage();
    log.end_time = t + ts;
    if (settings.progress) settings.progress(log.rows.back());
    if (res.status == ControllerStatus::projection_failed) {
      log.termination = "controller: projection_failed";
      break;
    }
    stopped_for = res.motion == MotionStatus::stopped ? stopped_for + ts : Scalar(0);
    if (settings.stop_time > 0 && stopped_for >= settings.stop_time - Scalar(1e-9) * ts) {
      log.stopped = true;
      log.termination = "stopped before a closed corridor";
      break;
    }
  }
  return log;
}

}  // namespace sim
}  // namespace pathmpc
