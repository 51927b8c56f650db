// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file condense/condensed_stages.hpp
/// The condensing recursions of docs/formulation.md §13 for a model of NX states and NU inputs,
/// with fixed-size stage matrices: Condenser (condense.hpp) holds one of these for the model's
/// sizes and writes the QP through OcpLayout. Augmented state xa = (x, u_prev), NA = NX + NU
/// entries; e_y and e_psi are its first two, the steering command's u_prev is entry NX. With
/// NU = 2 the second input is the acceleration: E = v^2/2 follows the lateral states (entry
/// NX - 1, or NX - 2 when the actual acceleration alpha of a lagging actuator is the last state)
/// and the acceleration's a_prev is entry NX + 1 (docs/formulation.md §17). The same (NX, NU)
/// then holds two layouts (NX = 5: the dynamic model with E, or the lagged bicycle with E and
/// alpha), so the indices that differ are members set by the constructor, not constants: one
/// kernel per size serves both.

#include <pathmpc/discretise.hpp>
#include <pathmpc/ocp_layout.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/stage_data.hpp>

#include <vector>

namespace pathmpc::detail {

/// The gains of the longitudinal rows that enter A (the Condenser's copy, compared bit for bit to
/// decide whether A changed).
template <typename Scalar>
struct LongitudinalGains {
  VectorX<Scalar> lat_upper_energy, lat_lower_energy, lat_wheel;  ///< StageData's lat_* gains
  VectorX<Scalar> energy_accel;                                   ///< StageData::energy_accel_gain

  void resize(Index n) {
    lat_upper_energy.setZero(n);
    lat_lower_energy.setZero(n);
    lat_wheel.setZero(n);
    energy_accel.setZero(n);
  }
  /// True when every gain equals data's, bit for bit.
  bool same_as(const StageData<Scalar>& d) const {
    return lat_upper_energy == d.lat_upper_gain_energy &&
           lat_lower_energy == d.lat_lower_gain_energy && lat_wheel == d.lat_gain_wheel &&
           energy_accel == d.energy_accel_gain;
  }
  /// Copies data's gains (allocation-free at the same size).
  void assign(const StageData<Scalar>& d) {
    lat_upper_energy = d.lat_upper_gain_energy;
    lat_lower_energy = d.lat_lower_gain_energy;
    lat_wheel = d.lat_gain_wheel;
    energy_accel = d.energy_accel_gain;
  }
};

/// The weights of the condensed cost on the augmented state (diagonal) and on the increments.
template <typename Scalar, int NA, int NU>
struct CondensingWeights {
  Eigen::Matrix<Scalar, NA, 1> state;      ///< diag of the weight of xa_m, 1 <= m < N
  Eigen::Matrix<Scalar, NA, 1> terminal;   ///< diag of the weight of xa_N
  Eigen::Matrix<Scalar, NU, 1> increment;  ///< weight of each input's increment (R)
  Scalar slack_linear{0};                  ///< rho of every slack
  Scalar slack_quadratic{0};               ///< q_eps of every slack
};

/// Stage matrices, Gamma columns and the backward sums of one horizon, for NX states and NU
/// inputs. Storage is sized by the constructor; every other function is allocation-free.
template <typename Scalar, int NX, int NU>
class CondensedStages {
 public:
  static constexpr int NA = NX + NU;              ///< augmented states
  static constexpr int kInputs = NU;              ///< the model's inputs
  static constexpr int kSteer = NX;               ///< index of the steering command's u_prev in xa
  static constexpr bool kLongitudinal = NU == 2;  ///< the second input is the acceleration
  static constexpr int kAccel = NX + 1;           ///< a_prev's index in xa (kLongitudinal only)
  using MatA = Eigen::Matrix<Scalar, NA, NA>;     ///< augmented stage matrix
  using MatB = Eigen::Matrix<Scalar, NA, NU>;     ///< augmented input matrix
  using VecA = Eigen::Matrix<Scalar, NA, 1>;      ///< augmented state
  using Weights = CondensingWeights<Scalar, NA, NU>;  ///< the cost's weights

