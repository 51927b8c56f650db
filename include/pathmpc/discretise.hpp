// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file discretise.hpp
/// Linearisation of the spatial bicycle about an operating point and its discretisation over one
/// sampling distance ds = v Ts (docs/formulation.md §7-8; thesis §III-C and Eq. (12)):
///
///     x_{k+1} = A_k x_k + B_k u_k + c_k
///
/// for the model's state x (nx = 2: e_y, e_psi; nx = 3 with the wheel angle of a lagging
/// actuator, §9 "Steering actuator"; two more, v_y and r, with the dynamic model, §18) and input u
/// (the steering command), and the augmented increment form with xa = (x, u_prev)
/// (docs/formulation.md §9; thesis Eq. (11), (13)):
///
///     xa_{k+1} = [A_k B_k; 0 I] xa_k + [B_k; I] du_k + [c_k; 0].

#include <pathmpc/detail/expm.hpp>
#include <pathmpc/settings_table.hpp>
#include <pathmpc/spatial_model.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

namespace pathmpc {

/// How a linearised model is discretised over one step ds.
enum class Discretisation {
  euler,  ///< forward Euler, as in the thesis: A = I + ds Jx, B = ds Ju, c = ds w
  exact,  ///< zero-order hold: matrix exponential of the affine Jacobian (exact for the linear
          ///< model)
};

/// Where the model is linearised at each stage of the horizon.
enum class Linearisation {
  fixed,   ///< x_bar = 0, delta_bar = atan(l kappa_k): the path's steady state
  moving,  ///< x_bar, delta_bar = the previous prediction shifted by one stage (LTV)
};

/// The enumerator's name: "euler" or "exact".
inline const char* to_string(Discretisation d) {
  return d == Discretisation::euler ? "euler" : "exact";
}
/// The enumerator's name: "fixed" or "moving".
inline const char* to_string(Linearisation l) {
  return l == Linearisation::fixed ? "fixed" : "moving";
}

/// The choices of Discretisation (settings_table.hpp).
template <>
struct EnumValues<Discretisation> {
  /// Every value, in the order the scenario format and Python list them.
  static constexpr std::array<Discretisation, 2> values{Discretisation::euler,
                                                        Discretisation::exact};
};
/// The choices of Linearisation (settings_table.hpp).
template <>
struct EnumValues<Linearisation> {
  /// Every value, in the order the scenario format and Python list them.
  static constexpr std::array<Linearisation, 2> values{Linearisation::fixed, Linearisation::moving};
};

/// The longitudinal motion a stage is linearised at: the speed [m/s] (the lag's time per stage;
/// the dynamic model's tyres) and the acceleration [m/s^2] (the dynamic model's load transfer).
template <typename Scalar>
struct StageMotion {
  Scalar speed{0};  ///< [m/s]
  Scalar accel{0};  ///< [m/s^2]
  /// Both equal, bit for bit.
  bool operator==(const StageMotion& o) const { return speed == o.speed && accel == o.accel; }
};

/// The most entries of an augmented state xa = (x, u_prev).
inline constexpr int kMaxAugmentedStates = kMaxModelStates + kMaxModelInputs;

/// Augmented matrices of one stage in the increment form (nx + nu augmented states).
template <typename Scalar>
struct AugmentedStage {
  /// [A_k B_k; 0 I]
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxAugmentedStates,
                kMaxAugmentedStates>
      A;
  /// [B_k; I]
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxAugmentedStates,
                kMaxModelInputs>
      B;
  /// [c_k; 0]
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxAugmentedStates, 1> c;
};

/// The horizon's affine models (A_k, B_k, c_k), k = 0..N-1, in storage sized once by resize()
/// (the matrices keep their entries inline: no allocation when a stage is rewritten).
template <typename Scalar>
struct LinearModelSequence {
  std::vector<ModelMatrix<Scalar>> A;       ///< nx x nx state transition of stage k
  std::vector<ModelInputMatrix<Scalar>> B;  ///< nx x nu input matrix of stage k
  std::vector<ModelVector<Scalar>> c;       ///< nx affine term of stage k (0 at an equilibrium)

