// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file condense.hpp
/// Condensing of the steering-increment MPC problem into the dense QP of qp/problem.hpp:
/// docs/formulation.md §10 (cost and constraints; thesis Eq. (10a)-(10e)), §11 (slacks and the
/// exact penalty) and §13 (condensing; thesis Eq. (14)-(19), here without the states as variables
/// and without the matrix powers of Eq. (16)).
///
/// Decision vector z = (du_0 .. du_{N-1}, eps_steer, eps_near, eps_corridor), n = N + 3; with the
/// acceleration as a second input (docs/formulation.md §17) each du_k holds both increments and
/// eps_speed, eps_lat follow, n = 2N + 5.
/// Augmented state xa_k = (e_y, e_psi, [delta,] [v_y, r,] [E, [alpha,]] u_{k-1}[, a_{k-1}]), with
/// the wheel angle delta when the actuator's lag is modelled (docs/formulation.md §9, "Steering
/// actuator"), the dynamic model's v_y and r (§18), and the energy E = v^2/2 and the acceleration
/// with longitudinal control, with the actual acceleration alpha when its actuator lags (§17);
/// xa_{k+1} = Aa_k xa_k + Ba_k du_k + ca_k.
/// Cost (docs/formulation.md §10; thesis Eq. (10a), generalised):
///     sum_{k=1..N} Q1 (e_y,k - eref_{k-1})^2 + Q2 e_psi,k^2 + Q4 (u_{k-1} - uref_{k-1})^2
///     + R du_{k-1}^2
///     + terminal (Qt1 (e_y,N - eref_{N-1})^2 + Qt2 e_psi,N^2) + sum_groups (rho eps + q_eps
///     eps^2),
///     [+ Qv (E_k - E_ref,k-1)^2 / v_s^2 + Qa a_{k-1}^2 + Ra da_{k-1}^2 with the acceleration],
/// so that 1/2 z'Hz + g'z + objective_constant equals it exactly.
/// General rows (m = (2 + 2P) N for P body points per side, (6 + 2P) N with the acceleration:
/// the longitudinal groups of ocp_layout.hpp after the body points'), grouped so that a working set
/// shifts by one stage within each group (the indices of z, of the rows and of the working set
/// belong to OcpLayout, ocp_layout.hpp):
///     [0, N)    u_k - eps_steer <= u_max          (steering, upper; soft)
///     [N, 2N)   u_k + eps_steer >= -u_max         (steering, lower; soft)
///     then one group per body point p: e_p,k+1 + eps_corr >= lb_p,k (right side) or
///               e_p,k+1 - eps_corr <= ub_p,k (left side), with the point's linearised offset
///               e_p = const_p,k + gain_e_y_p,k e_y + gain_e_psi_p,k e_psi (soft;
///               docs/formulation.md §12, "Body constraints")
/// Simple bounds: |du_k| <= du_max (hard; the acceleration's increment by max_accel_increment),
/// eps >= 0.
///
/// H and A are built by O(N^2) recursions (forward Gamma columns, backward Riccati-like sums),
/// never by forming matrix powers or dense products of the stacked matrices. When the stage
/// matrices (A_k, B_k) and the weights are bit-for-bit those of the previous call, H and A are
/// kept and only g, the bounds and the constant are refreshed; the returned update mask says so.

#include <pathmpc/condense/condensed_stages.hpp>
#include <pathmpc/detail/validate.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/ocp_layout.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/settings_table.hpp>
#include <pathmpc/stage_data.hpp>

#include <cstring>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <variant>

