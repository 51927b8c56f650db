// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file spatial_model.hpp
/// The kinematic bicycle in road-aligned (Frenet) coordinates: the time-domain form
/// (docs/formulation.md §5; thesis Eq. (5a)-(5c)) and the spatial form with arc length s as the
/// independent variable (docs/formulation.md §6; thesis Eq. (6)-(8b), generalised to a curvature
/// kappa(s) = 1/rho_s), with analytic Jacobians (docs/formulation.md §6), and the steering
/// actuator's first-order lag as a third state when the vehicle declares one (§9, "Steering
/// actuator"), or with the dynamic single-track model's lateral velocity and yaw rate as two more
/// states (§18, single_track_model.hpp).

#include <pathmpc/bicycle.hpp>
#include <pathmpc/disturbance.hpp>
#include <pathmpc/single_track_model.hpp>

#include <optional>

namespace pathmpc {

/// Spatial state x = (e_y [m], e_psi [rad]); the input is the front steering angle delta [rad].
template <typename Scalar>
using SpatialState = Vector2<Scalar>;

/// The most states and inputs a spatial model has: (e_y, e_psi, wheel angle, v_y, r, E = v^2/2,
/// the actual acceleration alpha) and the steering command and the acceleration (the longitudinal
/// states and the acceleration are appended by append_energy_state(), discretise.hpp). The
/// model-sized vectors and matrices below keep their storage inline up to these sizes, so sizing
/// them at run time allocates nothing.
inline constexpr int kMaxModelStates = 7;
inline constexpr int kMaxModelInputs = 2;  ///< see kMaxModelStates

/// A state of the model that SpatialBicycle::num_states() sizes (2 to 5 entries).
template <typename Scalar>
using ModelVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxModelStates, 1>;
/// An input of the model (SpatialBicycle::num_inputs() entries).
template <typename Scalar>
using InputVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxModelInputs, 1>;
/// A state-by-state matrix of the model (A, df/dx).
template <typename Scalar>
using ModelMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                  kMaxModelStates, kMaxModelStates>;
/// A state-by-input matrix of the model (B, df/du).
template <typename Scalar>
using ModelInputMatrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                       kMaxModelStates, kMaxModelInputs>;

/// The kinematic bicycle in Frenet coordinates. All functions are allocation-free and assume
/// 1 - kappa e_y > 0 (inside the path's radius of curvature) and |e_psi| < pi/2.
///
/// Without an actuator lag (tau = 0) the state is (e_y, e_psi) and the input the wheel angle,
/// which follows the command at once (thesis Eq. (8a)-(8b)). With tau > 0 the wheel angle delta
/// is a third state driven by the command u through d delta/dt = (u - delta) / tau, which in the
/// spatial domain is d delta/ds = (u - delta) dt/ds (docs/formulation.md §9, "Steering
/// actuator"); model() gives that form.
template <typename Scalar>
class SpatialBicycle {
 public:
  /// The model of a vehicle with wheelbase l = `wheelbase` [m] and steering time constant
  /// tau = `steer_time_constant` [s] (0: no lag).
  /// @throws std::invalid_argument when wheelbase is not finite and > 0, or tau not finite and
  ///   >= 0.
  explicit SpatialBicycle(Scalar wheelbase, Scalar steer_time_constant = Scalar(0))
      : l_(wheelbase), tau_(steer_time_constant) {
    if (!(std::isfinite(wheelbase) && wheelbase > 0))
      throw std::invalid_argument("SpatialBicycle: wheelbase must be finite and > 0, got " +
                                  std::to_string(static_cast<double>(wheelbase)));
    if (!(std::isfinite(steer_time_constant) && steer_time_constant >= 0))
      throw std::invalid_argument(
          "SpatialBicycle: steer_time_constant must be finite and >= 0, got " +
          std::to_string(static_cast<double>(steer_time_constant)));
  }
  /// The model with p.wheelbase and p.steer_time_constant; the other fields of p are neither
  /// used nor validated.
  /// @throws std::invalid_argument as the constructor above.
  explicit SpatialBicycle(const VehicleParameters<Scalar>& p)
      : SpatialBicycle(p.wheelbase, p.steer_time_constant) {}
  /// The model of kind `kind` for vehicle p: the kinematic bicycle as above, or the dynamic
  /// single-track model with its lateral velocity and yaw rate as two more states, blended into
  /// the kinematic one below blend_speed [m/s] (docs/formulation.md §18).
  /// @throws std::invalid_argument for bad parameters (the dynamic model validates all of p).
  SpatialBicycle(const VehicleParameters<Scalar>& p, ModelKind kind, Scalar blend_speed)
      : SpatialBicycle(p.wheelbase, p.steer_time_constant) {
    if (kind == ModelKind::dynamic) dynamics_.emplace(p, blend_speed);
  }

