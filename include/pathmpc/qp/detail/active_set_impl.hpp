// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/detail/active_set_impl.hpp
/// Bodies of ActiveSetSolver (see qp/active_set.hpp for the method and the API).

#include <pathmpc/qp/active_set.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pathmpc {
namespace detail {

/// A pseudo-random 64-bit key of (constraint, side) for hashing working sets (splitmix64).
inline std::uint64_t working_set_key(Index j, int sigma) {
  std::uint64_t z = static_cast<std::uint64_t>(2 * j + (sigma > 0 ? 1 : 0)) + 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

}  // namespace detail

template <typename Scalar>
ActiveSetSolver<Scalar>::ActiveSetSolver(Index n, Index m, const QpSettings<Scalar>& settings) {
  set_settings(settings);
  reserve(n, m);
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::set_settings(const QpSettings<Scalar>& settings) {
  settings.validate();
  settings_ = settings;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::reserve(Index n, Index m) {
  if (n < 0 || m < 0) throw std::invalid_argument("ActiveSetSolver::reserve: n and m must be >= 0");
  n_ = n;
  m_ = m;
  const Index nc = n + m;
  L_.setZero(n, n);
  Kt_.setZero(nc, n);
  inv_nu_.setZero(nc);
  anorm1_.setZero(nc);
  ymul_.setZero(m);
  Q_.setZero(n, n);
  R_.setZero(n, n);
  widx_.setZero(n);
  wsig_.setZero(n);
  lam_.setZero(n);
  ew_.setZero(n);
  act_.setZero(nc);
  ws_.setZero(nc);
  lo_.setZero(nc);
  up_.setZero(nc);
  kind_.setZero(nc);
  val_.setZero(nc);
  tol_lo_.setZero(nc);
  tol_up_.setZero(nc);
  cand_.setZero(nc);
  score_.setZero(nc);
  for (Vector* vec : {&v_, &w_, &geff_, &xc_, &y_, &h_, &z_, &r_, &c_, &tmp_, &hx_}) {
    vec->setZero(n);
  }
  result_ = QpResult<Scalar>{};
  result_.x.setZero(n);
  result_.y_rows.setZero(m);
  result_.y_bounds.setZero(n);
  q_ = 0;
  eps_ = Scalar(0);
  h_scale_ = Scalar(1);
  psd_ = false;
  factor_valid_ = false;
  normals_valid_ = false;
  have_solution_ = false;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::set_working_set(const Eigen::Ref<const WorkingSet>& ws) {
  if (ws.size() != n_ + m_) {
    throw std::invalid_argument("ActiveSetSolver::set_working_set: size " +
                                std::to_string(ws.size()) +
                                " != n + m = " + std::to_string(n_ + m_));
  }
  ws_ = ws;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::clear_working_set() {
  ws_.setZero();
  have_solution_ = false;  // nor does a proximal centre carry over: a cold start repeats exactly
}

// ---- solve ----------------------------------------------------------------------------------

template <typename Scalar>
const QpResult<Scalar>& ActiveSetSolver<Scalar>::solve(const QpProblem<Scalar>& qp,
                                                       std::uint32_t update_mask) {
  t_start_ = Clock::now();
  iterations_ = 0;
  stalled_ = false;
  residuals_current_ = false;
  tol_boost_ = Scalar(1);
  refine_steps_ = 1;
  result_.prox_iterations = 0;
  const Index n = n_, m = m_;
  if (qp.H.rows() != n || qp.H.cols() != n || qp.g.size() != n || qp.A.rows() != m ||
      qp.A.cols() != n || qp.lbA.size() != m || qp.ubA.size() != m || qp.lb.size() != n ||
      qp.ub.size() != n) {
    finish(qp, QpStatus::invalid_input);
    return result_;
  }
  std::uint32_t mask = update_mask;
  if (!factor_valid_) mask |= kQpUpdateHessian;
  if (!normals_valid_) mask |= kQpUpdateConstraints;
  QpStatus status = check_input(qp, mask);
  if (status != QpStatus::optimal) {
    if (mask & kQpUpdateHessian) factor_valid_ = normals_valid_ = false;
    if (mask & kQpUpdateConstraints) normals_valid_ = false;
    finish(qp, status);
    return result_;
  }
  lo_.head(n) = qp.lb;
  lo_.tail(m) = qp.lbA;
  up_.head(n) = qp.ub;
  up_.tail(m) = qp.ubA;

  if (mask & kQpUpdateHessian) {
    normals_valid_ = false;
    status = factorize(qp.H);
  }
  if (status == QpStatus::optimal && (!normals_valid_ || (mask & kQpUpdateConstraints))) {
    compute_normals(qp.A);
  }
  if (status == QpStatus::optimal) status = classify_constraints();
  if (status == QpStatus::optimal) {
    load_working_set();
    refine_ = psd_ || ill_conditioned_;
    if (psd_) {
      status = solve_prox(qp);
    } else {
      geff_ = qp.g;
      set_gradient(geff_);
      status = solve_inner(qp);
      if ((status == QpStatus::optimal &&
           stationarity_error(qp) > Scalar(1000) * settings_.dual_tol) ||
          (status == QpStatus::iteration_limit && stalled_)) {
        // The Cholesky factor passed, but H is so close to singular that the solution does not
        // satisfy H x + g + A'y + z = 0, or the iteration cycles however x is refined: treat H as
        // semidefinite (proximal iterations) from the present working set on.
        if (stalled_) result_.x = val_.head(n);  // the proximal centre: the last iterate
        status = switch_to_prox(qp);
      }
    }
  }
  finish(qp, status);
  return result_;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::check_input(const QpProblem<Scalar>& qp,
                                              std::uint32_t mask) const {
  // 0 * v is 0 for every finite v and NaN for +-inf and NaN: one vectorised pass (Eigen's
  // allFinite() compares entry by entry).
  auto finite = [](const auto& M) { return (M.array() * Scalar(0)).sum() == Scalar(0); };
  if ((mask & kQpUpdateHessian) && !finite(qp.H)) return QpStatus::invalid_input;
  if ((mask & kQpUpdateConstraints) && !finite(qp.A)) return QpStatus::invalid_input;
  if (!finite(qp.g) || !std::isfinite(qp.objective_constant)) return QpStatus::invalid_input;
  const Scalar inf = infinity<Scalar>();
  auto bad = [inf](Scalar lo, Scalar up) {
    // NaN fails every comparison; a lower bound of +inf or an upper bound of -inf is nonsense.
    return !(lo <= up) || lo == inf || up == -inf;
  };
  for (Index i = 0; i < n_; ++i) {
    if (bad(qp.lb(i), qp.ub(i))) return QpStatus::invalid_input;
  }
  for (Index i = 0; i < m_; ++i) {
    if (bad(qp.lbA(i), qp.ubA(i))) return QpStatus::invalid_input;
  }
  return QpStatus::optimal;
}

// ---- factorisation of H and the transformed normals -----------------------------------------

template <typename Scalar>
bool ActiveSetSolver<Scalar>::cholesky(const MatrixX<Scalar>& H, Scalar shift, Scalar min_pivot) {
  const Index n = n_;
  L_.template triangularView<Eigen::Lower>() = H;
  if (shift != Scalar(0)) L_.diagonal().array() += shift;
  for (Index j = 0; j < n; ++j) {
    const Index rest = n - j;
    if (j > 0) {
      L_.col(j).tail(rest).noalias() -= L_.block(j, 0, rest, j) * L_.row(j).head(j).transpose();
    }
    const Scalar d = L_(j, j);
    if (!(d > min_pivot)) return false;
    const Scalar s = std::sqrt(d);
    L_(j, j) = s;
    if (rest > 1) L_.col(j).tail(rest - 1) /= s;
  }
  return true;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::factorize(const MatrixX<Scalar>& H) {
  factor_valid_ = false;
  Scalar dmax(0);
  for (Index i = 0; i < n_; ++i) dmax = std::max(dmax, std::abs(H(i, i)));
  h_scale_ = std::max(dmax, Scalar(1));
  const Scalar ztol = settings_.zero_tol;
  if (cholesky(H, Scalar(0), ztol * dmax)) {
    psd_ = false;
    eps_ = Scalar(0);
  } else {
    // Semidefinite (or indefinite by rounding): proximal weight, raised until H + eps I is
    // positive definite, up to the nonconvexity bound.
    Scalar hnorm(1);
    for (Index i = 0; i < n_; ++i) hnorm = std::max(hnorm, H.row(i).cwiseAbs().sum());
    const Scalar eps_max = settings_.nonconvex_tol * hnorm;
    psd_ = true;
    eps_ = std::min(settings_.prox_eps * h_scale_, eps_max);
    while (!cholesky(H, eps_, ztol * eps_)) {
      if (eps_ >= eps_max) return QpStatus::nonconvex;
      eps_ = std::min(eps_ * Scalar(10), eps_max);
    }
  }
  factor_valid_ = true;
  return QpStatus::optimal;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::switch_to_prox(const QpProblem<Scalar>& qp) {
  psd_ = true;
  eps_ = settings_.prox_eps * h_scale_;
  if (!cholesky(qp.H, eps_, settings_.zero_tol * eps_)) {
    factor_valid_ = normals_valid_ = false;
    return QpStatus::nonconvex;
  }
  ws_ = act_;
  compute_normals(qp.A);
  load_working_set();
  refine_ = true;
  residuals_current_ = false;
  have_solution_ = result_.x.allFinite();  // the proximal centre starts at the present x
  return solve_prox(qp);
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::compute_normals(const MatrixX<Scalar>& A) {
  const Index n = n_, m = m_, nc = n + m;
  // Row j of Kt_ is c_j' = (L^-1 a_j)', so Kt_ L' = [I; A]: a triangular solve from the right,
  // left-looking in blocks of kBlock columns. Each block first subtracts the contribution of all
  // columns before it with one matrix-matrix product (in row panels small enough that Eigen's
  // packing buffers stay on the stack: no heap allocation), then solves its own columns one by one.
  // This streams Kt_ once per block instead of once per column (one triangular solve per
  // constraint was 80 % of a moving-linearisation step at Np = 100). The bounds' block is L^-T,
  // upper triangular, so only its rows 0..j enter column j.
  constexpr Index kBlock = 8;
  const Index panel =
      std::max<Index>(8, std::min<Index>(256, (8192 / std::max<Index>(n, 1)) / 8 * 8));
  auto update = [&](Index row0, Index rows, Index j0, Index bs) {
    for (Index r = row0; r < row0 + rows; r += panel) {
      const Index pr = std::min(panel, row0 + rows - r);
      Kt_.block(r, j0, pr, bs).noalias() -=
          Kt_.block(r, 0, pr, j0) * L_.block(j0, 0, bs, j0).transpose();
    }
  };
  for (Index j0 = 0; j0 < n; j0 += kBlock) {
    const Index bs = std::min(kBlock, n - j0);
    Kt_.block(0, j0, n, bs).setZero();
    for (Index j = j0; j < j0 + bs; ++j) Kt_(j, j) = Scalar(1);
    if (m > 0) Kt_.block(n, j0, m, bs) = A.middleCols(j0, bs);
    if (j0 > 0) {
      update(0, j0, j0, bs);  // rows j0.. of the bounds' block are still zero here
      update(n, m, j0, bs);
    }
    for (Index j = j0; j < j0 + bs; ++j) {
      const Index jj = j - j0;
      const Scalar inv_d = Scalar(1) / L_(j, j);
      tmp_.head(jj) = L_.row(j).segment(j0, jj).transpose();
      auto col = Kt_.col(j);
      if (jj > 0) col.head(j).noalias() -= Kt_.block(0, j0, j, jj) * tmp_.head(jj);
      col.head(j + 1) *= inv_d;
      if (m > 0) {
        auto rows = col.tail(m);
        if (jj > 0) rows.noalias() -= Kt_.block(n, j0, m, jj) * tmp_.head(jj);
        rows *= inv_d;
      }
    }
  }
  anorm1_.head(n).setOnes();
  anorm1_.tail(m).setZero();
  inv_nu_.setZero();
  for (Index j = 0; j < n; ++j) {
    anorm1_.tail(m) += A.col(j).cwiseAbs();
    inv_nu_ += Kt_.col(j).cwiseAbs2();  // squared row norms, column by column (contiguous)
  }
  for (Index j = 0; j < nc; ++j) {
    const Scalar nu = std::sqrt(inv_nu_(j));
    inv_nu_(j) = nu > Scalar(0) && std::isfinite(nu) ? Scalar(1) / nu : Scalar(0);
  }
  for (Index j = 0; j < n; ++j) Kt_.col(j) = Kt_.col(j).cwiseProduct(inv_nu_);
  for (Index j = 0; j < nc; ++j) {
    if (inv_nu_(j) == Scalar(0)) Kt_.row(j).setZero();  // a zero (or overflowing) row: no normal
  }
  // Condition estimate max_i (H + eps I)_ii * max_i (H + eps I)^-1_ii: beyond about
  // 1 / sqrt(machine eps), x = L^-T (v - w) loses digits and is refined.
  Scalar dmax(0), dinv(0);
  for (Index i = 0; i < n; ++i) {
    dmax = std::max(dmax, L_.row(i).head(i + 1).squaredNorm());
    if (inv_nu_(i) > Scalar(0)) dinv = std::max(dinv, Scalar(1) / (inv_nu_(i) * inv_nu_(i)));
  }
  ill_conditioned_ = dmax * dinv > Scalar(0.01) / std::sqrt(std::numeric_limits<Scalar>::epsilon());
  normals_valid_ = true;
  // The factorisation of the working set refers to the old normals.
  q_ = 0;
  wshash_ = 0;
  act_.setZero();
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::classify_constraints() {
  const Scalar inf = infinity<Scalar>();
  const Scalar ptol = settings_.primal_tol;
  has_equalities_ = false;
  // Violation tolerances (infinite for an absent bound, whose violation is -inf anyway).
  tol_lo_.array() = ptol * (Scalar(1) + lo_.array().abs());
  tol_up_.array() = ptol * (Scalar(1) + up_.array().abs());
  for (Index j = 0; j < n_ + m_; ++j) {
    const Scalar lo = lo_(j), up = up_(j);
    std::uint8_t k = 0;
    if (lo > -inf) k |= kHasLower;
    if (up < inf) k |= kHasUpper;
    if (k == (kHasLower | kHasUpper) && lo == up) k |= kEquality;
    if (inv_nu_(j) == Scalar(0)) {
      // A zero row: 0 must lie within its bounds.
      if (lo > ptol * (Scalar(1) + std::abs(lo)) || up < -ptol * (Scalar(1) + std::abs(up))) {
        return QpStatus::infeasible;
      }
      k = 0;
    }
    kind_(j) = k;
    has_equalities_ = has_equalities_ || (k & kEquality);
    // Candidates for addition: constraints with a bound outside the factorised working set (kept
    // up to date by append, add and drop).
    cand_(j) = k != 0 && act_(j) == kInactive ? Scalar(1) : Scalar(0);
  }
  return QpStatus::optimal;
}

// ---- working set ----------------------------------------------------------------------------

template <typename Scalar>
Scalar ActiveSetSolver<Scalar>::project(Index p, int sigma) {
  const Index q = q_;
  if (sigma > 0) {
    c_ = Kt_.row(p).transpose();
  } else {
    c_ = -Kt_.row(p).transpose();
  }
  z_ = c_;
  if (q == 0) return z_.norm();
  auto Qq = Q_.leftCols(q);
  h_.head(q).noalias() = Qq.transpose() * c_;
  z_.noalias() -= Qq * h_.head(q);
  Scalar rho = z_.norm();
  // Reorthogonalise once when much of c was cancelled ("twice is enough").
  if (rho < Scalar(0.7071067811865476)) {
    tmp_.head(q).noalias() = Qq.transpose() * z_;
    z_.noalias() -= Qq * tmp_.head(q);
    h_.head(q) += tmp_.head(q);
    rho = z_.norm();
  }
  return rho;
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::append_if_independent(Index j, int sigma) {
  if (q_ >= n_) return false;
  const Scalar rho = project(j, sigma);
  if (!(rho > settings_.zero_tol)) return false;
  const Index q = q_;
  Q_.col(q) = z_ / rho;
  R_.col(q).head(q) = h_.head(q);
  R_(q, q) = rho;
  widx_(q) = j;
  wsig_(q) = static_cast<std::int8_t>(sigma);
  lam_(q) = Scalar(0);
  ew_(q) = Scalar(0);
  act_(j) = sigma > 0 ? kAtLower : kAtUpper;
  cand_(j) = Scalar(0);
  wshash_ ^= detail::working_set_key(j, sigma);
  ++q_;
  return true;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::drop(Index k) {
  const Index q = q_;
  // Remove column k of R: the trailing part becomes upper Hessenberg.
  for (Index c = k; c + 1 < q; ++c) R_.col(c).head(c + 2) = R_.col(c + 1).head(c + 2);
  for (Index j = k; j + 1 < q; ++j) {
    const Scalar a = R_(j, j), b = R_(j + 1, j);
    if (b == Scalar(0)) continue;
    const Scalar rr = std::sqrt(a * a + b * b);
    const Scalar cs = a / rr, sn = b / rr;
    R_(j, j) = rr;
    R_(j + 1, j) = Scalar(0);
    for (Index l = j + 1; l + 1 < q; ++l) {
      const Scalar t1 = R_(j, l), t2 = R_(j + 1, l);
      R_(j, l) = cs * t1 + sn * t2;
      R_(j + 1, l) = cs * t2 - sn * t1;
    }
    tmp_ = Q_.col(j);
    Q_.col(j) = cs * tmp_ + sn * Q_.col(j + 1);
    Q_.col(j + 1) = cs * Q_.col(j + 1) - sn * tmp_;
    // h = Q' c of the constraint being added (add_constraint) rotates with Q's columns; column
    // q - 1 ends up as the direction that left the span.
    const Scalar h1 = h_(j), h2 = h_(j + 1);
    h_(j) = cs * h1 + sn * h2;
    h_(j + 1) = cs * h2 - sn * h1;
  }
  act_(widx_(k)) = kInactive;
  cand_(widx_(k)) = kind_(widx_(k)) != 0 ? Scalar(1) : Scalar(0);
  wshash_ ^= detail::working_set_key(widx_(k), wsig_(k));
  for (Index i = k; i + 1 < q; ++i) {
    widx_(i) = widx_(i + 1);
    wsig_(i) = wsig_(i + 1);
    lam_(i) = lam_(i + 1);
    ew_(i) = ew_(i + 1);
  }
  --q_;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::load_working_set() {
  const Index nc = n_ + m_;
  Index n_drop = 0, n_add = 0;  // entries to leave / to join the factorised working set
  for (Index j = 0; j < nc; ++j) {
    std::int8_t s = ws_(j);
    const std::uint8_t k = kind_(j);
    if ((s == kAtLower && !(k & kHasLower)) || (s == kAtUpper && !(k & kHasUpper)) ||
        (s != kAtLower && s != kAtUpper)) {
      s = kInactive;
    }
    if ((k & kEquality) && s != kInactive && act_(j) != kInactive) s = act_(j);
    ws_(j) = s;
    if (s != act_(j)) {
      n_drop += act_(j) != kInactive;
      n_add += s != kInactive;
    }
  }
  bool same = n_drop == 0 && n_add == 0;
  if (!same && !has_equalities_ && q_ > 0) {
    // The factorised working set (act_, normals unchanged) and the requested one often differ in
    // a few entries only (a block of active rows shifted by one stage differs at its two ends):
    // then drop and append those, O(n q) each, instead of factorising all q afresh (O(n q^2)).
    const Index q_new = q_ - n_drop + n_add;
    if ((n_drop + 2 * n_add) * q_ < q_new * q_new) {
      for (Index i = q_ - 1; i >= 0; --i) {
        if (ws_(widx_(i)) != act_(widx_(i))) drop(i);
      }
      for (Index j = 0; j < nc; ++j) {
        if (ws_(j) == kInactive || act_(j) != kInactive) continue;
        if (!append_if_independent(j, ws_(j) == kAtLower ? 1 : -1)) ws_(j) = kInactive;
      }
      same = true;
    }
  }
  if (!same) {
    // Factorise the requested working set: equalities first, dependent entries are left out.
    q_ = 0;
    wshash_ = 0;
    act_.setZero();
    for (Index j = 0; j < nc; ++j) cand_(j) = kind_(j) != 0 ? Scalar(1) : Scalar(0);
    for (int pass = 0; pass < 2; ++pass) {
      for (Index j = 0; j < nc; ++j) {
        const std::int8_t s = ws_(j);
        if (s == kInactive || ((kind_(j) & kEquality) != 0) != (pass == 0)) continue;
        if (!append_if_independent(j, s == kAtLower ? 1 : -1)) ws_(j) = kInactive;
      }
    }
  }
}

// ---- iterations -----------------------------------------------------------------------------

template <typename Scalar>
void ActiveSetSolver<Scalar>::set_gradient(const VectorX<Scalar>& g) {
  w_ = g;
  L_.template triangularView<Eigen::Lower>().solveInPlace(w_);
}

template <typename Scalar>
Scalar ActiveSetSolver<Scalar>::rhs_of(Index j, int sigma) const {
  const Scalar b = sigma > 0 ? lo_(j) : up_(j);
  const Scalar e = b * inv_nu_(j) + Kt_.row(j).dot(w_.transpose());
  return sigma > 0 ? e : -e;
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::restore_dual_feasibility(bool y_current) {
  bool dropped = false;
  for (;; y_current = false) {
    const Index q = q_;
    if (q == 0) return dropped;
    auto Rq = R_.topLeftCorner(q, q);
    if (!y_current) {
      y_.head(q) = ew_.head(q);
      Rq.template triangularView<Eigen::Upper>().transpose().solveInPlace(y_.head(q));
    }
    lam_.head(q) = y_.head(q);
    Rq.template triangularView<Eigen::Upper>().solveInPlace(lam_.head(q));
    const Scalar tol = settings_.dual_tol * std::max(Scalar(1), lam_.head(q).cwiseAbs().maxCoeff());
    Index worst = -1;
    Scalar worst_val = -tol;
    for (Index i = 0; i < q; ++i) {
      if (kind_(widx_(i)) & kEquality) continue;
      if (lam_(i) < worst_val) {
        worst_val = lam_(i);
        worst = i;
      }
    }
    if (worst < 0) {
      for (Index i = 0; i < q; ++i) {
        if (!(kind_(widx_(i)) & kEquality) && lam_(i) < Scalar(0)) lam_(i) = Scalar(0);
      }
      return dropped;
    }
    drop(worst);
    dropped = true;
    ++iterations_;
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::compute_primal(const QpProblem<Scalar>& qp) {
  const Index n = n_, m = m_;
  auto x = val_.head(n);
  x = v_ - w_;
  L_.template triangularView<Eigen::Lower>().transpose().solveInPlace(x);
  if (m > 0) val_.tail(m).noalias() = qp.A * x;
  round_ = Scalar(16) * std::numeric_limits<Scalar>::epsilon() *
           (n > 0 ? x.cwiseAbs().maxCoeff() : Scalar(0));
  if (!refine_ || n == 0) return;
  for (int step = 0; step < refine_steps_; ++step) {
    // One step of iterative refinement of x for the working set in the original space: with a small
    // proximal weight x = L^-T (v - w) cancels large terms. r1 = (H + eps I) x + g - N lam,
    // r2 = N' x - b (scaled), correction from the same factorisation.
    const Index q = q_;
    tmp_.noalias() = qp.H * x;
    tmp_ += eps_ * x + geff_;
    // - N lam: bounds directly, rows through one product A' c (rows of A are strided).
    Index rows = 0;
    for (Index i = 0; i < q; ++i) rows += widx_(i) >= n;
    if (rows > 0) ymul_.setZero();
    for (Index i = 0; i < q; ++i) {
      const Index j = widx_(i);
      const Scalar coef = lam_(i) * Scalar(wsig_(i)) * inv_nu_(j);
      if (j < n) {
        tmp_(j) -= coef;
      } else {
        ymul_(j - n) = coef;
      }
    }
    if (rows > 0) tmp_.noalias() -= qp.A.transpose() * ymul_;
    L_.template triangularView<Eigen::Lower>().solveInPlace(tmp_);  // w' = L^-1 r1
    for (Index i = 0; i < q; ++i) {
      const Index j = widx_(i);
      const int sg = wsig_(i);
      const Scalar b = sg > 0 ? lo_(j) : up_(j);
      const Scalar r2 = Scalar(sg) * (val_(j) - b) * inv_nu_(j);
      r_(i) = -r2 + Scalar(sg) * Kt_.row(j).dot(tmp_.transpose());
    }
    if (q > 0) {
      auto Rq = R_.topLeftCorner(q, q);
      Rq.template triangularView<Eigen::Upper>().transpose().solveInPlace(r_.head(q));
      z_.noalias() = Q_.leftCols(q) * r_.head(q);
      z_ -= tmp_;
    } else {
      z_ = -tmp_;
    }
    L_.template triangularView<Eigen::Lower>().transpose().solveInPlace(z_);
    x += z_;
    if (m > 0) val_.tail(m).noalias() = qp.A * x;
  }
  round_ = Scalar(16) * std::numeric_limits<Scalar>::epsilon() * x.cwiseAbs().maxCoeff();
}

template <typename Scalar>
Index ActiveSetSolver<Scalar>::select_violated(int& sigma, Scalar& scaled_slack,
                                               Scalar& scaled_noise) {
  const Scalar ptol = settings_.primal_tol;
  const Scalar boost = tol_boost_;
  if (!has_equalities_) {
    // Vectorised: violation beyond the tolerance, scaled by 1 / |L^-1 a_j|, over the candidates
    // (an infinite bound gives -inf, which the max with 0 removes). The most violated one wins.
    const Scalar rnd = round_;
    score_.array() =
        (((lo_ - val_).array() - boost * (tol_lo_.array() + rnd * anorm1_.array()))
             .cwiseMax((val_ - up_).array() - boost * (tol_up_.array() + rnd * anorm1_.array()))
             .cwiseMax(Scalar(0)) *
         inv_nu_.array() * cand_.array());
    const Scalar best = n_ + m_ > 0 ? score_.maxCoeff() : Scalar(0);
    if (!(best > Scalar(0))) return -1;
    Index p = 0;
    while (score_(p) != best) ++p;
    const bool lower = (lo_(p) - val_(p)) - boost * (tol_lo_(p) + rnd * anorm1_(p)) > Scalar(0);
    sigma = lower ? 1 : -1;
    scaled_slack = (lower ? val_(p) - lo_(p) : up_(p) - val_(p)) * inv_nu_(p);
    scaled_noise =
        Scalar(1000) * boost * ((lower ? tol_lo_(p) : tol_up_(p)) + rnd * anorm1_(p)) * inv_nu_(p);
    return p;
  }
  Index best = -1, best_eq = -1;
  Scalar score = Scalar(0), score_eq = Scalar(0);
  int sig = 0, sig_eq = 0;
  Scalar slack = Scalar(0), slack_eq = Scalar(0);
  for (Index j = 0; j < n_ + m_; ++j) {
    const std::uint8_t k = kind_(j);
    if (k == 0 || act_(j) != kInactive) continue;
    const Scalar vj = val_(j);
    if (k & kHasLower) {
      const Scalar lo = lo_(j);
      const Scalar s = vj - lo;
      if (s < -boost * (ptol * (Scalar(1) + std::abs(lo)) + round_ * anorm1_(j))) {
        const Scalar sc = -s * inv_nu_(j);
        if (k & kEquality) {
          if (sc > score_eq) score_eq = sc, best_eq = j, sig_eq = 1, slack_eq = s * inv_nu_(j);
        } else if (sc > score) {
          score = sc, best = j, sig = 1, slack = s * inv_nu_(j);
        }
        continue;
      }
    }
    if (k & kHasUpper) {
      const Scalar up = up_(j);
      const Scalar s = up - vj;
      if (s < -boost * (ptol * (Scalar(1) + std::abs(up)) + round_ * anorm1_(j))) {
        const Scalar sc = -s * inv_nu_(j);
        if (k & kEquality) {
          if (sc > score_eq) score_eq = sc, best_eq = j, sig_eq = -1, slack_eq = s * inv_nu_(j);
        } else if (sc > score) {
          score = sc, best = j, sig = -1, slack = s * inv_nu_(j);
        }
      }
    }
  }
  const Index p = best_eq >= 0 ? best_eq : best;
  if (best_eq >= 0) {
    sigma = sig_eq;
    scaled_slack = slack_eq;
  } else {
    sigma = sig;
    scaled_slack = slack;
  }
  if (p >= 0) {
    // 1000 x the violation tolerance of p, scaled like scaled_slack.
    const Scalar b = sigma > 0 ? lo_(p) : up_(p);
    scaled_noise = Scalar(1000) * boost * (ptol * (Scalar(1) + std::abs(b)) + round_ * anorm1_(p)) *
                   inv_nu_(p);
  }
  return p;
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::AddResult ActiveSetSolver<Scalar>::add_constraint(Index p,
                                                                                    int sigma,
                                                                                    Scalar slack) {
  const Scalar ztol = settings_.zero_tol;
  const Scalar inf = infinity<Scalar>();
  Scalar lam_p(0);
  Scalar rho = project(p, sigma);
  bool dropped = false;
  for (;;) {
    const Index q = q_;
    r_.head(q) = h_.head(q);
    R_.topLeftCorner(q, q).template triangularView<Eigen::Upper>().solveInPlace(r_.head(q));
    // Dual step: the first active inequality whose multiplier reaches zero.
    Scalar t1 = inf;
    Index k = -1;
    for (Index i = 0; i < q; ++i) {
      if (r_(i) > ztol && !(kind_(widx_(i)) & kEquality)) {
        const Scalar t = lam_(i) / r_(i);
        if (t < t1) t1 = t, k = i;
      }
    }
    const bool dependent = !(rho > ztol) || q >= n_;
    if (dependent && k < 0) {
      // p is a combination of active constraints and no active constraint can leave: the QP is
      // infeasible, unless the violation is a rounding error of x; refine x first to tell.
      return refine_ ? AddResult::infeasible : AddResult::retry;
    }
    if (dependent && !refine_ && -slack < noise_slack_) {
      // A dependent constraint violated by little more than the tolerance: at a degenerate vertex
      // this is typically a rounding error of x, and exchanging constraints over it can cycle.
      // Refine x from here on and look again.
      return AddResult::retry;
    }
    const Scalar t2 = dependent ? inf : -slack / (rho * rho);
    if (!dependent && t2 <= t1) {
      // Full step: p joins the working set.
      Q_.col(q) = z_ / rho;
      R_.col(q).head(q) = h_.head(q);
      R_(q, q) = rho;
      widx_(q) = p;
      wsig_(q) = static_cast<std::int8_t>(sigma);
      lam_(q) = lam_p + t2;
      ew_(q) = rhs_of(p, sigma);
      act_(p) = sigma > 0 ? kAtLower : kAtUpper;
      cand_(p) = Scalar(0);
      wshash_ ^= detail::working_set_key(p, sigma);
      ++q_;
      ++iterations_;
      if (!dropped) {
        // R gained a last column and nothing else changed: y = R^-T e gains its last entry (the
        // last step of the forward substitution) and v = Q y one term, O(n + q) instead of O(n q).
        y_(q) = (ew_(q) - R_.col(q).head(q).dot(y_.head(q))) / rho;
        if (!restore_dual_feasibility(true)) {
          v_.noalias() += y_(q) * Q_.col(q);
          return AddResult::added;
        }
      } else {
        restore_dual_feasibility(false);
      }
      v_.noalias() = Q_.leftCols(q_) * y_.head(q_);
      return AddResult::added;
    }
    // Partial step: constraint k leaves, p stays violated (less so).
    lam_.head(q) -= t1 * r_.head(q);
    lam_p += t1;
    if (!dependent) {
      v_ += t1 * z_;
      slack += t1 * rho * rho;
    }
    drop(k);
    dropped = true;
    ++iterations_;
    // The span lost one direction, now Q_.col(q_) (drop rotated h_ with Q): c's component along
    // it joins z, O(n) instead of projecting c afresh.
    z_.noalias() += h_(q_) * Q_.col(q_);
    rho = z_.norm();
  }
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::out_of_time() const {
  if (!(settings_.time_limit > 0.0)) return false;
  const double elapsed = std::chrono::duration<double>(Clock::now() - t_start_).count();
  return elapsed > settings_.time_limit;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::solve_inner(const QpProblem<Scalar>& qp) {
  for (Index i = 0; i < q_; ++i) ew_(i) = rhs_of(widx_(i), wsig_(i));
  restore_dual_feasibility();
  if (q_ > 0) {
    v_.noalias() = Q_.leftCols(q_) * y_.head(q_);
  } else {
    v_.setZero();
  }
  // Cycle guard: in exact arithmetic the dual objective rises at every addition, so no working
  // set comes back. When one does (hash of the working set seen among the last additions),
  // rounding errors of x drive the iteration round: refine x, then widen the violation tolerance
  // tenfold (at most 1000-fold) for the rest of this solve.
  hist_.fill(0);
  std::size_t hist_pos = 0;
  for (;;) {
    compute_primal(qp);
    int sigma = 0;
    Scalar slack(0);
    const Index p = select_violated(sigma, slack, noise_slack_);
    if (p < 0) return QpStatus::optimal;
    if (iterations_ >= settings_.max_iterations) return QpStatus::iteration_limit;
    if (out_of_time()) return QpStatus::time_limit;
    const AddResult a = add_constraint(p, sigma, slack);
    if (a == AddResult::infeasible) return QpStatus::infeasible;
    if (a == AddResult::added) {
      bool seen = false;
      for (const std::uint64_t h : hist_) seen = seen || h == wshash_;
      hist_[hist_pos] = wshash_;
      hist_pos = (hist_pos + 1) % hist_.size();
      if (seen) {
        hist_.fill(0);
        if (!refine_) {
          refine_ = true;
        } else if (refine_steps_ < 2) {
          refine_steps_ = 2;
        } else if (tol_boost_ < Scalar(1000)) {
          tol_boost_ *= Scalar(10);
        } else {
          // Still cycling: the iterate is as accurate as this problem allows. It counts as
          // optimal when no constraint is violated by more than 10^4 x the tolerance.
          tol_boost_ = Scalar(10000);
          compute_primal(qp);
          int sg = 0;
          Scalar sl(0), ns(0);
          if (select_violated(sg, sl, ns) < 0) return QpStatus::optimal;
          stalled_ = true;
          return QpStatus::iteration_limit;
        }
      }
    }
    if (a == AddResult::retry) {
      // Start again from the present working set with refined primal iterates.
      refine_ = true;
      restore_dual_feasibility();
      if (q_ > 0) {
        v_.noalias() = Q_.leftCols(q_) * y_.head(q_);
      } else {
        v_.setZero();
      }
    }
  }
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::solve_prox(const QpProblem<Scalar>& qp) {
  const Index n = n_;
  if (have_solution_ && result_.x.allFinite()) {
    xc_ = result_.x;
  } else {
    xc_.setZero();
  }
  const Scalar gnorm = qp.g.size() > 0 ? qp.g.cwiseAbs().maxCoeff() : Scalar(0);
  const Scalar stop = settings_.dual_tol * (Scalar(1) + gnorm);
  Scalar eps_floor = settings_.prox_eps_min * h_scale_;
  Scalar dx_prev = infinity<Scalar>();
  int slow = 0;
  for (int k = 0; k < settings_.max_prox_iterations; ++k) {
    geff_ = qp.g - eps_ * xc_;
    set_gradient(geff_);
    const QpStatus s = solve_inner(qp);
    ++result_.prox_iterations;
    if (s != QpStatus::optimal) return s;
    auto x = val_.head(n);
    const Scalar dx = n > 0 ? (x - xc_).cwiseAbs().maxCoeff() : Scalar(0);
    if (eps_ * dx <= stop) return QpStatus::optimal;
    xc_ = x;
    // Slow linear convergence: a smaller weight (refactorise, keep the working set).
    slow = dx > Scalar(0.5) * dx_prev ? slow + 1 : 0;
    dx_prev = dx;
    if (slow >= 3 && eps_ > eps_floor) {
      // Refactorise with the smaller weight and refactorise the same working set. Should H + eps I
      // not be positive definite for the smaller weight, keep the present one from now on.
      const Scalar eps_old = eps_;
      const Scalar eps_new = std::max(eps_floor, eps_ * Scalar(0.01));
      ws_ = act_;
      if (cholesky(qp.H, eps_new, settings_.zero_tol * eps_new)) {
        eps_ = eps_new;
      } else {
        cholesky(qp.H, eps_old, settings_.zero_tol * eps_old);
        eps_floor = eps_old;
      }
      compute_normals(qp.A);
      load_working_set();
      slow = 0;
      dx_prev = infinity<Scalar>();
    }
  }
  return QpStatus::iteration_limit;
}

// ---- result ---------------------------------------------------------------------------------

template <typename Scalar>
Scalar ActiveSetSolver<Scalar>::stationarity_error(const QpProblem<Scalar>& qp) {
  QpResult<Scalar>& res = result_;
  const Index n = n_;
  res.x = val_.head(n);
  res.y_rows.setZero();
  res.y_bounds.setZero();
  for (Index i = 0; i < q_; ++i) {
    const Index j = widx_(i);
    const Scalar y = -Scalar(wsig_(i)) * lam_(i) * inv_nu_(j);
    if (j < n) {
      res.y_bounds(j) = y;
    } else {
      res.y_rows(j - n) = y;
    }
  }
  hx_.noalias() = qp.H * res.x;
  z_.setZero();  // A' y_rows, over the active rows only
  for (Index i = 0; i < q_; ++i) {
    const Index j = widx_(i);
    if (j >= n) z_ += res.y_rows(j - n) * qp.A.row(j - n).transpose();
  }
  tmp_ = hx_ + qp.g + res.y_bounds + z_;
  residuals_current_ = true;
  if (n == 0) {
    res.dual_residual = Scalar(0);
    return Scalar(0);
  }
  res.dual_residual = tmp_.cwiseAbs().maxCoeff();
  const Scalar scale =
      Scalar(1) + std::max(std::max(hx_.cwiseAbs().maxCoeff(), qp.g.cwiseAbs().maxCoeff()),
                           std::max(z_.cwiseAbs().maxCoeff(), res.y_bounds.cwiseAbs().maxCoeff()));
  return res.dual_residual / scale;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::finish(const QpProblem<Scalar>& qp, QpStatus status) {
  QpResult<Scalar>& res = result_;
  res.iterations = iterations_;
  const Index n = n_, m = m_;
  const bool sizes_ok = qp.g.size() == n && qp.H.rows() == n && qp.H.cols() == n &&
                        qp.A.rows() == m && qp.A.cols() == n;
  if (status == QpStatus::invalid_input || status == QpStatus::nonconvex || !sizes_ok) {
    res.status = sizes_ok ? status : QpStatus::invalid_input;
    res.x.setZero();
    res.y_rows.setZero();
    res.y_bounds.setZero();
    res.objective = Scalar(0);
    res.primal_residual = infinity<Scalar>();
    res.dual_residual = infinity<Scalar>();
    have_solution_ = false;
  } else {
    if (status != QpStatus::optimal) {
      compute_primal(qp);
      residuals_current_ = false;
    }
    if (!residuals_current_) stationarity_error(qp);
    res.objective = Scalar(0.5) * res.x.dot(hx_) + qp.g.dot(res.x) + qp.objective_constant;
    Scalar pres(0);
    for (Index j = 0; j < n + m; ++j) {
      const Scalar vj = val_(j);
      pres = std::max(pres, std::max(lo_(j) - vj, vj - up_(j)));
    }
    res.primal_residual = pres;
    res.status = status;
    if (!res.x.allFinite() || !std::isfinite(res.objective)) {
      // Overflow on extreme data: never report a non-finite point as a solution.
      res.status = QpStatus::invalid_input;
      res.x.setZero();
      have_solution_ = false;
    } else {
      have_solution_ = true;
    }
    ws_ = act_;
  }
  res.solve_time_us = std::chrono::duration<double, std::micro>(Clock::now() - t_start_).count();
}

}  // namespace pathmpc