namespace pathmpc {

/// Weights of the MPC cost. Units: Q1 [1/m^2], Q2, Q4, R [1/rad^2] (the cost is dimensionless);
/// each field's rule and meaning: settings_table(). Defaults: the thesis's experiments (Q1 0.8, Q2
/// 0.03, Q4 0.0015, R 0.1). See docs/formulation.md §10-11; thesis Eq. (10a) (its Q3 eps^2 is
/// replaced by rho eps + q_eps eps^2 per constraint group).
template <typename Scalar>
struct CostWeights {
  Scalar e_y{Scalar(0.8)};              ///< Q1, lateral offset
  Scalar e_psi{Scalar(0.03)};           ///< Q2, heading error
  Scalar steer{Scalar(0.0015)};         ///< Q4, steering (relative to the reference steering)
  Scalar steer_rate{Scalar(0.1)};       ///< R, steering increment per step
  Scalar terminal_e_y{Scalar(0)};       ///< extra weight on e_y at the last stage
  Scalar terminal_e_psi{Scalar(0)};     ///< extra weight on e_psi at the last stage
  Scalar slack_linear{Scalar(1000)};    ///< rho: exact-penalty weight of each slack
  Scalar slack_quadratic{Scalar(100)};  ///< q_eps: quadratic weight of each slack
  /// Qv [s^2/m^2] on the speed's deviation from the profile, (E - E_ref)^2 / v_s^2 with
  /// E = v^2/2 (longitudinal control only, docs/formulation.md §17)
  Scalar speed{Scalar(1)};
  Scalar accel{Scalar(0.05)};       ///< Qa [s^4/m^2] on the acceleration a_k (longitudinal)
  Scalar accel_rate{Scalar(0.05)};  ///< Ra [s^4/m^2] on its change per stage (longitudinal)

  /// The table of these fields: name, unit, rule, meaning (settings_table.hpp).
  static auto settings_table() {
    using W = CostWeights;
    const Rule weight = Rule::non_negative();
    return make_settings_table(
        "CostWeights", setting("e_y", &W::e_y, Unit::per_metre2, weight, "Q1, the lateral offset"),
        setting("e_psi", &W::e_psi, Unit::per_radian2, weight, "Q2, the heading error"),
        setting("steer", &W::steer, Unit::per_radian2, weight,
                "Q4, the steering angle (relative to the reference steering)"),
        setting("steer_rate", &W::steer_rate, Unit::per_radian2, Rule::positive(),
                "R, the steering increment per step"),
        setting("terminal_e_y", &W::terminal_e_y, Unit::per_metre2, weight,
                "the extra weight on e_y at the last stage"),
        setting("terminal_e_psi", &W::terminal_e_psi, Unit::per_radian2, weight,
                "the extra weight on e_psi at the last stage"),
        setting("slack_linear", &W::slack_linear, Unit::none, weight,
                "rho, the linear (exact-penalty) weight of each slack"),
        setting("slack_quadratic", &W::slack_quadratic, Unit::none, Rule::positive(),
                "q_eps, the quadratic weight of each slack"),
        setting("speed", &W::speed, Unit::second2_per_metre2, weight,
                "Qv, the speed's deviation from the speed profile (longitudinal control)"),
        setting("accel", &W::accel, Unit::second4_per_metre2, weight,
                "Qa, the acceleration (longitudinal control)"),
        setting("accel_rate", &W::accel_rate, Unit::second4_per_metre2, Rule::positive(),
                "Ra, the acceleration's change per stage (longitudinal control)"));
  }

  /// Throws std::invalid_argument (SettingError) naming the first bad field.
  void validate() const { validate_fields(*this, settings_table()); }

  /// True when every weight is exactly equal (the Condenser's test for reusing H and A).
  bool operator==(const CostWeights& o) const {
    return e_y == o.e_y && e_psi == o.e_psi && steer == o.steer && steer_rate == o.steer_rate &&
           terminal_e_y == o.terminal_e_y && terminal_e_psi == o.terminal_e_psi &&
           slack_linear == o.slack_linear && slack_quadratic == o.slack_quadratic &&
           speed == o.speed && accel == o.accel && accel_rate == o.accel_rate;
  }
  /// Negation of operator==.
  bool operator!=(const CostWeights& o) const { return !(*this == o); }
};

/// Builds the condensed QP of one MPC step into preallocated storage, for a model of nx = 2 or 3
/// states (e_y, e_psi[, the wheel angle]), 4 or 5 with the dynamic model's v_y and r after them,
/// and nu = 1 input (the steering command), or with the acceleration one more state (E) and
/// nu = 2, and two more (E, then the actual acceleration alpha) when the acceleration's actuator
/// lags; the augmented state is xa = (x, u_prev), nx + nu entries.
template <typename Scalar>
class Condenser {
 public:
  /// An augmented state xa = (x, u_prev): e_y [m], e_psi [rad], [wheel angle [rad],] u_prev [rad].
  using AugmentedVector =
      Eigen::Matrix<Scalar, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxAugmentedStates, 1>;