  /// Wheelbase l [m].
  Scalar wheelbase() const { return l_; }
  /// tau [s] of the steering actuator's lag; 0 when the wheels follow the command at once.
  Scalar steer_time_constant() const { return tau_; }
  /// True when the wheel angle is a state (tau > 0).
  bool models_actuator() const { return tau_ > Scalar(0); }
  /// True for the dynamic single-track model (ModelKind::dynamic).
  bool dynamic() const { return dynamics_.has_value(); }
  /// nx: 2 (e_y, e_psi), 3 with the wheel angle delta as the third state; the dynamic model adds
  /// v_y and r after them (4 or 5).
  Index num_states() const { return (models_actuator() ? 3 : 2) + (dynamic() ? 2 : 0); }
  /// The index of v_y in the state (the dynamic model; r follows it).
  Index lateral_velocity_index() const { return models_actuator() ? 3 : 2; }
  /// The index of the state the lateral-acceleration rows bound (docs/formulation.md §17,
  /// "Lateral acceleration"; §18): the yaw rate with the dynamic model, else -1 (they bound the
  /// wheel angle).
  Index yaw_rate_index() const { return dynamic() ? lateral_velocity_index() + 1 : -1; }
  /// nu: 1, the steering command u [rad].
  static constexpr Index num_inputs() { return 1; }

  /// Writes the model's state at offset e_y [m] and heading error e_psi [rad] with the wheels at
  /// `wheel` [rad] (a state only with the lag) into the first num_states() entries of x: where
  /// the plan starts. Entry by entry: GCC 12 with AVX-512 warns (-Warray-bounds, a false
  /// positive) on a vectorised copy from a small fixed-capacity vector.
  template <typename Vector>
  void write_state(Scalar e_y, Scalar e_psi, Scalar wheel, Vector&& x) const {
    write_state(e_y, e_psi, wheel, LateralMotion<Scalar>{}, x);
  }
  /// As above, with the dynamic model's lateral velocity and yaw rate from `motion`.
  template <typename Vector>
  void write_state(Scalar e_y, Scalar e_psi, Scalar wheel, const LateralMotion<Scalar>& motion,
                   Vector&& x) const {
    x(0) = e_y;
    x(1) = e_psi;
    if (models_actuator()) x(2) = wheel;
    if (!dynamic()) return;
    x(lateral_velocity_index()) = motion.lateral_velocity;
    x(lateral_velocity_index() + 1) = motion.yaw_rate;
  }

  /// The lateral motion in a state x of this model: the dynamic model's states, or the kinematic
  /// bicycle's (v_y = 0, r = v tan(delta) / l with the wheel angle `wheel` [rad]) at speed v.
  template <typename Vector>
  LateralMotion<Scalar> motion_of(const Vector& x, Scalar wheel, Scalar v) const {
    if (!dynamic()) return LateralMotion<Scalar>{Scalar(0), v * std::tan(wheel) / l_};
    return LateralMotion<Scalar>{x(lateral_velocity_index()), x(lateral_velocity_index() + 1)};
  }

