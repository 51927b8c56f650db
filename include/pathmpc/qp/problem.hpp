// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/problem.hpp
/// The dense QP standard form shared by the condensing step and the QP solvers
/// (docs/formulation.md §13-14; generalises thesis Eq. (14): linear term, bounds, two-sided rows):
///
///     minimise    1/2 z' H z + g' z
///     subject to  lb  <= z   <= ub       (simple bounds, n rows)
///                 lbA <= A z <= ubA      (general rows, m rows; lbA = ubA is an equality)
///
/// Absent bounds are +/- infinity. H is symmetric positive semidefinite (n x n), A is m x n.

#include <pathmpc/common.hpp>

#include <cstdint>

namespace pathmpc {

/// Which parts of a QpProblem changed since the solver last saw it; each bit lets
/// ActiveSetSolver::solve() keep what it computed from that part (docs/formulation.md §14,
/// "Update mask"). A bit left out for data that did change gives wrong results.
enum QpUpdate : std::uint32_t {
  kQpUpdateNone = 0u,              ///< nothing changed: everything is kept
  kQpUpdateHessian = 1u << 0,      ///< H changed: refactorise H (and recompute the normals)
  kQpUpdateGradient = 1u << 1,     ///< g changed: recompute w = L^-1 g
  kQpUpdateConstraints = 1u << 2,  ///< A changed: recompute the transformed normals
  kQpUpdateBounds = 1u << 3,       ///< lb, ub, lbA or ubA changed: reread and reclassify them
  kQpUpdateAll = 0xFu,             ///< everything changed (the default)
};

/// Storage of one dense QP. Sized once by resize(); the solvers never resize it.
template <typename Scalar>
struct QpProblem {
  MatrixX<Scalar> H;             ///< n x n Hessian, symmetric (both triangles stored)
  VectorX<Scalar> g;             ///< n gradient
  MatrixX<Scalar> A;             ///< m x n general constraint matrix
  VectorX<Scalar> lbA;           ///< m lower bounds of A z (-inf when absent)
  VectorX<Scalar> ubA;           ///< m upper bounds of A z (+inf when absent)
  VectorX<Scalar> lb;            ///< n lower bounds of z (-inf when absent)
  VectorX<Scalar> ub;            ///< n upper bounds of z (+inf when absent)
  Scalar objective_constant{0};  ///< added to the reported objective only

  QpProblem() = default;
  /// Storage for n variables and m general rows, as resize(n, m).
  QpProblem(Index n, Index m) { resize(n, m); }

  /// Allocates storage for n variables and m general rows: H = 0, g = 0, A = 0, all bounds absent.
  void resize(Index n, Index m) {
    H.setZero(n, n);
    g.setZero(n);
    A.setZero(m, n);
    lbA.setConstant(m, -infinity<Scalar>());
    ubA.setConstant(m, infinity<Scalar>());
    lb.setConstant(n, -infinity<Scalar>());
    ub.setConstant(n, infinity<Scalar>());
    objective_constant = Scalar(0);
  }

  /// n, the number of variables.
  Index num_variables() const { return g.size(); }
  /// m, the number of general rows.
  Index num_constraints() const { return A.rows(); }
};

}  // namespace pathmpc