  Condenser() = default;
  /// Allocates everything for a horizon of N >= 1 stages, P = points_per_side >= 1 body points
  /// per side and a model of `states` states and `inputs` inputs (`accel_lag`: as reserve()).
  /// @throws std::invalid_argument.
  explicit Condenser(Index horizon, Index points_per_side = 2, Index states = 2, Index inputs = 1,
                     bool accel_lag = false) {
    reserve(horizon, points_per_side, states, inputs, accel_lag);
  }

  /// Allocates everything for a horizon of N = horizon stages, P = points_per_side body points
  /// per side and a model of `states` states and `inputs` inputs, and forgets the cached H and A.
  /// `accel_lag` (2 inputs only): the last state is the actual acceleration alpha, after E
  /// (docs/formulation.md §17, "Acceleration actuator").
  /// @throws std::invalid_argument when horizon < 1, points_per_side < 1, or the sizes are not
  ///   those of a supported model (2 to 5 states and 1 input; 3 to 6 states and 2 inputs; 4 to 7
  ///   and 2 with accel_lag).
  void reserve(Index horizon, Index points_per_side = 2, Index states = 2, Index inputs = 1,
               bool accel_lag = false);

  /// N, the number of stages (0 before reserve()).
  Index horizon() const { return n_; }
  /// Where the variables and rows of the QP sit (the one owner of these indices).
  const OcpLayout& layout() const { return layout_; }
  /// n = nu N + 3 (+ 2 with the acceleration): the increments and the slacks.
  Index num_variables() const { return layout_.num_variables(); }
  /// m = (2 + 2P) N general rows ((6 + 2P) N with the acceleration).
  Index num_constraints() const { return layout_.num_constraints(); }
  /// nx, the model's states.
  Index num_states() const { return states_; }
  /// nx + nu, the entries of an augmented state (the rows of predict()'s states).
  Index augmented_size() const { return states_ + inputs_; }
  /// Index of the steering command's u_prev in an augmented state (after the model's states).
  Index steering_index() const { return states_; }
  /// True when the model's last state is the actual acceleration alpha (reserve()'s accel_lag).
  bool models_accel_lag() const { return accel_lag_; }
  /// Index of E = v^2/2 in an augmented state (2 inputs only): after the lateral states.
  Index energy_index() const { return states_ - (accel_lag_ ? 2 : 1); }
  /// Index of the actual acceleration alpha in an augmented state (accel_lag only; else that of
  /// the acceleration command a_prev, which the wheels then follow at once).
  Index accel_state_index() const { return accel_lag_ ? states_ - 1 : states_ + 1; }

  /// Forgets the cached H and A so that the next condense() rebuilds them.
  void invalidate() { have_structure_ = false; }

  /// Writes the QP for the stage models `model` (N stages of the reserved sizes), the initial
  /// augmented state xa0 = (x_0, u_prev), the stage data and the weights into `qp` (which must
  /// have been resized to num_variables() x num_constraints(); `data` sized for N stages and P
  /// points per side). Returns the QpUpdate mask of what changed: H and A are rebuilt unless the
  /// stage matrices, the body points' gains and the weights are bit-for-bit those of the previous
  /// call. Allocation-free. See docs/formulation.md §13; the dense counterpart of thesis Eq.
  /// (14)-(19).
  std::uint32_t condense(const LinearModelSequence<Scalar>& model, const AugmentedVector& xa0,
                         const StageData<Scalar>& data, const CostWeights<Scalar>& w,
                         QpProblem<Scalar>& qp);