  /// The Frenet state (s, e_y, e_psi) after one queued `command` [rad] acted for `duration` [s]
  /// at speed v [m/s] (the delay predictor of docs/formulation.md §15, "Predict through the
  /// delay"): held at the wheels without the lag; with it through the actuator (rate limit
  /// max_rate [rad/s]), `wheel` [rad] receiving the angle at the end. Allocation-free.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> act_for(const Eigen::Matrix<Scalar, 3, 1>& state, Scalar& wheel,
                                      Scalar command, Scalar max_rate, Scalar v, Scalar duration,
                                      const CurvatureAt& curvature) const {
    command += disturbance_.steer_offset;  // §20: the offset acts as a shift of the command
    if (models_actuator())
      return integrate_time(state, wheel, command, max_rate, v, duration, curvature);
    return integrate_time(state, command, v, duration, curvature);
  }

  /// As act_for() above, with the dynamic model's lateral motion `motion` integrated with the
  /// pose and receiving its value at the end (the kinematic model leaves it as it is).
  /// `accel` [m/s^2]: the longitudinal acceleration meanwhile (the tyres' load transfer).
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> act_for(const Eigen::Matrix<Scalar, 3, 1>& state, Scalar& wheel,
                                      LateralMotion<Scalar>& motion, Scalar command,
                                      Scalar max_rate, Scalar v, Scalar duration,
                                      const CurvatureAt& curvature,
                                      Scalar accel = Scalar(0)) const {
    if (!dynamic()) return act_for(state, wheel, command, max_rate, v, duration, curvature);
    command += disturbance_.steer_offset;  // §20: the offset acts as a shift of the command
    const int substeps = 4;
    const Scalar h = duration / Scalar(substeps);
    Eigen::Matrix<Scalar, 5, 1> y;
    y << state, motion.lateral_velocity, motion.yaw_rate;
    for (int i = 0; i < substeps; ++i) {
      Scalar delta = command;
      if (models_actuator()) {
        const Scalar next = steer_actuator_step(wheel, command, tau_, max_rate, h);
        delta = Scalar(0.5) * (wheel + next);
        wheel = next;
      }
      y = rk4_dynamic(y, delta, v, accel, h, curvature);
    }
    motion = LateralMotion<Scalar>{y(3), y(4)};
    return y.template head<3>();
  }

  /// Time-domain Frenet dynamics of the dynamic model for (s, e_y, e_psi, v_y, r) with the wheels
  /// at delta [rad] at speed v [m/s] (docs/formulation.md §18, Eq. (18.1)):
  ///   ds/dt = (v cos e_psi - v_y sin e_psi) / (1 - kappa e_y),
  ///   de_y/dt = v sin e_psi + v_y cos e_psi,  de_psi/dt = heading rate - kappa ds/dt,
  /// and the rates of v_y and r of SingleTrackDynamics::rates(). @pre dynamic().
  Eigen::Matrix<Scalar, 5, 1> time_derivative_dynamic(const Eigen::Matrix<Scalar, 5, 1>& y,
                                                      Scalar delta, Scalar v, Scalar kappa,
                                                      Scalar accel = Scalar(0)) const {
    const auto rt = dynamics_->rates(y(3), y(4), delta, v, accel);
    const Scalar cp = std::cos(y(2)), sp = std::sin(y(2));
    const Scalar sdot = (v * cp - y(3) * sp) / (Scalar(1) - kappa * y(1));
    Eigen::Matrix<Scalar, 5, 1> d;
    d << sdot, v * sp + y(3) * cp + disturbance_.lateral_drift * sdot,
        rt.heading_rate - kappa * sdot, rt.lateral_accel, rt.yaw_accel;
    return d;
  }