  /// Storage for a horizon of n >= 1 stages. `accel_lag` (NU = 2 only): the model's last state is
  /// the actual acceleration alpha of a lagging actuator, after E (docs/formulation.md §17,
  /// "Acceleration actuator").
  explicit CondensedStages(Index n, bool accel_lag = false)
      : lateral_(NX - (kLongitudinal ? (accel_lag ? 2 : 1) : 0)),
        energy_(lateral_),
        rate_(kLongitudinal && accel_lag ? lateral_ + 1 : kAccel),
        wheel_(lateral_ >= 4 ? lateral_ - 1 : (lateral_ == 3 ? 2 : NX)),
        n_(n),
        gamma_t_(MatrixX<Scalar>::Zero(NU * n, NA * n)),
        aa_(static_cast<std::size_t>(n), MatA::Zero()),
        p_(static_cast<std::size_t>(n + 1), MatA::Zero()),
        ba_(static_cast<std::size_t>(n), MatB::Zero()),
        ca_(static_cast<std::size_t>(n), VecA::Zero()),
        free_(Eigen::Matrix<Scalar, NA, Eigen::Dynamic>::Zero(NA, n + 1)),
        reference_(Eigen::Matrix<Scalar, NA, Eigen::Dynamic>::Zero(NA, n + 1)) {}

  /// The model's lateral states: 2 or 3 (the kinematic bicycle, with the lag's wheel angle
  /// third), 4 or 5 (the dynamic model: v_y and r after them).
  Index lateral_states() const { return lateral_; }
  /// E's index in xa (NU = 2 only): right after the lateral states.
  Index energy_index() const { return energy_; }
  /// The index in xa of the acceleration at a stage's end that the stop row's interpolation
  /// takes (NU = 2 only): alpha with the actuator's lag, else the command a_prev.
  Index rate_index() const { return rate_; }
  /// The state the lateral-acceleration rows bound (docs/formulation.md §17-18): the yaw rate of
  /// the dynamic model (its last lateral state), else the wheel angle, the lag's state or the
  /// command.
  Index wheel_index() const { return wheel_; }

  /// Takes the model's stages in the augmented form [A B; 0 I], [B; I], [c; 0] (thesis Eq.
  /// (13)). Returns true when every Aa_k and Ba_k equals, bit for bit, the one stored before.
  bool load(const LinearModelSequence<Scalar>& model) {
    eigen_assert(model.size() == n_ && model.num_states() == NX && model.num_inputs() == NU);
    bool same = true;
    for (Index k = 0; k < n_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      MatA a = MatA::Zero();
      a.template topLeftCorner<NX, NX>() = model.A[i];
      a.template topRightCorner<NX, NU>() = model.B[i];
      a.template bottomRightCorner<NU, NU>().setIdentity();
      MatB b;
      b.template topRows<NX>() = model.B[i];
      b.template bottomRows<NU>().setIdentity();
      VecA c = VecA::Zero();
      c.template head<NX>() = model.c[i];
      same = same && a == aa_[i] && b == ba_[i];
      aa_[i] = a;
      ba_[i] = b;
      ca_[i] = c;
    }
    return same;
  }

  /// H and A (docs/formulation.md §13, "Hessian"): O(N^2) via Gamma columns (forward) and
  /// P_m = Q_m + Aa_m' P_{m+1} Aa_m (backward); replaces the stacked matrices of thesis Eq. (16).
  /// gain_e_y / gain_e_psi: the body points' rows (2P x N); `lon`: the longitudinal rows'
  /// gains (used with the acceleration only).
  void build_structure(const Weights& w, const MatrixX<Scalar>& gain_e_y,
                       const MatrixX<Scalar>& gain_e_psi, const LongitudinalGains<Scalar>& lon,
                       const OcpLayout& L, QpProblem<Scalar>& qp) {
    build_gamma();
    build_hessian(w, L, qp);
    build_constraints(gain_e_y, gain_e_psi, L, qp);
    if constexpr (kLongitudinal) build_longitudinal_constraints(lon, L, qp);
  }

  /// g, the bounds and the constant (docs/formulation.md §13, "Gradient and constant"): O(N) via
  /// the free response and lambda_m = Q_m d_m + Aa_m' lambda_{m+1}.
  void build_vectors(const VecA& xa0, const StageData<Scalar>& data, const Weights& w,
                     const OcpLayout& L, QpProblem<Scalar>& qp);

