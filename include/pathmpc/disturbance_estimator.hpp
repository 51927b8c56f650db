// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file disturbance_estimator.hpp
/// The offset-free controller's estimator (docs/formulation.md §20, "Estimator"): a Kalman filter
/// on the measured lateral offset and heading error augmented with the constant disturbances
/// (Disturbance: the steering offset and the lateral drift, each a random walk). The controller's
/// "estimate the disturbances" stage.

#include <pathmpc/controller_settings.hpp>
#include <pathmpc/disturbance.hpp>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

namespace pathmpc {

/// The Kalman filter of docs/formulation.md §20 on z = (e_y, e_psi, d_delta, d_y), measured
/// through y = (e_y, e_psi). Between two measurements z moves by the controller's own time-domain
/// prediction of the pose (the same one that predicts through the delay), its Jacobian by finite
/// differences; the disturbances are random walks of the settings' rates. Fixed-size and
/// allocation-free. It filters only for the disturbances: the plan still starts at the measured
/// pose.
template <typename Scalar>
class DisturbanceEstimator {
 public:
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;  ///< (e_y, e_psi)
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;  ///< z = (e_y, e_psi, d_delta, d_y)
  using Matrix4 = Eigen::Matrix<Scalar, 4, 4>;  ///< the covariance of z

  /// The filter for one measurement per sample time [s]; the estimate starts at zero (reset()).
  DisturbanceEstimator(const DisturbanceSettings<Scalar>& settings, Scalar sample_time)
      : settings_(settings), sample_time_(sample_time) {
    reset();
  }

  /// The estimate becomes zero with its initial covariance (a third of each bound as the standard
  /// deviation), and the next update() is frozen.
  void reset() {
    z_.setZero();
    P_.setZero();
    P_(2, 2) = square(settings_.max_steer_offset / Scalar(3));
    P_(3, 3) = square(settings_.max_lateral_drift / Scalar(3));
    forget_prediction();
  }

  /// Sets the estimate (e.g. one saved from an earlier drive), keeping its covariance.
  /// @pre finite and within the bounds (the controller checks).
  void set(const Disturbance<Scalar>& d) {
    z_(2) = d.steer_offset;
    z_(3) = d.lateral_drift;
  }

  /// There is no prediction for the next measurement (the vehicle was moved, the path replaced,
  /// or this step applied no plan): the next update() is frozen.
  void forget_prediction() { predicted_ = false; }

  /// The measurement update from the measured e_y [m] and e_psi [rad] at speed [m/s]: frozen below
  /// min_speed or without a prediction (the filter restarts its pose part at the measurement),
  /// rejected when the normalised innovation exceeds ControllerConstants::disturbance_gate (a
  /// jump of the pose, not a disturbance: restarted likewise), else updated, and clamped when an
  /// estimate left its bound.
  DisturbanceStatus update(Scalar e_y, Scalar e_psi, Scalar speed) {
    const Vector2 y(e_y, e_psi);
    const bool have = predicted_;
    predicted_ = false;
    if (!have || !(speed >= settings_.min_speed)) {
      restart_pose(y);
      return DisturbanceStatus::frozen;
    }
    const Vector2 nu = y - z_.template head<2>();
    Eigen::Matrix<Scalar, 2, 2> S = P_.template topLeftCorner<2, 2>();
    S(0, 0) += square(settings_.position_noise);
    S(1, 1) += square(settings_.heading_noise);
    // S is symmetric positive definite (R > 0): its inverse in closed form.
    const Scalar det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
    Eigen::Matrix<Scalar, 2, 2> S_inv;
    S_inv << S(1, 1) / det, -S(0, 1) / det, -S(1, 0) / det, S(0, 0) / det;
    if (!(nu.dot(S_inv * nu) <= Scalar(ControllerConstants::disturbance_gate))) {
      restart_pose(y);
      return DisturbanceStatus::rejected;
    }
    // K = P H' S^-1 with H = [I 0]; the Joseph form keeps P symmetric and positive semidefinite.
    const Eigen::Matrix<Scalar, 4, 2> K = P_.template leftCols<2>() * S_inv;
    z_ += K * nu;
    Matrix4 I_KH = Matrix4::Identity();
    I_KH.template leftCols<2>() -= K;
    Eigen::Matrix<Scalar, 2, 2> R = Eigen::Matrix<Scalar, 2, 2>::Zero();
    R(0, 0) = square(settings_.position_noise);
    R(1, 1) = square(settings_.heading_noise);
    P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
    return clamp() ? DisturbanceStatus::clamped : DisturbanceStatus::updated;
  }

  /// The time update to the next measurement: advance(z) is the pose (e_y, e_psi) one sample time
  /// on from the pose and disturbances z (the controller's prediction with the command that acts
  /// meanwhile). Its Jacobian by forward differences; Q adds each disturbance's random walk over
  /// the sample time, rate^2 Ts (docs/formulation.md §20, Eq. (20.6)).
  template <typename Advance>
  void predict(const Advance& advance) {
    const Vector2 next = advance(z_);
    Matrix4 F = Matrix4::Identity();
    const Scalar h = std::sqrt(std::numeric_limits<Scalar>::epsilon());
    for (int j = 0; j < 4; ++j) {
      Vector4 zj = z_;
      zj(j) += h;
      const Vector2 dj = (advance(zj) - next) / h;
      F(0, j) = dj(0);
      F(1, j) = dj(1);
    }
    if (!next.allFinite() || !F.allFinite()) return forget_prediction();
    z_.template head<2>() = next;
    P_ = F * P_ * F.transpose();
    P_(2, 2) += square(settings_.steer_offset_rate) * sample_time_;
    P_(3, 3) += square(settings_.lateral_drift_rate) * sample_time_;
    predicted_ = true;
  }

  /// The estimate of the disturbances.
  Disturbance<Scalar> estimate() const { return Disturbance<Scalar>{z_(2), z_(3)}; }
  /// The filter's state z = (e_y, e_psi, d_delta, d_y).
  const Vector4& state() const { return z_; }
  /// Its covariance.
  const Matrix4& covariance() const { return P_; }

 private:
  static Scalar square(Scalar x) { return x * x; }

  // The pose part restarts at the measurement, uncorrelated with the disturbances.
  void restart_pose(const Vector2& y) {
    z_.template head<2>() = y;
    P_.template topRows<2>().setZero();
    P_.template leftCols<2>().setZero();
    P_(0, 0) = square(settings_.position_noise);
    P_(1, 1) = square(settings_.heading_noise);
  }

  // Each disturbance within its bound; true when one was outside.
  bool clamp() {
    const Scalar b2 = settings_.max_steer_offset, b3 = settings_.max_lateral_drift;
    const bool out = !(std::abs(z_(2)) <= b2) || !(std::abs(z_(3)) <= b3);
    z_(2) = std::max(-b2, std::min(b2, z_(2)));
    z_(3) = std::max(-b3, std::min(b3, z_(3)));
    return out;
  }

  DisturbanceSettings<Scalar> settings_;
  Scalar sample_time_;
  Vector4 z_{Vector4::Zero()};
  Matrix4 P_{Matrix4::Zero()};
  bool predicted_{false};  // z_ and P_ are the prediction for the next measurement
};

}  // namespace pathmpc