  /// The path's steady state at curvature kappa, x = (0, 0[, atan(l kappa)]), and its input
  /// u = atan(l kappa): the fixed linearisation point (docs/formulation.md §7).
  void steady_state(Scalar kappa, ModelVector<Scalar>& x, InputVector<Scalar>& u) const {
    steady_state(kappa, Scalar(0), x, u);
  }
  /// As above at speed v [m/s]: for the dynamic model its steady state on the path
  /// (SingleTrackDynamics::steady_state(), docs/formulation.md §18, Eq. (18.7)); the kinematic
  /// model's does not depend on v.
  void steady_state(Scalar kappa, Scalar v, ModelVector<Scalar>& x, InputVector<Scalar>& u) const {
    LateralMotion<Scalar> motion;
    Scalar e_psi;
    const Scalar delta = steady_state(kappa, v, motion, &e_psi);
    x.setZero(num_states());
    write_state(Scalar(0), e_psi, delta, motion, x);
    u.setConstant(num_inputs(), delta);
  }

  /// The spatial dynamics dx/ds = f(x, u; kappa, v) of the model's state (num_states()
  /// entries) at speed v [m/s]; when jx / ju are non-null they receive df/dx (nx x nx) and df/du
  /// (nx x 1). Without the lag this is derivative() below with delta = u (v unused); with it
  ///   delta' = g (u - delta),  g = (1 - kappa e_y) / (tau v cos e_psi)
  /// and e_psi' takes delta from the state (docs/formulation.md §9, "Steering actuator").
  /// The dynamic model's tyres take the longitudinal acceleration `accel` [m/s^2] (their load
  /// transfer, docs/formulation.md §18); the kinematic model does not use it.
  ModelVector<Scalar> model(const ModelVector<Scalar>& x, const InputVector<Scalar>& u,
                            Scalar kappa, Scalar v, ModelMatrix<Scalar>* jx = nullptr,
                            ModelInputMatrix<Scalar>* ju = nullptr,
                            Scalar accel = Scalar(0)) const {
    if (dynamic()) return dynamic_model(x, u, kappa, v, accel, jx, ju);
    const Index nx = num_states();
    eigen_assert(x.size() == nx && u.size() == num_inputs());
    if (jx != nullptr) jx->setZero(nx, nx);
    if (ju != nullptr) ju->setZero(nx, num_inputs());
    Matrix2<Scalar> j2;
    Vector2<Scalar> u2;
    const Scalar delta = models_actuator() ? x(2) : u(0);
    const SpatialState<Scalar> f2 = derivative(x.template head<2>(), delta, kappa,
                                               jx ? &j2 : nullptr, (jx || ju) ? &u2 : nullptr);
    ModelVector<Scalar> f(nx);
    f.template head<2>() = f2;
    if (jx != nullptr) jx->template topLeftCorner<2, 2>() = j2;
    if (!models_actuator()) {
      if (ju != nullptr) ju->template topRows<2>() = u2;
      return f;
    }
    if (jx != nullptr) jx->template block<2, 1>(0, 2) = u2;
    const Scalar a = Scalar(1) - kappa * x(0), cp = std::cos(x(1));
    const Scalar g = a / (tau_ * v * cp), e = u(0) - x(2);
    f(2) = g * e;
    if (jx != nullptr) {
      (*jx)(2, 0) = -kappa / (tau_ * v * cp) * e;
      (*jx)(2, 1) = g * std::tan(x(1)) * e;
      (*jx)(2, 2) = -g;
    }
    if (ju != nullptr) (*ju)(2, 0) = g;
    return f;
  }

