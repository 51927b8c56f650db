// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file condense.hpp
/// Condensing of the steering-increment MPC problem into the dense QP of qp/problem.hpp:
/// docs/formulation.md §10 (cost and constraints; thesis Eq. (10a)-(10e)), §11 (slacks and the
/// exact penalty) and §13 (condensing; thesis Eq. (14)-(19), here without the states as variables
/// and without the matrix powers of Eq. (16)).
///
/// Decision vector z = (du_0 .. du_{N-1}, eps_steer, eps_near, eps_corridor), n = N + 3.
/// Augmented state xa_k = (e_y, e_psi, u_{k-1}); xa_{k+1} = Aa_k xa_k + Ba_k du_k + ca_k.
/// Cost (docs/formulation.md §10; thesis Eq. (10a), generalised):
///     sum_{k=1..N} Q1 (e_y,k - eref_{k-1})^2 + Q2 e_psi,k^2 + Q4 (u_{k-1} - uref_{k-1})^2
///     + R du_{k-1}^2
///     + terminal (Qt1 (e_y,N - eref_{N-1})^2 + Qt2 e_psi,N^2) + sum_groups (rho eps + q_eps
///     eps^2),
/// so that 1/2 z'Hz + g'z + objective_constant equals it exactly.
/// General rows (m = (2 + 2P) N for P body points per side), grouped so that a working set
/// shifts by one stage within each group (the indices of z, of the rows and of the working set
/// belong to OcpLayout, ocp_layout.hpp):
///     [0, N)    u_k - eps_steer <= u_max          (steering, upper; soft)
///     [N, 2N)   u_k + eps_steer >= -u_max         (steering, lower; soft)
///     then one group per body point p: e_p,k+1 + eps_corr >= lb_p,k (right side) or
///               e_p,k+1 - eps_corr <= ub_p,k (left side), with the point's linearised offset
///               e_p = const_p,k + gain_e_y_p,k e_y + gain_e_psi_p,k e_psi (soft;
///               docs/formulation.md §12, "Body constraints")
/// Simple bounds: |du_k| <= du_max (hard), eps >= 0.
///
/// H and A are built by O(N^2) recursions (forward Gamma columns, backward Riccati-like sums),
/// never by forming matrix powers or dense products of the stacked matrices. When the stage
/// matrices (A_k, B_k) and the weights are bit-for-bit those of the previous call, H and A are
/// kept and only g, the bounds and the constant are refreshed; the returned update mask says so.

#include <pathmpc/detail/validate.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/ocp_layout.hpp>
#include <pathmpc/qp/problem.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {

/// Weights of the MPC cost. Units: Q1 [1/m^2], Q2, Q4, R [1/rad^2]; all >= 0 (the cost is
/// dimensionless). Defaults: the thesis's experiments (Q1 0.8, Q2 0.03, Q4 0.0015, R 0.1).
/// See docs/formulation.md §10-11; thesis Eq. (10a) (its Q3 eps^2 is replaced by rho eps +
/// q_eps eps^2 per constraint group).
template <typename Scalar>
struct CostWeights {
  Scalar e_y{Scalar(0.8)};              ///< Q1, lateral offset
  Scalar e_psi{Scalar(0.03)};           ///< Q2, heading error
  Scalar steer{Scalar(0.0015)};         ///< Q4, steering (relative to the reference steering)
  Scalar steer_rate{Scalar(0.1)};       ///< R, steering increment per step, > 0
  Scalar terminal_e_y{Scalar(0)};       ///< extra weight on e_y at the last stage
  Scalar terminal_e_psi{Scalar(0)};     ///< extra weight on e_psi at the last stage
  Scalar slack_linear{Scalar(1000)};    ///< rho: exact-penalty weight of each slack, >= 0
  Scalar slack_quadratic{Scalar(100)};  ///< q_eps: quadratic weight of each slack, > 0

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const {
    const char* owner = "CostWeights";
    detail::require_non_negative(owner, "e_y", double(e_y));
    detail::require_non_negative(owner, "e_psi", double(e_psi));
    detail::require_non_negative(owner, "steer", double(steer));
    detail::require_positive(owner, "steer_rate", double(steer_rate));
    detail::require_non_negative(owner, "terminal_e_y", double(terminal_e_y));
    detail::require_non_negative(owner, "terminal_e_psi", double(terminal_e_psi));
    detail::require_non_negative(owner, "slack_linear", double(slack_linear));
    detail::require_positive(owner, "slack_quadratic", double(slack_quadratic));
  }

