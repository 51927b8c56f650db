// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file wheel_estimator.hpp
/// The wheel angle at each measurement (docs/formulation.md §9, "Steering actuator"): the
/// measured one when given, else the last estimate moved through the actuator model by the
/// command that acted on the wheel since the last step. The controller's "estimate the wheel
/// angle" stage.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/controller_settings.hpp>

#include <algorithm>
#include <cmath>

namespace pathmpc {

/// The steering actuator's state as the controller knows it.
template <typename Scalar>
class WheelAngleEstimator {
 public:
  /// `lag`: the model declares the actuator's lag (vehicle.steer_time_constant > 0); without it
  /// the wheel is at the command.
  WheelAngleEstimator(const VehicleParameters<Scalar>& vehicle, Scalar sample_time, bool lag)
      : tau_(vehicle.steer_time_constant),
        max_rate_(vehicle.max_steer_rate),
        max_steer_(vehicle.max_steer),
        sample_time_(sample_time),
        lag_(lag) {}

  /// The wheels are at `angle` [rad] (reset()).
  void reset(Scalar angle) {
    wheel_ = angle;
    acting_ = angle;
    moved_ = false;
  }

  /// The estimate at this measurement: the last one moved through the actuator model by the
  /// command that acted since (one sample time on ControllerConstants::wheel_estimate_substeps
  /// substeps), replaced by `measured` (clamped to +/- max_steer) when `given`. False for a
  /// given measurement that is not finite (the estimate is kept).
  bool update(Scalar measured, bool given) {
    if (moved_ && lag_) {
      constexpr int substeps = ControllerConstants::wheel_estimate_substeps;
      const Scalar h = sample_time_ / Scalar(substeps);
      for (int i = 0; i < substeps; ++i)
        wheel_ = steer_actuator_step(wheel_, acting_, tau_, max_rate_, h);
    } else if (moved_) {
      wheel_ = acting_;
    }
    moved_ = false;
    const bool usable_measurement = !given || std::isfinite(measured);
    if (given && usable_measurement) wheel_ = std::max(-max_steer_, std::min(max_steer_, measured));
    return usable_measurement;
  }

  /// `command` [rad] acts on the actuator until the next step.
  void acting(Scalar command) {
    acting_ = command;
    moved_ = true;
  }

  /// [rad] the wheel angle at the last measurement.
  Scalar angle() const { return wheel_; }

 private:
  Scalar tau_, max_rate_, max_steer_, sample_time_;
  bool lag_;
  Scalar wheel_{0};    // the wheel angle at the last measurement
  Scalar acting_{0};   // the command that acted on it since
  bool moved_{false};  // whether it has acted since that measurement
};

}  // namespace pathmpc