  /// Steering that holds the vehicle on a path of curvature kappa: atan(l kappa)
  /// (docs/formulation.md §6).
  Scalar steady_state_steering(Scalar kappa) const { return std::atan(l_ * kappa); }
  /// As above at speed v [m/s]: the dynamic model's steady-state steering (with the understeer of
  /// its tyres, docs/formulation.md §18, Eq. (18.7)); the kinematic model's atan(l kappa).
  Scalar steady_state_steering(Scalar kappa, Scalar v) const {
    LateralMotion<Scalar> motion;
    return steady_state(kappa, v, motion);
  }
  /// The steady state on a path of curvature kappa at speed v: returns the wheel angle, puts the
  /// lateral motion in `motion` and, when non-null, the heading error in `e_psi` (the kinematic
  /// model: v_y = 0, r = v kappa, e_psi = 0; the dynamic model's crab angle,
  /// SingleTrackDynamics::steady_state()).
  Scalar steady_state(Scalar kappa, Scalar v, LateralMotion<Scalar>& motion,
                      Scalar* e_psi = nullptr) const {
    Scalar delta, heading = Scalar(0);
    if (!dynamic()) {
      motion = LateralMotion<Scalar>{Scalar(0), v * kappa};
      delta = steady_state_steering(kappa);
    } else {
      dynamics_->steady_state(kappa, v, motion, delta, heading);
    }
    if (e_psi != nullptr) *e_psi = heading;
    return delta;
  }
  /// The dynamic model's tyre and blend part; @pre dynamic().
  const SingleTrackDynamics<Scalar>& dynamics() const { return *dynamics_; }

  /// The constant disturbances the time-domain dynamics act with (docs/formulation.md §20,
  /// Eq. (20.1)): time_derivative(), time_derivative_dynamic(), act_for() and integrate_time()
  /// steer at the command plus d.steer_offset and let e_y grow by d.lateral_drift per metre of
  /// path more; disturbed_steady_state() holds the path against them. The spatial model() and
  /// steady_state() stay the undisturbed ones the QP's stages are linearised about: there the
  /// disturbance enters linearly (add_disturbance(), discretise.hpp; §20, Eq. (20.3)).
  void set_disturbance(const Disturbance<Scalar>& d) { disturbance_ = d; }
  /// The disturbances set by set_disturbance() (zero at construction).
  const Disturbance<Scalar>& disturbance() const { return disturbance_; }

  /// The steady state on a path of curvature kappa at speed v against the disturbances
  /// (docs/formulation.md §20, Eq. (20.4)): the heading error that cancels the lateral drift,
  /// e_psi = e_psi_0 - atan(d_y) (e_psi_0: the undisturbed model's, 0 or the crab angle), where
  /// the path turns at kappa cos(atan(d_y)) per metre of the vehicle's travel; returns the
  /// command, the wheel angle there less the steering offset. `motion` and `e_psi` as
  /// steady_state(). With zero disturbances this is steady_state().
  Scalar disturbed_steady_state(Scalar kappa, Scalar v, LateralMotion<Scalar>& motion,
                                Scalar* e_psi = nullptr) const {
    const Scalar d_y = disturbance_.lateral_drift;
    const Scalar turn = kappa / std::sqrt(Scalar(1) + d_y * d_y);  // kappa cos(atan(d_y))
    Scalar heading;
    const Scalar wheel = steady_state(turn, v, motion, &heading);
    if (e_psi != nullptr) *e_psi = heading - std::atan(d_y);
    return wheel - disturbance_.steer_offset;
  }