  /// True when every weight is exactly equal (the Condenser's test for reusing H and A).
  bool operator==(const CostWeights& o) const {
    return e_y == o.e_y && e_psi == o.e_psi && steer == o.steer && steer_rate == o.steer_rate &&
           terminal_e_y == o.terminal_e_y && terminal_e_psi == o.terminal_e_psi &&
           slack_linear == o.slack_linear && slack_quadratic == o.slack_quadratic;
  }
  /// Negation of operator==.
  bool operator!=(const CostWeights& o) const { return !(*this == o); }
};

/// Per-stage data of one MPC problem; every vector has N entries, entry k refers to the state
/// xa_{k+1} (arc length s_0 + (k+1) ds) or to the input u_k. The corridor bounds points of the
/// body (OcpLayout's order: P per side, the right side first): point p has the linearised lateral
/// offset
///     e_p,k+1 = body_constant(p, k) + body_gain_e_y(p, k) e_y,k+1
///               + body_gain_e_psi(p, k) e_psi,k+1
/// and stays above body_bound(p, k) (right side, p < P) or below it (left side),
/// docs/formulation.md §12, "Body constraints". With the defaults of resize() every point is the
/// reference point itself, and with set_corridor() the rows are the thesis's bounds on e_y (its
/// Eq. (19)).
template <typename Scalar>
struct StageData {
  MatrixX<Scalar> body_bound;       ///< [m] 2P x N: lb (right side) or ub (left side), may be inf
  MatrixX<Scalar> body_constant;    ///< [m] 2P x N: offset of point p at e_y = e_psi = 0
  MatrixX<Scalar> body_gain_e_y;    ///< 2P x N: d e_p / d e_y
  MatrixX<Scalar> body_gain_e_psi;  ///< [m/rad] 2P x N: d e_p / d e_psi
  VectorX<Scalar>
      steer_reference;  ///< uref_k [rad] that Q4 measures u_k against (0 or atan(l kappa))
  /// eref_k [m] that Q1 (and the terminal weight) measures e_y,k+1 against: 0 (the path), or
  /// where an obstacle ahead will need the vehicle (the controller's preview, formulation §12)
  VectorX<Scalar> e_y_reference;
  Scalar max_steer{Scalar(30) * pi<Scalar>() / Scalar(180)};  ///< u_max [rad], soft
  Scalar max_steer_increment{pi<Scalar>() / Scalar(60)};      ///< du_max [rad] per step, hard

  StageData() = default;
  /// Data for n stages and points_per_side points per side, initialised as by resize().
  explicit StageData(Index n, Index points_per_side = 2) { resize(n, points_per_side); }
  /// Sizes everything to n stages and 2 points_per_side body points (allocates): no corridor
  /// bounds (-inf / +inf), every point at the reference point (constant 0, gains 1 and 0) and
  /// steering reference 0; max_steer and max_steer_increment are kept.
  /// @pre n >= 0, points_per_side >= 1.
  void resize(Index n, Index points_per_side = 2) {
    points_per_side_ = points_per_side;
    const Index p = 2 * points_per_side;
    body_bound.resize(p, n);
    body_bound.topRows(points_per_side).setConstant(-infinity<Scalar>());
    body_bound.bottomRows(points_per_side).setConstant(infinity<Scalar>());
    body_constant.setZero(p, n);
    body_gain_e_y.setOnes(p, n);
    body_gain_e_psi.setZero(p, n);
    steer_reference.setZero(n);
    e_y_reference.setZero(n);
  }

