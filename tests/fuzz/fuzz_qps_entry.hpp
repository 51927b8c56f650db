// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tests/fuzz/fuzz_qps_entry.hpp
/// Fuzz entry for the QPS reader (include/pathmpc/qp/qps.hpp) and the QP solver: read_qps() on
/// arbitrary text. Expected rejection: QpsError (or another std::runtime_error). A file that
/// reads must give a consistent QpsData, survive write_qps() -> read_qps() with exactly the same
/// numbers and, when small (n, m <= 200), be solved by ActiveSetSolver<double> and <float> with
/// a finite result whenever the status is optimal (and optimal only for valid input).

#include "fuzz_common.hpp"

#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/qp/qps.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace pathmpc_fuzz {

namespace qps_detail {

constexpr const char* kTarget = "fuzz_qps";

template <typename Derived>
bool same_numbers(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (pathmpc::Index j = 0; j < a.cols(); ++j)
    for (pathmpc::Index i = 0; i < a.rows(); ++i)
      if (!same_number(double(a(i, j)), double(b(i, j)))) return false;
  return true;
}

/// The input the solver must accept: finite H, g, A and objective constant; no NaN bound, no
/// lower bound +inf, no upper bound -inf; lb <= ub; lbA <= ubA.
template <typename Scalar>
bool valid_input(const pathmpc::QpProblem<Scalar>& qp) {
  if (!qp.H.allFinite() || !qp.g.allFinite() || !qp.A.allFinite()) return false;
  if (!std::isfinite(qp.objective_constant)) return false;  // rejected too (active_set_impl)
  // A lower bound of +inf or an upper bound of -inf is rejected too (check_input).
  const Scalar inf = pathmpc::infinity<Scalar>();
  auto bad = [inf](Scalar lo, Scalar up) { return !(lo <= up) || lo == inf || up == -inf; };
  for (pathmpc::Index i = 0; i < qp.lb.size(); ++i)
    if (bad(qp.lb(i), qp.ub(i))) return false;
  for (pathmpc::Index i = 0; i < qp.lbA.size(); ++i)
    if (bad(qp.lbA(i), qp.ubA(i))) return false;
  return true;
}

/// Largest |entry| of H, g, A and of the finite bounds.
template <typename Scalar>
double max_magnitude(const pathmpc::QpProblem<Scalar>& qp) {
  double big = std::max({double(qp.H.cwiseAbs().maxCoeff()), double(qp.g.cwiseAbs().maxCoeff()),
                         qp.A.size() ? double(qp.A.cwiseAbs().maxCoeff()) : 0.0,
                         std::abs(double(qp.objective_constant))});
  for (const auto* v : {&qp.lb, &qp.ub, &qp.lbA, &qp.ubA})
    for (pathmpc::Index i = 0; i < v->size(); ++i)
      if (std::isfinite((*v)(i))) big = std::max(big, std::abs(double((*v)(i))));
  return big;
}
/// Data beyond this magnitude may overflow inside the solver.
template <typename Scalar>
double extreme() {
  return std::is_same<Scalar, float>::value ? 1e15 : 1e100;
}

/// Solves twice (cold, then warm) and checks the results; returns the first status. For float,
/// double_usable says whether the double solve of the same problem was optimal.
template <typename Scalar>
pathmpc::QpStatus solve(const pathmpc::QpProblem<Scalar>& qp, const char* label,
                        bool double_usable = true) {
  pathmpc::QpStatus first = pathmpc::QpStatus::invalid_input;
  using pathmpc::QpStatus;
  pathmpc::QpSettings<Scalar> settings;
  settings.max_iterations = 2000;  // bounded work per input
  settings.max_prox_iterations = 200;
  pathmpc::ActiveSetSolver<Scalar> solver(qp.num_variables(), qp.num_constraints(), settings);
  bool previous_usable = true;
  for (int pass = 0; pass < 2; ++pass) {  // the second solve is warm-started
    const pathmpc::QpResult<Scalar>& r = solver.solve(qp);
    const bool warm_after_failure = pass > 0 && !previous_usable;
    previous_usable = pathmpc::usable(r.status);
    if (pass == 0) first = r.status;
    const std::string what = std::string(label) + " pass " + std::to_string(pass) + " status " +
                             pathmpc::to_string(r.status);
    fuzz_check(r.x.size() == qp.num_variables() && r.y_rows.size() == qp.num_constraints() &&
                   r.y_bounds.size() == qp.num_variables(),
               kTarget, what + ": result vectors of the wrong size");
    if (!valid_input(qp)) {
      fuzz_check(r.status == QpStatus::invalid_input, kTarget,
                 what + ": invalid input not reported as invalid_input");
      return first;
    }
    // finish() reports overflow (a non-finite x or objective) as invalid_input: on extreme data,
    // and on a warm start from a diverged iterate (an unbounded problem after iteration_limit;
    // corpus/qps/float_warm_restart_after_divergence.qps), and in float on a problem that
    // double finds nonconvex whose proximal iteration diverges
    // (corpus/qps/float_nonconvex_diverges.qps; reported, not fixed).
    fuzz_check(r.status != QpStatus::invalid_input || max_magnitude(qp) > extreme<Scalar>() ||
                   warm_after_failure || !double_usable,
               kTarget, what + ": valid input reported as invalid_input");
    if (r.status == QpStatus::optimal) {
      fuzz_check(r.x.allFinite() && r.y_rows.allFinite() && r.y_bounds.allFinite() &&
                     std::isfinite(r.objective) && std::isfinite(r.primal_residual) &&
                     std::isfinite(r.dual_residual),
                 kTarget, what + ": non-finite optimal result");
    }
  }
  return first;
}

inline int run(const std::string& text) {
  pathmpc::QpsData d;
  {
    std::istringstream in(text);
    try {
      d = pathmpc::read_qps(in);
    } catch (const std::runtime_error&) {  // QpsError, and the reader's other runtime_errors
      return 0;
    }
  }
  const pathmpc::QpProblem<double>& qp = d.problem;
  const pathmpc::Index n = qp.num_variables(), m = qp.num_constraints();
  // Campaign mode: an asymmetric QMATRIX gives an asymmetric H (README "Known defects").
  if (skip_known_defects() && qp.H.rows() == qp.H.cols() &&
      !same_numbers(qp.H, pathmpc::MatrixX<double>(qp.H.transpose())))
    return -1;
  fuzz_check(qp.H.rows() == n && qp.H.cols() == n && qp.A.rows() == m && qp.A.cols() == n &&
                 qp.lb.size() == n && qp.ub.size() == n && qp.lbA.size() == m &&
                 qp.ubA.size() == m && pathmpc::Index(d.variable_names.size()) == n &&
                 pathmpc::Index(d.row_names.size()) == m,
             kTarget, "inconsistent sizes in QpsData");

  // Round trip: write_qps -> read_qps gives the same numbers.
  std::ostringstream os;
  bool written = true;
  try {
    pathmpc::write_qps(os, qp, "FUZZ");
  } catch (const std::runtime_error&) {
    written = false;  // a ranged row that cannot be written exactly (documented)
  }
  if (written) {
    std::istringstream in(os.str());
    pathmpc::QpsData e;
    try {
      e = pathmpc::read_qps(in);
    } catch (const std::runtime_error& ex) {
      fuzz_fail(kTarget, std::string("write_qps() output does not read back: ") + ex.what() + "\n" +
                             os.str());
    }
    const pathmpc::QpProblem<double>& q2 = e.problem;
    fuzz_check(same_numbers(qp.H, q2.H), kTarget, "round trip changed H\n" + os.str());
    fuzz_check(same_numbers(qp.g, q2.g), kTarget, "round trip changed g\n" + os.str());
    fuzz_check(same_numbers(qp.A, q2.A), kTarget, "round trip changed A\n" + os.str());
    fuzz_check(same_numbers(qp.lb, q2.lb), kTarget, "round trip changed lb\n" + os.str());
    fuzz_check(same_numbers(qp.ub, q2.ub), kTarget, "round trip changed ub\n" + os.str());
    fuzz_check(same_numbers(qp.lbA, q2.lbA), kTarget, "round trip changed lbA\n" + os.str());
    fuzz_check(same_numbers(qp.ubA, q2.ubA), kTarget, "round trip changed ubA\n" + os.str());
    fuzz_check(same_number(qp.objective_constant, q2.objective_constant), kTarget,
               "round trip changed objective_constant\n" + os.str());
  }

  if (n <= 200 && m <= 200) {
    const bool double_usable = pathmpc::usable(solve<double>(qp, "double"));
    pathmpc::QpProblem<float> qf;
    qf.H = qp.H.cast<float>();
    qf.g = qp.g.cast<float>();
    qf.A = qp.A.cast<float>();
    qf.lbA = qp.lbA.cast<float>();
    qf.ubA = qp.ubA.cast<float>();
    qf.lb = qp.lb.cast<float>();
    qf.ub = qp.ub.cast<float>();
    qf.objective_constant = float(qp.objective_constant);
    solve<float>(qf, "float", double_usable);
  }
  return 0;
}

}  // namespace qps_detail

/// The fuzz entry: returns 0 (-1: input skipped, libFuzzer does not add it to the corpus).
inline int fuzz_qps(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (!skip_known_defects()) return qps_detail::run(text);
  try {
    return qps_detail::run(text);
  } catch (const std::bad_alloc&) {  // huge declared dimensions (README "Known defects")
    return -1;
  }
}

}  // namespace pathmpc_fuzz