  /// Predicted augmented states xa_1..xa_N (NA x N) for z by the forward recursion
  /// xa_{k+1} = Aa_k xa_k + Ba_k du_k + ca_k (the same model as Gamma dU + free response, in
  /// O(N) instead of O(N^2)); starts from the xa0 of the last build_vectors().
  void predict(const VectorX<Scalar>& z, const OcpLayout& L, MatrixX<Scalar>& states) const {
    VecA x = free_.col(0);
    for (Index k = 0; k < n_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if constexpr (NU == 1) {
        x = (aa_[i] * x + ba_[i] * z(L.increment(k)) + ca_[i]).eval();
      } else {
        Eigen::Matrix<Scalar, NU, 1> du;
        for (Index j = 0; j < NU; ++j) du(j) = z(L.increment(k, j));
        x = (aa_[i] * x + ba_[i] * du + ca_[i]).eval();
      }
      for (Index r = 0; r < NA; ++r)
        states(r, k) = x(r);  // coefficient-wise: no packet
                              // access past a short dynamic column
    }
  }

 private:
  MatA stage_weight(const Weights& w, Index m) const {
    MatA q = MatA::Zero();
    q.diagonal() = m == n_ ? w.terminal : w.state;
    return q;
  }

  // Stage by stage: Gamma_{k,j} = Aa_k Gamma_{k-1,j} for all j < k at once, stored transposed
  // so that the product runs down contiguous columns (running j outer instead makes each small
  // product wait for the previous one).
  void build_gamma() {
    for (Index k = 0; k < n_; ++k) {
      const auto i = static_cast<std::size_t>(k);
      if (k > 0)
        gamma_t_.block(0, NA * k, NU * k, NA).noalias() =
            gamma_t_.block(0, NA * (k - 1), NU * k, NA).lazyProduct(aa_[i].transpose());
      gamma_t_.template block<NU, NA>(NU * k, NA * k) = ba_[i].transpose();
    }
  }

  // Column by column (contiguous writes), then mirrored: H is exactly symmetric.
  // H_(j,i),(l,i') = 2 Gamma_{l+1,j}' P_{l+1} Ba_l for j <= l.
  void build_hessian(const Weights& w, const OcpLayout& L, QpProblem<Scalar>& qp) {
    p_[static_cast<std::size_t>(n_)] = stage_weight(w, n_);
    for (Index m = n_ - 1; m >= 1; --m) {
      const auto i = static_cast<std::size_t>(m);
      p_[i].noalias() = aa_[i].transpose() * p_[i + 1] * aa_[i];
      p_[i] += stage_weight(w, m);
    }
    const Index nv = L.num_variables(), inputs = NU * n_;
    for (Index j = 0; j < n_; ++j) {
      const auto i = static_cast<std::size_t>(j);
      const MatB v = Scalar(2) * (p_[i + 1] * ba_[i]);
      for (Index u = 0; u < NU; ++u) {
        const Index col = L.increment(j, u);
        const VecA vu = v.col(u);
        qp.H.col(col).head(NU * (j + 1)).noalias() =
            gamma_t_.block(0, NA * j, NU * (j + 1), NA) * vu;
        qp.H(col, col) += Scalar(2) * w.increment(u);
        qp.H.col(col).tail(nv - col - 1).setZero();
      }
    }
    for (Index j = 0; j < inputs; ++j)
      for (Index i = 0; i < j; ++i) qp.H(j, i) = qp.H(i, j);
    for (Index e = L.steer_slack(); e < nv; ++e) {
      qp.H.col(e).setZero();
      qp.H(e, e) = Scalar(2) * w.slack_quadratic;
    }
  }

  // A, column by column: the increment du_j acts on stages k >= j only; a body point's row is
  // its gains times the e_y and e_psi rows of Gamma, a steering row the command's.
  void build_constraints(const MatrixX<Scalar>& gain_e_y, const MatrixX<Scalar>& gain_e_psi,
                         const OcpLayout& L, QpProblem<Scalar>& qp) {
    for (Index j = 0; j < n_; ++j) {
      for (Index in = 0; in < NU; ++in) {
        const Index r = NU * j + in;  // Gamma's row of this increment
        auto col = qp.A.col(L.increment(j, in));
        for (Index g = 0; g < L.row_groups(); ++g) col.segment(L.group_row(g, 0), j).setZero();
        for (Index k = j; k < n_; ++k) {
          const Scalar u = gamma_t_(r, NA * k + kSteer), ey = gamma_t_(r, NA * k);
          const Scalar epsi = gamma_t_(r, NA * k + 1);
          col(L.row(RowGroup::steer_upper, k)) = u;
          col(L.row(RowGroup::steer_lower, k)) = u;
          for (Index p = 0; p < L.body_points(); ++p)
            col(L.body_row(p, k)) = gain_e_y(p, k) * ey + gain_e_psi(p, k) * epsi;
        }
      }
    }
    for (Index e = L.steer_slack(); e < L.num_variables(); ++e) qp.A.col(e).setZero();
    auto steer_slack = qp.A.col(L.steer_slack());
    steer_slack.segment(L.row(RowGroup::steer_upper, 0), n_).setConstant(Scalar(-1));
    steer_slack.segment(L.row(RowGroup::steer_lower, 0), n_).setConstant(Scalar(1));
    for (Index k = 0; k < n_; ++k)
      for (Index p = 0; p < L.body_points(); ++p)
        qp.A(L.body_row(p, k), L.corridor_slack(k)) =
            L.body_point_is_left(p) ? Scalar(-1) : Scalar(1);
  }

