// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file sim/single_track.hpp
/// The simulator's dynamic single-track ("bicycle") vehicle: the motion of sim::Plant with
/// PlantModel::single_track (docs/formulation.md §19, "Simulator: single-track plant"). It is the
/// plant's model, not the controller's.
///
/// State at the centre of gravity (CG), body frame: position (X, Y), yaw psi, longitudinal
/// velocity v_x (an input here: the plant prescribes it), lateral velocity v_y and yaw rate r.
/// With l_f, l_r the CG's distances to the axles, l = l_f + l_r, m, I_z, mu and g = 9.81 m/s^2:
///
///   slip angles     alpha_f = delta - atan((v_y + l_f r) / v_x)
///                   alpha_r = -atan((v_y - l_r r) / v_x)
///   axle loads      F_zf = m (g l_r - a_x h) / l,  F_zr = m (g l_f + a_x h) / l,  a_x = dv_x/dt
///   lateral forces  F_yf = F(alpha_f, F_zf; C_f),  F_yr = F(alpha_r, F_zr; C_r)  (TyreModel)
///   dv_y/dt = (F_yf cos delta + F_yr) / m - v_x r + a_x sin(beta),  beta = atan(v_y / v_x)
///   dr/dt   = (l_f F_yf cos delta - l_r F_yr) / I_z
///   dX/dt = v_x cos psi - v_y sin psi,  dY/dt = v_x sin psi + v_y cos psi,  dpsi/dt = r
///
/// The drive and brake force m a_x acts along the CG's velocity, as in CommonRoad's single-track
/// model (whose input is the derivative of the CG's speed): its lateral part is the last term
/// of dv_y/dt (a_x beta to first order), while v_x follows a_x as the plant prescribes (the
/// longitudinal difference, of second order in beta, is what holding v_x implies).
///
/// Tyres (C = cornering_stiffness_*, the axle's force per slip angle at its static load F_zs =
/// m g l_r / l front, m g l_f / l rear):
///  - linear: F = C (F_z / F_zs) alpha = mu C_S F_z alpha with C_S = C / (mu F_zs), CommonRoad's
///    form (vehicle_dynamics_st: the force grows with the load, without a limit);
///  - magic_formula (Pacejka's simplified magic formula): F = D sin(Cs atan(B alpha - E (B alpha -
///    atan(B alpha)))) with the peak D = mu F_z, the shape Cs = 1.3 and the curvature E = 0, and
///    B = C / (Cs mu F_zs), so that the slope at zero slip, B Cs D, is the linear tyre's C F_z /
///    F_zs: the two agree at small slip, and the force saturates at mu F_z.
///
/// Low speed. The slip angles are singular as v_x -> 0 and the lateral dynamics are stiff (their
/// eigenvalues grow like 1 / v_x). Below kKinematicSpeed (0.1 m/s, CommonRoad's switch) the
/// motion is the kinematic bicycle's: v_y and r are those of rolling without slip, v_y = v_x l_r
/// tan(delta) / l, r = v_x tan(delta) / l (the rear-axle centre then moves along its heading,
/// as in sim::Plant's kinematic model). Between kKinematicSpeed and kDynamicSpeed the motion
/// uses w v + (1 - w) v_kin for v_y and r, with the weight w(v_x) rising smoothly (3 t^2 - 2 t^3)
/// from 0 to 1, while the dynamic states integrate on; above kDynamicSpeed it is the dynamic
/// model alone. No discrete mode, so no chatter: starting from rest and stopping are
/// continuous, and the dynamic states start from the kinematic ones.
///
/// Integration: one advance() of h [s] takes n RK4 substeps, n = ceil(h rho / kStiffnessStep)
/// with rho a bound of the lateral dynamics' eigenvalues at the step's lowest dynamic speed
/// (their Jacobian's Frobenius norm, with the stiffness at the larger of the step's loads), so
/// that each substep stays well inside RK4's stability region whatever v_x.
///
/// Conventions: SI units, radians; the reference point that sim::Plant reports is the rear-axle
/// centre (docs/conventions.md): X_ra = X - l_r cos psi, and its lateral velocity v_y - l_r r.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/settings_table.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>