  /// P, the body points per side.
  Index points_per_side() const { return points_per_side_; }
  /// Sets the bounds of stage k: `lower` for every right-side point, `upper` for every left one.
  void set_corridor(Index k, Scalar lower, Scalar upper) {
    body_bound.col(k).head(points_per_side_).setConstant(lower);
    body_bound.col(k).tail(points_per_side_).setConstant(upper);
  }
  /// The linearised offset [m] of body point p at stage k for the state (e_y, e_psi).
  Scalar body_offset(Index p, Index k, Scalar e_y, Scalar e_psi) const {
    return body_constant(p, k) + body_gain_e_y(p, k) * e_y + body_gain_e_psi(p, k) * e_psi;
  }
  /// How far [m] body point p at stage k is beyond its bound for the state (e_y, e_psi); <= 0
  /// when the bound is met.
  Scalar body_violation(Index p, Index k, Scalar e_y, Scalar e_psi) const {
    const Scalar e = body_offset(p, k, e_y, e_psi);
    return p >= points_per_side_ ? e - body_bound(p, k) : body_bound(p, k) - e;
  }

 private:
  Index points_per_side_{2};
};

/// Builds the condensed QP of one MPC step into preallocated storage.
template <typename Scalar>
class Condenser {
 public:
  /// 3 x 1 augmented state xa = (e_y [m], e_psi [rad], u_prev [rad]).
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  /// 3 x 3 augmented stage matrix.
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;

  Condenser() = default;
  /// Allocates everything for a horizon of N >= 1 stages and P = points_per_side >= 1 body points
  /// per side. @throws std::invalid_argument.
  explicit Condenser(Index horizon, Index points_per_side = 2) {
    reserve(horizon, points_per_side);
  }

  /// Allocates everything for a horizon of N = horizon stages and P = points_per_side body points
  /// per side, and forgets the cached H and A.
  /// @throws std::invalid_argument when horizon < 1 or points_per_side < 1.
  void reserve(Index horizon, Index points_per_side = 2) {
    if (horizon < 1)
      throw std::invalid_argument("Condenser: horizon must be >= 1, got " +
                                  std::to_string(horizon));
    layout_ = OcpLayout(horizon, points_per_side);
    n_ = horizon;
    gamma_t_.setZero(n_, 3 * n_);
    aa_.assign(static_cast<std::size_t>(n_), Matrix3::Zero());
    ba_.assign(static_cast<std::size_t>(n_), Vector3::Zero());
    ca_.assign(static_cast<std::size_t>(n_), Vector3::Zero());
    p_.assign(static_cast<std::size_t>(n_ + 1), Matrix3::Zero());
    free_.setZero(3, n_ + 1);
    lambda_.setZero(3, n_ + 1);
    gain_e_y_.setZero(layout_.body_points(), n_);
    gain_e_psi_.setZero(layout_.body_points(), n_);
    have_structure_ = false;
  }

  /// N, the number of stages (0 before reserve()).
  Index horizon() const { return n_; }
  /// Where the variables and rows of the QP sit (the one owner of these indices).
  const OcpLayout& layout() const { return layout_; }
  /// n = N + 3: the N steering increments and the three slacks.
  Index num_variables() const { return layout_.num_variables(); }
  /// m = (2 + 2P) N general rows.
  Index num_constraints() const { return layout_.num_constraints(); }

  /// Forgets the cached H and A so that the next condense() rebuilds them.
  void invalidate() { have_structure_ = false; }

  /// Writes the QP for the stage models `model` (N stages), the initial augmented state
  /// xa0 = (e_y, e_psi, u_prev), the stage data and the weights into `qp` (which must have been
  /// resized to num_variables() x num_constraints(); `data` sized for N stages and P points per
  /// side). Returns the QpUpdate mask of what changed: H and A are rebuilt unless the stage
  /// matrices, the body points' gains and the weights are
  /// bit-for-bit those of the previous call. Allocation-free. See docs/formulation.md §13; the
  /// dense counterpart of thesis Eq. (14)-(19).
  std::uint32_t condense(const LinearModelSequence<Scalar>& model, const Vector3& xa0,
                         const StageData<Scalar>& data, const CostWeights<Scalar>& w,
                         QpProblem<Scalar>& qp);

