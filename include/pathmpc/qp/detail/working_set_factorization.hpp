// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/detail/working_set_factorization.hpp
/// WorkingSetFactorization: the factors C_W = Q R of the working set's transformed normals and
/// their updates (docs/formulation.md §14, "Factorisation updates"). The factorisation part of
/// ActiveSetSolver, after qpmad's factorization / active set / givens split: the solver decides
/// which constraint joins or leaves, this class keeps Q and R and solves with them.

#include <pathmpc/common.hpp>
#include <pathmpc/qp/settings.hpp>

#include <algorithm>
#include <cmath>

namespace pathmpc {
namespace detail {

/// Q (n x q, orthonormal columns) and R (q x q, upper triangular) with C_W = Q R, where the
/// columns of C_W are the normals c_j of the working set in the order they joined; q <= n.
///
/// A candidate normal c is first projected (project()): h = Q'c, z = c - Q h and rho = |z|. Then
/// append() makes it the last column of C_W (Q gains z / rho, R gains [h; rho]), in O(n q).
/// remove() deletes a column and restores R with Givens rotations, rotating Q and h alike, in
/// O(n q); after it the direction that left the span is Q's column q, and
/// restore_removed_direction() gives the candidate's component along it back to z. Nothing is
/// refactorised. All storage is sized by reserve(); no member function allocates after it.
template <typename Scalar>
class WorkingSetFactorization {
 public:
  using Vector = VectorX<Scalar>;  ///< dynamic column vector of Scalar
  using Matrix = MatrixX<Scalar>;  ///< dynamic column-major matrix of Scalar

  WorkingSetFactorization() = default;
  /// Storage for normals of dimension n (at most n columns).
  explicit WorkingSetFactorization(Index n) { reserve(n); }

  /// Allocates storage for normals of dimension n and empties the factorisation.
  void reserve(Index n) {
    Q_.setZero(n, n);
    R_.setZero(n, n);
    inv_diag_.setZero(n);
    h_.setZero(n);
    z_.setZero(n);
    reorth_.setZero(n);
    q_ = 0;
    inv_valid_ = 0;
  }

  /// Empties the factorisation (q = 0); the storage stays.
  void clear() {
    q_ = 0;
    inv_valid_ = 0;
  }
  /// q, the number of columns of C_W.
  Index size() const { return q_; }
  /// n, the dimension of the normals.
  Index dimension() const { return Q_.rows(); }
  /// True when q = n: every further normal is dependent.
  bool full() const { return q_ >= Q_.rows(); }

  /// Q, n x n; its first size() columns are the factor.
  const Matrix& Q() const { return Q_; }
  /// R, n x n; its upper-left size() x size() triangle is the factor.
  const Matrix& R() const { return R_; }
  /// h = Q'c of the last projected candidate, rotated by the removals since (first size() entries).
  const Vector& coefficients() const { return h_; }
  /// z = c - Q Q'c of the last projected candidate: its component outside the span (n entries).
  const Vector& remainder() const { return z_; }

  /// Projects the candidate normal c onto the span of Q: h = Q'c, z = c - Q h; returns rho = |z|.
  /// Classical Gram–Schmidt, repeated once when rho has lost more than
  /// QpDefaultTolerances::reorthogonalise of |c| = 1 ("twice is enough", §14).
  Scalar project(const Vector& c) {
    const Index q = q_;
    z_ = c;
    if (q == 0) return z_.norm();
    auto Qq = Q_.leftCols(q);
    h_.head(q).noalias() = Qq.transpose() * c;
    z_.noalias() -= Qq * h_.head(q);
    Scalar rho = z_.norm();
    if (rho < Scalar(QpDefaultTolerances<Scalar>::reorthogonalise)) {
      reorth_.head(q).noalias() = Qq.transpose() * z_;
      z_.noalias() -= Qq * reorth_.head(q);
      h_.head(q) += reorth_.head(q);
      rho = z_.norm();
    }
    return rho;
  }

  /// The projected candidate joins as the last column: Q gains z / rho, R gains [h; rho].
  /// Needs rho = |z| > 0 from project() (or restore_removed_direction()) and size() < n.
  void append(Scalar rho) {
    const Index q = q_;
    Q_.col(q) = z_ / rho;
    R_.col(q).head(q) = h_.head(q);
    R_(q, q) = rho;
    ++q_;
  }

  /// Removes column k of C_W. The columns after it shift left, which leaves R upper Hessenberg
  /// from column k on; Givens rotations of rows j, j + 1 (j = k .. q - 2) restore the triangle and
  /// rotate Q's columns and h alike, so that Q R = C_W still holds and Q's column q - 1 (after
  /// the removal: column size()) is the direction that left the span.
  void remove(Index k) {
    const Index q = q_;
    for (Index c = k; c + 1 < q; ++c) R_.col(c).head(c + 2) = R_.col(c + 1).head(c + 2);
    for (Index j = k; j + 1 < q; ++j) {
      const Scalar a = R_(j, j), b = R_(j + 1, j);
      if (b == Scalar(0)) continue;
      const Scalar rr = std::sqrt(a * a + b * b);
      rotate(j, a / rr, b / rr, rr);
    }
    --q_;
    inv_valid_ = std::min(inv_valid_, k);  // R(j, j) changed from k on
  }