  /// Spatial dynamics dx/ds = f(x, delta; kappa):
  ///   e_y'   = (1 - kappa e_y) tan(e_psi)
  ///   e_psi' = (1 - kappa e_y) tan(delta) / (l cos(e_psi)) - kappa
  /// When jx / ju are non-null they receive df/dx (2 x 2) and df/ddelta (2 x 1).
  /// See docs/formulation.md §6 (f and its Jacobians); thesis Eq. (8a), (8b) with 1/rho_s = kappa.
  SpatialState<Scalar> derivative(const SpatialState<Scalar>& x, Scalar delta, Scalar kappa,
                                  Matrix2<Scalar>* jx = nullptr,
                                  Vector2<Scalar>* ju = nullptr) const {
    const Scalar ey = x(0), epsi = x(1);
    const Scalar a = Scalar(1) - kappa * ey;  // ratio of path speed to projected speed
    const Scalar cp = std::cos(epsi), tp = std::tan(epsi);
    const Scalar td = std::tan(delta);
    const Scalar r = td / (l_ * cp);  // tan(delta) / (l cos e_psi)
    SpatialState<Scalar> f(a * tp, a * r - kappa);
    if (jx != nullptr) {
      (*jx)(0, 0) = -kappa * tp;
      (*jx)(0, 1) = a / (cp * cp);
      (*jx)(1, 0) = -kappa * r;
      (*jx)(1, 1) = a * r * tp;  // d/de_psi of 1/cos = tan/cos
    }
    if (ju != nullptr) {
      (*ju)(0) = Scalar(0);
      (*ju)(1) = a * (Scalar(1) + td * td) / (l_ * cp);
    }
    return f;
  }

  /// Time along the path per unit arc length, dt/ds = (1 - kappa e_y) / (v cos e_psi)
  /// (docs/formulation.md §6; thesis Eq. (7) with (5c)).
  Scalar time_per_distance(const SpatialState<Scalar>& x, Scalar v, Scalar kappa) const {
    return (Scalar(1) - kappa * x(0)) / (v * std::cos(x(1)));
  }

  /// Time-domain Frenet dynamics for the state (s, e_y, e_psi) at speed v [m/s]:
  ///   ds/dt = v cos(e_psi) / (1 - kappa e_y),  de_y/dt = v sin(e_psi),
  ///   de_psi/dt = v tan(delta) / l - kappa ds/dt.
  /// See docs/formulation.md §5; thesis Eq. (5a)-(5c) with 1/rho_s = kappa.
  Eigen::Matrix<Scalar, 3, 1> time_derivative(const Eigen::Matrix<Scalar, 3, 1>& state,
                                              Scalar delta, Scalar v, Scalar kappa) const {
    const Scalar sdot = v * std::cos(state(2)) / (Scalar(1) - kappa * state(1));
    Eigen::Matrix<Scalar, 3, 1> d;
    d << sdot, v * std::sin(state(2)) + disturbance_.lateral_drift * sdot,
        v * std::tan(delta) / l_ - kappa * sdot;
    return d;
  }

