// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file accel_estimator.hpp
/// The actual acceleration at each measurement (docs/formulation.md §17, "Acceleration
/// actuator"): the last estimate moved through the actuator's first-order lag by the acceleration
/// command that acted on it since the last step, as WheelAngleEstimator does for the wheel. The
/// controller's "estimate the wheel angle" stage, for longitudinal control with a lagging
/// acceleration actuator (VehicleParameters::accel_time_constant > 0).

#include <pathmpc/bicycle.hpp>

#include <algorithm>
#include <cmath>

namespace pathmpc {

/// The acceleration actuator's state as the controller knows it.
template <typename Scalar>
class AccelerationEstimator {
 public:
  /// For the lag vehicle.accel_time_constant [s] (0: the acceleration is the command), a step of
  /// sample_time [s] and a vehicle at rest at or below standstill_speed [m/s].
  AccelerationEstimator(const VehicleParameters<Scalar>& vehicle, Scalar sample_time,
                        Scalar standstill_speed)
      : tau_(vehicle.accel_time_constant),
        sample_time_(sample_time),
        standstill_speed_(standstill_speed) {}

  /// The actual acceleration is `accel` [m/s^2] (reset(): 0).
  void reset(Scalar accel = Scalar(0)) {
    accel_ = accel;
    acting_ = accel;
    moved_ = false;
  }

  /// The estimate at this measurement of the speed `speed` [m/s]: the last one moved through the
  /// lag by the command that acted since, over one sample time (the exponential is exact for a
  /// held command: no substeps). At rest (speed at or below the standstill speed, or not finite)
  /// a braking estimate becomes 0: a vehicle at rest does not decelerate (the brake holds it), and
  /// when it drives off its acceleration rises from 0.
  void update(Scalar speed) {
    if (moved_) accel_ = accel_actuator_step(accel_, acting_, tau_, sample_time_);
    moved_ = false;
    if (!(speed > standstill_speed_)) accel_ = std::max(accel_, Scalar(0));
  }

  /// `command` [m/s^2] acts on the actuator until the next step.
  void acting(Scalar command) {
    acting_ = command;
    moved_ = true;
  }

  /// [m/s^2] the actual acceleration at the last measurement.
  Scalar accel() const { return accel_; }
  /// [s] the lag's time constant tau_a.
  Scalar time_constant() const { return tau_; }

 private:
  Scalar tau_, sample_time_, standstill_speed_;
  Scalar accel_{0};    // the actual acceleration at the last measurement
  Scalar acting_{0};   // the command that acted on it since
  bool moved_{false};  // whether a command has acted since that measurement
};

}  // namespace pathmpc