namespace pathmpc {
namespace sim {

/// The lateral tyre force of the single-track plant (file comment).
enum class TyreModel {
  linear,         ///< F = C (F_z / F_zs) alpha: CommonRoad's vehicle_dynamics_st
  magic_formula,  ///< Pacejka's simplified magic formula: the same slope at zero, peak mu F_z
};

/// The enumerator's name: "linear" or "magic_formula".
inline const char* to_string(TyreModel t) {
  return t == TyreModel::linear ? "linear" : "magic_formula";
}

}  // namespace sim

/// The choices of sim::TyreModel (settings_table.hpp).
template <>
struct EnumValues<sim::TyreModel> {
  /// Every value, in the order the scenario format and Python list them.
  static constexpr std::array<sim::TyreModel, 2> values{sim::TyreModel::linear,
                                                        sim::TyreModel::magic_formula};
};

namespace sim {

/// The slip angles, loads and lateral forces of both axles at one instant.
template <typename Scalar>
struct AxleForces {
  Scalar slip_front{0};   ///< alpha_f [rad]
  Scalar slip_rear{0};    ///< alpha_r [rad]
  Scalar load_front{0};   ///< F_zf [N], >= 0 (0: the axle has lifted)
  Scalar load_rear{0};    ///< F_zr [N], >= 0
  Scalar force_front{0};  ///< F_yf [N], in the front wheel's frame
  Scalar force_rear{0};   ///< F_yr [N]
};

/// The state of the single-track model at the centre of gravity (file comment).
template <typename Scalar>
struct SingleTrackState {
  Scalar x{0};    ///< X [m] of the centre of gravity
  Scalar y{0};    ///< Y [m]
  Scalar yaw{0};  ///< psi [rad]
  Scalar v_x{0};  ///< [m/s] longitudinal velocity (of every point of the body)
  /// [m/s] lateral velocity of the centre of gravity, as integrated (the motion blends it with
  /// the kinematic one at low speed: lateral_velocity_cg())
  Scalar v_y{0};
  Scalar yaw_rate{0};  ///< r [rad/s], as integrated (likewise: SingleTrack::yaw_rate())
};

/// The lateral force [N] of one axle at slip angle alpha [rad] and load [N] (clamped to >= 0),
/// for the axle's cornering stiffness [N/rad] at its static load static_load [N] and the
/// friction coefficient mu (file comment).
template <typename Scalar>
Scalar tyre_lateral_force(TyreModel tyre, Scalar alpha, Scalar load, Scalar stiffness,
                          Scalar static_load, Scalar mu);

/// The single-track vehicle (file comment). Copyable; advance() allocates nothing.
template <typename Scalar>
class SingleTrack {
 public:
  static constexpr double kGravity = 9.81;  ///< g [m/s^2], CommonRoad's value
  /// [m/s] below this longitudinal speed the motion is the kinematic bicycle's (CommonRoad's
  /// vehicle_dynamics_st switches at the same speed)
  static constexpr double kKinematicSpeed = 0.1;
  /// [m/s] above this speed the motion is the dynamic model's alone (the blend's upper end)
  static constexpr double kDynamicSpeed = 0.5;
  /// Cs, the magic formula's shape factor: Pacejka's typical value for the side force
  /// (H. B. Pacejka, E. Bakker, "The Magic Formula tyre model", Vehicle System Dynamics 21
  /// (supplement), 1992; CommonRoad's BMW 320i has p_cy1 = 1.3507)
  static constexpr double kMagicShape = 1.3;
  /// E, the magic formula's curvature factor (CommonRoad's BMW 320i: p_ey1 = -0.0075, about 0)
  static constexpr double kMagicCurvature = 0.0;
  /// The largest h rho of one RK4 substep (file comment, "Integration")
  static constexpr double kStiffnessStep = 0.5;
  /// The most RK4 substeps of one advance(): just above kKinematicSpeed the BMW 320i of
  /// CommonRoad takes about 30 for h = 5 ms
  static constexpr int kMaxSubsteps = 2000;