  /// The Frenet state (s, e_y, e_psi) after `duration` [s] at speed v [m/s] with the steering
  /// delta held, by `substeps` classical RK4 steps of time_derivative(); `curvature(s)` gives the
  /// path's kappa at arc length s. The delay predictor of docs/formulation.md §15, "Predict through
  /// the delay": the commands still queued in the actuator act in time, before the spatial horizon
  /// starts. Allocation-free. @pre substeps >= 1.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> integrate_time(Eigen::Matrix<Scalar, 3, 1> state, Scalar delta,
                                             Scalar v, Scalar duration,
                                             const CurvatureAt& curvature, int substeps = 4) const {
    using V3 = Eigen::Matrix<Scalar, 3, 1>;
    auto f = [&](const V3& y) { return time_derivative(y, delta, v, curvature(y(0))); };
    const Scalar h = duration / Scalar(substeps);
    for (int i = 0; i < substeps; ++i) {
      const V3 k1 = f(state);
      const V3 k2 = f(state + h / 2 * k1);
      const V3 k3 = f(state + h / 2 * k2);
      const V3 k4 = f(state + h * k3);
      state += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    return state;
  }

  /// As integrate_time(), with the wheel angle following the command through the actuator: on
  /// each of the `substeps` substeps the wheel moves by steer_actuator_step() (tau and the rate
  /// limit max_rate [rad/s]) and the bicycle is integrated by one RK4 step at the substep's mean
  /// wheel angle, as the simulated plant does. `wheel` [rad] is the angle at the start and
  /// receives the angle at the end. The delay predictor with the lag modelled
  /// (docs/formulation.md §15, "Predict through the delay"). Allocation-free. @pre substeps >= 1.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 3, 1> integrate_time(Eigen::Matrix<Scalar, 3, 1> state, Scalar& wheel,
                                             Scalar command, Scalar max_rate, Scalar v,
                                             Scalar duration, const CurvatureAt& curvature,
                                             int substeps = 4) const {
    const Scalar h = duration / Scalar(substeps);
    for (int i = 0; i < substeps; ++i) {
      const Scalar next = steer_actuator_step(wheel, command, tau_, max_rate, h);
      state = integrate_time(state, Scalar(0.5) * (wheel + next), v, h, curvature, 1);
      wheel = next;
    }
    return state;
  }

 private:
  // The dynamic model's spatial form (docs/formulation.md §18, Eq. (18.6)): every row is its time
  // derivative g times dt/ds = T = (1 - kappa e_y) / (v cos e_psi - v_y sin e_psi), e_psi's less
  // kappa, so df/dx = g (dT/dx)^T + T dg/dx, with dT/d(e_y, e_psi, v_y) =
  // (-kappa, T g_ey, T sin e_psi) / D.
  ModelVector<Scalar> dynamic_model(const ModelVector<Scalar>& x, const InputVector<Scalar>& u,
                                    Scalar kappa, Scalar v, Scalar accel, ModelMatrix<Scalar>* jx,
                                    ModelInputMatrix<Scalar>* ju) const {
    const Index nx = num_states(), iv = lateral_velocity_index(), ir = iv + 1;
    const bool lag = models_actuator();
    const Scalar delta = lag ? x(2) : u(0);
    const Scalar vy = x(iv), r = x(ir);
    const auto rt = dynamics_->rates(vy, r, delta, v, accel);
    const Scalar a = Scalar(1) - kappa * x(0), cp = std::cos(x(1)), sp = std::sin(x(1));
    const Scalar d = v * cp - vy * sp, t = a / d;
    const Scalar g_ey = v * sp + vy * cp;
    // g: the time derivatives, row by row (e_psi's without the path's -kappa ds/dt term, which
    // becomes the constant -kappa)
    ModelVector<Scalar> g(nx);
    g(0) = g_ey;
    g(1) = rt.heading_rate;
    if (lag) g(2) = (u(0) - delta) / dynamic_lag();
    g(iv) = rt.lateral_accel;
    g(ir) = rt.yaw_accel;
    // Entry by entry here and below: GCC 12 with AVX-512 warns (-Warray-bounds, a false positive)
    // on the packet loads of an expression over these small fixed-capacity vectors.
    ModelVector<Scalar> f(nx);
    for (Index row = 0; row < nx; ++row) f(row) = t * g(row);
    f(1) -= kappa;
    if (jx == nullptr && ju == nullptr) return f;
    // dg/dx and dg/du
    ModelMatrix<Scalar> gx = ModelMatrix<Scalar>::Zero(nx, nx);
    ModelInputMatrix<Scalar> gu = ModelInputMatrix<Scalar>::Zero(nx, 1);
    gx(0, 1) = d;
    gx(0, iv) = cp;
    const std::array<Index, 3> rows{1, iv, ir};  // heading, v_y, r: rates' rows 2, 0, 1
    const std::array<Index, 3> of{2, 0, 1};
    for (std::size_t i = 0; i < 3; ++i) {
      gx(rows[i], iv) = rt.jacobian(of[i], 0);
      gx(rows[i], ir) = rt.jacobian(of[i], 1);
      if (lag)
        gx(rows[i], 2) = rt.jacobian(of[i], 2);
      else
        gu(rows[i], 0) = rt.jacobian(of[i], 2);
    }
    if (lag) {
      gx(2, 2) = -Scalar(1) / dynamic_lag();
      gu(2, 0) = Scalar(1) / dynamic_lag();
    }
    if (jx != nullptr) {
      jx->resize(nx, nx);
      for (Index c = 0; c < nx; ++c)
        for (Index row = 0; row < nx; ++row) (*jx)(row, c) = t * gx(row, c);
      const Scalar dt_ey = -kappa / d, dt_epsi = t * g_ey / d, dt_vy = t * sp / d;
      for (Index row = 0; row < nx; ++row) {
        (*jx)(row, 0) += g(row) * dt_ey;
        (*jx)(row, 1) += g(row) * dt_epsi;
        (*jx)(row, iv) += g(row) * dt_vy;
      }
    }
    if (ju != nullptr) {
      ju->resize(nx, 1);
      for (Index row = 0; row < nx; ++row) (*ju)(row, 0) = t * gu(row, 0);
    }
    return f;
  }

  // The lag's time constant in the dynamic model, at least a microsecond: its matrix exponential
  // stays accurate (Ts / tau below 1e5 squarings' reach) where a shorter lag is the same wheel
  // angle to within rounding a sample later.
  Scalar dynamic_lag() const { return std::max(tau_, Scalar(1e-6)); }

  // One classical RK4 step of time_derivative_dynamic() over h with delta and v held.
  template <typename CurvatureAt>
  Eigen::Matrix<Scalar, 5, 1> rk4_dynamic(const Eigen::Matrix<Scalar, 5, 1>& y, Scalar delta,
                                          Scalar v, Scalar accel, Scalar h,
                                          const CurvatureAt& curvature) const {
    using V5 = Eigen::Matrix<Scalar, 5, 1>;
    auto f = [&](const V5& z) {
      return time_derivative_dynamic(z, delta, v, curvature(z(0)), accel);
    };
    const V5 k1 = f(y);
    const V5 k2 = f(y + h / 2 * k1);
    const V5 k3 = f(y + h / 2 * k2);
    const V5 k4 = f(y + h * k3);
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }

  Scalar l_;
  Scalar tau_{0};
  std::optional<SingleTrackDynamics<Scalar>> dynamics_;  // the dynamic model's tyres and blend
  Disturbance<Scalar> disturbance_{};                    // of the time-domain dynamics (§20)
};

