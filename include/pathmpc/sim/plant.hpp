// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file sim/plant.hpp
/// The simulated vehicle ("plant") for closed-loop tests: a vehicle model behind a steering
/// actuator with a command delay, saturation, a rate limit and an optional first-order lag, and a
/// pose measurement with seeded Gaussian noise. Its VehicleParameters may differ from the
/// controller's, to test robustness to model mismatch. The vehicle model (PlantSettings::model):
///  - kinematic (the default): the nonlinear kinematic bicycle (KinematicBicycle::rk4_step on a
///    fine internal step) of docs/formulation.md §2 (thesis Eq. (4a)-(4c));
///  - single_track: the dynamic single-track vehicle with load transfer and the tyres of
///    PlantSettings::tyre (SingleTrack, sim/single_track.hpp; docs/formulation.md §19).
///
/// Actuator, in the order a command goes through it at each step(command, speed, dt):
///  1. delay: the command enters a FIFO of delay_steps samples; the one that leaves it (issued
///     delay_steps calls earlier; at first the initial steering given to reset()) is the one
///     acted on during this sample; drive()'s acceleration command goes through a FIFO of the
///     same length beside it (at first 0);
///  2. saturation: that command is clamped to [-max_steer, max_steer];
///  3. dynamics:
///     - vehicle.steer_time_constant == 0 (ideal servo, zero-order hold): at the start of the
///     sample the
///       wheel angle jumps towards the target by at most max_steer_rate * dt and is then held
///       for the whole sample (this is the controller's own model of the actuator);
///     - vehicle.steer_time_constant = tau > 0: the wheel angle follows d delta/dt = (target -
///     delta) /
///       tau, with |d delta/dt| <= max_steer_rate, integrated exactly (exponential) on each
///       internal step and held at the step's mean value while the bicycle is integrated over it
///       (steer_actuator_step(), bicycle.hpp: the controller's own actuator model with tau > 0).
/// The bicycle is integrated with RK4 on n = ceil(dt / internal_step) equal internal steps
/// (internal_steps()). Within one internal step the wheel angle and the speed are held (at their
/// means over it), so the rear axle moves on a circular arc of curvature tan(delta) / l (a
/// straight line for delta = 0); substep_poses() keeps the poses at the ends of the last
/// sample's internal steps, from which the motion between two samples is known exactly (up to
/// RK4's error), as the swept collision check of sim/metrics.hpp needs.
/// The single-track model takes the same internal steps (each of them in as many RK4 substeps as
/// its stiffness needs, SingleTrack::advance()), the wheel angle held as above and the speed
/// going linearly over it. Its rear axle moves on a circular arc too where the body's
/// velocities (v_x, v_y, r) are constant over the internal step (a steady turn, with the rear
/// axle's slip angle), and the arc through the step's end poses, which the swept check draws,
/// is then exact; where they change (a transient), the motion departs from that arc by
/// O(h^2 (|dv_y/dt| + reach |dr/dt|)) over an internal step of h: with the default h = Ts / 10
/// (5 ms at Ts = 0.05 s) well below a millimetre for the cars of tuning.md, "Tyres".
///
/// Steering offset (PlantSettings::steer_offset, b): the road wheels stand at the actuator's
/// angle plus b, as with a steering sensor whose zero is off or a misaligned steering linkage.
/// The vehicle model (the kinematic bicycle's arcs, the single-track model's tyres) moves with
/// the road-wheel angle delta + b, while steering() (the wheel angle a sensor reports, and the
/// controller's measured wheel angle) is the actuator's delta; the saturation and the rate limit
/// act on delta. b = 0 (the default) leaves every result as it was, bit for bit.
///
/// Further measurements: yaw_rate() and lateral_velocity() (of the rear-axle centre, in the body
/// frame), and grip_usage(), the largest share |F_y| / (mu F_z) of an axle's grip used over the
/// last sample; the kinematic model reports its own (v tan(delta) / l, 0, and the grip the
/// kinematic motion needs: SingleTrack::kinematic_grip_usage()).
///
/// Measurement: after reset() and after every step(), measured_pose() is the true pose moved by
/// n_lat ~ N(0, noise_lateral^2) perpendicular to the true heading (to the left for n_lat > 0)
/// with the yaw offset by n_yaw ~ N(0, noise_yaw^2), wrapped to (-pi, pi]; then the speed, the
/// yaw rate and the lateral velocity get N(0, noise_speed^2), N(0, noise_yaw_rate^2) and
/// N(0, noise_lateral_velocity^2), each drawn only when its deviation is > 0, in this order (so a
/// noise that is 0 leaves the others' sequences as they were). The generator is std::mt19937_64
/// seeded with `seed` at construction and at every reset(), so runs repeat exactly.
///
/// Conventions: SI units, angles in radians, yaw counter-clockwise from the global x axis.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/settings_table.hpp>
#include <pathmpc/sim/single_track.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {
namespace sim {

/// The vehicle model of the simulated plant (file comment).
enum class PlantModel {
  kinematic,     ///< the kinematic bicycle (docs/formulation.md §2)
  single_track,  ///< the dynamic single-track vehicle (sim/single_track.hpp, §19)
};

/// The enumerator's name: "kinematic" or "single_track".
inline const char* to_string(PlantModel m) {
  return m == PlantModel::kinematic ? "kinematic" : "single_track";
}

}  // namespace sim

