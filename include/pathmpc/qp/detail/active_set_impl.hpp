// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/detail/active_set_impl.hpp
/// Bodies of ActiveSetSolver (see qp/active_set.hpp for the method and the API, and
/// docs/formulation.md §14). The factorisation of the working set is
/// detail::WorkingSetFactorization (qp/detail/working_set_factorization.hpp).

#include <pathmpc/qp/active_set.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace pathmpc {
namespace detail {

/// A pseudo-random 64-bit key of (constraint, side) for hashing working sets (splitmix64).
inline std::uint64_t working_set_key(Index j, bool lower) {
  std::uint64_t z = static_cast<std::uint64_t>(2 * j + (lower ? 1 : 0)) + 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

/// The orientation of a side's half-space in the transformed space: a lower bound a'x >= lo has
/// normal +c, an upper bound a'x <= up normal -c (§14 "Method").
template <typename Scalar>
Scalar orientation(std::int8_t side) {
  return side < 0 ? Scalar(1) : Scalar(-1);  // ActiveSetSolver::kAtLower = -1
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
  C_.setZero(n, nc);
  Linv_t_.setZero(n, n);
  inv_nu_.setZero(nc);
  anorm1_.setZero(nc);
  row_coef_.setZero(m);
  fact_.reserve(n);
  packed_.reserve(m, n);
  widx_.setZero(n);
  wside_.setZero(n);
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
  reach_.setZero(nc);
  score_.setZero(nc);
  for (Vector* vec : {&lrow_, &v_, &w_, &geff_, &xc_, &y_, &dual_dir_, &normal_, &refine_res_,
                      &refine_rhs_, &refine_step_, &hx_, &aty_, &kkt_res_, &diff_, &v_eval_}) {
    vec->setZero(n);
  }
  result_ = QpResult<Scalar>{};
  result_.x.setZero(n);
  result_.y_rows.setZero(m);
  result_.y_bounds.setZero(n);
  eps_ = Scalar(0);
  h_scale_ = Scalar(1);
  psd_ = false;
  factor_valid_ = false;
  normals_valid_ = false;
  classified_ = false;
  plain_gradient_ = false;
  have_solution_ = false;
  rows_exact_ = true;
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
  start_solve();
  if (!sizes_match(qp)) {
    finish(qp, QpStatus::invalid_input);
    return result_;
  }
  // What the solver does not hold for this QP counts as changed, whatever the mask says.
  std::uint32_t mask = update_mask;
  if (!factor_valid_) mask |= kQpUpdateHessian;
  if (!normals_valid_) mask |= kQpUpdateConstraints;
  if (!classified_) mask |= kQpUpdateBounds;
  if (!plain_gradient_) mask |= kQpUpdateGradient;
  QpStatus status = check_input(qp, mask);
  if (status != QpStatus::optimal) {
    if (mask & kQpUpdateHessian) factor_valid_ = normals_valid_ = false;
    if (mask & kQpUpdateConstraints) normals_valid_ = false;
    if (mask & kQpUpdateBounds) classified_ = false;
    if (mask & kQpUpdateGradient) plain_gradient_ = false;
    finish(qp, status);
    return result_;
  }
  status = prepare(qp, mask);
  if (status == QpStatus::optimal) status = run(qp, mask);
  finish(qp, status);
  return result_;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::start_solve() {
  t_start_ = Clock::now();
  iterations_ = 0;
  residuals_current_ = false;
  tol_boost_ = Scalar(1);
  refine_steps_ = 1;
  result_.prox_iterations = 0;
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::sizes_match(const QpProblem<Scalar>& qp) const {
  const Index n = n_, m = m_;
  return qp.H.rows() == n && qp.H.cols() == n && qp.g.size() == n && qp.A.rows() == m &&
         qp.A.cols() == n && qp.lbA.size() == m && qp.ubA.size() == m && qp.lb.size() == n &&
         qp.ub.size() == n;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::check_input(const QpProblem<Scalar>& qp,
                                              std::uint32_t mask) const {
  // 0 * v is 0 for every finite v and NaN for +-inf and NaN: one vectorised pass (Eigen's
  // allFinite() compares entry by entry). g and the bounds are cheap to check and are checked at
  // every solve; H and A only when they are read.
  auto finite = [](const auto& M) { return (M.array() * Scalar(0)).sum() == Scalar(0); };
  if ((mask & kQpUpdateHessian) && !finite(qp.H)) return QpStatus::invalid_input;
  if ((mask & kQpUpdateConstraints) && !finite(qp.A)) return QpStatus::invalid_input;
  if (!finite(qp.g) || !std::isfinite(qp.objective_constant)) return QpStatus::invalid_input;
  // lo - up <= 0 fails for NaN and for lo = up = +inf or -inf (the difference is NaN): with
  // lo > up, a lower bound of +inf and an upper bound of -inf, exactly the nonsensical bounds.
  // Counted rather than tested with an early exit, so that the loop vectorises (every solve).
  auto ordered = [](const VectorX<Scalar>& lo, const VectorX<Scalar>& up) {
    Index bad = 0;
    for (Index i = 0; i < lo.size(); ++i) bad += !(lo(i) - up(i) <= Scalar(0));
    return bad == 0;
  };
  if (!ordered(qp.lb, qp.ub) || !ordered(qp.lbA, qp.ubA)) return QpStatus::invalid_input;
  return QpStatus::optimal;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::prepare(const QpProblem<Scalar>& qp, std::uint32_t mask) {
  // The update mask (qp/problem.hpp): each part is recomputed only when it changed or depends on
  // a part that changed (normals on H and A, the constraint kinds on the bounds and the normals).
  if (mask & kQpUpdateHessian) {
    normals_valid_ = false;
    const QpStatus status = factorize(qp.H);
    if (status != QpStatus::optimal) return status;
  }
  if (!normals_valid_ || (mask & kQpUpdateConstraints)) compute_normals(qp.A);
  if (classified_ && !(mask & kQpUpdateBounds)) return QpStatus::optimal;
  const Index n = n_, m = m_;
  lo_.head(n) = qp.lb;
  lo_.tail(m) = qp.lbA;
  up_.head(n) = qp.ub;
  up_.tail(m) = qp.ubA;
  return classify_constraints();
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::run(const QpProblem<Scalar>& qp, std::uint32_t mask) {
  load_working_set();
  refine_ = psd_ || ill_conditioned_;
  if (psd_) return solve_prox(qp);
  if ((mask & kQpUpdateGradient) || !plain_gradient_) {
    geff_ = qp.g;
    set_gradient(geff_);
    plain_gradient_ = true;  // w = L^-1 g: kept while neither g nor L changes
  }
  const QpStatus status = solve_inner(qp);
  const bool inaccurate = status == QpStatus::optimal &&
                          stationarity_error(qp) > Scalar(Tol::prox_switch) * settings_.dual_tol;
  if (!inaccurate && status != QpStatus::cycling) return status;
  // The Cholesky factor passed, but H is so close to singular that the solution does not satisfy
  // H x + g + A'y + z = 0, or the iteration cycles however x is refined: treat H as semidefinite
  // (proximal iterations) from the present working set on.
  if (status == QpStatus::cycling) result_.x = val_.head(n_);  // the proximal centre
  return switch_to_prox(qp);
}

// ---- factorisation of H and the transformed normals -----------------------------------------

template <typename Scalar>
bool ActiveSetSolver<Scalar>::cholesky(const MatrixX<Scalar>& H, Scalar shift, Scalar min_pivot) {
  const Index n = n_;
  plain_gradient_ = false;  // w_ belongs to the old factor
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
    // positive definite, up to the nonconvexity bound (§14 "Semidefinite H").
    Scalar hnorm(1);
    for (Index i = 0; i < n_; ++i) hnorm = std::max(hnorm, H.row(i).cwiseAbs().sum());
    const Scalar eps_max = settings_.nonconvex_tol * hnorm;
    psd_ = true;
    eps_ = std::min(settings_.prox_eps * h_scale_, eps_max);
    while (!cholesky(H, eps_, ztol * eps_)) {
      if (eps_ >= eps_max) return QpStatus::nonconvex;
      eps_ = std::min(eps_ * settings_.prox_eps_raise, eps_max);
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
  transform_normals(A);
  normalise_normals(A);
  packed_.build(A);
  ill_conditioned_ = estimate_ill_conditioned();
  store_inverse_factor();
  normals_valid_ = true;
  classified_ = false;  // the kinds depend on which normals are zero
  // The factorisation of the working set refers to the old normals.
  fact_.clear();
  wshash_ = 0;
  act_.setZero();
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::transform_normals(const MatrixX<Scalar>& A) {
  const Index n = n_, m = m_;
  // Row j of Kt_ is c_j' = (L^-1 a_j)', so Kt_ L' = [I; A]: a triangular solve from the right,
  // left-looking in blocks of kBlock columns. Each block first subtracts the contribution of all
  // columns before it with one matrix-matrix product (in row panels small enough that Eigen's
  // packing buffers stay on the stack: no heap allocation), then solves its own columns one by one.
  // This streams Kt_ once per block instead of once per column (one triangular solve per
  // constraint was 80 % of a moving-linearisation step at Np = 100). The bounds' block is L^-T,
  // upper triangular, so only its rows 0..j enter column j. kBlock and the panel size are cache
  // blocking, not numerics: they change no result.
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
      lrow_.head(jj) = L_.row(j).segment(j0, jj).transpose();
      auto col = Kt_.col(j);
      if (jj > 0) col.head(j).noalias() -= Kt_.block(0, j0, j, jj) * lrow_.head(jj);
      col.head(j + 1) *= inv_d;
      if (m > 0) {
        auto rows = col.tail(m);
        if (jj > 0) rows.noalias() -= Kt_.block(n, j0, m, jj) * lrow_.head(jj);
        rows *= inv_d;
      }
    }
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::normalise_normals(const MatrixX<Scalar>& A) {
  const Index n = n_, m = m_, nc = n + m;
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
  zero_normals_ = (inv_nu_.array() == Scalar(0)).count();
  // The iterations read one normal at a time: a row of Kt_, strided by n + m. Their transposed
  // copy makes each a contiguous column (at n + m = 900 every strided read of a normal missed
  // the cache n times).
  C_ = Kt_.transpose();
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::store_inverse_factor() {
  // The bounds' normals are the columns of L^-1, normalised: row j of Kt_ is (L^-1 e_j)' / nu_j,
  // so L^-T = diag(nu) Kt_.topRows(n) (upper triangular) comes for free. It is used for x when
  // H is well conditioned (estimate_ill_conditioned(); otherwise x is refined from the triangular
  // solve, which is backward stable) and positive definite, and every bound's normal is finite.
  const Index n = n_;
  explicit_inverse_ = !psd_ && !ill_conditioned_ && (n == 0 || inv_nu_.head(n).minCoeff() > 0);
  // Screened row values (§14 "Cost per iteration") need x = L^-T (v - w) from the stored L^-T.
  // Below kScreenMinEntries entries of A the dense A x is one kernel call over an A that fits in
  // the L1 cache, and screening measured slower (the thesis scenario's Np 20 QPs, m n = 3680).
  constexpr Index kScreenMinEntries = 8192;
  screening_ = explicit_inverse_ && m_ * n >= kScreenMinEntries;
  if (!explicit_inverse_) return;
  for (Index j = 0; j < n; ++j) {
    Linv_t_.col(j).head(j + 1) =
        Kt_.col(j).head(j + 1).cwiseQuotient(inv_nu_.head(j + 1));  // rows 0..j: upper triangle
  }
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::estimate_ill_conditioned() const {
  // Condition estimate max_i (H + eps I)_ii * max_i (H + eps I)^-1_ii: beyond about
  // 1 / sqrt(machine eps), x = L^-T (v - w) loses digits and is refined (§14 "Accuracy").
  Scalar dmax(0), dinv(0);
  for (Index i = 0; i < n_; ++i) {
    dmax = std::max(dmax, L_.row(i).head(i + 1).squaredNorm());
    if (inv_nu_(i) > Scalar(0)) dinv = std::max(dinv, Scalar(1) / (inv_nu_(i) * inv_nu_(i)));
  }
  return dmax * dinv >
         Scalar(Tol::refine_condition) / std::sqrt(std::numeric_limits<Scalar>::epsilon());
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::classify_constraints() {
  const Scalar inf = infinity<Scalar>();
  const Scalar ptol = settings_.primal_tol;
  has_equalities_ = false;
  classified_ = false;
  // Violation tolerances (infinite for an absent bound, whose violation is -inf anyway).
  tol_lo_.array() = ptol * (Scalar(1) + lo_.array().abs());
  tol_up_.array() = ptol * (Scalar(1) + up_.array().abs());
  if (zero_normals_ > 0) return classify_with_zero_rows();
  // The common case, every normal nonzero, in loops without branches that the compiler
  // vectorises (this runs at every solve with new bounds). lo = up is an equality; check_input()
  // has rejected lo = up = +-inf.
  // Raw pointers: a store through a byte type may alias anything, so indexing the members
  // would reload their data pointers at every entry and keep the loops from vectorising.
  const Index total = n_ + m_;
  const Scalar* __restrict lo_p = lo_.data();
  const Scalar* __restrict up_p = up_.data();
  const Side* __restrict act_p = act_.data();
  std::uint8_t* __restrict kind_p = kind_.data();
  Scalar* __restrict cand_p = cand_.data();
  Index equalities = 0;
  for (Index j = 0; j < total; ++j) {
    const Scalar lo = lo_p[j], up = up_p[j];
    kind_p[j] = static_cast<std::uint8_t>((lo > -inf ? kHasLower : 0) | (up < inf ? kHasUpper : 0) |
                                          (lo == up ? kEquality : 0));
    equalities += lo == up;
  }
  // Candidates for addition: constraints with a bound outside the factorised working set (kept
  // up to date by push_working, drop and refactorise_working_set).
  for (Index j = 0; j < total; ++j)
    cand_p[j] = kind_p[j] != 0 && act_p[j] == kInactive ? Scalar(1) : Scalar(0);
  has_equalities_ = equalities > 0;
  classified_ = true;
  return QpStatus::optimal;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::classify_with_zero_rows() {
  // classify_constraints() when some rows of A are zero: they have no normal and no kind, and 0
  // must lie within their bounds.
  const Scalar inf = infinity<Scalar>();
  for (Index j = 0; j < n_ + m_; ++j) {
    const Scalar lo = lo_(j), up = up_(j);
    std::uint8_t k = 0;
    if (lo > -inf) k |= kHasLower;
    if (up < inf) k |= kHasUpper;
    if (k == (kHasLower | kHasUpper) && lo == up) k |= kEquality;
    if (inv_nu_(j) == Scalar(0)) {
      if (lo > tol_lo_(j) || up < -tol_up_(j)) return QpStatus::infeasible;
      k = 0;
    }
    kind_(j) = k;
    has_equalities_ = has_equalities_ || (k & kEquality);
    cand_(j) = k != 0 && act_(j) == kInactive ? Scalar(1) : Scalar(0);
  }
  classified_ = true;
  return QpStatus::optimal;
}

// ---- working set ----------------------------------------------------------------------------

template <typename Scalar>
void ActiveSetSolver<Scalar>::set_normal(Index j, Side side) {
  if (side == kAtLower) {
    normal_ = C_.col(j);
  } else {
    normal_ = -C_.col(j);
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::push_working(Index j, Side side, Scalar rho, Scalar lambda,
                                           Scalar e) {
  // The one place where a constraint joins: the factors gain its projected normal (§14
  // "Factorisation updates") and the bookkeeping follows.
  fact_.append(rho);
  const Index q = fact_.size() - 1;
  widx_(q) = j;
  wside_(q) = side;
  lam_(q) = lambda;
  ew_(q) = e;
  act_(j) = side;
  cand_(j) = Scalar(0);
  reach_(j) = infinity<Scalar>();  // in the working set: not screened
  wshash_ ^= detail::working_set_key(j, side == kAtLower);
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::append_if_independent(Index j, Side side) {
  if (fact_.full()) return false;
  set_normal(j, side);
  const Scalar rho = fact_.project(normal_);
  if (!(rho > settings_.zero_tol)) return false;
  push_working(j, side, rho, Scalar(0), Scalar(0));
  return true;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::drop(Index k) {
  const Index q = fact_.size();
  fact_.remove(k);
  const Index j = widx_(k);
  act_(j) = kInactive;
  cand_(j) = kind_(j) != 0 ? Scalar(1) : Scalar(0);
  reach_(j) = -infinity<Scalar>();  // its value is stale (not screened while active)
  wshash_ ^= detail::working_set_key(j, wside_(k) == kAtLower);
  for (Index i = k; i + 1 < q; ++i) {
    widx_(i) = widx_(i + 1);
    wside_(i) = wside_(i + 1);
    lam_(i) = lam_(i + 1);
    ew_(i) = ew_(i + 1);
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::load_working_set() {
  Index n_drop = 0, n_add = 0;  // entries to leave / to join the factorised working set
  bool same = sanitise_requested(n_drop, n_add);
  const Index q = fact_.size();
  if (!same && !has_equalities_ && q > 0) {
    // The factorised working set (act_, normals unchanged) and the requested one often differ in
    // a few entries only (a block of active rows shifted by one stage differs at its two ends):
    // then drop and append those, O(n q) each, instead of factorising all q afresh (O(n q^2)).
    const Index q_new = q - n_drop + n_add;
    if ((n_drop + 2 * n_add) * q < q_new * q_new) {
      update_working_set();
      same = true;
    }
  }
  if (!same) refactorise_working_set();
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::sanitise_requested(Index& n_drop, Index& n_add) {
  // The usual case, a solve from its own last working set: nothing to sanitise when the request
  // is the factorised working set and each of its entries still has its bound (q checks and one
  // comparison of n + m bytes instead of the loop below).
  const Index nc = n_ + m_;
  if (std::equal(ws_.data(), ws_.data() + nc, act_.data())) {
    bool valid = true;
    for (Index i = 0; i < fact_.size(); ++i) {
      const std::uint8_t k = kind_(widx_(i));
      valid = valid & ((k & (wside_(i) == kAtLower ? kHasLower : kHasUpper)) != 0);
    }
    if (valid) return true;
  }
  // Entries that are not kAtLower / kAtUpper or point at an absent bound become inactive; an
  // active equality keeps the side it is factorised with. Raw pointers, as in
  // classify_constraints(): the byte stores would otherwise reload the members' data pointers.
  Side* __restrict ws_p = ws_.data();
  const Side* __restrict act_p = act_.data();
  const std::uint8_t* __restrict kind_p = kind_.data();
  Index drops = 0, adds = 0;
  for (Index j = 0; j < nc; ++j) {
    Side s = ws_p[j];
    const std::uint8_t k = kind_p[j];
    const Side a = act_p[j];
    const bool bounded = (s == kAtLower && (k & kHasLower)) || (s == kAtUpper && (k & kHasUpper));
    s = bounded ? s : Side(kInactive);
    if ((k & kEquality) && s != kInactive && a != kInactive) s = a;
    ws_p[j] = s;
    drops += s != a && a != kInactive;
    adds += s != a && s != kInactive;
  }
  n_drop += drops;
  n_add += adds;
  return n_drop == 0 && n_add == 0;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::update_working_set() {
  for (Index i = fact_.size() - 1; i >= 0; --i) {
    if (ws_(widx_(i)) != act_(widx_(i))) drop(i);
  }
  for (Index j = 0; j < n_ + m_; ++j) {
    if (ws_(j) == kInactive || act_(j) != kInactive) continue;
    if (!append_if_independent(j, ws_(j))) ws_(j) = kInactive;
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::refactorise_working_set() {
  // Factorise the requested working set: equalities first, dependent entries are left out.
  const Index nc = n_ + m_;
  fact_.clear();
  wshash_ = 0;
  act_.setZero();
  for (Index j = 0; j < nc; ++j) cand_(j) = kind_(j) != 0 ? Scalar(1) : Scalar(0);
  for (int pass = 0; pass < 2; ++pass) {
    for (Index j = 0; j < nc; ++j) {
      const Side s = ws_(j);
      if (s == kInactive || ((kind_(j) & kEquality) != 0) != (pass == 0)) continue;
      if (!append_if_independent(j, s)) ws_(j) = kInactive;
    }
  }
}

// ---- iterations -----------------------------------------------------------------------------

template <typename Scalar>
void ActiveSetSolver<Scalar>::set_gradient(const VectorX<Scalar>& g) {
  w_ = g;
  L_.template triangularView<Eigen::Lower>().solveInPlace(w_);
  plain_gradient_ = false;  // the caller says whether g was the QP's own
}

template <typename Scalar>
Scalar ActiveSetSolver<Scalar>::rhs_of(Index j, Side side) const {
  const bool lower = side == kAtLower;
  const Scalar b = lower ? lo_(j) : up_(j);
  const Scalar e = b * inv_nu_(j) + C_.col(j).dot(w_);
  return lower ? e : -e;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::refresh_multipliers() {
  // lam = R^-1 R^-T e for the present working set, negative ones clamped, nothing dropped (for a
  // point accepted by the cycle guard, which must keep its working set).
  const Index q = fact_.size();
  y_.head(q) = ew_.head(q);
  fact_.solve_rt(y_);
  lam_.head(q) = y_.head(q);
  fact_.solve_r(lam_);
  clamp_multipliers();
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::clamp_multipliers() {
  // Inequalities' multipliers below zero (within the dual tolerance, or by rounding) become 0.
  for (Index i = 0; i < fact_.size(); ++i) {
    if (!(kind_(widx_(i)) & kEquality) && lam_(i) < Scalar(0)) lam_(i) = Scalar(0);
  }
  lam_fresh_ = true;
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::restore_dual_feasibility(bool y_current) {
  bool dropped = false;
  // y = R^-T e is current in its first `solved` entries: after a removal at position k the
  // leading k columns of R and entries of e are those of before, and so are y's first k.
  Index solved = y_current ? fact_.size() : 0;
  for (;;) {
    const Index q = fact_.size();
    if (q == 0) {
      lam_fresh_ = true;
      return dropped;
    }
    if (solved < q) {
      y_.segment(solved, q - solved) = ew_.segment(solved, q - solved);
      fact_.solve_rt_from(y_, solved);
    }
    lam_.head(q) = y_.head(q);
    fact_.solve_r(lam_);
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
      clamp_multipliers();
      return dropped;
    }
    drop(worst);
    solved = worst;
    dropped = true;
    ++iterations_;
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::update_rounding_level() {
  const Index n = n_;
  round_ = Scalar(Tol::rounding) * std::numeric_limits<Scalar>::epsilon() *
           (n > 0 ? val_.head(n).cwiseAbs().maxCoeff() : Scalar(0));
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::compute_primal(const QpProblem<Scalar>& qp, bool screened) {
  // screened (only with the stored L^-T, which leaves diff_ = v - w, and without refinement): the
  // row values are recomputed only where v's path since the last full A x may have reached a
  // bound (screen_row_values); otherwise all are.
  const Index n = n_, m = m_;
  auto x = val_.head(n);
  if (explicit_inverse_) {
    // x = L^-T (v - w) as a product with the stored L^-T: a triangular solve is a chain of n
    // dependent steps and was the largest cost of an iteration at n = 23.
    diff_ = v_ - w_;
    x.noalias() = Linv_t_ * diff_;  // zeros below the diagonal: one dense kernel call
  } else {
    x = v_ - w_;
    L_.template triangularView<Eigen::Lower>().transpose().solveInPlace(x);
  }
  update_rounding_level();  // of x: the screened rows' violations need it
  if (m > 0 && screened) {
    screen_row_values();
  } else if (m > 0) {
    compute_row_values(qp);
    rows_exact_ = true;
    if (screening_) reset_screening();
  }
  if (!refine_ || n == 0) return;
  for (int step = 0; step < refine_steps_; ++step) refine_primal(qp);
  update_rounding_level();
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::refine_primal(const QpProblem<Scalar>& qp) {
  // One step of iterative refinement of x for the working set in the original space (§14
  // "Accuracy"): with a small proximal weight x = L^-T (v - w) cancels large terms.
  // r1 = (H + eps I) x + g - N lam, r2 = N' x - b (scaled), correction from the same factors.
  const Index n = n_, m = m_, q = fact_.size();
  auto x = val_.head(n);
  refine_res_.noalias() = qp.H * x;
  refine_res_ += eps_ * x + geff_;
  // - N lam: bounds directly, rows through one product A' c (rows of A are strided).
  Index rows = 0;
  for (Index i = 0; i < q; ++i) rows += widx_(i) >= n;
  if (rows > 0) row_coef_.setZero();
  for (Index i = 0; i < q; ++i) {
    const Index j = widx_(i);
    const Scalar coef = lam_(i) * detail::orientation<Scalar>(wside_(i)) * inv_nu_(j);
    if (j < n) {
      refine_res_(j) -= coef;
    } else {
      row_coef_(j - n) = coef;
    }
  }
  if (rows > 0) refine_res_.noalias() -= qp.A.transpose() * row_coef_;
  L_.template triangularView<Eigen::Lower>().solveInPlace(refine_res_);  // w' = L^-1 r1
  for (Index i = 0; i < q; ++i) {
    const Index j = widx_(i);
    const Scalar o = detail::orientation<Scalar>(wside_(i));
    const Scalar b = wside_(i) == kAtLower ? lo_(j) : up_(j);
    const Scalar r2 = o * (val_(j) - b) * inv_nu_(j);
    refine_rhs_(i) = -r2 + o * C_.col(j).dot(refine_res_);
  }
  if (q > 0) {
    fact_.solve_rt(refine_rhs_);
    fact_.multiply_q(refine_rhs_, refine_step_);
    refine_step_ -= refine_res_;
  } else {
    refine_step_ = -refine_res_;
  }
  L_.template triangularView<Eigen::Lower>().transpose().solveInPlace(refine_step_);
  x += refine_step_;
  if (m > 0) compute_row_values(qp);
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::compute_row_values(const QpProblem<Scalar>& qp) {
  // A x, the largest cost of an iteration at large m: skipping A's zero blocks when it has them
  // (packed_ holds the A of the last compute_normals(), which the update mask says is qp.A).
  const Index n = n_, m = m_;
  auto rows = val_.tail(m);
  if (packed_.used()) {
    packed_.multiply(val_.head(n), rows);
  } else {
    rows.noalias() = qp.A * val_.head(n);
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::reset_screening() {
  // After a full A x: each row may be skipped until v has travelled its scaled distance to the
  // nearer bound (§14 "Cost per iteration"); violated rows (distance <= 0) are never skipped.
  const Index m = m_;
  path_ = Scalar(0);
  v_eval_ = v_;
  reach_.tail(m).array() =
      (cand_.tail(m).array() == Scalar(0))
          .select(infinity<Scalar>(),
                  (val_.tail(m) - lo_.tail(m)).cwiseMin(up_.tail(m) - val_.tail(m)).array() *
                      inv_nu_.tail(m).array());
  rows_exact_ = true;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::screen_row_values() {
  // a'x - lo = nu c'(v - w) - lo with |c| = 1 (§14 "Method"): while x = L^-T (v - w) (no
  // refinement), a row's scaled slack changes by at most the length of v's path, so a row whose
  // scaled distance to its nearer bound exceeded the path travelled since its value was computed
  // is still strictly feasible and keeps its (stale) value: only the others are recomputed, each
  // as nu c'(v - w) from its contiguous normal (diff_ = v - w, set by compute_primal). Rows in the
  // working set are not candidates and not recomputed (drop() marks a leaving row); screen_margin
  // covers the rounding of |c| and of the norms. solve_inner() recomputes all of A x before it
  // accepts a point. The most violated of the recomputed rows is found on the way
  // (select_violated() needs only the bounds then): the others are not violated.
  const Index n = n_, m = m_;
  path_ += (v_ - v_eval_).norm();
  v_eval_ = v_;
  const Scalar reach = path_ * Scalar(Tol::screen_margin);
  const Scalar boost = tol_boost_, rnd = round_;
  row_best_ = -1;
  row_best_score_ = Scalar(0);
  auto recompute = [&](Index j) {
    const Scalar a = C_.col(j).dot(diff_) / inv_nu_(j);  // a'x = nu c'(v - w)
    val_(j) = a;
    reach_(j) = path_ + std::min(a - lo_(j), up_(j) - a) * inv_nu_(j);
    const Scalar score =
        std::max(beyond_tolerance(lo_(j) - a, tol_lo_(j), anorm1_(j), boost, rnd),
                 beyond_tolerance(a - up_(j), tol_up_(j), anorm1_(j), boost, rnd)) *
        inv_nu_(j);
    if (score > row_best_score_) row_best_score_ = score, row_best_ = j;
  };
  // Blocks of kScreenBlock rows tested at once without branches: most blocks have no row to
  // recompute (a branch per row mispredicted at every recomputed row).
  constexpr Index kScreenBlock = 8;
  const Scalar* r = reach_.data();
  Index j = n;
  for (; j + kScreenBlock <= n + m; j += kScreenBlock) {
    int near = 0;
    for (Index k = 0; k < kScreenBlock; ++k) near += r[j + k] <= reach;
    if (near == 0) continue;
    for (Index k = j; k < j + kScreenBlock; ++k) {
      if (r[k] <= reach) recompute(k);  // not the rows in the working set (reach_ = inf)
    }
  }
  for (; j < n + m; ++j) {
    if (r[j] <= reach) recompute(j);
  }
  rows_exact_ = false;
}

template <typename Scalar>
template <typename Shortfall, typename Tolerance, typename Norm1>
auto ActiveSetSolver<Scalar>::beyond_tolerance(const Shortfall& shortfall, const Tolerance& tol,
                                               const Norm1& anorm1, Scalar boost, Scalar round) {
  // The violation test, written once for a single constraint and for all (Eigen arrays): how far
  // the shortfall (lo - a'x or a'x - up) exceeds boost (primal_tol (1 + |bound|) + round |a|_1);
  // > 0 means violated (§14 "Accuracy").
  return shortfall - boost * (tol + round * anorm1);
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::Violated ActiveSetSolver<Scalar>::select_violated() const {
  if (has_equalities_) return select_violated_with_equalities();
  return rows_exact_ ? select_violated_vectorised(n_ + m_) : select_violated_screened();
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::Violated ActiveSetSolver<Scalar>::select_violated_screened()
    const {
  // After screen_row_values(): the bounds' best against the recomputed rows' best (ties go to
  // the lower index, as in the full scan).
  const Violated b = select_violated_vectorised(n_);
  if (row_best_ < 0) return b;
  if (b.index >= 0 && !(row_best_score_ > score_(b.index))) return b;
  const Index p = row_best_;
  const bool lower =
      beyond_tolerance(lo_(p) - val_(p), tol_lo_(p), anorm1_(p), tol_boost_, round_) > Scalar(0);
  return describe_violated(p, lower ? kAtLower : kAtUpper);
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::Violated ActiveSetSolver<Scalar>::describe_violated(
    Index p, Side side) const {
  const bool lower = side == kAtLower;
  Violated v;
  v.index = p;
  v.side = side;
  v.slack = (lower ? val_(p) - lo_(p) : up_(p) - val_(p)) * inv_nu_(p);
  // noise x the violation tolerance of p, scaled like the slack.
  v.noise = Scalar(Tol::noise) * tol_boost_ *
            ((lower ? tol_lo_(p) : tol_up_(p)) + round_ * anorm1_(p)) * inv_nu_(p);
  return v;
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::Violated ActiveSetSolver<Scalar>::select_violated_vectorised(
    Index count) const {
  // Violation beyond the tolerance, scaled by 1 / |L^-1 a_j|, over the candidates among the first
  // count constraints (an infinite bound gives -inf, which the max with 0 removes). The most
  // violated one wins.
  const Scalar boost = tol_boost_, rnd = round_;
  auto lo = lo_.head(count), up = up_.head(count), val = val_.head(count);
  auto tlo = tol_lo_.head(count), tup = tol_up_.head(count), a1 = anorm1_.head(count);
  auto score = score_.head(count);
  score.array() =
      (beyond_tolerance((lo - val).array(), tlo.array(), a1.array(), boost, rnd)
           .cwiseMax(beyond_tolerance((val - up).array(), tup.array(), a1.array(), boost, rnd))
           .cwiseMax(Scalar(0)) *
       inv_nu_.head(count).array() * cand_.head(count).array());
  const Scalar best = count > 0 ? score.maxCoeff() : Scalar(0);
  if (!(best > Scalar(0))) return Violated{};
  Index p = 0;
  while (score_(p) != best) ++p;
  const bool lower =
      beyond_tolerance(lo_(p) - val_(p), tol_lo_(p), anorm1_(p), boost, rnd) > Scalar(0);
  return describe_violated(p, lower ? kAtLower : kAtUpper);
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::Violated
ActiveSetSolver<Scalar>::select_violated_with_equalities() const {
  // Equalities first (§14, step 2): the most violated equality, else the most violated
  // inequality. The score here is the scaled violation itself, not its excess over the tolerance
  // as in select_violated_vectorised(); both pick among the same violated constraints.
  Index best = -1, best_eq = -1;
  Scalar score(0), score_eq(0);
  Side side = kInactive, side_eq = kInactive;
  for (Index j = 0; j < n_ + m_; ++j) {
    const std::uint8_t k = kind_(j);
    if (k == 0 || act_(j) != kInactive) continue;
    const Scalar short_lo = lo_(j) - val_(j), short_up = val_(j) - up_(j);
    Side s = kInactive;
    Scalar sc(0);
    if ((k & kHasLower) &&
        beyond_tolerance(short_lo, tol_lo_(j), anorm1_(j), tol_boost_, round_) > Scalar(0)) {
      s = kAtLower;
      sc = short_lo * inv_nu_(j);
    } else if ((k & kHasUpper) &&
               beyond_tolerance(short_up, tol_up_(j), anorm1_(j), tol_boost_, round_) > Scalar(0)) {
      s = kAtUpper;
      sc = short_up * inv_nu_(j);
    } else {
      continue;
    }
    if (k & kEquality) {
      if (sc > score_eq) score_eq = sc, best_eq = j, side_eq = s;
    } else if (sc > score) {
      score = sc, best = j, side = s;
    }
  }
  if (best_eq >= 0) return describe_violated(best_eq, side_eq);
  if (best >= 0) return describe_violated(best, side);
  return Violated{};
}

template <typename Scalar>
Index ActiveSetSolver<Scalar>::blocking_constraint(Scalar& t1) {
  // Dual direction r = R^-1 Q'c of the constraint being added, and the first active inequality
  // whose multiplier reaches zero along it (-1: none) with its step t1 (§14, step 3).
  const Index q = fact_.size();
  const Scalar ztol = settings_.zero_tol;
  dual_dir_.head(q) = fact_.coefficients().head(q);
  fact_.solve_r(dual_dir_);
  t1 = infinity<Scalar>();
  Index k = -1;
  for (Index i = 0; i < q; ++i) {
    if (dual_dir_(i) > ztol && !(kind_(widx_(i)) & kEquality)) {
      const Scalar t = lam_(i) / dual_dir_(i);
      if (t < t1) t1 = t, k = i;
    }
  }
  return k;
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::AddResult ActiveSetSolver<Scalar>::add_constraint(
    const Violated& p) {
  const Scalar ztol = settings_.zero_tol;
  const Scalar inf = infinity<Scalar>();
  Scalar lam_p(0);
  Scalar slack = p.slack;
  set_normal(p.index, p.side);
  Scalar rho = fact_.project(normal_);
  bool dropped = false;
  for (;;) {
    Scalar t1(0);
    const Index k = blocking_constraint(t1);
    const bool dependent = !(rho > ztol) || fact_.full();
    if (dependent && k < 0) {
      // p is a combination of active constraints and no active constraint can leave: the QP is
      // infeasible, unless the violation is a rounding error of x; refine x first to tell.
      return refine_ ? AddResult::infeasible : AddResult::retry;
    }
    if (dependent && !refine_ && -slack < p.noise) {
      // A dependent constraint violated by little more than the tolerance: at a degenerate vertex
      // this is typically a rounding error of x, and exchanging constraints over it can cycle.
      // Refine x from here on and look again.
      return AddResult::retry;
    }
    const Scalar t2 = dependent ? inf : -slack / (rho * rho);
    if (!dependent && t2 <= t1) {
      take_full_step(p, rho, lam_p, t2, dropped);
      return AddResult::added;
    }
    // Partial step: constraint k leaves, p stays violated (less so).
    const Index q = fact_.size();
    lam_.head(q) -= t1 * dual_dir_.head(q);
    lam_p += t1;
    if (!dependent) {
      v_ += t1 * fact_.remainder();
      slack += t1 * rho * rho;
    }
    drop(k);
    dropped = true;
    ++iterations_;
    rho = fact_.restore_removed_direction();
  }
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::take_full_step(const Violated& p, Scalar rho, Scalar lam_p, Scalar t,
                                             bool dropped) {
  // Full step t: p joins the working set with multiplier lam_p + t.
  const Index q = fact_.size();
  push_working(p.index, p.side, rho, lam_p + t, rhs_of(p.index, p.side));
  ++iterations_;
  if (dropped) {
    restore_dual_feasibility(false);
    fact_.multiply_q(y_, v_);
    return;
  }
  // R gained a last column and nothing else changed: y = R^-T e gains its last entry (the last
  // step of the forward substitution) and v = Q y one term, O(n + q) instead of O(n q).
  y_(q) = fact_.solve_rt_last(y_, ew_(q));
  if (refine_) {
    // Multipliers afresh from R^-1 y (refined iterates: rounding is what is being fought).
    if (restore_dual_feasibility(true)) {
      fact_.multiply_q(y_, v_);
      return;
    }
  } else {
    // The multipliers move along the dual direction r = R^-1 Q'c of this addition, lam - t r
    // (Goldfarb–Idnani), O(q) instead of the O(q^2) solve lam = R^-1 y: t <= the step at which
    // the first of them reaches zero, so they stay >= 0 up to rounding. Rounding can leave one a
    // hair negative where R^-1 y would be below the dual tolerance: solve_inner() recomputes them
    // before it accepts a point (lam_fresh_).
    for (Index i = 0; i < q; ++i) {
      const Scalar l = lam_(i) - t * dual_dir_(i);
      lam_(i) = (kind_(widx_(i)) & kEquality) ? l : std::max(l, Scalar(0));
    }
    lam_fresh_ = false;
  }
  v_.noalias() += y_(q) * fact_.Q().col(q);
}

template <typename Scalar>
bool ActiveSetSolver<Scalar>::out_of_time() const {
  if (!(settings_.time_limit > 0.0)) return false;
  const double elapsed = std::chrono::duration<double>(Clock::now() - t_start_).count();
  return elapsed > settings_.time_limit;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::restart_iterate() {
  // The minimiser on the present working set: multipliers made dual feasible, v = Q R^-T e.
  restore_dual_feasibility();
  fact_.multiply_q(y_, v_);
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::solve_inner(const QpProblem<Scalar>& qp) {
  for (Index i = 0; i < fact_.size(); ++i) ew_(i) = rhs_of(widx_(i), wside_(i));
  restart_iterate();
  hist_.fill(0);
  std::size_t hist_pos = 0;
  for (int point = 0;; ++point) {
    // The first two points of a solve get all of A x, later ones the screened rows (without
    // refinement); a point that looks feasible gets all of A x again before it is accepted. (A
    // solve with a single addition, the most common one after the first, so needs no third A x.)
    compute_primal(qp, point >= 2 && screening_ && !refine_);
    Violated p = select_violated();
    if (p.index < 0 && !rows_exact_) {
      compute_row_values(qp);  // x is exact: the rows only
      reset_screening();
      p = select_violated();
    }
    if (p.index < 0) {
      // Primal feasible: optimal once the multipliers, recomputed as R^-1 R^-T e if they were
      // updated along the way (take_full_step), are dual feasible; else one leaves, go on.
      if (lam_fresh_ || !restore_dual_feasibility()) return QpStatus::optimal;
      fact_.multiply_q(y_, v_);
      continue;
    }
    if (iterations_ >= settings_.max_iterations) return QpStatus::iteration_limit;
    if (out_of_time()) return QpStatus::time_limit;
    const AddResult a = add_constraint(p);
    if (a == AddResult::infeasible) return QpStatus::infeasible;
    if (a == AddResult::added) {
      const CycleCheck c = check_cycle(qp, hist_pos);
      if (c == CycleCheck::accepted) {
        if (!lam_fresh_) refresh_multipliers();
        return QpStatus::optimal;
      }
      if (c == CycleCheck::cycling) return QpStatus::cycling;
    } else {
      // Start again from the present working set with refined primal iterates.
      refine_ = true;
      restart_iterate();
    }
  }
}

template <typename Scalar>
typename ActiveSetSolver<Scalar>::CycleCheck ActiveSetSolver<Scalar>::check_cycle(
    const QpProblem<Scalar>& qp, std::size_t& hist_pos) {
  // Cycle guard (§14 "Accuracy"): in exact arithmetic the dual objective rises at every addition,
  // so no working set comes back. When one does (its hash among the last additions), rounding
  // errors of x drive the iteration round: refine x, then refine twice, then widen the violation
  // tolerance tenfold at a time up to cycle_widen_max for the rest of this solve.
  bool seen = false;
  for (const std::uint64_t h : hist_) seen = seen || h == wshash_;
  hist_[hist_pos] = wshash_;
  hist_pos = (hist_pos + 1) % hist_.size();
  if (!seen) return CycleCheck::none;
  hist_.fill(0);
  if (!refine_) {
    refine_ = true;
  } else if (refine_steps_ < Tol::cycle_refine_steps) {
    refine_steps_ = Tol::cycle_refine_steps;
  } else if (tol_boost_ < Scalar(Tol::cycle_widen_max)) {
    tol_boost_ *= Scalar(Tol::cycle_widen);
  } else {
    // Still cycling: the iterate is as accurate as this problem allows. It counts as optimal
    // when no constraint is violated by more than cycle_accept x the tolerance.
    tol_boost_ = Scalar(Tol::cycle_accept);
    compute_primal(qp);
    return select_violated().index < 0 ? CycleCheck::accepted : CycleCheck::cycling;
  }
  return CycleCheck::escalated;
}

template <typename Scalar>
QpStatus ActiveSetSolver<Scalar>::solve_prox(const QpProblem<Scalar>& qp) {
  // Proximal-point outer iterations (§14 "Semidefinite H").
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
    slow = dx > settings_.prox_slow_ratio * dx_prev ? slow + 1 : 0;
    dx_prev = dx;
    if (slow >= settings_.prox_slow_steps && eps_ > eps_floor) {
      shrink_prox_weight(qp, eps_floor);
      slow = 0;
      dx_prev = infinity<Scalar>();
    }
  }
  return QpStatus::iteration_limit;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::shrink_prox_weight(const QpProblem<Scalar>& qp, Scalar& eps_floor) {
  // Refactorise with the smaller weight and refactorise the same working set. Should H + eps I
  // not be positive definite for the smaller weight, keep the present one from now on.
  const Scalar eps_old = eps_;
  const Scalar eps_new = std::max(eps_floor, eps_ * settings_.prox_eps_shrink);
  ws_ = act_;
  if (cholesky(qp.H, eps_new, settings_.zero_tol * eps_new)) {
    eps_ = eps_new;
  } else {
    cholesky(qp.H, eps_old, settings_.zero_tol * eps_old);
    eps_floor = eps_old;
  }
  compute_normals(qp.A);
  load_working_set();
}

// ---- result ---------------------------------------------------------------------------------

template <typename Scalar>
Scalar ActiveSetSolver<Scalar>::stationarity_error(const QpProblem<Scalar>& qp) {
  QpResult<Scalar>& res = result_;
  const Index n = n_, q = fact_.size();
  res.x = val_.head(n);
  res.y_rows.setZero();
  res.y_bounds.setZero();
  for (Index i = 0; i < q; ++i) {
    // Multiplier convention of QpResult: <= 0 at a lower bound, >= 0 at an upper bound.
    const Index j = widx_(i);
    const Scalar y = -detail::orientation<Scalar>(wside_(i)) * lam_(i) * inv_nu_(j);
    if (j < n) {
      res.y_bounds(j) = y;
    } else {
      res.y_rows(j - n) = y;
    }
  }
  hx_.noalias() = qp.H * res.x;
  aty_.setZero();  // A' y_rows, over the active rows only
  for (Index i = 0; i < q; ++i) {
    const Index j = widx_(i);
    if (j >= n) aty_ += res.y_rows(j - n) * qp.A.row(j - n).transpose();
  }
  kkt_res_ = hx_ + qp.g + res.y_bounds + aty_;
  residuals_current_ = true;
  if (n == 0) {
    res.dual_residual = Scalar(0);
    return Scalar(0);
  }
  res.dual_residual = kkt_res_.cwiseAbs().maxCoeff();
  const Scalar scale =
      Scalar(1) +
      std::max(std::max(hx_.cwiseAbs().maxCoeff(), qp.g.cwiseAbs().maxCoeff()),
               std::max(aty_.cwiseAbs().maxCoeff(), res.y_bounds.cwiseAbs().maxCoeff()));
  return res.dual_residual / scale;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::report_failure(QpStatus status) {
  QpResult<Scalar>& res = result_;
  res.status = status;
  res.x.setZero();
  res.y_rows.setZero();
  res.y_bounds.setZero();
  res.objective = Scalar(0);
  res.primal_residual = infinity<Scalar>();
  res.dual_residual = infinity<Scalar>();
  have_solution_ = false;
}

template <typename Scalar>
void ActiveSetSolver<Scalar>::finish(const QpProblem<Scalar>& qp, QpStatus status) {
  QpResult<Scalar>& res = result_;
  res.iterations = iterations_;
  const Index n = n_, m = m_;
  const bool sizes_ok = qp.g.size() == n && qp.H.rows() == n && qp.H.cols() == n &&
                        qp.A.rows() == m && qp.A.cols() == n;
  if (status == QpStatus::invalid_input || status == QpStatus::nonconvex || !sizes_ok) {
    report_failure(sizes_ok ? status : QpStatus::invalid_input);
  } else {
    if (status != QpStatus::optimal) {
      compute_primal(qp);
      residuals_current_ = false;
    }
    if (!residuals_current_) stationarity_error(qp);
    res.objective = Scalar(0.5) * res.x.dot(hx_) + qp.g.dot(res.x) + qp.objective_constant;
    // Largest violation (an absent bound gives -inf), at least 0; vectorised.
    res.primal_residual =
        n + m > 0 ? std::max(Scalar(0), (lo_ - val_).cwiseMax(val_ - up_).maxCoeff()) : Scalar(0);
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