  // The longitudinal rows (docs/formulation.md §17): a_k, E_k+1 and the linearised lateral
  // acceleration gE E_k+1 + gd delta_k+1, each through Gamma's rows of those entries.
  void build_longitudinal_constraints(const LongitudinalGains<Scalar>& lon, const OcpLayout& L,
                                      QpProblem<Scalar>& qp) {
    using G = LongitudinalGroup;
    for (Index j = 0; j < n_; ++j) {
      for (Index in = 0; in < NU; ++in) {
        const Index r = NU * j + in;
        auto col = qp.A.col(L.increment(j, in));
        for (Index k = j; k < n_; ++k) {
          const Scalar e = gamma_t_(r, NA * k + energy_), d = gamma_t_(r, NA * k + wheel_);
          const Scalar a = gamma_t_(r, NA * k + kAccel), wd = lon.lat_wheel(k) * d;
          const Scalar rate = gamma_t_(r, NA * k + rate_);
          col(L.longitudinal_row(G::accel, k)) = a;
          col(L.longitudinal_row(G::speed, k)) = e - lon.energy_accel(k) * rate;
          col(L.longitudinal_row(G::lat_upper, k)) = lon.lat_upper_energy(k) * e + wd;
          col(L.longitudinal_row(G::lat_lower, k)) = lon.lat_lower_energy(k) * e + wd;
        }
      }
    }
    auto speed = qp.A.col(L.speed_slack());
    speed.segment(L.longitudinal_row(G::speed, 0), n_).setConstant(Scalar(-1));
    auto lat = qp.A.col(L.lat_slack());
    lat.segment(L.longitudinal_row(G::lat_upper, 0), n_).setConstant(Scalar(-1));
    lat.segment(L.longitudinal_row(G::lat_lower, 0), n_).setConstant(Scalar(1));
  }

  // The longitudinal rows' bounds, about the free response.
  void longitudinal_bounds(Index k, const StageData<Scalar>& data, const OcpLayout& L,
                           QpProblem<Scalar>& qp) const {
    using G = LongitudinalGroup;
    const Scalar inf = infinity<Scalar>();
    const Scalar a_free = free_(kAccel, k + 1), e_free = free_(energy_, k + 1);
    const Scalar rate_free = free_(rate_, k + 1);
    const Scalar wheel_free = data.lat_gain_wheel(k) * free_(wheel_, k + 1);
    const Scalar upper_free =
        data.lat_upper_constant(k) + data.lat_upper_gain_energy(k) * e_free + wheel_free;
    const Scalar lower_free =
        data.lat_lower_constant(k) + data.lat_lower_gain_energy(k) * e_free + wheel_free;
    const Index ra = L.longitudinal_row(G::accel, k), rs = L.longitudinal_row(G::speed, k);
    const Index ru = L.longitudinal_row(G::lat_upper, k), rl = L.longitudinal_row(G::lat_lower, k);
    qp.lbA(ra) = -data.max_decel - a_free;
    qp.ubA(ra) = data.max_accel - a_free;
    const Scalar row_free = e_free - data.energy_accel_gain(k) * rate_free;
    qp.lbA(rs) = data.energy_min(k) - row_free;  // -inf stays -inf
    qp.ubA(rs) = data.energy_max(k) - row_free;
    qp.lbA(ru) = -inf;
    qp.ubA(ru) = data.max_lat_accel - upper_free;
    qp.lbA(rl) = -data.max_lat_accel - lower_free;
    qp.ubA(rl) = inf;
    qp.lb(L.increment(k, 1)) = -data.max_accel_increment;
    qp.ub(L.increment(k, 1)) = data.max_accel_increment;
  }

