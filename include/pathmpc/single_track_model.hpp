// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file single_track_model.hpp
/// The dynamic single-track model the controller predicts with when ControllerSettings::model is
/// ModelKind::dynamic (docs/formulation.md §18): the lateral velocity v_y of the rear-axle centre
/// (body frame) and the yaw rate r as states, linear tyres at the static loads, and a blend into
/// the kinematic bicycle at low speed, where the tyre model is singular (v -> 0).

#include <pathmpc/bicycle.hpp>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pathmpc {

/// Which model the controller predicts with.
enum class ModelKind {
  kinematic,  ///< the kinematic bicycle: no tyre slip (docs/formulation.md §5-6; the thesis's)
  dynamic,    ///< the dynamic single-track model with linear tyres (docs/formulation.md §18)
};

/// The enumerator's name: "kinematic" or "dynamic".
inline const char* to_string(ModelKind m) {
  return m == ModelKind::kinematic ? "kinematic" : "dynamic";
}

/// The choices of ModelKind (settings_table.hpp).
template <>
struct EnumValues<ModelKind> {
  /// Every value, in the order the scenario format and Python list them.
  static constexpr std::array<ModelKind, 2> values{ModelKind::kinematic, ModelKind::dynamic};
};

/// The lateral motion of the rear-axle centre: its lateral velocity in the body frame and the
/// yaw rate (docs/conventions.md). The dynamic model's two extra states.
template <typename Scalar>
struct LateralMotion {
  Scalar lateral_velocity{0};  ///< v_y [m/s], positive to the left of the heading
  Scalar yaw_rate{0};          ///< r [rad/s], counter-clockwise
};

/// The time-domain lateral dynamics of the single-track model at the rear-axle centre, with
/// linear tyres at the static axle loads and the kinematic blend (docs/formulation.md §18,
/// Eq. (18.2)-(18.5)). At speed v the slip angles are (small-angle form, as CommonRoad's
/// single-track model)
///     alpha_f = delta - (v_y + l r) / v,   alpha_r = -v_y / v,
/// the axle forces F_f = C_f alpha_f, F_r = C_r alpha_r with the stiffnesses moved with the
/// axle loads by the longitudinal acceleration a (load transfer, as CommonRoad's model:
/// C_f (g l_r - a h) / (g l_r), C_r (g l_f + a h) / (g l_f)), and at the centre of gravity
///     d v_y,cg / dt = (F_f + F_r) / m - v r,   I dr/dt = l_f F_f - l_r F_r,
/// with v_y = v_y,cg - l_r r. Below blend_speed the model blends, by the weight lambda(v), into
/// the kinematic bicycle: the heading turns at lambda r + (1 - lambda) v tan(delta) / l, and the
/// two states relax towards the kinematic motion (v_y = 0, r = v tan(delta) / l) with the time
/// constant relax_time(); lambda is 0 up to blend_speed / 2 and 1 from blend_speed, a cubic
/// smoothstep between (continuous with its slope: no jump in the prediction, no chatter).
template <typename Scalar>
class SingleTrackDynamics {
 public:
  /// The rates of the lateral motion and the heading and their Jacobian.
  struct Rates {
    Scalar lateral_accel{0};  ///< d v_y / dt [m/s^2] of the rear-axle centre
    Scalar yaw_accel{0};      ///< d r / dt [rad/s^2]
    Scalar heading_rate{0};   ///< [rad/s] the rate the heading turns at (blended yaw rate)
    /// d(lateral_accel, yaw_accel, heading_rate) / d(v_y, r, delta), row by row
    Eigen::Matrix<Scalar, 3, 3> jacobian{Eigen::Matrix<Scalar, 3, 3>::Zero()};
  };

  /// The dynamics of vehicle p (mass, yaw_inertia, cg_to_rear_axle, the cornering stiffnesses;
  /// validated) with the blend up to blend_speed [m/s].
  /// @throws std::invalid_argument for bad parameters or blend_speed not finite and > 0.
  SingleTrackDynamics(const VehicleParameters<Scalar>& p, Scalar blend_speed)
      : l_(p.wheelbase),
        lr_(p.cg_to_rear_axle),
        lf_(p.wheelbase - p.cg_to_rear_axle),
        m_(p.mass),
        iz_(p.yaw_inertia),
        cf_(p.cornering_stiffness_front),
        cr_(p.cornering_stiffness_rear),
        h_(p.cg_height),
        blend_speed_(blend_speed) {
    p.validate();
    if (!(std::isfinite(blend_speed) && blend_speed > 0))
      throw std::invalid_argument("SingleTrackDynamics: blend_speed must be finite and > 0, got " +
                                  std::to_string(static_cast<double>(blend_speed)));
  }

  /// [m/s] from this speed on the model is fully dynamic; below half of it, kinematic.
  Scalar blend_speed() const { return blend_speed_; }
  /// [s] the time constant with which v_y and r follow the kinematic motion where lambda < 1:
  /// a tenth of a second, short against a manoeuvre and long against a sample time, so that the
  /// two states are the kinematic ones when the blend moves to the dynamic model.
  static constexpr Scalar relax_time() { return Scalar(0.1); }

  /// lambda(v) in [0, 1]: the dynamic model's share at speed v [m/s].
  Scalar blend(Scalar v) const {
    const Scalar t = (v - Scalar(0.5) * blend_speed_) / (Scalar(0.5) * blend_speed_);
    if (!(t > 0)) return Scalar(0);
    if (t >= 1) return Scalar(1);
    return t * t * (Scalar(3) - Scalar(2) * t);
  }