  /// @throws std::invalid_argument when the parameters are out of range.
  SingleTrack(const VehicleParameters<Scalar>& params, TyreModel tyre) : p_(params), tyre_(tyre) {
    p_.validate();
    const Scalar l = p_.wheelbase;
    const Scalar g = Scalar(kGravity);
    static_load_front_ = p_.mass * g * p_.cg_to_rear_axle / l;
    static_load_rear_ = p_.mass * g * p_.cg_to_front_axle() / l;
    peak_slip_front_ =
        magic_formula_peak_slip(p_.cornering_stiffness_front, static_load_front_, p_.friction);
    peak_slip_rear_ =
        magic_formula_peak_slip(p_.cornering_stiffness_rear, static_load_rear_, p_.friction);
    reset(Pose2<Scalar>{}, Scalar(0), Scalar(0));
  }

  /// The vehicle parameters (validated at construction).
  const VehicleParameters<Scalar>& parameters() const { return p_; }
  /// The tyre model.
  TyreModel tyre() const { return tyre_; }

  /// Puts the rear-axle centre at `rear_axle` at longitudinal speed `speed` [m/s] >= 0 with the
  /// wheels at `steering` [rad], rolling without slip (v_y and r of the kinematic bicycle).
  void reset(const Pose2<Scalar>& rear_axle, Scalar steering, Scalar speed) {
    state_.yaw = rear_axle.yaw;
    state_.x = rear_axle.x + p_.cg_to_rear_axle * std::cos(rear_axle.yaw);
    state_.y = rear_axle.y + p_.cg_to_rear_axle * std::sin(rear_axle.yaw);
    state_.v_x = speed;
    state_.v_y = kinematic_lateral_velocity(speed, steering);
    state_.yaw_rate = kinematic_yaw_rate(speed, steering);
    delta_ = steering;
    accel_ = Scalar(0);
    grip_usage_ = Scalar(0);
  }

  /// Advances by h [s] > 0 with the wheel angle delta [rad] held and the longitudinal speed
  /// going linearly from v0 to v1 [m/s] (both >= 0; a_x = (v1 - v0) / h for the load transfer).
  /// grip_usage() becomes the largest over the substeps' ends.
  void advance(Scalar delta, Scalar v0, Scalar v1, Scalar h) {
    delta_ = delta;
    accel_ = (v1 - v0) / h;
    const int n = substeps(delta, v0, v1, h);
    const Scalar dt = h / static_cast<Scalar>(n);
    Vec z;
    z << state_.x, state_.y, state_.yaw, state_.v_y, state_.yaw_rate;
    grip_usage_ = Scalar(0);
    for (int i = 0; i < n; ++i) {
      const Scalar t0 = static_cast<Scalar>(i) * dt;
      auto speed_at = [&](Scalar t) { return v0 + (v1 - v0) * (t / h); };
      const Vec k1 = derivative(z, delta, speed_at(t0));
      const Vec k2 = derivative(z + Scalar(0.5) * dt * k1, delta, speed_at(t0 + Scalar(0.5) * dt));
      const Vec k3 = derivative(z + Scalar(0.5) * dt * k2, delta, speed_at(t0 + Scalar(0.5) * dt));
      const Vec k4 = derivative(z + dt * k3, delta, speed_at(t0 + dt));
      z += dt / Scalar(6) * (k1 + Scalar(2) * k2 + Scalar(2) * k3 + k4);
      const Scalar v = i + 1 == n ? v1 : speed_at(t0 + dt);
      if (blend_weight(v) <= Scalar(0)) {  // kinematic: the dynamic states follow it (file comment)
        z(3) = kinematic_lateral_velocity(v, delta);
        z(4) = kinematic_yaw_rate(v, delta);
      }
      grip_usage_ = std::max(grip_usage_, usage_at(z(3), z(4), v, delta));
    }
    state_.x = z(0);
    state_.y = z(1);
    state_.yaw = wrap_angle(z(2));
    state_.v_x = v1;
    state_.v_y = z(3);
    state_.yaw_rate = z(4);
  }

  /// The state as integrated (at the centre of gravity).
  const SingleTrackState<Scalar>& state() const { return state_; }

  /// The pose of the rear-axle centre.
  Pose2<Scalar> rear_axle_pose() const {
    return Pose2<Scalar>{state_.x - p_.cg_to_rear_axle * std::cos(state_.yaw),
                         state_.y - p_.cg_to_rear_axle * std::sin(state_.yaw), state_.yaw};
  }