  LinearModelSequence() = default;
  /// Storage for n stages of a model with `states` states and `inputs` inputs, as by resize().
  explicit LinearModelSequence(Index n, Index states = 2, Index inputs = 1) {
    resize(n, states, inputs);
  }

  /// Sets the number of stages to n (allocates) and the sizes; every stage becomes A = I,
  /// B = 0, c = 0. @pre n >= 0, 1 <= states <= kMaxModelStates, 1 <= inputs <= kMaxModelInputs.
  void resize(Index n, Index states = 2, Index inputs = 1) {
    eigen_assert(states >= 1 && states <= kMaxModelStates && inputs >= 1 &&
                 inputs <= kMaxModelInputs);
    const auto count = static_cast<std::size_t>(n);
    A.assign(count, ModelMatrix<Scalar>::Identity(states, states));
    B.assign(count, ModelInputMatrix<Scalar>::Zero(states, inputs));
    c.assign(count, ModelVector<Scalar>::Zero(states));
    states_ = states;
    inputs_ = inputs;
  }
  /// Number of stages N.
  Index size() const { return static_cast<Index>(A.size()); }
  /// nx, the states of every stage's model.
  Index num_states() const { return states_; }
  /// nu, the inputs of every stage's model.
  Index num_inputs() const { return inputs_; }

  /// Stage k in the augmented increment form (docs/formulation.md §9; thesis Eq. (13), with 0 in
  /// the input rows of the affine term as Eq. (11) requires).
  AugmentedStage<Scalar> augmented(Index k) const {
    const auto i = static_cast<std::size_t>(k);
    const Index nx = states_, nu = inputs_;
    AugmentedStage<Scalar> s;
    s.A.setZero(nx + nu, nx + nu);
    s.A.topLeftCorner(nx, nx) = A[i];
    s.A.topRightCorner(nx, nu) = B[i];
    s.A.bottomRightCorner(nu, nu).setIdentity();
    s.B.resize(nx + nu, nu);
    s.B.topRows(nx) = B[i];
    s.B.bottomRows(nu).setIdentity();
    s.c.setZero(nx + nu);
    s.c.head(nx) = c[i];
    return s;
  }