  /// The rates of (v_y [m/s], r [rad/s]) and of the heading with the wheels at delta [rad] at
  /// speed v [m/s] >= 0 and longitudinal acceleration a [m/s^2], with their Jacobian
  /// (Eq. (18.2)-(18.5)).
  Rates rates(Scalar vy, Scalar r, Scalar delta, Scalar v, Scalar a = Scalar(0)) const {
    Rates out;
    const Scalar lambda = blend(v);
    const Scalar td = std::tan(delta);
    const Scalar kin_r = v * td / l_, kin_r_delta = v * (Scalar(1) + td * td) / l_;
    const Scalar k = Scalar(1) - lambda;
    out.lateral_accel = -k * vy / relax_time();
    out.yaw_accel = k * (kin_r - r) / relax_time();
    out.heading_rate = lambda * r + k * kin_r;
    out.jacobian(0, 0) = -k / relax_time();
    out.jacobian(1, 1) = -k / relax_time();
    out.jacobian(1, 2) = k * kin_r_delta / relax_time();
    out.jacobian(2, 1) = lambda;
    out.jacobian(2, 2) = k * kin_r_delta;
    if (lambda == Scalar(0)) return out;
    // The tyres (lambda > 0 only where v > blend_speed / 2 > 0).
    const Scalar cf = front_stiffness(a), cr = rear_stiffness(a);
    const Scalar ff = cf * (delta - (vy + l_ * r) / v), fr = -cr * vy / v;
    const Eigen::Matrix<Scalar, 1, 3> dff(-cf / v, -cf * l_ / v, cf);
    const Eigen::Matrix<Scalar, 1, 3> dfr(-cr / v, Scalar(0), Scalar(0));
    const Scalar yaw_accel = (lf_ * ff - lr_ * fr) / iz_;
    const Eigen::Matrix<Scalar, 1, 3> dyaw = (lf_ * dff - lr_ * dfr) / iz_;
    const Scalar cg_accel = (ff + fr) / m_ - v * r;
    Eigen::Matrix<Scalar, 1, 3> dcg = (dff + dfr) / m_;
    dcg(1) -= v;
    out.lateral_accel += lambda * (cg_accel - lr_ * yaw_accel);
    out.yaw_accel += lambda * yaw_accel;
    out.jacobian.row(0) += lambda * (dcg - lr_ * dyaw);
    out.jacobian.row(1) += lambda * dyaw;
    return out;
  }

  /// The motion, the wheel angle and the heading error that hold the rear-axle centre on a
  /// path of curvature kappa [1/m] at speed v [m/s] (Eq. (18.7)): the rear axle slips outwards at
  /// v_y, so the body is yawed by e_psi = -atan(v_y / v) against the path, which the axle then
  /// follows at hypot(v, v_y) with r = kappa hypot(v, v_y); the axle forces F_f = m v r l_r / l,
  /// F_r = m v r l_f / l give v_y = -v F_r / C_r and delta = F_f / C_f + (v_y + l r) / v, i.e.
  /// l kappa + K a_y to first order (understeer). A fixed point, four passes from r = v kappa
  /// (each shrinks the error by about (v_y / v)^2). Blended with the kinematic bicycle's (v_y = 0,
  /// e_psi = 0, delta = atan(l kappa)) by lambda(v).
  void steady_state(Scalar kappa, Scalar v, LateralMotion<Scalar>& motion, Scalar& delta,
                    Scalar& e_psi) const {
    const Scalar lambda = blend(v);
    const Scalar kin_delta = std::atan(l_ * kappa);
    motion = LateralMotion<Scalar>{Scalar(0), v * kappa};
    delta = kin_delta;
    e_psi = Scalar(0);
    if (lambda == Scalar(0)) return;
    Scalar vy = 0, r = v * kappa;
    for (int pass = 0; pass < 4; ++pass) {
      vy = -v * (m_ * v * r * lf_ / l_) / cr_;
      r = kappa * std::hypot(v, vy);
    }
    vy = -v * (m_ * v * r * lf_ / l_) / cr_;  // the forces of the final r
    const Scalar dyn_delta = (m_ * v * r * lr_ / l_) / cf_ + (vy + l_ * r) / v;
    motion.lateral_velocity = lambda * vy;
    motion.yaw_rate = lambda == Scalar(1) ? r : kappa * std::hypot(v, motion.lateral_velocity);
    delta = kin_delta + lambda * (dyn_delta - kin_delta);
    e_psi = -std::atan(motion.lateral_velocity / v);
  }

  /// Wheelbase l [m].
  Scalar wheelbase() const { return l_; }

  /// C_f [N/rad] at longitudinal acceleration a [m/s^2]: the front load m (g l_r - a h) / l over
  /// the static one, never below 0 (the front wheels lifted).
  Scalar front_stiffness(Scalar a) const {
    return cf_ * std::max(Scalar(0), Scalar(1) - a * h_ / (gravity() * lr_));
  }
  /// C_r [N/rad] at longitudinal acceleration a [m/s^2], as front_stiffness().
  Scalar rear_stiffness(Scalar a) const {
    return cr_ * std::max(Scalar(0), Scalar(1) + a * h_ / (gravity() * lf_));
  }
  /// g [m/s^2], the standard gravity.
  static constexpr Scalar gravity() { return Scalar(9.81); }

 private:
  Scalar l_, lr_, lf_, m_, iz_, cf_, cr_, h_, blend_speed_;
};

}  // namespace pathmpc