  /// r [rad/s] of the motion (blended with the kinematic one at low speed, file comment).
  Scalar yaw_rate() const {
    return blend(state_.yaw_rate, kinematic_yaw_rate(state_.v_x, delta_), state_.v_x);
  }
  /// [m/s] the lateral velocity of the centre of gravity in the body frame (blended likewise).
  Scalar lateral_velocity_cg() const {
    return blend(state_.v_y, kinematic_lateral_velocity(state_.v_x, delta_), state_.v_x);
  }
  /// [m/s] the lateral velocity of the rear-axle centre in the body frame: v_y - l_r r.
  Scalar lateral_velocity() const {
    return lateral_velocity_cg() - p_.cg_to_rear_axle * yaw_rate();
  }
  /// The largest |F_y| / (mu F_z) of the two axles at the ends of the last advance()'s substeps
  /// (0 after reset()). With the magic formula a slip angle at or beyond the force's peak counts
  /// 1 (the tyre slides), so that the value is < 1 exactly while both tyres are within their
  /// grip. Below kDynamicSpeed it blends with kinematic_grip_usage() by the same weight.
  Scalar grip_usage() const { return grip_usage_; }

  /// w(v_x) in [0, 1]: 0 at and below kKinematicSpeed, 1 at and above kDynamicSpeed, 3 t^2 -
  /// 2 t^3 of t = (v_x - kKinematicSpeed) / (kDynamicSpeed - kKinematicSpeed) between.
  static Scalar blend_weight(Scalar v_x) {
    const Scalar t = (v_x - Scalar(kKinematicSpeed)) / Scalar(kDynamicSpeed - kKinematicSpeed);
    if (!(t > Scalar(0))) return Scalar(0);
    if (t >= Scalar(1)) return Scalar(1);
    return t * t * (Scalar(3) - Scalar(2) * t);
  }

  /// The axles' slip angles, loads and forces at (v_x > 0, v_y, r) with the wheel angle delta and
  /// the longitudinal acceleration a_x (file comment).
  AxleForces<Scalar> forces(Scalar v_x, Scalar v_y, Scalar r, Scalar delta, Scalar a_x) const {
    const Scalar l = p_.wheelbase, lf = p_.cg_to_front_axle(), lr = p_.cg_to_rear_axle;
    const Scalar mg = p_.mass * Scalar(kGravity);
    AxleForces<Scalar> f;
    f.slip_front = delta - std::atan2(v_y + lf * r, v_x);
    f.slip_rear = -std::atan2(v_y - lr * r, v_x);
    const Scalar transfer = p_.mass * a_x * p_.cg_height / l;
    f.load_front = std::max(Scalar(0), mg * lr / l - transfer);
    f.load_rear = std::max(Scalar(0), mg * lf / l + transfer);
    f.force_front =
        tyre_lateral_force(tyre_, f.slip_front, f.load_front, p_.cornering_stiffness_front,
                           static_load_front_, p_.friction);
    f.force_rear = tyre_lateral_force(tyre_, f.slip_rear, f.load_rear, p_.cornering_stiffness_rear,
                                      static_load_rear_, p_.friction);
    return f;
  }

  /// (dv_y/dt [m/s^2], dr/dt [rad/s^2]) of the dynamic model (without the low-speed blend) at
  /// (v_x > 0, v_y, r) with the wheel angle delta and the longitudinal acceleration a_x (file
  /// comment).
  Eigen::Matrix<Scalar, 2, 1> lateral_derivative(Scalar v_x, Scalar v_y, Scalar r, Scalar delta,
                                                 Scalar a_x) const {
    const AxleForces<Scalar> f = forces(v_x, v_y, r, delta, a_x);
    const Scalar front = f.force_front * std::cos(delta);
    Eigen::Matrix<Scalar, 2, 1> d;
    // the drive force m a_x along the CG's velocity (file comment): its lateral part
    const Scalar drive = a_x * v_y / std::sqrt(v_x * v_x + v_y * v_y);
    d << (front + f.force_rear) / p_.mass - v_x * r + drive,
        (p_.cg_to_front_axle() * front - p_.cg_to_rear_axle * f.force_rear) / p_.yaw_inertia;
    return d;
  }