/// The choices of sim::PlantModel (settings_table.hpp).
template <>
struct EnumValues<sim::PlantModel> {
  /// Every value, in the order the scenario format and Python list them.
  static constexpr std::array<sim::PlantModel, 2> values{sim::PlantModel::kinematic,
                                                         sim::PlantModel::single_track};
};

namespace sim {

/// Description of the simulated vehicle. Aggregate with defaults; call validate(). Each field's
/// rule: settings_table().
template <typename Scalar>
struct PlantSettings {
  /// The plant's true geometry and actuators: max_steer and max_steer_rate are enforced,
  /// steer_time_constant is the lag of its steering and accel_time_constant that of its
  /// acceleration in drive() (0: none), whose response is clamped to [-max_decel, max_accel].
  VehicleParameters<Scalar> vehicle{};
  /// [s] longest RK4 internal step; 0 = one tenth of each step()'s dt (i.e. Ts / 10). At least
  /// dt / kMaxInternalSteps (validate(dt)).
  Scalar internal_step{Scalar(0)};
  /// [samples] commands take effect this many step() calls after they are issued.
  int delay_steps{0};
  /// [m] standard deviation of the measured position's offset across the heading.
  Scalar noise_lateral{Scalar(0)};
  /// [rad] standard deviation of the measured yaw's offset.
  Scalar noise_yaw{Scalar(0)};
  /// [m/s] standard deviation of the measured speed's noise (for drive(); clamped to >= 0).
  /// It is drawn at every measurement after the pose's, so a non-zero value changes the pose
  /// noise's sequence of a seed too
  Scalar noise_speed{Scalar(0)};
  /// Seed of the measurement-noise generator (std::mt19937_64).
  std::uint64_t seed{20180601u};
  /// The vehicle model: the kinematic bicycle or the dynamic single-track vehicle (file comment).
  PlantModel model{PlantModel::kinematic};
  /// The single-track model's tyres (sim/single_track.hpp; unused by the kinematic model).
  TyreModel tyre{TyreModel::linear};
  /// [rad/s] standard deviation of the measured yaw rate's noise. Drawn at every measurement
  /// after the pose's and the speed's: 0 leaves their sequences of a seed as they were (a
  /// non-zero value changes them from the second measurement on)
  Scalar noise_yaw_rate{Scalar(0)};
  /// [m/s] standard deviation of the measured lateral velocity's noise, drawn after the yaw
  /// rate's
  Scalar noise_lateral_velocity{Scalar(0)};
  /// b [rad] the steering offset: the road wheels stand at the actuator's angle + b (file
  /// comment); |b| <= 0.2
  Scalar steer_offset{Scalar(0)};

  /// The most RK4 internal steps one step() may take (limits::max_plant_internal_steps, 1e5:
  /// about 50 ms): dt / internal_step beyond this is a setting error (1e-12 s against Ts = 0.05 s
  /// would be 5e10 steps, and overflow the count).
  static constexpr double kMaxInternalSteps = limits::max_plant_internal_steps;

  /// Throws std::invalid_argument when internal_step is too short for steps of `dt` [s]
  /// (more than kMaxInternalSteps internal steps), and for what validate() rejects.
  void validate(Scalar dt) const {
    validate();
    validate_internal_step(dt);
  }