 private:
  Index states_{2};
  Index inputs_{1};
};

namespace detail {

/// dst = src coefficient by coefficient (dst resized): copies a fixed-size matrix into a
/// model-sized one without the packet loads that GCC 12 flags past a short dynamic size.
template <typename Dst, typename Src>
void assign_coefficients(Dst& dst, const Src& src) {
  dst.resize(src.rows(), src.cols());
  for (Index j = 0; j < src.cols(); ++j)
    for (Index i = 0; i < src.rows(); ++i) dst(i, j) = src(i, j);
}

/// Zero-order hold of the affine model x' = Jx x + Ju u + w over ds (docs/formulation.md §8):
/// exp([Jx Ju w; 0 0 0; 0 0 0] ds) = [A B c; 0 1 0; 0 0 1], one (NX + 2)-square exponential.
template <typename Scalar, int NX>
void zero_order_hold(const Eigen::Matrix<Scalar, NX, NX>& jx,
                     const Eigen::Matrix<Scalar, NX, 1>& ju, const Eigen::Matrix<Scalar, NX, 1>& w,
                     Scalar ds, Eigen::Matrix<Scalar, NX, NX>& A, Eigen::Matrix<Scalar, NX, 1>& B,
                     Eigen::Matrix<Scalar, NX, 1>& c) {
  using Mat = Eigen::Matrix<Scalar, NX + 2, NX + 2>;
  Mat m = Mat::Zero();
  m.template topLeftCorner<NX, NX>() = jx * ds;
  m.template block<NX, 1>(0, NX) = ju * ds;
  m.template block<NX, 1>(0, NX + 1) = w * ds;
  const Mat e = detail::expm<Scalar, NX + 2>(m);
  A = e.template topLeftCorner<NX, NX>();
  B = e.template block<NX, 1>(0, NX);
  c = e.template block<NX, 1>(0, NX + 1);
}

/// The stage of the two-state bicycle (no actuator lag): docs/formulation.md §7-8, the form of
/// the thesis. Euler: A = I + ds Jx, B = ds Ju, c = ds w; exact: one 4 x 4 matrix exponential.
template <typename Scalar>
void discretise_bicycle(const SpatialBicycle<Scalar>& model, const SpatialState<Scalar>& x_bar,
                        Scalar delta_bar, Scalar kappa, Scalar ds, Discretisation method,
                        Matrix2<Scalar>& A, Vector2<Scalar>& B, Vector2<Scalar>& c) {
  Matrix2<Scalar> jx;
  Vector2<Scalar> ju;
  const SpatialState<Scalar> f = model.derivative(x_bar, delta_bar, kappa, &jx, &ju);
  const Vector2<Scalar> w = f - jx * x_bar - ju * delta_bar;
  if (method == Discretisation::euler) {
    A = Matrix2<Scalar>::Identity() + ds * jx;
    B = ds * ju;
    c = ds * w;
    return;
  }
  zero_order_hold<Scalar, 2>(jx, ju, w, ds, A, B, c);
}

/// The lag rate g ds over one stage (g = (1 - kappa e_y) / (tau v cos e_psi)) from which on the
/// lagged stage is discretised as its limit tau -> 0 (the wheel at its quasi-steady angle from the
/// stage's start): 1e8 in double (float: about 1e4). The neglected transient is of relative size
/// 1 / (g ds) (below 1e-8; float: about its rounding), while the matrix exponential of the full
/// model loses accuracy beyond this rate (its squarings: 1e-5 at g ds = 5e10) and overflows once
/// 1/tau does (tau below ~1e-308, the denormals, all accepted by VehicleParameters::validate()).
template <typename Scalar>
constexpr Scalar max_lag_rate() {
  return std::min(Scalar(1e8), Scalar(1e-3) / std::numeric_limits<Scalar>::epsilon());
}

/// The stage of the bicycle with the actuator lag (x = (e_y, e_psi, delta), docs/formulation.md
/// §9, "Steering actuator"). Exact: one 5 x 5 matrix exponential. Euler: forward Euler for the
/// vehicle's rows, but the lag's row integrated exactly with the other states and the command
/// held over the stage (an exponential integrator): its rate g ds = Ts / tau reaches 1.7 for the
/// 0.03 s lags of R/C servos, where forward Euler's 1 - g ds would make the wheel oscillate.
/// From max_lag_rate() on, the lag's row is formed from its rate-free part
///   delta' = g (d - delta),  d = u + h . (e_y, e_psi) + h0,  h = (-kappa e / a, tan(e_psi) e),
/// e = u_bar - delta_bar, a = 1 - kappa e_y (the affine model's, h0 = -h . (e_y_bar, e_psi_bar)),
/// so that no tau > 0 gives an infinite or NaN entry: exact uses the limit delta = d throughout
/// the stage (the zero-order hold of the two vehicle states with delta = d, and delta_k+1 = d at
/// the stage's end); Euler the formula above with exp(-g ds) = 0.
template <typename Scalar>
void discretise_lagged_bicycle(const SpatialBicycle<Scalar>& model,
                               const ModelVector<Scalar>& x_bar, const InputVector<Scalar>& u_bar,
                               Scalar kappa, Scalar ds, Scalar speed, Discretisation method,
                               ModelMatrix<Scalar>& A, ModelInputMatrix<Scalar>& B,
                               ModelVector<Scalar>& c) {
  using M3 = Eigen::Matrix<Scalar, 3, 3>;
  using V3 = Eigen::Matrix<Scalar, 3, 1>;
  ModelMatrix<Scalar> jxd;
  ModelInputMatrix<Scalar> jud;
  const V3 f = model.model(x_bar, u_bar, kappa, speed, &jxd, &jud);
  const M3 jx = jxd;
  const V3 ju = jud;
  const V3 x = x_bar;
  const V3 w = f - jx * x - ju * u_bar(0);
  // The lag's rate over the stage, g ds, and its row divided by g (finite for every tau).
  const Scalar ey_factor = Scalar(1) - kappa * x(0), cp = std::cos(x(1));
  const Scalar rate = ey_factor * ds / (speed * cp) / model.steer_time_constant();
  const bool stiff = !(rate <= max_lag_rate<Scalar>());
  const Scalar e = u_bar(0) - x(2);
  const Scalar h_ey = -kappa * e / ey_factor, h_epsi = std::tan(x(1)) * e;
  const Scalar h0 = -(h_ey * x(0) + h_epsi * x(1));  // w(2) / g
  M3 a;
  V3 b, cc;
  if (method == Discretisation::exact && stiff) {
    // The vehicle's rows y' = J11 y + j12 delta + w1 with delta = d = u + h . y + h0.
    using M2 = Eigen::Matrix<Scalar, 2, 2>;
    using V2 = Eigen::Matrix<Scalar, 2, 1>;
    const V2 h(h_ey, h_epsi);
    const V2 j12 = jx.template block<2, 1>(0, 2);
    const M2 jr = jx.template topLeftCorner<2, 2>() + j12 * h.transpose();
    const V2 wr = w.template head<2>() + j12 * h0;
    M2 ar;
    V2 br, cr;
    zero_order_hold<Scalar, 2>(jr, j12, wr, ds, ar, br, cr);
    a.setZero();
    a.template topLeftCorner<2, 2>() = ar;
    a.template block<1, 2>(2, 0) = h.transpose() * ar;
    b << br, Scalar(1) + h.dot(br);
    cc << cr, h.dot(cr) + h0;
  } else if (method == Discretisation::exact) {
    zero_order_hold<Scalar, 3>(jx, ju, w, ds, a, b, cc);
  } else if (stiff) {
    a = M3::Identity() + ds * jx;
    b = ds * ju;
    cc = ds * w;
    const Scalar q = std::exp(-rate);           // 0 from about rate 745 (double)
    const Scalar settled = -std::expm1(-rate);  // 1 - q
    a(2, 0) = settled * h_ey;
    a(2, 1) = settled * h_epsi;
    a(2, 2) = q;
    b(2) = settled;
    cc(2) = settled * h0;
  } else {
    a = M3::Identity() + ds * jx;
    b = ds * ju;
    cc = ds * w;
    const Scalar g = -jx(2, 2);  // > 0: (1 - kappa e_y) / (tau v cos e_psi)
    const Scalar q = std::exp(-g * ds);
    const Scalar phi = -std::expm1(-g * ds) / g;  // (1 - q) / g, accurate for small g ds
    a(2, 0) = phi * jx(2, 0);
    a(2, 1) = phi * jx(2, 1);
    a(2, 2) = q;
    b(2) = phi * ju(2);
    cc(2) = phi * w(2);
  }
  assign_coefficients(A, a);
  assign_coefficients(B, b);
  assign_coefficients(c, cc);
}

/// The stage of the dynamic single-track model (docs/formulation.md §18): Euler A = I + ds Jx,
/// B = ds Ju, c = ds w, on as many equal substeps as keep each one stable; exact the zero-order
/// hold, one (nx + 2)-square exponential (nx = 4, or 5 with the lag).
template <typename Scalar, int NX>
void discretise_dynamic(const SpatialBicycle<Scalar>& model, const ModelVector<Scalar>& x_bar,
                        const InputVector<Scalar>& u_bar, Scalar kappa, Scalar ds, Scalar speed,
                        Scalar accel, Discretisation method, ModelMatrix<Scalar>& A,
                        ModelInputMatrix<Scalar>& B, ModelVector<Scalar>& c) {
  using M = Eigen::Matrix<Scalar, NX, NX>;
  using V = Eigen::Matrix<Scalar, NX, 1>;
  ModelMatrix<Scalar> jxd;
  ModelInputMatrix<Scalar> jud;
  const ModelVector<Scalar> fd = model.model(x_bar, u_bar, kappa, speed, &jxd, &jud, accel);
  M jx;
  V ju, f, x;
  for (Index i = 0; i < NX; ++i) {
    for (Index j = 0; j < NX; ++j) jx(i, j) = jxd(i, j);
    ju(i) = jud(i, 0);
    f(i) = fd(i);
    x(i) = x_bar(i);
  }
  const V w = f - jx * x - ju * u_bar(0);
  M a;
  V b, cc;
  if (method == Discretisation::euler) {
    // Forward Euler on n equal substeps, n the fewest with h ||Jx||_inf <= 1/2: one step (the
    // plain A = I + ds Jx) at road speeds; at low speed the tyres' rates grow as 1/v^2 per metre
    // and one Euler step of the stage would diverge.
    const Scalar rate = jx.cwiseAbs().rowwise().sum().maxCoeff() * ds;
    const int n = rate > Scalar(0.5) ? int(std::min(Scalar(1e4), std::ceil(Scalar(2) * rate))) : 1;
    const Scalar h = ds / Scalar(n);
    const M step = M::Identity() + h * jx;
    a = step;
    b = h * ju;
    cc = h * w;
    for (int i = 1; i < n; ++i) {
      a = (step * a).eval();
      b = (step * b).eval() + h * ju;
      cc = (step * cc).eval() + h * w;
    }
  } else {
    zero_order_hold<Scalar, NX>(jx, ju, w, ds, a, b, cc);
  }
  assign_coefficients(A, a);
  assign_coefficients(B, b);
  assign_coefficients(c, cc);
}

}  // namespace detail

/// Linearises the spatial model about (x_bar, u_bar) at curvature kappa and discretises it over
/// ds [m] at speed [m/s] (the lag's rate per metre depends on it; unused without the lag). The
/// affine term keeps the linear model exact at the operating point:
/// w = f(x_bar, u_bar) - Jx x_bar - Ju u_bar (docs/formulation.md §7). Euler gives A = I + ds Jx,
/// B = ds Ju, c = ds w (§8; thesis Eq. (12) on a straight path at the fixed point), with the
/// actuator's row integrated exactly (§9); exact is the zero-order hold of §8 (one matrix
/// exponential of size nx + 2). x_bar has model.num_states() entries; A, B and c are resized.
/// The dynamic model's tyres take the stage's longitudinal acceleration `accel` [m/s^2] (their
/// load transfer, §18).
template <typename Scalar>
void discretise_stage(const SpatialBicycle<Scalar>& model, const ModelVector<Scalar>& x_bar,
                      const InputVector<Scalar>& u_bar, Scalar kappa, Scalar ds, Scalar speed,
                      Discretisation method, ModelMatrix<Scalar>& A, ModelInputMatrix<Scalar>& B,
                      ModelVector<Scalar>& c, Scalar accel = Scalar(0)) {
  eigen_assert(x_bar.size() == model.num_states() && u_bar.size() == model.num_inputs());
  if (model.dynamic()) {
    if (model.models_actuator())
      detail::discretise_dynamic<Scalar, 5>(model, x_bar, u_bar, kappa, ds, speed, accel, method, A,
                                            B, c);
    else
      detail::discretise_dynamic<Scalar, 4>(model, x_bar, u_bar, kappa, ds, speed, accel, method, A,
                                            B, c);
    return;
  }
  if (model.models_actuator()) {
    detail::discretise_lagged_bicycle(model, x_bar, u_bar, kappa, ds, speed, method, A, B, c);
    return;
  }
  Matrix2<Scalar> a;
  Vector2<Scalar> b, cc;
  detail::discretise_bicycle(model, SpatialState<Scalar>(x_bar), u_bar(0), kappa, ds, method, a, b,
                             cc);
  detail::assign_coefficients(A, a);
  detail::assign_coefficients(B, b);
  detail::assign_coefficients(c, cc);
}

/// Fixed-point linearisation over the horizon: stage k about the path's steady state at kappa_k
/// (SpatialBicycle::steady_state(): x_bar = 0, the wheel and the command at atan(l kappa_k)).
/// kappa has one curvature [1/m] per stage; out must have kappa.size() stages of the model's
/// sizes. See docs/formulation.md §7; for kappa = 0 this is the thesis's operating point
/// e_y = e_psi = delta = 0 (thesis §III-C).
template <typename Scalar>
void linearise_fixed(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa, Scalar ds,
                     Scalar speed, Discretisation method, LinearModelSequence<Scalar>& out) {
  linearise_fixed(
      model, kappa, ds, [speed](Index) { return StageMotion<Scalar>{speed}; }, method, out);
}

/// As linearise_fixed() above with the speed and acceleration of stage k given by motion_at(k), a
/// StageMotion (the dynamic model's steady state and stage depend on them, docs/formulation.md
/// §18).
template <typename Scalar, typename MotionAt,
          typename = std::enable_if_t<std::is_invocable_v<const MotionAt&, Index>>>
void linearise_fixed(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa, Scalar ds,
                     const MotionAt& motion_at, Discretisation method,
                     LinearModelSequence<Scalar>& out) {
  eigen_assert(out.size() == kappa.size() && out.num_states() == model.num_states());
  ModelVector<Scalar> x;
  InputVector<Scalar> u;
  for (Index k = 0; k < kappa.size(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    const StageMotion<Scalar> m = motion_at(k);
    if (k > 0 && kappa(k) == kappa(k - 1) && m == motion_at(k - 1)) {
      // The same curvature gives the same stage, bit for bit (a straight or circular stretch):
      // a copy instead of the model's trigonometry, most of this function's cost.
      out.A[i] = out.A[i - 1];
      out.B[i] = out.B[i - 1];
      out.c[i] = out.c[i - 1];
      continue;
    }
    model.steady_state(kappa(k), m.speed, x, u);
    discretise_stage(model, x, u, kappa(k), ds, m.speed, method, out.A[i], out.B[i], out.c[i],
                     m.accel);
  }
}

/// Linearisation along a trajectory (LTV): stage k about (x_bar.col(k), u_bar.col(k)).
/// x_bar is nx x N, u_bar nu x N, kappa has N entries; out must have N stages of the model's
/// sizes. See docs/formulation.md §7 (the thesis's linearisation around the last calculated
/// state).
template <typename Scalar>
void linearise_moving(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa,
                      const MatrixX<Scalar>& x_bar, const MatrixX<Scalar>& u_bar, Scalar ds,
                      Scalar speed, Discretisation method, LinearModelSequence<Scalar>& out) {
  linearise_moving(
      model, kappa, x_bar, u_bar, ds, [speed](Index) { return StageMotion<Scalar>{speed}; }, method,
      out);
}

/// As linearise_moving() above with the speed and acceleration of stage k given by motion_at(k).
template <typename Scalar, typename MotionAt,
          typename = std::enable_if_t<std::is_invocable_v<const MotionAt&, Index>>>
void linearise_moving(const SpatialBicycle<Scalar>& model, const VectorX<Scalar>& kappa,
                      const MatrixX<Scalar>& x_bar, const MatrixX<Scalar>& u_bar, Scalar ds,
                      const MotionAt& motion_at, Discretisation method,
                      LinearModelSequence<Scalar>& out) {
  eigen_assert(out.size() == kappa.size() && x_bar.cols() == kappa.size() &&
               u_bar.cols() == kappa.size() && x_bar.rows() == model.num_states() &&
               u_bar.rows() == model.num_inputs());
  ModelVector<Scalar> x;
  InputVector<Scalar> u;
  for (Index k = 0; k < kappa.size(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    detail::assign_coefficients(x, x_bar.col(k));
    detail::assign_coefficients(u, u_bar.col(k));
    const StageMotion<Scalar> m = motion_at(k);
    discretise_stage(model, x, u, kappa(k), ds, m.speed, method, out.A[i], out.B[i], out.c[i],
                     m.accel);
  }
}

/// Adds the constant disturbances' effect to the stage models' affine terms, linearly
/// (docs/formulation.md §20, Eq. (20.3)): c_k += B_k d_delta + Gamma_k d_y. The steering offset
/// acts as a shift of the command, so its column is the command's own B_k, exact for either
/// discretisation; the lateral drift adds d_y to e_y's spatial rate, Gamma_k = ds e_1 (Euler) or
/// ds (I + A_k) e_1 / 2 (exact: the trapezoid rule for the hold's integral of exp(Jx s) e_1,
/// within O(ds^3)). `seq` holds the lateral stages (one input, the steering command).
template <typename Scalar>
void add_disturbance(const Disturbance<Scalar>& d, Scalar ds, Discretisation method,
                     LinearModelSequence<Scalar>& seq) {
  const Index nx = seq.num_states();
  for (std::size_t i = 0; i < seq.A.size(); ++i) {
    ModelVector<Scalar>& c = seq.c[i];
    for (Index r = 0; r < nx; ++r) {
      const Scalar drift = method == Discretisation::euler
                               ? (r == 0 ? ds : Scalar(0))
                               : ds * (Scalar(r == 0 ? 1 : 0) + seq.A[i](r, 0)) / Scalar(2);
      c(r) += seq.B[i](r, 0) * d.steer_offset + drift * d.lateral_drift;
    }
  }
}

/// The lateral stage models `lateral` (nx states, the steering command) extended by the
/// longitudinal state E = v^2/2 [m^2/s^2] and the acceleration a [m/s^2] as a second input, into
/// `out` (N stages of nx + 1 states and 2 inputs; allocation-free when sized so already):
///     E_k+1 = E_k + ds a_k,
/// exact for the acceleration held over the stage's arc length while the vehicle is on the path:
/// dE/ds = v (dv/dt) (dt/ds) = a (1 - kappa e_y) / cos e_psi, whose factor is taken as 1 (a
/// relative error of |kappa e_y| + e_psi^2/2; docs/formulation.md §17). The lateral blocks are
/// copied unchanged.
template <typename Scalar>
void append_energy_state(const LinearModelSequence<Scalar>& lateral, Scalar ds,
                         LinearModelSequence<Scalar>& out) {
  const Index nx = lateral.num_states();
  eigen_assert(lateral.num_inputs() == 1 && out.size() == lateral.size() &&
               out.num_states() == nx + 1 && out.num_inputs() == 2);
  for (std::size_t i = 0; i < lateral.A.size(); ++i) {
    ModelMatrix<Scalar>& a = out.A[i];
    ModelInputMatrix<Scalar>& b = out.B[i];
    for (Index r = 0; r <= nx; ++r) {
      for (Index c = 0; c <= nx; ++c)
        a(r, c) = r < nx && c < nx ? lateral.A[i](r, c) : Scalar(r == c ? 1 : 0);
      b(r, 0) = r < nx ? lateral.B[i](r, 0) : Scalar(0);
      b(r, 1) = r < nx ? Scalar(0) : ds;
      out.c[i](r) = r < nx ? lateral.c[i](r) : Scalar(0);
    }
  }
}

/// The acceleration actuator's part of one stage (docs/formulation.md §17, "Acceleration
/// actuator"): the energy E = v^2/2 and the actual acceleration alpha after ds [m] with the
/// command a held, for the lag's length L = tau_a v [m] (the distance its time constant covers):
///     E_k+1     = E_k + energy_alpha alpha_k + energy_accel a_k,
///     alpha_k+1 =       alpha_alpha  alpha_k + alpha_accel  a_k,
/// the exact solution of dE/ds = alpha, d alpha/ds = (a - alpha) / L:
/// alpha_alpha = q = exp(-ds / L), alpha_accel = 1 - q, energy_alpha = L (1 - q),
/// energy_accel = ds - L (1 - q).
template <typename Scalar>
struct AccelLagStage {
  Scalar energy_alpha{0};  ///< [m] dE_k+1 / d alpha_k
  Scalar energy_accel{0};  ///< [m] dE_k+1 / d a_k
  Scalar alpha_alpha{1};   ///< q
  Scalar alpha_accel{0};   ///< 1 - q
};

/// AccelLagStage for a stage of ds [m] and the lag's length lag_length = tau_a v > 0 [m].
/// 1 - (1 - q) L / ds is formed from its series below ds / L = 0.1 (its cancellation would
/// cost float two of its seven digits there), so that every entry keeps its relative accuracy.
template <typename Scalar>
AccelLagStage<Scalar> accel_lag_stage(Scalar ds, Scalar lag_length) {
  const Scalar x = ds / lag_length;
  const Scalar settled = -std::expm1(-x);  // 1 - q
  // g = 1 - (1 - q) / x = (x - 1 + e^-x) / x = x/2 - x^2/6 + x^3/24 - x^4/120 + x^5/720 ...
  const Scalar g =
      x < Scalar(0.1)
          ? x * (Scalar(1) / 2 -
                 x * (Scalar(1) / 6 - x * (Scalar(1) / 24 - x * (Scalar(1) / 120 - x / 720))))
          : Scalar(1) - settled / x;
  AccelLagStage<Scalar> st;
  st.alpha_alpha = std::exp(-x);
  st.alpha_accel = settled;
  st.energy_accel = ds * g;
  st.energy_alpha = lag_length * settled;  // L (1 - q): no cancellation at any ds / L
  return st;
}

/// As append_energy_state() above, with the acceleration actuator's lag (docs/formulation.md §17,
/// "Acceleration actuator"): `out` has nx + 2 states, E and then the actual acceleration alpha,
/// and 2 inputs; stage k's longitudinal block is accel_lag_stage(ds, lag_length(k)), lag_length(k)
/// = tau_a v_k [m] > 0 with v_k the speed the stage is linearised at. The block is the exact
/// solution for both Discretisation methods: forward Euler's E_k+1 = E_k + ds alpha_k would see a
/// command only a stage later, ds (a - alpha) of energy, metres of stopping distance on the long
/// stages of a fast car, where the closed form costs one exponential per stage. Allocation-free.
template <typename Scalar, typename LagLengthAt,
          typename = std::enable_if_t<std::is_invocable_v<const LagLengthAt&, Index>>>
void append_energy_state(const LinearModelSequence<Scalar>& lateral, Scalar ds,
                         const LagLengthAt& lag_length, LinearModelSequence<Scalar>& out) {
  const Index nx = lateral.num_states();
  eigen_assert(lateral.num_inputs() == 1 && out.size() == lateral.size() &&
               out.num_states() == nx + 2 && out.num_inputs() == 2);
  for (std::size_t i = 0; i < lateral.A.size(); ++i) {
    ModelMatrix<Scalar>& a = out.A[i];
    ModelInputMatrix<Scalar>& b = out.B[i];
    for (Index r = 0; r < nx; ++r) {
      for (Index c = 0; c < nx + 2; ++c) a(r, c) = c < nx ? lateral.A[i](r, c) : Scalar(0);
      b(r, 0) = lateral.B[i](r, 0);
      b(r, 1) = Scalar(0);
      out.c[i](r) = lateral.c[i](r);
    }
    const AccelLagStage<Scalar> st = accel_lag_stage(ds, lag_length(static_cast<Index>(i)));
    for (Index r = nx; r < nx + 2; ++r) {
      for (Index c = 0; c < nx; ++c) a(r, c) = Scalar(0);
      b(r, 0) = Scalar(0);
      out.c[i](r) = Scalar(0);
    }
    a(nx, nx) = Scalar(1);
    a(nx, nx + 1) = st.energy_alpha;
    b(nx, 1) = st.energy_accel;
    a(nx + 1, nx) = Scalar(0);
    a(nx + 1, nx + 1) = st.alpha_alpha;
    b(nx + 1, 1) = st.alpha_accel;
  }
}

}  // namespace pathmpc