  /// The larger |F_y| / (mu F_z) of the two axles of `f` (grip_usage()'s rule for the magic
  /// formula's peak; an unloaded axle with slip counts +inf).
  Scalar axle_usage(const AxleForces<Scalar>& f) const {
    return std::max(one_usage(f.slip_front, f.force_front, f.load_front, peak_slip_front_),
                    one_usage(f.slip_rear, f.force_rear, f.load_rear, peak_slip_rear_));
  }

  /// [rad] the magic formula's slip angle of peak force for an axle of cornering stiffness C
  /// [N/rad] at static load F_zs [N]: x_peak / B, x_peak solving x - E (x - atan x) =
  /// tan(pi / (2 Cs)).
  static Scalar magic_formula_peak_slip(Scalar stiffness, Scalar static_load, Scalar mu) {
    const Scalar b = stiffness / (Scalar(kMagicShape) * mu * static_load);
    return magic_formula_peak() / b;
  }
  /// x_peak of magic_formula_peak_slip() (Newton on a monotonic function: E < 1).
  static Scalar magic_formula_peak() {
    const Scalar e = Scalar(kMagicCurvature);
    const Scalar target = std::tan(pi<Scalar>() / (Scalar(2) * Scalar(kMagicShape)));
    Scalar x = target;
    for (int i = 0; i < 50; ++i) {
      const Scalar g = x - e * (x - std::atan(x)) - target;
      const Scalar dg = Scalar(1) - e * (x * x) / (Scalar(1) + x * x);
      x -= g / dg;
    }
    return x;
  }

 private:
  using Vec = Eigen::Matrix<Scalar, 5, 1>;  // X, Y, psi, v_y, r

  Scalar kinematic_yaw_rate(Scalar v_x, Scalar delta) const {
    return v_x * std::tan(delta) / p_.wheelbase;
  }
  Scalar kinematic_lateral_velocity(Scalar v_x, Scalar delta) const {
    return p_.cg_to_rear_axle * kinematic_yaw_rate(v_x, delta);
  }
  static Scalar blend(Scalar dynamic, Scalar kinematic, Scalar v_x) {
    const Scalar w = blend_weight(v_x);
    return w * dynamic + (Scalar(1) - w) * kinematic;
  }

  // The time derivative of (X, Y, psi, v_y, r) at longitudinal speed v_x (file comment; the
  // dynamic states stand still where the motion is kinematic).
  Vec derivative(const Vec& z, Scalar delta, Scalar v_x) const {
    const Scalar w = blend_weight(v_x);
    Scalar dvy = Scalar(0), dr = Scalar(0);
    if (w > Scalar(0)) {
      const Eigen::Matrix<Scalar, 2, 1> d = lateral_derivative(v_x, z(3), z(4), delta, accel_);
      dvy = d(0);
      dr = d(1);
    }
    const Scalar vy = w * z(3) + (Scalar(1) - w) * kinematic_lateral_velocity(v_x, delta);
    const Scalar r = w * z(4) + (Scalar(1) - w) * kinematic_yaw_rate(v_x, delta);
    const Scalar c = std::cos(z(2)), s = std::sin(z(2));
    Vec dz;
    dz << v_x * c - vy * s, v_x * s + vy * c, r, dvy, dr;
    return dz;
  }

  // grip usage at the end of a substep: the dynamic forces' blended with the kinematic demand.
  Scalar usage_at(Scalar v_y, Scalar r, Scalar v_x, Scalar delta) const {
    const Scalar w = blend_weight(v_x);
    const Scalar kin = kinematic_grip_usage(p_, v_x, delta, accel_);
    if (!(w > Scalar(0))) return kin;
    const Scalar dyn = axle_usage(forces(v_x, v_y, r, delta, accel_));
    return w * dyn + (Scalar(1) - w) * kin;
  }

  Scalar one_usage(Scalar alpha, Scalar force, Scalar load, Scalar peak_slip) const {
    if (!(load > Scalar(0))) return alpha == Scalar(0) ? Scalar(0) : infinity<Scalar>();
    if (tyre_ == TyreModel::magic_formula && std::abs(alpha) >= peak_slip) return Scalar(1);
    return std::abs(force) / (p_.friction * load);
  }

