// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp/result.hpp
/// Outcome of one QP solve: a status code and the solution with its multipliers and diagnostics
/// (docs/formulation.md §14; multiplier signs in docs/conventions.md).

#include <pathmpc/common.hpp>

namespace pathmpc {

/// Why a QP solve stopped. Positive = the solution is usable, negative = failure.
enum class QpStatus : int {
  optimal = 1,  ///< KKT conditions hold to the tolerances
  iteration_limit =
      -1,           ///< QpSettings::max_iterations reached; x is the last (dual-feasible) iterate
  time_limit = -2,  ///< QpSettings::time_limit reached; x is the last iterate
  infeasible = -3,  ///< the constraints contradict each other (primal infeasible)
  nonconvex = -4,   ///< H has a negative eigenvalue (Cholesky of H + eps I failed)
  invalid_input = -5,  ///< NaN/Inf in H, g, A or a finite bound; lb > ub; lbA > ubA; wrong sizes
  /// Working sets kept repeating (rounding at a degenerate vertex) although x was refined and the
  /// violation tolerance widened to its limit; x is the last iterate, as after iteration_limit
  /// (DAQP's cycling exit; docs/formulation.md §14, "Accuracy")
  cycling = -6,
};

/// "optimal", "iteration_limit", "time_limit", "infeasible", "nonconvex", "invalid_input" or
/// "cycling".
constexpr const char* to_string(QpStatus status) {
  switch (status) {
    case QpStatus::optimal:
      return "optimal";
    case QpStatus::iteration_limit:
      return "iteration_limit";
    case QpStatus::time_limit:
      return "time_limit";
    case QpStatus::infeasible:
      return "infeasible";
    case QpStatus::nonconvex:
      return "nonconvex";
    case QpStatus::invalid_input:
      return "invalid_input";
    case QpStatus::cycling:
      return "cycling";
  }
  return "unknown";
}

/// True when the result may be applied (the solution is optimal). After iteration_limit,
/// time_limit or cycling the iterate of a dual method is in general not primal feasible, so it is
/// not usable.
constexpr bool usable(QpStatus status) { return static_cast<int>(status) > 0; }

/// Result of ActiveSetSolver<Scalar>::solve(). Sized once by the solver; the vectors keep their
/// size between solves.
///
/// Sign convention of the multipliers (stationarity):
///     H x + g + A' y_rows + y_bounds = 0,
/// y_rows(i) <= 0 when row i is active at its lower bound lbA(i), >= 0 at its upper bound ubA(i),
/// 0 when inactive (any sign for an equality row, lbA(i) = ubA(i)); the same for y_bounds and
/// lb/ub.
template <typename Scalar>
struct QpResult {
  QpStatus status = QpStatus::invalid_input;  ///< why the solver stopped; usable() when > 0
  VectorX<Scalar> x;                          ///< n: solution (or last iterate when not optimal)
  VectorX<Scalar> y_rows;                     ///< m: multipliers of lbA <= A x <= ubA
  VectorX<Scalar> y_bounds;                   ///< n: multipliers of lb <= x <= ub
  Scalar objective{0};                        ///< 1/2 x'Hx + g'x + objective_constant at x
  int iterations = 0;          ///< working-set changes (additions + removals), all proximal steps
  int prox_iterations = 0;     ///< proximal outer steps (0 when H was positive definite)
  Scalar primal_residual{0};   ///< max violation of lb <= x <= ub and lbA <= A x <= ubA
  Scalar dual_residual{0};     ///< max |H x + g + A' y_rows + y_bounds|
  double solve_time_us = 0.0;  ///< wall-clock time of solve() [us], std::chrono::steady_clock
};

}  // namespace pathmpc