  /// Predicted augmented states xa_1..xa_N ((nx + nu) x N) for the decision vector z, by the
  /// same linear model the QP was built from: X = Gamma dU + free response (docs/formulation.md
  /// §13, "Prediction"; the condensed form of thesis Eq. (16)), from the last condense()'s xa0.
  void predict(const VectorX<Scalar>& z, MatrixX<Scalar>& states) const;

  /// Largest violation [m, rad, m/s or m/s^2] of the un-slacked steering, corridor, speed and
  /// lateral-acceleration limits of stage k
  /// for the predicted states ((nx + nu) x N): the steering command's limit and every body
  /// point's bound, by the linearised offsets the QP was built from — positive where the solution
  /// used the slack (docs/formulation.md §11).
  Scalar stage_violation(const MatrixX<Scalar>& states, const StageData<Scalar>& data,
                         Index k) const;

 private:
  // Bit for bit (a memcmp: faster than a coefficient-wise ==; -0 and +0 differ, which only
  // rebuilds H and A once more).
  static bool same_bits(const MatrixX<Scalar>& a, const MatrixX<Scalar>& b) {
    return a.rows() == b.rows() && a.cols() == b.cols() &&
           std::memcmp(a.data(), b.data(), sizeof(Scalar) * std::size_t(a.size())) == 0;
  }

  // Runs f on the kernel of the reserved sizes (no-op before reserve()); Self is Condenser or
  // const Condenser.
  template <typename Self, typename F>
  static void visit(Self& self, F&& f) {
    if (auto* a = std::get_if<detail::CondensedStages<Scalar, 2, 1>>(&self.stages_)) f(*a);
    if (auto* b = std::get_if<detail::CondensedStages<Scalar, 3, 1>>(&self.stages_)) f(*b);
    if (auto* c = std::get_if<detail::CondensedStages<Scalar, 3, 2>>(&self.stages_)) f(*c);
    if (auto* d = std::get_if<detail::CondensedStages<Scalar, 4, 2>>(&self.stages_)) f(*d);
    if (auto* e = std::get_if<detail::CondensedStages<Scalar, 4, 1>>(&self.stages_)) f(*e);
    if (auto* g = std::get_if<detail::CondensedStages<Scalar, 5, 1>>(&self.stages_)) f(*g);
    if (auto* h = std::get_if<detail::CondensedStages<Scalar, 5, 2>>(&self.stages_)) f(*h);
    if (auto* i = std::get_if<detail::CondensedStages<Scalar, 6, 2>>(&self.stages_)) f(*i);
    if (auto* j = std::get_if<detail::CondensedStages<Scalar, 7, 2>>(&self.stages_)) f(*j);
  }

  // The augmented state's row that the lateral-acceleration rows bound
  // (CondensedStages::wheel_index()).
  Index lateral_row_state() const {
    const Index lateral = inputs_ == 2 ? energy_index() : states_;
    return lateral >= 4 ? lateral - 1 : (lateral == 3 ? 2 : steering_index());
  }

  // The cost of docs/formulation.md §10 on the augmented state: Q1 on e_y, Q2 on e_psi, nothing
  // on the wheel angle, Q4 on the steering command; the terminal weights add to e_y and e_psi.
  // With the acceleration: Qv / v_s^2 on E (the speed's deviation scaled to m/s near v_s), Qa on
  // the acceleration command, Ra on its increments, nothing on the actual acceleration (§17).
  template <int NA, int NU>
  detail::CondensingWeights<Scalar, NA, NU> condensing_weights(const CostWeights<Scalar>& w,
                                                               Scalar speed_scale) const {
    detail::CondensingWeights<Scalar, NA, NU> c;
    c.state.setZero();
    c.state(0) = w.e_y;
    c.state(1) = w.e_psi;
    c.state(NA - NU) = w.steer;
    if constexpr (NU == 2) {
      c.state(energy_index()) = w.speed / (speed_scale * speed_scale);
      c.state(NA - 1) = w.accel;
    }
    c.terminal = c.state;
    c.terminal(0) = w.e_y + w.terminal_e_y;
    c.terminal(1) = w.e_psi + w.terminal_e_psi;
    c.increment.setConstant(w.steer_rate);
    if constexpr (NU == 2) c.increment(1) = w.accel_rate;
    c.slack_linear = w.slack_linear;
    c.slack_quadratic = w.slack_quadratic;
    return c;
  }