  /// Predicted augmented states xa_1..xa_N (3 x N) for the decision vector z, by the same
  /// linear model the QP was built from: X = Gamma dU + free response (docs/formulation.md §13,
  /// "Prediction"; the condensed form of thesis Eq. (16)).
  void predict(const VectorX<Scalar>& z, Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& states) const {
    eigen_assert(states.cols() == n_ && z.size() >= n_);
    // The forward recursion xa_{k+1} = Aa_k xa_k + Ba_k du_k + ca_k: O(N), the same model as
    // Gamma dU + free response (which would cost O(N^2)).
    Vector3 x = free_.col(0);
    for (Index k = 0; k < n_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      x = (aa_[i] * x + ba_[i] * z(layout_.increment(k)) + ca_[i]).eval();
      states.col(k) = x;
    }
  }

  /// Largest violation [m or rad] of the hard (un-slacked) steering and corridor limits of stage k
  /// for the predicted states (3 x N): the steering limit and every body point's bound, by the
  /// linearised offsets the QP was built from — positive where the solution used the slack
  /// (docs/formulation.md §11).
  static Scalar stage_violation(const Eigen::Matrix<Scalar, 3, Eigen::Dynamic>& states,
                                const StageData<Scalar>& data, Index k) {
    const Scalar ey = states(0, k), epsi = states(1, k), u = states(2, k);
    Scalar v = std::max(std::abs(u) - data.max_steer, Scalar(0));
    for (Index p = 0; p < data.body_bound.rows(); ++p)
      v = std::max(v, data.body_violation(p, k, ey, epsi));
    return v;
  }

 private:
  // H and A: O(N^2) via Gamma columns (forward) and P_m = Q_m + Aa_m' P_{m+1} Aa_m (backward).
  // docs/formulation.md §13, "Hessian"; replaces the stacked matrices of thesis Eq. (16).
  void build_structure(QpProblem<Scalar>& qp);

  // g, bounds and the constant: O(N) via the free response and lambda_m = Q_m d_m + Aa_m'
  // lambda_{m+1} (docs/formulation.md §13, "Gradient and constant").
  void build_vectors(const Vector3& xa0, const StageData<Scalar>& data, QpProblem<Scalar>& qp);

  // diag(Q1, Q2, Q4) of state xa_m, plus the terminal weights at m = N.
  Matrix3 stage_weight(Index m) const {
    Matrix3 q = Matrix3::Zero();
    q(0, 0) = weights_.e_y + (m == n_ ? weights_.terminal_e_y : Scalar(0));
    q(1, 1) = weights_.e_psi + (m == n_ ? weights_.terminal_e_psi : Scalar(0));
    q(2, 2) = weights_.steer;
    return q;
  }

  Index n_{0};
  OcpLayout layout_{};
  CostWeights<Scalar> weights_{};
  bool have_structure_{false};
  MatrixX<Scalar> gamma_t_;      // N x 3N: block (j, k) = (d xa_{k+1} / d du_j)'
  std::vector<Matrix3> aa_, p_;  // augmented stage matrices; backward sums P_m
  std::vector<Vector3> ba_, ca_;
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> free_;    // free response xa_0..xa_N (dU = 0)
  Eigen::Matrix<Scalar, 3, Eigen::Dynamic> lambda_;  // backward gradient sums
  MatrixX<Scalar> gain_e_y_, gain_e_psi_;            // the body points' rows in A (2P x N)
};

