// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/detail/packed_rows.hpp
/// PackedRows: the constraint matrix A with its rows sorted so that its zeros form blocks that
/// the product A x can skip, for ActiveSetSolver's iterations (docs/formulation.md §14, "Cost per
/// iteration").

#include <pathmpc/common.hpp>

#include <algorithm>

namespace pathmpc {
namespace detail {

/// A copy of an m x n matrix A with its rows sorted by their number of nonzeros (a stable
/// counting sort), and for each group of kGroup consecutive columns the range of sorted rows
/// that holds their nonzeros. A x is then one matrix-vector product per group over that range
/// only.
///
/// Condensed MPC rows are stage-lower-triangular (the row of stage k depends on the inputs 0..k
/// and perhaps a slack): about half of A is zero, and at large m the dense product is bound by
/// reading A. Sorted by their number of nonzeros, the rows that depend on input j come after all
/// that do not, so the nonzeros of a group of input columns are one range of rows, and the
/// product reads little more than nnz(A) entries. Groups of columns rather than single columns
/// keep the partial sums in registers across columns (Eigen's kernel), which single-column
/// updates (an axpy per column) did not: they were slower than the dense product at m = 160.
/// When the ranges cover more than kDenseFraction of A, used() is false and the caller uses the
/// dense product. All storage is sized by reserve(); build() and multiply() allocate nothing.
template <typename Scalar>
class PackedRows {
 public:
  using Vector = VectorX<Scalar>;  ///< dynamic column vector of Scalar
  using Matrix = MatrixX<Scalar>;  ///< dynamic column-major matrix of Scalar
  using IndexVector = Eigen::Matrix<Index, Eigen::Dynamic, 1>;  ///< dynamic vector of Index

  /// Columns per group (one product each).
  static constexpr Index kGroup = 8;
  /// Above this share of m n entries in the groups' ranges the sorted product is not used.
  static constexpr double kDenseFraction = 0.8;

  /// Storage for an m x n matrix.
  void reserve(Index m, Index n) {
    m_ = m;
    n_ = n;
    perm_.setZero(m);
    key_.setZero(m);
    count_.setZero(n + 2);
    const Index groups = (n + kGroup - 1) / kGroup;
    lo_.setZero(groups);
    hi_.setZero(groups);
    sorted_A_.setZero(m, n);
    sorted_.setZero(m);
    used_ = false;
  }

  /// Sorts and copies A (m x n as given to reserve()). Afterwards used() says whether multiply()
  /// is worth it.
  template <typename Derived>
  void build(const Eigen::MatrixBase<Derived>& A) {
    used_ = false;
    if (m_ == 0 || n_ == 0) return;
    sort_rows(A);
    Index area = 0;
    for (Index j0 = 0, g = 0; j0 < n_; j0 += kGroup, ++g) {
      Index lo = m_, hi = 0;  // the group's nonzeros lie in sorted rows [lo, hi)
      for (Index j = j0; j < std::min(n_, j0 + kGroup); ++j) {
        for (Index i = 0; i < m_; ++i) {
          const Scalar a = A(perm_(i), j);
          sorted_A_(i, j) = a;
          if (a != Scalar(0)) lo = std::min(lo, i), hi = std::max(hi, i + 1);
        }
      }
      lo_(g) = lo;
      hi_(g) = std::max(lo, hi);
      area += (hi_(g) - lo) * (std::min(n_, j0 + kGroup) - j0);
    }
    used_ = static_cast<double>(area) <= kDenseFraction * static_cast<double>(m_ * n_);
  }

  /// True when the last build() found A's zeros worth skipping.
  bool used() const { return used_; }

  /// out = A x for the A of the last build() (only when used()); out has m entries.
  template <typename In, typename Out>
  void multiply(const Eigen::MatrixBase<In>& x, Eigen::MatrixBase<Out>& out) {
    sorted_.setZero();
    for (Index j0 = 0, g = 0; j0 < n_; j0 += kGroup, ++g) {
      const Index lo = lo_(g), rows = hi_(g) - lo_(g), cols = std::min(kGroup, n_ - j0);
      if (rows == 0) continue;
      sorted_.segment(lo, rows).noalias() +=
          sorted_A_.block(lo, j0, rows, cols) * x.segment(j0, cols);
    }
    for (Index i = 0; i < m_; ++i) out(perm_(i)) = sorted_(i);
  }

 private:
  // perm_: the rows by ascending number of nonzeros, ties in their order (counting sort).
  template <typename Derived>
  void sort_rows(const Eigen::MatrixBase<Derived>& A) {
    count_.setZero();
    for (Index i = 0; i < m_; ++i) {
      Index nnz = 0;
      for (Index j = 0; j < n_; ++j) nnz += A(i, j) != Scalar(0);
      key_(i) = nnz;
      ++count_(nnz + 1);
    }
    for (Index k = 1; k <= n_ + 1; ++k) count_(k) += count_(k - 1);
    // count_(k) is now the first sorted position of key k.
    for (Index i = 0; i < m_; ++i) perm_(count_(key_(i))++) = i;
  }

  Index m_ = 0;
  Index n_ = 0;
  IndexVector perm_;   // m: original row of each sorted position
  IndexVector key_;    // m: number of nonzeros of each row
  IndexVector count_;  // n + 2: counting sort buckets
  IndexVector lo_;     // per group of columns: first sorted row with a nonzero
  IndexVector hi_;     // per group: one past the last
  Matrix sorted_A_;    // m x n: A's rows in sorted order
  Vector sorted_;      // m: A x in sorted row order
  bool used_ = false;
};

}  // namespace detail
}  // namespace pathmpc