  Index n_{0};
  Index states_{2};
  Index inputs_{1};
  bool accel_lag_{false};
  OcpLayout layout_{};
  CostWeights<Scalar> weights_{};
  bool have_structure_{false};
  std::variant<std::monostate, detail::CondensedStages<Scalar, 2, 1>,
               detail::CondensedStages<Scalar, 3, 1>, detail::CondensedStages<Scalar, 3, 2>,
               detail::CondensedStages<Scalar, 4, 2>, detail::CondensedStages<Scalar, 4, 1>,
               detail::CondensedStages<Scalar, 5, 1>, detail::CondensedStages<Scalar, 5, 2>,
               detail::CondensedStages<Scalar, 6, 2>, detail::CondensedStages<Scalar, 7, 2>>
      stages_;
  MatrixX<Scalar> gain_e_y_, gain_e_psi_;  // the body points' rows in A (2P x N)
  detail::LongitudinalGains<Scalar> lon_;  // the longitudinal rows' gains in A (N each)
  Scalar speed_scale_{1};
};

// Defined outside the class: not implicitly inline, so that PATHMPC_EXTERN_TEMPLATES builds
// compile them once (pathmpc::instances) instead of in every file that uses the controller.

template <typename Scalar>
void Condenser<Scalar>::reserve(Index horizon, Index points_per_side, Index states, Index inputs,
                                bool accel_lag) {
  if (horizon < 1)
    throw std::invalid_argument("Condenser: horizon must be >= 1, got " + std::to_string(horizon));
  if (accel_lag && !(inputs == 2 && states >= 4 && states <= 7))
    throw std::invalid_argument("Condenser: no model with the acceleration's lag has " +
                                std::to_string(states) + " states and " + std::to_string(inputs) +
                                " inputs (4 to 7 states and 2)");
  // One kernel per size: the layouts that share a size differ in run-time indices only.
  if (inputs == 1 && states == 2)
    stages_.template emplace<detail::CondensedStages<Scalar, 2, 1>>(horizon);
  else if (inputs == 1 && states == 3)
    stages_.template emplace<detail::CondensedStages<Scalar, 3, 1>>(horizon);
  else if (inputs == 2 && states == 3)
    stages_.template emplace<detail::CondensedStages<Scalar, 3, 2>>(horizon);
  else if (inputs == 2 && states == 4)
    stages_.template emplace<detail::CondensedStages<Scalar, 4, 2>>(horizon, accel_lag);
  else if (inputs == 1 && states == 4)
    stages_.template emplace<detail::CondensedStages<Scalar, 4, 1>>(horizon);
  else if (inputs == 1 && states == 5)
    stages_.template emplace<detail::CondensedStages<Scalar, 5, 1>>(horizon);
  else if (inputs == 2 && states == 5)
    stages_.template emplace<detail::CondensedStages<Scalar, 5, 2>>(horizon, accel_lag);
  else if (inputs == 2 && states == 6)
    stages_.template emplace<detail::CondensedStages<Scalar, 6, 2>>(horizon, accel_lag);
  else if (inputs == 2 && states == 7 && accel_lag)
    stages_.template emplace<detail::CondensedStages<Scalar, 7, 2>>(horizon, true);
  else
    throw std::invalid_argument("Condenser: no model has " + std::to_string(states) +
                                " states and " + std::to_string(inputs) +
                                " inputs (2 to 5 states and 1 input; 3 to 6 and 2)");
  layout_ = OcpLayout(horizon, points_per_side, inputs);
  n_ = horizon;
  states_ = states;
  inputs_ = inputs;
  accel_lag_ = accel_lag;
  gain_e_y_.setZero(layout_.body_points(), n_);
  gain_e_psi_.setZero(layout_.body_points(), n_);
  lon_.resize(n_);
  have_structure_ = false;
}

template <typename Scalar>
std::uint32_t Condenser<Scalar>::condense(const LinearModelSequence<Scalar>& model,
                                          const AugmentedVector& xa0, const StageData<Scalar>& data,
                                          const CostWeights<Scalar>& w, QpProblem<Scalar>& qp) {
  eigen_assert(model.size() == n_ && qp.num_variables() == num_variables() &&
               qp.num_constraints() == num_constraints() && xa0.size() == augmented_size());
  eigen_assert(data.body_gain_e_y.rows() == layout_.body_points() &&
               data.body_gain_e_y.cols() == n_ && data.body_gain_e_psi.cols() == n_);
  std::uint32_t mask = kQpUpdateGradient | kQpUpdateBounds;
  visit(*this, [&](auto& st) {
    using Stages = std::decay_t<decltype(st)>;
    const bool same_stages = st.load(model);
    bool same = have_structure_ && w == weights_ && same_bits(data.body_gain_e_y, gain_e_y_) &&
                same_bits(data.body_gain_e_psi, gain_e_psi_) && same_stages;
    if constexpr (Stages::kLongitudinal)
      same = same && data.speed_scale == speed_scale_ && lon_.same_as(data);
    const auto cw = condensing_weights<Stages::NA, Stages::kInputs>(w, data.speed_scale);
    if (!same) {
      weights_ = w;
      gain_e_y_ = data.body_gain_e_y;
      gain_e_psi_ = data.body_gain_e_psi;
      if constexpr (Stages::kLongitudinal) {
        speed_scale_ = data.speed_scale;
        lon_.assign(data);
      }
      st.build_structure(cw, gain_e_y_, gain_e_psi_, lon_, layout_, qp);
      have_structure_ = true;
      mask |= kQpUpdateHessian | kQpUpdateConstraints;
    }
    st.build_vectors(xa0, data, cw, layout_, qp);
  });
  return mask;
}

template <typename Scalar>
void Condenser<Scalar>::predict(const VectorX<Scalar>& z, MatrixX<Scalar>& states) const {
  eigen_assert(states.cols() == n_ && states.rows() == augmented_size() &&
               z.size() >= layout_.num_variables());
  visit(*this, [&](const auto& st) { st.predict(z, layout_, states); });
}

template <typename Scalar>
Scalar Condenser<Scalar>::stage_violation(const MatrixX<Scalar>& states,
                                          const StageData<Scalar>& data, Index k) const {
  const Scalar ey = states(0, k), epsi = states(1, k), u = states(steering_index(), k);
  Scalar v = std::max(std::abs(u) - data.max_steer, Scalar(0));
  for (Index p = 0; p < data.body_bound.rows(); ++p)
    v = std::max(v, data.body_violation(p, k, ey, epsi));
  if (layout_.longitudinal()) {
    // The speed above its bound [m/s] and the linearised lateral acceleration above its limit
    // [m/s^2].
    const Scalar e = states(energy_index(), k);
    const Scalar wheel = states(lateral_row_state(), k);
    const Scalar row = e - data.energy_accel_gain(k) * states(accel_state_index(), k);
    const Scalar speed = std::sqrt(std::max(Scalar(2) * row, Scalar(0)));
    const Scalar limit = std::sqrt(Scalar(2) * std::max(data.energy_max(k), Scalar(0)));
    const Scalar w = data.lat_gain_wheel(k) * wheel;
    const Scalar upper = data.lat_upper_constant(k) + data.lat_upper_gain_energy(k) * e + w;
    const Scalar lower = data.lat_lower_constant(k) + data.lat_lower_gain_energy(k) * e + w;
    v = std::max({v, speed - limit, upper - data.max_lat_accel, -data.max_lat_accel - lower});
  }
  return v;
}

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::Condenser<double>;
extern template class pathmpc::Condenser<float>;
#endif