  // The indices that (NX, NU) alone do not fix (the file comment): run-time members, read once
  // per column or row, which cost nothing beside the products around them.
  Index lateral_, energy_, rate_, wheel_;
  Index n_;
  MatrixX<Scalar> gamma_t_;   // NU N x NA N: block (j, k) = (d xa_{k+1} / d du_j)'
  std::vector<MatA> aa_, p_;  // augmented stage matrices; backward sums P_m
  std::vector<MatB> ba_;
  std::vector<VecA> ca_;
  Eigen::Matrix<Scalar, NA, Eigen::Dynamic> free_;       // free response xa_0..xa_N (dU = 0)
  Eigen::Matrix<Scalar, NA, Eigen::Dynamic> reference_;  // what the cost measures xa_m against
};

template <typename Scalar, int NX, int NU>
void CondensedStages<Scalar, NX, NU>::build_vectors(const VecA& xa0, const StageData<Scalar>& data,
                                                    const Weights& w, const OcpLayout& L,
                                                    QpProblem<Scalar>& qp) {
  const Index n = n_;
  // Both recursions carry their vector in registers (a column read back from memory right
  // after it was written waits for the store: most of this function's time at N = 20).
  VecA x = xa0;
  free_.col(0) = x;
  for (Index k = 0; k < n; ++k) {
    x = (aa_[static_cast<std::size_t>(k)] * x).eval() + ca_[static_cast<std::size_t>(k)];
    free_.col(k + 1) = x;
  }
  Scalar constant = 0;
  VecA lambda = VecA::Zero();
  // The references as columns, written before the loop reads them (a vector assembled from
  // scalars in the loop would also wait for its stores).
  reference_.row(0).tail(n) = data.e_y_reference.transpose();
  reference_.row(kSteer).tail(n) = data.steer_reference.transpose();
  reference_.row(1).tail(n) = data.e_psi_reference.transpose();
  if constexpr (kLongitudinal) reference_.row(energy_).tail(n) = data.energy_reference.transpose();
  for (Index m = n; m >= 1; --m) {
    const VecA d = free_.col(m) - reference_.col(m);
    const VecA qd = (m == n ? w.terminal : w.state).cwiseProduct(d);  // the weight is diagonal
    constant += d.dot(qd);
    lambda =
        m < n ? (qd + (aa_[static_cast<std::size_t>(m)].transpose() * lambda).eval()).eval() : qd;
    const auto s = static_cast<std::size_t>(m - 1);
    for (Index u = 0; u < NU; ++u)
      qp.g(L.increment(m - 1, u)) = Scalar(2) * ba_[s].col(u).dot(lambda);
  }
  qp.g.tail(L.num_slacks()).setConstant(w.slack_linear);
  qp.objective_constant = constant;

  const Scalar inf = infinity<Scalar>();
  for (Index k = 0; k < n; ++k) {
    const Scalar u_free = free_(kSteer, k + 1);
    const Index su = L.row(RowGroup::steer_upper, k), sl = L.row(RowGroup::steer_lower, k);
    qp.lbA(su) = -inf;
    qp.ubA(su) = data.max_steer - u_free;
    qp.lbA(sl) = -data.max_steer - u_free;
    qp.ubA(sl) = inf;
    qp.lb(L.increment(k)) = -data.max_steer_increment;  // the steering's
    qp.ub(L.increment(k)) = data.max_steer_increment;
    if constexpr (kLongitudinal) longitudinal_bounds(k, data, L, qp);
  }
  // Each body point's group: N consecutive rows, one side bounded.
  for (Index p = 0; p < L.body_points(); ++p) {
    const Index r0 = L.body_row(p, 0);
    auto bounded = L.body_point_is_left(p) ? qp.ubA.segment(r0, n) : qp.lbA.segment(r0, n);
    auto open = L.body_point_is_left(p) ? qp.lbA.segment(r0, n) : qp.ubA.segment(r0, n);
    for (Index k = 0; k < n; ++k)  // +-inf stays +-inf
      bounded(k) = data.body_bound(p, k) - data.body_offset(p, k, free_(0, k + 1), free_(1, k + 1));
    open.setConstant(L.body_point_is_left(p) ? -inf : inf);
  }
  qp.lb.tail(L.num_slacks()).setZero();
  qp.ub.tail(L.num_slacks()).setConstant(inf);
}

}  // namespace pathmpc::detail