  /// The internal_step part of validate(dt) alone (Plant::step() checks it for its dt).
  void validate_internal_step(Scalar dt) const {
    if (!(internal_step > 0) || double(dt) / double(internal_step) <= kMaxInternalSteps) return;
    using pathmpc::detail::format_number;
    const std::string rule = ">= dt / " + format_number(kMaxInternalSteps) + " = " +
                             format_number(double(dt) / kMaxInternalSteps) +
                             " s (dt = " + format_number(double(dt)) + " s)";
    pathmpc::detail::require(false, "PlantSettings", "internal_step", double(internal_step),
                             rule.c_str());
  }

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using P = PlantSettings;
    return make_settings_table(
        "PlantSettings",
        setting("vehicle", &P::vehicle,
                "the plant's true geometry and actuators (VehicleParameters): max_steer and "
                "max_steer_rate are enforced, steer_time_constant is its steering's lag and "
                "accel_time_constant its acceleration's"),
        setting("internal_step", &P::internal_step, Unit::second,
                Rule::non_negative().note("0: dt / 10"),
                "the longest RK4 internal step; at least dt / limits::max_plant_internal_steps"),
        setting("delay_steps", &P::delay_steps, Unit::sample,
                Rule::count(0, double(limits::max_delay_steps)).from("limits::max_delay_steps"),
                "commands take effect this many step() calls after they are issued"),
        setting("noise_lateral", &P::noise_lateral, Unit::metre, Rule::non_negative(),
                "the standard deviation of the measured position's offset across the heading"),
        setting("noise_yaw", &P::noise_yaw, Unit::radian, Rule::non_negative(),
                "the standard deviation of the measured yaw's offset"),
        setting("noise_speed", &P::noise_speed, Unit::metre_per_second, Rule::non_negative(),
                "the standard deviation of the measured speed (drive())"),
        setting("seed", &P::seed, "the seed of the measurement noise (std::mt19937_64)"),
        setting("model", &P::model,
                "the vehicle model: kinematic (the kinematic bicycle) or single_track (the "
                "dynamic single-track vehicle with load transfer and tyres)"),
        setting("tyre", &P::tyre,
                "the single-track model's lateral tyre force: linear (cornering stiffness, "
                "CommonRoad's) or magic_formula (Pacejka's, saturating at mu F_z)"),
        setting("noise_yaw_rate", &P::noise_yaw_rate, Unit::radian_per_second, Rule::non_negative(),
                "the standard deviation of the measured yaw rate"),
        setting("noise_lateral_velocity", &P::noise_lateral_velocity, Unit::metre_per_second,
                Rule::non_negative(),
                "the standard deviation of the measured lateral velocity of the rear-axle "
                "centre"),
        setting("steer_offset", &P::steer_offset, Unit::radian,
                Rule().finite().at_least(-0.2).at_most(0.2),
                "the steering offset: the road wheels stand at the actuator's angle plus this "
                "(a steering sensor's zero or the alignment off); the measured wheel angle is the "
                "actuator's"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first field that is out of range.
  void validate() const { validate_fields(*this, settings_table()); }
};

/// The simulated vehicle: true state, actuator state and noisy measurement (see the file
/// comment for the model). Not thread-safe; copyable.
template <typename Scalar>
class Plant {
 public:
  /// @throws std::invalid_argument when the settings are out of range.
  explicit Plant(const PlantSettings<Scalar>& settings = {})
      : settings_(settings),
        model_((settings.validate(), settings.vehicle)),
        single_track_(settings.vehicle, settings.tyre) {
    reset(Pose2<Scalar>{});
  }

  /// The settings (validated at construction).
  const PlantSettings<Scalar>& settings() const { return settings_; }

  /// Puts the vehicle at `pose` with the wheels at `steering` [rad] (clamped to +-max_steer),
  /// fills the delay buffer with that steering, zeroes time and distance, reseeds the noise and
  /// draws a new measurement. The single-track model starts rolling without slip (the yaw rate
  /// and lateral velocity of the kinematic bicycle at that steering and speed).
  /// @throws std::invalid_argument for a non-finite pose or steering.
  void reset(const Pose2<Scalar>& pose, Scalar steering = Scalar(0), Scalar speed = Scalar(0)) {
    if (!(std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.yaw) &&
          std::isfinite(steering)))
      throw std::invalid_argument("Plant::reset: pose and steering must be finite");
    if (!(std::isfinite(speed) && speed >= 0))
      throw std::invalid_argument("Plant::reset: the speed must be finite and >= 0, got " +
                                  std::to_string(static_cast<double>(speed)));
    speed_ = speed;
    accel_ = Scalar(0);
    pose_ = Pose2<Scalar>{pose.x, pose.y, wrap_angle(pose.yaw)};
    steering_ = saturate(steering);
    applied_command_ = steering_;
    buffer_.assign(static_cast<std::size_t>(settings_.delay_steps), steering_);
    accel_buffer_.assign(static_cast<std::size_t>(settings_.delay_steps), Scalar(0));
    head_ = 0;
    time_ = Scalar(0);
    distance_ = Scalar(0);
    substeps_.clear();
    single_track_.reset(pose_, with_offset(steering_), speed_);
    grip_usage_ = Scalar(0);
    rng_.seed(settings_.seed);
    normal_.reset();
    measure();
  }

  /// Advances the plant by dt [s] at speed [m/s] (held constant) with the steering command
  /// [rad] (the actuator model delays, saturates, rate-limits and lags it).
  /// @throws std::invalid_argument for a non-finite command or speed, or dt not finite and > 0.
  void step(Scalar command, Scalar speed, Scalar dt) {
    if (!(std::isfinite(command) && std::isfinite(speed)))
      throw std::invalid_argument("Plant::step: command and speed must be finite, got " +
                                  std::to_string(static_cast<double>(command)) + ", " +
                                  std::to_string(static_cast<double>(speed)));
    if (!(std::isfinite(dt) && dt > 0))
      throw std::invalid_argument("Plant::step: dt must be finite and > 0, got " +
                                  std::to_string(static_cast<double>(dt)));
    settings_.validate_internal_step(dt);  // bounds the internal step count (no int overflow)
    speed_ = speed;
    // This sample's place in drive()'s acceleration queue: no command (the speed is held), so
    // that a drive() delay_steps later does not act on a command from before this step().
    if (!accel_buffer_.empty()) accel_buffer_[head_] = Scalar(0);
    advance(command, dt, false, Scalar(0));
  }

  /// One sample with longitudinal dynamics: as step(), but the speed follows the acceleration
  /// command `accel_command` [m/s^2], delayed as the steering is: the acceleration responds
  /// through a first-order lag of vehicle.accel_time_constant, clamped to [-max_decel,
  /// max_accel], and the speed integrates it and stops at 0 (no reversing). The measured speed
  /// gets its noise.
  /// @throws std::invalid_argument for non-finite commands or a dt that is not finite and > 0.
  void drive(Scalar command, Scalar accel_command, Scalar dt) {
    if (!(std::isfinite(command) && std::isfinite(accel_command)))
      throw std::invalid_argument("Plant::drive: the commands must be finite, got " +
                                  std::to_string(static_cast<double>(command)) + ", " +
                                  std::to_string(static_cast<double>(accel_command)));
    if (!(std::isfinite(dt) && dt > 0))
      throw std::invalid_argument("Plant::drive: dt must be finite and > 0, got " +
                                  std::to_string(static_cast<double>(dt)));
    settings_.validate_internal_step(dt);
    Scalar acting = accel_command;
    if (!accel_buffer_.empty()) {  // the same ring as the steering's: the same head
      acting = accel_buffer_[head_];
      accel_buffer_[head_] = accel_command;
    }
    const VehicleParameters<Scalar>& v = settings_.vehicle;
    advance(command, dt, true, std::max(-v.max_decel, std::min(v.max_accel, acting)));
  }

  /// The number n = ceil(dt / internal_step) of RK4 internal steps a step of dt [s] takes
  /// (internal_step 0: 10), >= 1.
  int internal_steps(Scalar dt) const {
    const Scalar h_max = settings_.internal_step > 0 ? settings_.internal_step : dt / Scalar(10);
    return std::max(1, static_cast<int>(std::ceil(dt / h_max - Scalar(1e-9))));
  }

  /// The true poses at the ends of the internal steps of the last step() or drive(), in time
  /// order (internal_steps(dt) of them; the last is true_pose(); empty after reset()). Between
  /// two consecutive ones, and from the pose before the step to the first, the rear axle moved
  /// on one circular arc (file comment). The storage is reused: no allocation after the first
  /// step of a given dt.
  const std::vector<Pose2<Scalar>>& substep_poses() const { return substeps_; }

  /// [m/s] the true speed now.
  Scalar speed() const { return speed_; }
  /// [m/s] the measured speed (with noise_speed; the true one without it).
  Scalar measured_speed() const { return measured_speed_; }
  /// [m/s^2] the actual acceleration now (0 at standstill when braking).
  Scalar acceleration() const { return accel_; }
  /// [rad/s] the true yaw rate now: the single-track model's r, or the kinematic bicycle's
  /// speed() tan(road_wheel_angle()) / l.
  Scalar yaw_rate() const {
    return settings_.model == PlantModel::single_track
               ? single_track_.yaw_rate()
               : speed_ * std::tan(road_wheel_angle()) / settings_.vehicle.wheelbase;
  }
  /// [rad] the true angle of the road wheels now: steering() + steer_offset (file comment).
  Scalar road_wheel_angle() const { return with_offset(steering_); }
  /// [m/s] the true lateral velocity of the rear-axle centre in the body frame (positive to the
  /// left): v_y - l_r r of the single-track model (conventions.md converts a centre-of-gravity
  /// one), 0 for the kinematic bicycle (no slip).
  Scalar lateral_velocity() const {
    return settings_.model == PlantModel::single_track ? single_track_.lateral_velocity()
                                                       : Scalar(0);
  }
  /// [rad/s] the measured yaw rate: the true one with noise_yaw_rate (after reset() and every
  /// step).
  Scalar measured_yaw_rate() const { return measured_yaw_rate_; }
  /// [m/s] the measured lateral velocity of the rear-axle centre: the true one with
  /// noise_lateral_velocity.
  Scalar measured_lateral_velocity() const { return measured_lateral_velocity_; }
  /// The largest share |F_y| / (mu F_z) of an axle's grip used over the last step() or drive()
  /// (at the ends of its internal steps; 0 after reset()): below 1 while no tyre is beyond its
  /// grip (SingleTrack::grip_usage(); the kinematic model: the grip its motion needs,
  /// SingleTrack::kinematic_grip_usage()).
  Scalar grip_usage() const { return grip_usage_; }
  /// The single-track model's state (meaningful with PlantModel::single_track only).
  const SingleTrack<Scalar>& single_track() const { return single_track_; }

 private:
  // The delay line, the saturation, the actuators and the bicycle over one sample; with
  // `longitudinal` the speed follows accel_target, else it stays speed_.
  void advance(Scalar command, Scalar dt, bool longitudinal, Scalar accel_target) {
    // 1. delay
    Scalar acting = command;
    if (!buffer_.empty()) {  // ring buffer: the oldest command leaves, the new one takes its slot
      acting = buffer_[head_];
      buffer_[head_] = command;
      head_ = (head_ + 1) % buffer_.size();
    }
    applied_command_ = acting;
    // 2. saturation
    const Scalar target = saturate(acting);
    // 3. actuator dynamics and the bicycle
    const int n = internal_steps(dt);
    const Scalar h = dt / static_cast<Scalar>(n);
    const Scalar rate = settings_.vehicle.max_steer_rate;
    const Scalar tau = settings_.vehicle.steer_time_constant;
    if (tau <= 0) steering_ = steer_actuator_step(steering_, target, Scalar(0), rate, dt);
    substeps_.clear();  // keeps its capacity: reserved once for n poses
    substeps_.reserve(static_cast<std::size_t>(n));
    const bool single_track = settings_.model == PlantModel::single_track;
    grip_usage_ = Scalar(0);
    for (int i = 0; i < n; ++i) {
      Scalar delta = steering_;
      if (tau > 0) {
        const Scalar next = steer_actuator_step(steering_, target, tau, rate, h);
        delta = Scalar(0.5) * (steering_ + next);
        steering_ = next;
      }
      delta = with_offset(delta);  // the road wheels' angle moves the vehicle (file comment)
      const Scalar v0 = speed_;
      if (longitudinal) accelerate(accel_target, h);
      if (single_track) {
        single_track_.advance(delta, v0, speed_, h);
        pose_ = single_track_.rear_axle_pose();
        grip_usage_ = std::max(grip_usage_, single_track_.grip_usage());
      } else {
        pose_ = model_.rk4_step(pose_, delta, Scalar(0.5) * (v0 + speed_), h);
        grip_usage_ = std::max(grip_usage_, SingleTrack<Scalar>::kinematic_grip_usage(
                                                settings_.vehicle, Scalar(0.5) * (v0 + speed_),
                                                delta, longitudinal ? accel_ : Scalar(0)));
      }
      substeps_.push_back(pose_);
      if (longitudinal) distance_ += Scalar(0.5) * (v0 + speed_) * h;
    }
    if (!longitudinal) distance_ += std::abs(speed_) * dt;
    time_ += dt;
    measure();
  }

  // The acceleration's lag (exact exponential) and the speed over h; at standstill braking
  // holds the vehicle (the acceleration reads 0) instead of reversing it.
  void accelerate(Scalar target, Scalar h) {
    accel_ = accel_actuator_step(accel_, target, settings_.vehicle.accel_time_constant, h);
    speed_ += accel_ * h;
    if (speed_ <= Scalar(0)) {
      speed_ = Scalar(0);
      if (accel_ < Scalar(0)) accel_ = Scalar(0);
    }
  }

 public:
  /// The true pose of the rear-axle centre.
  const Pose2<Scalar>& true_pose() const { return pose_; }
  /// The noisy measurement of the pose drawn after the last reset() or step().
  const Pose2<Scalar>& measured_pose() const { return measured_; }
  /// [rad] the actuator's wheel angle now (what a steering sensor reports; the road wheels stand
  /// at road_wheel_angle(), steer_offset from it).
  Scalar steering() const { return steering_; }
  /// [rad] the (unsaturated) command that left the delay buffer at the last step().
  Scalar applied_command() const { return applied_command_; }
  /// [s] simulated time since reset().
  Scalar time() const { return time_; }
  /// [m] distance driven since reset() (integral of |speed|).
  Scalar distance_travelled() const { return distance_; }

 private:
  Scalar saturate(Scalar u) const { return clamp(u, settings_.vehicle.max_steer); }
  // The road wheels' angle at the actuator's angle `actuator`; without an offset `actuator`
  // itself (not actuator + 0, which would turn -0 into +0 and so change a logged bit).
  Scalar with_offset(Scalar actuator) const {
    return settings_.steer_offset != Scalar(0) ? actuator + settings_.steer_offset : actuator;
  }
  static Scalar clamp(Scalar u, Scalar limit) { return std::min(limit, std::max(-limit, u)); }

  void measure() {
    measured_ = pose_;
    if (settings_.noise_lateral > 0) {
      const Scalar n = static_cast<Scalar>(normal_(rng_)) * settings_.noise_lateral;
      measured_.x -= n * std::sin(pose_.yaw);
      measured_.y += n * std::cos(pose_.yaw);
    }
    if (settings_.noise_yaw > 0)
      measured_.yaw =
          wrap_angle(pose_.yaw + static_cast<Scalar>(normal_(rng_)) * settings_.noise_yaw);
    measured_speed_ = speed_;
    if (settings_.noise_speed > 0)
      measured_speed_ =
          std::max(Scalar(0), speed_ + static_cast<Scalar>(normal_(rng_)) * settings_.noise_speed);
    measured_yaw_rate_ = yaw_rate();
    if (settings_.noise_yaw_rate > 0)
      measured_yaw_rate_ += static_cast<Scalar>(normal_(rng_)) * settings_.noise_yaw_rate;
    measured_lateral_velocity_ = lateral_velocity();
    if (settings_.noise_lateral_velocity > 0)
      measured_lateral_velocity_ +=
          static_cast<Scalar>(normal_(rng_)) * settings_.noise_lateral_velocity;
  }

  PlantSettings<Scalar> settings_;
  KinematicBicycle<Scalar> model_;
  SingleTrack<Scalar> single_track_;
  Scalar grip_usage_{0};
  Pose2<Scalar> pose_{};
  Pose2<Scalar> measured_{};
  Scalar steering_{0};
  Scalar applied_command_{0};
  Scalar speed_{0};
  Scalar measured_speed_{0};
  Scalar measured_yaw_rate_{0};
  Scalar measured_lateral_velocity_{0};
  Scalar accel_{0};
  std::vector<Scalar> buffer_;           // delay line, sized once by reset()
  std::vector<Scalar> accel_buffer_;     // drive()'s acceleration commands beside it
  std::vector<Pose2<Scalar>> substeps_;  // poses at the ends of the last step's internal steps
  std::size_t head_{0};
  Scalar time_{0};
  Scalar distance_{0};
  std::mt19937_64 rng_{};
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace sim
}  // namespace pathmpc
