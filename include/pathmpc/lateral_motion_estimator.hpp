// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file lateral_motion_estimator.hpp
/// The lateral velocity and yaw rate at a measurement when the vehicle does not measure them
/// (docs/formulation.md §18, "Measurements"): the controller's own prediction, one sample on,
/// from the last step.

#include <pathmpc/single_track_model.hpp>

#include <cmath>
#include <optional>

namespace pathmpc {

/// Holds the lateral motion the controller expects at the next measurement and merges it with
/// what is measured. The estimate is the model's open-loop prediction (the previous step's
/// start moved by one sample, or its plan's first stage): it costs nothing beyond the prediction
/// the step makes anyway, and it follows the measured pose only through the model; a vehicle with
/// a yaw-rate sensor should give it.
template <typename Scalar>
class LateralMotionEstimator {
 public:
  /// Forgets the prediction: the next estimate is the kinematic one (v_y = 0, r = v tan(delta) /
  /// l), given by update()'s `kinematic`.
  void reset() { predicted_.reset(); }

  /// The motion at this measurement: each measured part where given, else the prediction (or
  /// `kinematic` without one). False when a given part is not finite (the estimate is used).
  bool update(const std::optional<Scalar>& lateral_velocity, const std::optional<Scalar>& yaw_rate,
              const LateralMotion<Scalar>& kinematic) {
    motion_ = predicted_ ? *predicted_ : kinematic;
    predicted_.reset();
    bool ok = true;
    if (lateral_velocity) {
      ok = ok && std::isfinite(*lateral_velocity);
      if (std::isfinite(*lateral_velocity)) motion_.lateral_velocity = *lateral_velocity;
    }
    if (yaw_rate) {
      ok = ok && std::isfinite(*yaw_rate);
      if (std::isfinite(*yaw_rate)) motion_.yaw_rate = *yaw_rate;
    }
    return ok;
  }

  /// The motion the model predicts for the next measurement (one sample time on).
  void predict(const LateralMotion<Scalar>& next) {
    if (std::isfinite(next.lateral_velocity) && std::isfinite(next.yaw_rate)) predicted_ = next;
  }

  /// The motion at the last measurement.
  const LateralMotion<Scalar>& motion() const { return motion_; }

 private:
  LateralMotion<Scalar> motion_{};
  std::optional<LateralMotion<Scalar>> predicted_{};
};

}  // namespace pathmpc