  /// After remove() during a candidate's addition: the candidate's component along the direction
  /// that left the span (Q's column size(), coefficient h(size())) joins z, O(n) instead of
  /// projecting afresh; returns the new rho = |z|.
  Scalar restore_removed_direction() {
    z_.noalias() += h_(q_) * Q_.col(q_);
    return z_.norm();
  }

  /// x.head(q) := R^-1 x.head(q) (back substitution).
  void solve_r(Vector& x) const {
    // Column by column (an axpy over a contiguous column of R each; at the q of MPC working sets,
    // tens, Eigen's blocked triangular solve spent more in its panel and kernel calls), with
    // products by the kept 1 / R(i, i): a division in each step of the chain was most of its time.
    refresh_inverse_diagonal();
    for (Index i = q_ - 1; i >= 0; --i) {
      const Scalar xi = x(i) * inv_diag_(i);
      x(i) = xi;
      if (i > 0) x.head(i).noalias() -= xi * R_.col(i).head(i);
    }
  }
  /// x.head(q) := R^-T x.head(q) (forward substitution).
  void solve_rt(Vector& x) const { solve_rt_from(x, 0); }
  /// x.head(q) := R^-T x.head(q) when its first `from` entries are already solved (those of R's
  /// leading columns, which a removal at position >= from leaves unchanged): O(q (q - from)).
  void solve_rt_from(Vector& x, Index from) const {
    refresh_inverse_diagonal();
    for (Index i = from; i < q_; ++i) {
      const Scalar d = i > 0 ? R_.col(i).head(i).dot(x.head(i)) : Scalar(0);
      x(i) = (x(i) - d) * inv_diag_(i);  // a dot product with a contiguous column of R each
    }
  }
  /// The last entry of y = R^-T e when the first q - 1 entries of y are those of the factor
  /// without its last column (the last step of the forward substitution, O(q)); e_last is e's.
  Scalar solve_rt_last(const Vector& y, Scalar e_last) const {
    const Index l = q_ - 1;
    refresh_inverse_diagonal();
    return (e_last - R_.col(l).head(l).dot(y.head(l))) * inv_diag_(l);
  }
  /// out = Q y (y: first q entries); out = 0 when q = 0.
  void multiply_q(const Vector& y, Vector& out) const {
    if (q_ > 0) {
      out.noalias() = Q_.leftCols(q_) * y.head(q_);
    } else {
      out.setZero();
    }
  }

 private:
  // 1 / R(j, j) for the entries that changed since the last solve: independent divisions that
  // pipeline, once per batch of appends and removals (a warm start's removals come in batches),
  // instead of one in every step of a substitution's dependency chain.
  void refresh_inverse_diagonal() const {
    for (Index j = inv_valid_; j < q_; ++j) inv_diag_(j) = Scalar(1) / R_(j, j);
    inv_valid_ = q_;
  }

  // Rotation of rows j, j + 1 of R (cs, sn zero R(j + 1, j); rr = the new R(j, j)) and of
  // columns j, j + 1 of Q and entries j, j + 1 of h.
  void rotate(Index j, Scalar cs, Scalar sn, Scalar rr) {
    const Index q = q_;
    R_(j, j) = rr;
    R_(j + 1, j) = Scalar(0);
    for (Index l = j + 1; l + 1 < q; ++l) {
      const Scalar t1 = R_(j, l), t2 = R_(j + 1, l);
      R_(j, l) = cs * t1 + sn * t2;
      R_(j + 1, l) = cs * t2 - sn * t1;
    }
    // One pass over both columns (the compiler vectorises it) instead of three with a copy.
    Scalar* qa = Q_.col(j).data();
    Scalar* qb = Q_.col(j + 1).data();
    for (Index r = 0; r < Q_.rows(); ++r) {
      const Scalar a = qa[r], b = qb[r];
      qa[r] = cs * a + sn * b;
      qb[r] = cs * b - sn * a;
    }
    const Scalar h1 = h_(j), h2 = h_(j + 1);
    h_(j) = cs * h1 + sn * h2;
    h_(j + 1) = cs * h2 - sn * h1;
  }

  Matrix Q_;                 // n x n, first q_ columns used
  Matrix R_;                 // n x n, upper-left q_ x q_ triangle used
  mutable Vector inv_diag_;  // n: 1 / R(j, j) for j < inv_valid_ (a cache of the solves)
  mutable Index inv_valid_ = 0;
  Vector h_;       // n: Q'c of the candidate (rotated with Q)
  Vector z_;       // n: c - Q Q'c of the candidate
  Vector reorth_;  // n: Q'z of the reorthogonalisation pass
  Index q_ = 0;
};

}  // namespace detail
}  // namespace pathmpc