template <typename Scalar>
std::uint32_t Condenser<Scalar>::condense(const LinearModelSequence<Scalar>& model,
                                          const Vector3& xa0, const StageData<Scalar>& data,
                                          const CostWeights<Scalar>& w, QpProblem<Scalar>& qp) {
  eigen_assert(model.size() == n_ && qp.num_variables() == num_variables() &&
               qp.num_constraints() == num_constraints());
  eigen_assert(data.body_gain_e_y.rows() == layout_.body_points() &&
               data.body_gain_e_y.cols() == n_ && data.body_gain_e_psi.cols() == n_);
  bool same = have_structure_ && w == weights_ && data.body_gain_e_y == gain_e_y_ &&
              data.body_gain_e_psi == gain_e_psi_;
  for (Index k = 0; k < n_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const AugmentedStage<Scalar> st = model.augmented(k);
    same = same && st.A == aa_[i] && st.B == ba_[i];
    aa_[i] = st.A;
    ba_[i] = st.B;
    ca_[i] = st.c;
  }
  std::uint32_t mask = kQpUpdateGradient | kQpUpdateBounds;
  if (!same) {
    weights_ = w;
    gain_e_y_ = data.body_gain_e_y;
    gain_e_psi_ = data.body_gain_e_psi;
    build_structure(qp);
    have_structure_ = true;
    mask |= kQpUpdateHessian | kQpUpdateConstraints;
  }
  build_vectors(xa0, data, qp);
  return mask;
}

template <typename Scalar>
void Condenser<Scalar>::build_structure(QpProblem<Scalar>& qp) {
  const Index n = n_;
  // Stage by stage: Gamma_{k,j} = Aa_k Gamma_{k-1,j} for all j < k at once, stored transposed
  // so that the product runs down contiguous columns of length k (running j outer instead makes
  // each 3 x 3 product wait for the previous one).
  for (Index k = 0; k < n; ++k) {
    if (k > 0)
      gamma_t_.block(0, 3 * k, k, 3).noalias() =
          gamma_t_.block(0, 3 * (k - 1), k, 3)
              .lazyProduct(aa_[static_cast<std::size_t>(k)].transpose());
    gamma_t_.template block<1, 3>(k, 3 * k) = ba_[static_cast<std::size_t>(k)].transpose();
  }
  p_[static_cast<std::size_t>(n)] = stage_weight(n);
  for (Index m = n - 1; m >= 1; --m) {
    const auto i = static_cast<std::size_t>(m);
    p_[i].noalias() = aa_[i].transpose() * p_[i + 1] * aa_[i];
    p_[i] += stage_weight(m);
  }
  // Column by column (contiguous writes), then mirrored: H is exactly symmetric.
  // H_ij = 2 Gamma_{j+1,i}' P_{j+1} Ba_j for i <= j (z's first N entries are the du_j).
  const OcpLayout& L = layout_;
  for (Index j = 0; j < n; ++j) {
    const Vector3 v =
        Scalar(2) * (p_[static_cast<std::size_t>(j + 1)] * ba_[static_cast<std::size_t>(j)]);
    qp.H.col(j).head(j + 1).noalias() = gamma_t_.block(0, 3 * j, j + 1, 3) * v;
    qp.H(j, j) += Scalar(2) * weights_.steer_rate;
    qp.H.col(j).tail(L.num_variables() - j - 1).setZero();
  }
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < j; ++i) qp.H(j, i) = qp.H(i, j);
  for (Index e = L.steer_slack(); e < L.num_variables(); ++e) {
    qp.H.col(e).setZero();
    qp.H(e, e) = Scalar(2) * weights_.slack_quadratic;
  }

  // A, column by column: the increment du_j acts on stages k >= j only; a body point's row is
  // its gains times the e_y and e_psi rows of Gamma.
  for (Index j = 0; j < n; ++j) {
    auto col = qp.A.col(L.increment(j));
    for (Index g = 0; g < L.row_groups(); ++g) col.segment(L.group_row(g, 0), j).setZero();
    for (Index k = j; k < n; ++k) {
      const Scalar u = gamma_t_(j, 3 * k + 2), ey = gamma_t_(j, 3 * k);
      const Scalar epsi = gamma_t_(j, 3 * k + 1);
      col(L.row(RowGroup::steer_upper, k)) = u;
      col(L.row(RowGroup::steer_lower, k)) = u;
      for (Index p = 0; p < L.body_points(); ++p)
        col(L.body_row(p, k)) = gain_e_y_(p, k) * ey + gain_e_psi_(p, k) * epsi;
    }
  }
  for (Index e = L.steer_slack(); e < L.num_variables(); ++e) qp.A.col(e).setZero();
  auto steer_slack = qp.A.col(L.steer_slack());
  steer_slack.segment(L.row(RowGroup::steer_upper, 0), n).setConstant(Scalar(-1));
  steer_slack.segment(L.row(RowGroup::steer_lower, 0), n).setConstant(Scalar(1));
  for (Index k = 0; k < n; ++k)
    for (Index p = 0; p < L.body_points(); ++p)
      qp.A(L.body_row(p, k), L.corridor_slack(k)) =
          L.body_point_is_left(p) ? Scalar(-1) : Scalar(1);
}