  // RK4 substeps for one advance() (file comment, "Integration").
  int substeps(Scalar delta, Scalar v0, Scalar v1, Scalar h) const {
    const Scalar v_top = std::max(v0, v1);
    if (!(v_top > Scalar(kKinematicSpeed))) return 1;
    const Scalar v = std::max(std::min(v0, v1), Scalar(kKinematicSpeed));
    const Scalar a_x = (v1 - v0) / h;
    const Scalar transfer = std::abs(p_.mass * a_x * p_.cg_height / p_.wheelbase);
    const Scalar cf =
        p_.cornering_stiffness_front * (static_load_front_ + transfer) / static_load_front_;
    const Scalar cr =
        p_.cornering_stiffness_rear * (static_load_rear_ + transfer) / static_load_rear_;
    const Scalar lf = p_.cg_to_front_axle(), lr = p_.cg_to_rear_axle, m = p_.mass;
    const Scalar iz = p_.yaw_inertia, c = std::cos(delta);
    const Scalar a11 = (c * cf + cr) / (m * v);
    const Scalar a12 = v_top + std::abs(c * cf * lf - cr * lr) / (m * v);
    const Scalar a21 = std::abs(c * cf * lf - cr * lr) / (iz * v);
    const Scalar a22 = (c * cf * lf * lf + cr * lr * lr) / (iz * v);
    const Scalar rho = std::sqrt(a11 * a11 + a12 * a12 + a21 * a21 + a22 * a22);
    const Scalar count = std::ceil(h * rho / Scalar(kStiffnessStep));
    if (!(count > Scalar(1))) return 1;
    return count >= Scalar(kMaxSubsteps) ? kMaxSubsteps : static_cast<int>(count);
  }

  VehicleParameters<Scalar> p_;
  TyreModel tyre_;
  Scalar static_load_front_{0};
  Scalar static_load_rear_{0};
  Scalar peak_slip_front_{0};  // [rad] the magic formula's peak slip angles
  Scalar peak_slip_rear_{0};
  SingleTrackState<Scalar> state_{};
  Scalar delta_{0};  // the wheel angle of the last advance() (or reset())
  Scalar accel_{0};  // a_x [m/s^2] of the last advance()
  Scalar grip_usage_{0};

 public:
  /// The lateral force that the kinematic bicycle's motion needs, as a share of the grip: with
  /// a_y = v^2 tan(delta) / l split between the axles as in a steady turn (F_yf = m a_y l_r / l,
  /// F_yr = m a_y l_f / l), the larger |F_y| / (mu F_z) with the loads of the longitudinal
  /// acceleration a_x (file comment; an unloaded axle with demand counts +inf). sim::Plant's
  /// kinematic model reports it as its grip usage.
  static Scalar kinematic_grip_usage(const VehicleParameters<Scalar>& p, Scalar v, Scalar delta,
                                     Scalar a_x) {
    const Scalar l = p.wheelbase, lf = p.cg_to_front_axle(), lr = p.cg_to_rear_axle;
    const Scalar a_y = v * v * std::tan(delta) / l;
    const Scalar transfer = a_x * p.cg_height;
    const Scalar g = Scalar(kGravity);
    // per unit mass: F_y / m and F_z / m
    const Scalar demand_f = std::abs(a_y * lr / l), demand_r = std::abs(a_y * lf / l);
    const Scalar load_f = (g * lr - transfer) / l, load_r = (g * lf + transfer) / l;
    auto share = [&](Scalar demand, Scalar load) {
      if (!(load > Scalar(0))) return demand == Scalar(0) ? Scalar(0) : infinity<Scalar>();
      return demand / (p.friction * load);
    };
    return std::max(share(demand_f, load_f), share(demand_r, load_r));
  }
};

template <typename Scalar>
Scalar tyre_lateral_force(TyreModel tyre, Scalar alpha, Scalar load, Scalar stiffness,
                          Scalar static_load, Scalar mu) {
  if (!(load > Scalar(0))) return Scalar(0);
  if (tyre == TyreModel::linear) return stiffness * (load / static_load) * alpha;
  const Scalar cs = Scalar(SingleTrack<Scalar>::kMagicShape);
  const Scalar e = Scalar(SingleTrack<Scalar>::kMagicCurvature);
  const Scalar b = stiffness / (cs * mu * static_load);
  const Scalar x = b * alpha;
  return mu * load * std::sin(cs * std::atan(x - e * (x - std::atan(x))));
}

}  // namespace sim
}  // namespace pathmpc