/// The longitudinal states' spatial dynamics with the acceleration actuator's lag
/// (docs/formulation.md §17, "Acceleration actuator"), for y = (E, alpha) (E = v^2/2 [m^2/s^2],
/// alpha the actual acceleration [m/s^2]) and the command a [m/s^2]:
///     dE/ds = alpha,   d alpha/ds = (a - alpha) / (tau_a v),   v = sqrt(2 E),
/// the time-domain lag d alpha/dt = (a - alpha) / tau_a per metre of path (dt/ds = 1/v, the path
/// factor (1 - kappa e_y) / cos e_psi taken as 1, as for E). When jy / ja are non-null they
/// receive d/dy (2 x 2) and d/da (2 x 1). At a steady point (alpha = a) the E column of the lag's
/// row vanishes, which is why the stages take the lag's rate at their speed
/// (append_energy_state(), discretise.hpp). @pre E > 0, tau_a > 0.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> accel_lag_derivative(const Eigen::Matrix<Scalar, 2, 1>& y, Scalar a,
                                                 Scalar tau_a,
                                                 Eigen::Matrix<Scalar, 2, 2>* jy = nullptr,
                                                 Eigen::Matrix<Scalar, 2, 1>* ja = nullptr) {
  const Scalar v = std::sqrt(Scalar(2) * y(0)), e = a - y(1);
  const Scalar g = Scalar(1) / (tau_a * v);  // the lag's rate per metre
  if (jy != nullptr) *jy << Scalar(0), Scalar(1), -e * g / (v * v), -g;
  if (ja != nullptr) *ja << Scalar(0), g;
  return Eigen::Matrix<Scalar, 2, 1>(y(1), g * e);
}

}  // namespace pathmpc