template <typename Scalar>
void Condenser<Scalar>::build_vectors(const Vector3& xa0, const StageData<Scalar>& data,
                                      QpProblem<Scalar>& qp) {
  const Index n = n_;
  free_.col(0) = xa0;
  for (Index k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    free_.col(k + 1).noalias() = aa_[i] * free_.col(k);
    free_.col(k + 1) += ca_[i];
  }
  Scalar constant = 0;
  for (Index m = n; m >= 1; --m) {
    Vector3 d = free_.col(m);
    d(0) -= data.e_y_reference(m - 1);
    d(2) -= data.steer_reference(m - 1);
    const Vector3 qd = stage_weight(m) * d;
    constant += d.dot(qd);
    lambda_.col(m) = qd;
    if (m < n)
      lambda_.col(m).noalias() += aa_[static_cast<std::size_t>(m)].transpose() * lambda_.col(m + 1);
  }
  const OcpLayout& L = layout_;
  for (Index i = 0; i < n; ++i)
    qp.g(L.increment(i)) = Scalar(2) * ba_[static_cast<std::size_t>(i)].dot(lambda_.col(i + 1));
  qp.g.tail(OcpLayout::kSlacks).setConstant(weights_.slack_linear);
  qp.objective_constant = constant;

  const Scalar inf = infinity<Scalar>();
  for (Index k = 0; k < n; ++k) {
    const Scalar u_free = free_(2, k + 1);
    const Index su = L.row(RowGroup::steer_upper, k), sl = L.row(RowGroup::steer_lower, k);
    qp.lbA(su) = -inf;
    qp.ubA(su) = data.max_steer - u_free;
    qp.lbA(sl) = -data.max_steer - u_free;
    qp.ubA(sl) = inf;
    for (Index p = 0; p < L.body_points(); ++p) {
      const Index r = L.body_row(p, k);
      const Scalar e_free = data.body_offset(p, k, free_(0, k + 1), free_(1, k + 1));
      const bool left = L.body_point_is_left(p);
      qp.lbA(r) = left ? -inf : data.body_bound(p, k) - e_free;  // -inf stays -inf
      qp.ubA(r) = left ? data.body_bound(p, k) - e_free : inf;   // +inf stays +inf
    }
    qp.lb(L.increment(k)) = -data.max_steer_increment;
    qp.ub(L.increment(k)) = data.max_steer_increment;
  }
  qp.lb.tail(OcpLayout::kSlacks).setZero();
  qp.ub.tail(OcpLayout::kSlacks).setConstant(inf);
}

}  // namespace pathmpc

#ifdef PATHMPC_EXTERN_TEMPLATES
// Compiled once, in the file that expands PATHMPC_INSTANTIATE (instantiate.hpp).
extern template class pathmpc::Condenser<double>;
extern template class pathmpc::Condenser<float>;
#endif
