// Tests of the dense dual active-set QP solver against independent computations: KKT conditions
// evaluated from the data in long double, QPs built with a known optimum, brute-force enumeration
// of active sets, and constructed infeasible / nonconvex / invalid problems.
#include "test_qp_common.hpp"

#include <pathmpc/qp.hpp>

#include <chrono>
#include <cstdio>
#include <sstream>
#include <vector>

using pathmpc::ActiveSetSolver;
using pathmpc::QpProblem;
using pathmpc::QpSettings;
using pathmpc::QpStatus;
using namespace pathmpc_test;

namespace {

using pathmpc_test::kInf;

/// Skewed size distribution: mostly small, up to n = 100, m = 200.
void random_size(std::mt19937_64& g, int& n, int& m) {
  const double u = uniform(g, 0.0, 1.0);
  n = 1 + static_cast<int>(99.0 * u * u * u * u);
  const double v = uniform(g, 0.0, 1.0);
  m = static_cast<int>(std::min(200.0, (2.0 * n + 4.0) * v * v));
}

std::string describe(int i, const KnownQpOptions& o) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "case %d: n %d m %d cond %.1e hscale %.1e rank deficit %d", i,
                o.n, o.m, o.cond, o.hscale, o.rank_deficit);
  return buf;
}

/// The solve ended optimal and its point satisfies the KKT conditions within tol; returns the
/// largest KKT error.
template <typename S>
double require_optimal_kkt(const QpProblem<S>& qp, const pathmpc::QpResult<S>& r,
                           const std::string& what, double tol) {
  INFO(what << " status " << pathmpc::to_string(r.status));
  REQUIRE(r.status == QpStatus::optimal);
  const KktErrors e = kkt_errors(qp, r.x, r.y_rows, r.y_bounds);
  INFO("primal " << e.primal << " stationarity " << e.stationarity << " sign " << e.sign
                 << " complementarity " << e.complementarity);
  CHECK(e.worst() <= tol);
  return e.worst();
}

/// Brute force for small QPs (H positive definite): every assignment of the constraints to
/// inactive / at lower / at upper with at most n active, the equality-constrained minimiser from
/// a dense KKT solve; the feasible one with the lowest objective is the optimum. Returns false
/// when no assignment is feasible (the QP is infeasible).
bool brute_force(const QpProblem<double>& qp, VectorXd& x_best, double& f_best) {
  const int n = static_cast<int>(qp.g.size()), m = static_cast<int>(qp.A.rows());
  const int nc = n + m;
  MatrixXd N(n, nc);
  VectorXd lo(nc), up(nc);
  N.leftCols(n) = MatrixXd::Identity(n, n);
  N.rightCols(m) = qp.A.transpose();
  lo << qp.lb, qp.lbA;
  up << qp.ub, qp.ubA;
  std::vector<int> state(static_cast<std::size_t>(nc), 0);
  bool found = false;
  f_best = kInf;
  for (;;) {
    int active = 0;
    bool ok = true;
    for (int j = 0; j < nc && ok; ++j) {
      const int s = state[static_cast<std::size_t>(j)];
      if (s == 1 && !std::isfinite(lo(j))) ok = false;
      if (s == 2 && (!std::isfinite(up(j)) || lo(j) == up(j))) ok = false;
      if (s != 0) ++active;
    }
    if (ok && active <= n) {
      MatrixXd K = MatrixXd::Zero(n + active, n + active);
      VectorXd rhs = VectorXd::Zero(n + active);
      K.topLeftCorner(n, n) = qp.H;
      rhs.head(n) = -qp.g;
      int c = 0;
      for (int j = 0; j < nc; ++j) {
        const int s = state[static_cast<std::size_t>(j)];
        if (s == 0) continue;
        K.block(0, n + c, n, 1) = N.col(j);
        K.block(n + c, 0, 1, n) = N.col(j).transpose();
        rhs(n + c) = s == 1 ? lo(j) : up(j);
        ++c;
      }
      Eigen::FullPivLU<MatrixXd> lu(K);
      if (lu.isInvertible()) {
        const VectorXd sol = lu.solve(rhs);
        const VectorXd x = sol.head(n);
        const VectorXd v = N.transpose() * x;
        bool feasible = true;
        for (int j = 0; j < nc && feasible; ++j) {
          const double tol = 1e-9 * (1.0 + std::abs(v(j)));
          if (v(j) < lo(j) - tol || v(j) > up(j) + tol) feasible = false;
        }
        if (feasible) {
          const double f = objective(qp, x);
          if (f < f_best) f_best = f, x_best = x;
          found = true;
        }
      }
    }
    // Next assignment (base 3 counter).
    int j = 0;
    while (j < nc && state[static_cast<std::size_t>(j)] == 2)
      state[static_cast<std::size_t>(j++)] = 0;
    if (j == nc) break;
    ++state[static_cast<std::size_t>(j)];
  }
  return found;
}

}  // namespace

TEST_CASE("qp status strings and usable()", "[qp]") {
  CHECK(std::string(pathmpc::to_string(QpStatus::optimal)) == "optimal");
  CHECK(std::string(pathmpc::to_string(QpStatus::iteration_limit)) == "iteration_limit");
  CHECK(std::string(pathmpc::to_string(QpStatus::time_limit)) == "time_limit");
  CHECK(std::string(pathmpc::to_string(QpStatus::infeasible)) == "infeasible");
  CHECK(std::string(pathmpc::to_string(QpStatus::nonconvex)) == "nonconvex");
  CHECK(std::string(pathmpc::to_string(QpStatus::invalid_input)) == "invalid_input");
  CHECK(std::string(pathmpc::to_string(QpStatus::cycling)) == "cycling");
  CHECK(pathmpc::usable(QpStatus::optimal));
  for (QpStatus s : {QpStatus::iteration_limit, QpStatus::time_limit, QpStatus::infeasible,
                     QpStatus::nonconvex, QpStatus::invalid_input, QpStatus::cycling}) {
    CHECK_FALSE(pathmpc::usable(s));
  }
}

TEST_CASE("qp settings validate() names the bad field and value", "[qp]") {
  auto expect_throw = [](QpSettings<double> s, const std::string& field, const std::string& value) {
    try {
      s.validate();
      FAIL("no exception for " << field);
    } catch (const std::invalid_argument& e) {
      const std::string msg = e.what();
      INFO(msg);
      CHECK(msg.find(field) != std::string::npos);
      CHECK(msg.find(value) != std::string::npos);
    }
  };
  QpSettings<double>{}.validate();
  QpSettings<float>{}.validate();
  QpSettings<double> s;
  s.primal_tol = -1e-3;
  expect_throw(s, "primal_tol", "-0.001");
  s = {};
  s.dual_tol = 0.0;
  expect_throw(s, "dual_tol", "0");
  s = {};
  s.zero_tol = std::nan("");
  expect_throw(s, "zero_tol", "nan");
  s = {};
  s.max_iterations = 0;
  expect_throw(s, "max_iterations", "0");
  s = {};
  s.time_limit = -2.5;
  expect_throw(s, "time_limit", "-2.5");
  s = {};
  s.prox_eps = 1e-8;
  s.prox_eps_min = 1e-6;
  expect_throw(s, "prox_eps_min", "1e-06");
  s = {};
  s.max_prox_iterations = -4;
  expect_throw(s, "max_prox_iterations", "-4");
  s = {};
  s.nonconvex_tol = kInf;
  expect_throw(s, "nonconvex_tol", "inf");
  s = {};
  s.prox_eps_raise = 1.0;
  expect_throw(s, "prox_eps_raise", "1");
  s = {};
  s.prox_slow_ratio = 1.5;
  expect_throw(s, "prox_slow_ratio", "1.5");
  s = {};
  s.prox_slow_steps = 0;
  expect_throw(s, "prox_slow_steps", "0");
  s = {};
  s.prox_eps_shrink = std::nan("");
  expect_throw(s, "prox_eps_shrink", "nan");
  // The solver checks its settings too.
  s = {};
  s.primal_tol = 0.0;
  CHECK_THROWS_AS(ActiveSetSolver<double>(3, 2, s), std::invalid_argument);
  ActiveSetSolver<double> solver(3, 2);
  CHECK_THROWS_AS(solver.set_settings(s), std::invalid_argument);
  CHECK_THROWS_AS(solver.reserve(-1, 2), std::invalid_argument);
}

TEST_CASE("qp closed forms: unconstrained, one bound, one equality", "[qp]") {
  // min 1/2 (x1^2 + 2 x2^2) - x1 - 4 x2: x = (1, 2), f = -4.5.
  QpProblem<double> qp(2, 1);
  qp.H << 1, 0, 0, 2;
  qp.g << -1, -4;
  ActiveSetSolver<double> s(2, 1);
  const auto& r = s.solve(qp);
  REQUIRE(r.status == QpStatus::optimal);
  CHECK(r.x(0) == Approx(1.0).epsilon(1e-14));
  CHECK(r.x(1) == Approx(2.0).epsilon(1e-14));
  CHECK(r.objective == Approx(-4.5).epsilon(1e-14));
  CHECK(r.iterations == 0);
  // x2 <= 1.5: x = (1, 1.5), multiplier of the upper bound 4 - 2*1.5 = 1 >= 0.
  qp.ub(1) = 1.5;
  const auto& r2 = s.solve(qp, pathmpc::kQpUpdateBounds);
  REQUIRE(r2.status == QpStatus::optimal);
  CHECK(r2.x(1) == Approx(1.5).epsilon(1e-14));
  CHECK(r2.y_bounds(1) == Approx(1.0).epsilon(1e-12));
  CHECK(r2.y_bounds(0) == 0.0);
  CHECK(s.working_set()(1) == ActiveSetSolver<double>::kAtUpper);
  // Equality row x1 + x2 = 1 (x2 <= 1.5 inactive): Lagrange: x1 - 1 + y = 0, 2 x2 - 4 + y = 0,
  // x1 + x2 = 1 -> x2 = 4/3 - ... solve: x1 = 1 - y, x2 = 2 - y/2, 3 - 1.5 y = 1 -> y = 4/3.
  qp.A << 1, 1;
  qp.lbA << 1;
  qp.ubA << 1;
  const auto& r3 = s.solve(qp, pathmpc::kQpUpdateConstraints | pathmpc::kQpUpdateBounds);
  REQUIRE(r3.status == QpStatus::optimal);
  CHECK(r3.x(0) == Approx(-1.0 / 3.0).epsilon(1e-13));
  CHECK(r3.x(1) == Approx(4.0 / 3.0).epsilon(1e-13));
  CHECK(r3.y_rows(0) == Approx(4.0 / 3.0).epsilon(1e-13));
  CHECK(r3.primal_residual <= 1e-14);
  CHECK(r3.dual_residual <= 1e-13);
}

TEST_CASE("qp degenerate sizes: no variables, no rows", "[qp]") {
  // n = 0: only rows 0 x in [lbA, ubA].
  QpProblem<double> qp(0, 2);
  qp.lbA << -1.0, -kInf;
  qp.ubA << 1.0, 0.0;
  qp.objective_constant = 2.5;
  ActiveSetSolver<double> s(0, 2);
  const auto& r = s.solve(qp);
  CHECK(r.status == QpStatus::optimal);
  CHECK(r.objective == 2.5);
  qp.lbA(1) = 0.5;
  qp.ubA(1) = kInf;
  CHECK(s.solve(qp).status == QpStatus::infeasible);
  // n = 0, m = 0.
  ActiveSetSolver<double> e(0, 0);
  CHECK(e.solve(QpProblem<double>(0, 0)).status == QpStatus::optimal);
  // m = 0, fixed variables only.
  QpProblem<double> f(2, 0);
  f.H.setIdentity();
  f.g << 1, 1;
  f.lb << 3, -2;
  f.ub = f.lb;
  ActiveSetSolver<double> sf(2, 0);
  const auto& rf = sf.solve(f);
  REQUIRE(rf.status == QpStatus::optimal);
  CHECK(rf.x(0) == 3.0);
  CHECK(rf.x(1) == -2.0);
  CHECK(rf.y_bounds(0) == Approx(-4.0));  // H x + g + z = 0
  CHECK(rf.y_bounds(1) == Approx(1.0));
}

TEST_CASE("qp KKT conditions on many seeded random QPs", "[qp][random]") {
  auto g = rng(101);
  const int count = random_count(10000);
  int semidefinite = 0, total_iterations = 0;
  double worst_kkt = 0.0, worst_obj = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < count; ++i) {
    KnownQpOptions o;
    random_size(g, o.n, o.m);
    const double kind = uniform(g, 0.0, 1.0);
    if (kind < 0.3) {
      o.cond = std::pow(10.0, uniform(g, 0.0, 8.0));  // badly scaled, condition up to 1e8
    } else {
      o.cond = std::pow(10.0, uniform(g, 0.0, 2.0));
    }
    o.hscale = std::pow(10.0, uniform(g, -2.0, 2.0));
    if (kind > 0.85 && o.n > 1) o.rank_deficit = uniform_int(g, 1, std::max(1, o.n / 2));
    o.p_equality = uniform(g, 0.0, 0.3);
    o.p_active = uniform(g, 0.1, 0.8);
    o.p_degenerate = uniform(g, 0.0, 0.5);
    const KnownQp k = random_known_qp(g, o);
    ActiveSetSolver<double> solver(o.n, o.m);
    const auto& r = solver.solve(k.qp);
    const KktErrors e = kkt_errors(k.qp, r.x, r.y_rows, r.y_bounds);
    // Looser for the badly conditioned ones (x itself is only known to ~eps * cond) and for the
    // semidefinite ones (the proximal outer loop stops at a stationarity error of
    // dual_tol * (1 + |g|_inf), relative to |g| rather than to each component).
    const double tol = 1e-9 * std::max(1.0, std::sqrt(o.cond)) + (o.rank_deficit ? 1e-7 : 0.0);
    // Value against the constructed optimum.
    const double f = objective(k.qp, r.x);
    const double obj_err = std::abs(f - k.f_star) / (1.0 + std::abs(k.f_star));
    const bool x_checked = o.rank_deficit == 0 && o.cond <= 1e4;
    const double x_err = (r.x - k.x_star).cwiseAbs().maxCoeff();
    const bool pass = r.status == QpStatus::optimal && e.primal <= tol && e.stationarity <= tol &&
                      e.sign <= tol && e.complementarity <= tol && obj_err <= 10 * tol &&
                      std::abs(r.objective - f) <= 1e-9 * (1.0 + std::abs(f)) &&
                      (!x_checked || x_err <= 1e-6 * (1.0 + k.x_star.norm())) &&
                      std::abs(r.primal_residual - e.primal_abs) <= 1e-12 * (1.0 + e.magnitude) &&
                      std::abs(r.dual_residual - e.stationarity_abs) <= 1e-12 * (1.0 + e.magnitude);
    // A failing QP is written out so that it can be replayed outside the test.
    const std::string replay =
        pass ? std::string()
             : write_failing_qp(k.qp, "qp_random_kkt_seed" + std::to_string(Catch::rngSeed()) +
                                          "_case" + std::to_string(i));
    INFO(describe(i, o) << " status " << pathmpc::to_string(r.status) << " iterations "
                        << r.iterations << "\n"
                        << replay);
    REQUIRE(r.status == QpStatus::optimal);
    INFO("primal " << e.primal << " (" << e.where << ") stationarity " << e.stationarity << " sign "
                   << e.sign << " complementarity " << e.complementarity);
    REQUIRE(e.primal <= tol);
    REQUIRE(e.stationarity <= tol);
    REQUIRE(e.sign <= tol);
    REQUIRE(e.complementarity <= tol);
    INFO("objective " << f << " known optimum " << k.f_star);
    REQUIRE(obj_err <= 10 * tol);
    REQUIRE(std::abs(r.objective - f) <= 1e-9 * (1.0 + std::abs(f)));
    if (x_checked) REQUIRE(x_err <= 1e-6 * (1.0 + k.x_star.norm()));
    // The reported residuals are those of the returned point.
    REQUIRE(std::abs(r.primal_residual - e.primal_abs) <= 1e-12 * (1.0 + e.magnitude));
    REQUIRE(std::abs(r.dual_residual - e.stationarity_abs) <= 1e-12 * (1.0 + e.magnitude));
    REQUIRE(pass);
    worst_kkt = std::max(worst_kkt, e.worst() / tol);
    worst_obj = std::max(worst_obj, obj_err / tol);
    semidefinite += o.rank_deficit > 0;
    total_iterations += r.iterations;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "random KKT: %d QPs (%d semidefinite), %d iterations, worst KKT / tol %.3g, "
      "worst objective error / tol %.3g, %.2f s\n",
      count, semidefinite, total_iterations, worst_kkt, worst_obj, secs);
}

TEST_CASE("qp staircase rows (packed A x): KKT and warm-started sequences", "[qp][random]") {
  // Rows that depend on a prefix of the variables and the last one, like condensed MPC rows: A x
  // is then evaluated without A's zero runs (detail::PackedRows). Each QP is checked against its
  // constructed optimum and the independent KKT checker, then perturbed four times and re-solved
  // warm (H and A kept: the packed copy of A is reused) against a new solver's cold solve.
  auto g = rng(1601);
  const int count = random_count(300);
  for (int i = 0; i < count; ++i) {
    KnownQpOptions o;
    o.n = uniform_int(g, 2, 60);
    o.m = uniform_int(g, 10, 5 * o.n);
    o.p_staircase = 0.95;
    o.p_duplicate = 0.02;
    o.p_combination = 0.02;
    o.p_box_row = 0.0;
    o.p_equality = uniform(g, 0.0, 0.2);
    o.p_active = uniform(g, 0.1, 0.6);
    o.cond = std::pow(10.0, uniform(g, 0.0, 3.0));
    const KnownQp k = random_known_qp(g, o);
    ActiveSetSolver<double> warm(o.n, o.m);
    const auto& r = warm.solve(k.qp);
    INFO(describe(i, o) << " status " << pathmpc::to_string(r.status));
    REQUIRE(r.status == QpStatus::optimal);
    const double tol = 1e-9 * std::max(1.0, std::sqrt(o.cond));
    REQUIRE(kkt_errors(k.qp, r.x, r.y_rows, r.y_bounds).worst() <= tol);
    REQUIRE(std::abs(r.objective - k.f_star) <= 10 * tol * (1.0 + std::abs(k.f_star)));
    QpProblem<double> p = k.qp;
    for (int step = 0; step < 4; ++step) {
      // Stays feasible: the constraints move with a shift dx of the variables.
      VectorXd dx(o.n);
      for (int j = 0; j < o.n; ++j) {
        p.g(j) += 0.1 * normal(g);
        dx(j) = 0.05 * normal(g);
      }
      const VectorXd adx = p.A * dx;
      p.lb += dx;
      p.ub += dx;
      p.lbA += adx;
      p.ubA += adx;
      const auto& rw = warm.solve(p, pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds);
      ActiveSetSolver<double> cold(o.n, o.m);
      const auto& rc = cold.solve(p);
      INFO("step " << step << " warm " << pathmpc::to_string(rw.status) << " cold "
                   << pathmpc::to_string(rc.status));
      REQUIRE(rw.status == QpStatus::optimal);
      REQUIRE(rc.status == QpStatus::optimal);
      const KktErrors e = kkt_errors(p, rw.x, rw.y_rows, rw.y_bounds);
      INFO("primal " << e.primal << " (" << e.where << ") stationarity " << e.stationarity
                     << " sign " << e.sign << " complementarity " << e.complementarity
                     << " iterations " << rw.iterations);
      // At a degenerate vertex the cycle guard may accept violations of a few primal_tol (1e-9)
      // for that solve (active_set.hpp, "Accuracy"; case 294 needs 1.6e-9, with main's solver
      // too): the primal check has that slack, the others have none.
      CHECK(e.primal <= 10 * tol);
      CHECK(std::max({e.stationarity, e.sign, e.complementarity}) <= tol);
      CHECK(std::abs(rw.primal_residual - e.primal_abs) <= 1e-12 * (1.0 + e.magnitude));
      CHECK(std::abs(rw.objective - rc.objective) <= 10 * tol * (1.0 + std::abs(rc.objective)));
    }
  }
}

TEST_CASE("qp screened row values: long warm-started solves equal cold solves", "[qp][warm]") {
  // From the third point of a solve on, only the rows that v's path may have brought to a bound
  // are recomputed (active_set_impl.hpp, screen_row_values; §14 "Cost per iteration"), and all of
  // A x again before a point is accepted. Warm solves of many iterations (a corridor that jumps
  // from step to step, the previous working set kept, as in compare_daqp) must give the cold
  // solve's optimum, satisfy the KKT conditions evaluated in long double, and report the primal
  // residual of a fresh dense A x. (Screening needs m n >= 8192: np >= 46 here.)
  for (const int np : {50, 80}) {
    MpcLikeQp mpc(np);
    const int n = np + 2, m = 4 * np;
    ActiveSetSolver<double> warm(n, m);
    Eigen::Vector3d x0(0.3, 0.0, 0.0);
    int long_solves = 0;
    for (int step = 0; step < 60; ++step) {
      VectorXd lo = VectorXd::Constant(np, -0.3), hi = VectorXd::Constant(np, 0.3);
      for (int k = 0; k < np; ++k) {
        const double sk = 0.4 * std::sin(0.7 * step) + 0.02 * k;  // jumps by up to 0.26 a step
        if (std::abs(sk - 0.2) < 0.15) hi(k) = -0.1 + 0.1 * std::cos(0.3 * step);
        if (std::abs(sk + 0.3) < 0.1) lo(k) = 0.05;
      }
      mpc.update(x0, lo, hi);
      const std::uint32_t mask =
          step == 0 ? pathmpc::kQpUpdateAll : pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
      const auto& rw = warm.solve(mpc.qp, mask);
      ActiveSetSolver<double> cold(n, m);
      const auto& rc = cold.solve(mpc.qp);
      INFO("np " << np << " step " << step << " iterations " << rw.iterations);
      REQUIRE(rw.status == QpStatus::optimal);
      REQUIRE(rc.status == QpStatus::optimal);
      CHECK((rw.x - rc.x).cwiseAbs().maxCoeff() <= 1e-8 * (1.0 + rc.x.cwiseAbs().maxCoeff()));
      CHECK(rw.objective == Approx(rc.objective).epsilon(1e-10).margin(1e-10));
      const KktErrors e = kkt_errors(mpc.qp, rw.x, rw.y_rows, rw.y_bounds);
      CHECK(e.worst() <= 1e-9);
      const VectorXd ax = mpc.qp.A * rw.x;  // fresh, dense
      double viol = 0.0;
      for (int i = 0; i < m; ++i) {
        viol = std::max({viol, mpc.qp.lbA(i) - ax(i), ax(i) - mpc.qp.ubA(i)});
      }
      for (int j = 0; j < n; ++j) {
        viol = std::max({viol, mpc.qp.lb(j) - rw.x(j), rw.x(j) - mpc.qp.ub(j)});
      }
      CHECK(std::abs(rw.primal_residual - viol) <= 1e-12 * (1.0 + ax.cwiseAbs().maxCoeff()));
      long_solves += rw.iterations >= 6;
      x0 = MpcLikeQp::step(x0, rw.x(0));
    }
    std::printf("screened rows, MPC-like np %d: %d of 60 warm solves with >= 6 iterations\n", np,
                long_solves);
    CHECK(long_solves >= 10);  // the screened path was taken
  }
}

TEST_CASE("qp optimum equals brute-force enumeration of active sets (n <= 6)", "[qp]") {
  auto g = rng(202);
  int feasible = 0, infeasible = 0;
  for (int i = 0; i < 150; ++i) {
    const int n = uniform_int(g, 1, 6), m = uniform_int(g, 0, 7 - n);
    QpProblem<double> qp(n, m);
    qp.H = random_hessian(g, n, std::pow(10.0, uniform(g, 0.0, 3.0)), uniform(g, 0.5, 5.0));
    for (int j = 0; j < n; ++j) {
      qp.g(j) = 3.0 * normal(g);
      if (coin(g, 0.7)) qp.lb(j) = normal(g) - 0.5;
      if (coin(g, 0.7))
        qp.ub(j) = std::isfinite(qp.lb(j)) ? qp.lb(j) + uniform(g, 0.0, 2.0) : normal(g) + 0.5;
      if (coin(g, 0.1) && std::isfinite(qp.lb(j))) qp.ub(j) = qp.lb(j);
    }
    for (int k = 0; k < m; ++k) {
      for (int j = 0; j < n; ++j) qp.A(k, j) = coin(g, 0.8) ? normal(g) : 0.0;
      if (k > 0 && coin(g, 0.15)) qp.A.row(k) = qp.A.row(k - 1) * uniform(g, 0.5, 2.0);
      const double c = normal(g);
      if (coin(g, 0.15)) {
        qp.lbA(k) = qp.ubA(k) = c;
      } else {
        if (coin(g, 0.7)) qp.lbA(k) = c - uniform(g, 0.0, 1.0);
        if (coin(g, 0.7)) qp.ubA(k) = c + uniform(g, 0.0, 1.0);
      }
    }
    VectorXd xb;
    double fb = 0.0;
    const bool has_optimum = brute_force(qp, xb, fb);
    ActiveSetSolver<double> solver(n, m);
    const auto& r = solver.solve(qp);
    INFO("case " << i << " n " << n << " m " << m << " status " << pathmpc::to_string(r.status));
    if (has_optimum) {
      ++feasible;
      REQUIRE(r.status == QpStatus::optimal);
      CHECK(r.objective == Approx(fb).epsilon(1e-9).margin(1e-9));
      CHECK((r.x - xb).cwiseAbs().maxCoeff() <= 1e-7);
    } else {
      ++infeasible;
      CHECK(r.status == QpStatus::infeasible);
    }
  }
  std::printf("brute force: %d feasible, %d infeasible\n", feasible, infeasible);
  CHECK(feasible > 50);
  CHECK(infeasible > 5);
}

TEST_CASE("qp infeasible problems are reported as infeasible, quickly", "[qp]") {
  ActiveSetSolver<double> s2(2, 2);
  SECTION("contradictory rows") {
    QpProblem<double> qp(2, 2);
    qp.H.setIdentity();
    qp.A << 1, 1, 1, 1;
    qp.lbA << 1, -kInf;
    qp.ubA << kInf, 0;
    const auto& r = s2.solve(qp);
    CHECK(r.status == QpStatus::infeasible);
    CHECK(r.iterations <= 4);
  }
  SECTION("rows against bounds") {
    // x1 + x2 >= 3 with x1, x2 <= 1.
    QpProblem<double> qp(2, 1);
    qp.H.setIdentity();
    qp.A << 1, 1;
    qp.lbA << 3;
    qp.ub << 1, 1;
    ActiveSetSolver<double> s(2, 1);
    const auto& r = s.solve(qp);
    CHECK(r.status == QpStatus::infeasible);
    CHECK(r.iterations <= 4);
  }
  SECTION("inconsistent equalities") {
    QpProblem<double> qp(3, 3);
    qp.H.setIdentity();
    qp.A << 1, 2, 3, 0, 1, 1, 1, 3, 4;  // row 3 = row 1 + row 2
    qp.lbA << 1, 2, 3.5;
    qp.ubA = qp.lbA;
    ActiveSetSolver<double> s(3, 3);
    const auto& r = s.solve(qp);
    CHECK(r.status == QpStatus::infeasible);
    // ... and consistent ones are fine.
    qp.lbA(2) = qp.ubA(2) = 3.0;
    const auto& r2 = s.solve(qp, pathmpc::kQpUpdateBounds);
    REQUIRE(r2.status == QpStatus::optimal);
    CHECK((qp.A * r2.x - qp.lbA).cwiseAbs().maxCoeff() <= 1e-12);
  }
  SECTION("a violated zero row") {
    QpProblem<double> qp(2, 1);
    qp.H.setIdentity();
    qp.lbA << 1e-3;  // 0 x >= 1e-3
    ActiveSetSolver<double> s(2, 1);
    CHECK(s.solve(qp).status == QpStatus::infeasible);
    qp.lbA << -1.0;
    CHECK(s.solve(qp).status == QpStatus::optimal);
  }
  SECTION("random Farkas-certified infeasible problems") {
    auto g = rng(303);
    for (int i = 0; i < 300; ++i) {
      // Rows a_1..a_k with sum lam_i a_i = 0 (lam > 0) and sum lam_i b_i > 0 cannot all hold
      // (a_i' x >= b_i); embedded among feasible random rows, bounds and equalities.
      const int n = uniform_int(g, 2, 30), k = uniform_int(g, 2, std::min(n + 1, 8));
      const int extra = uniform_int(g, 0, 20), m = k + extra;
      QpProblem<double> qp(n, m);
      qp.H = random_hessian(g, n, std::pow(10.0, uniform(g, 0.0, 4.0)), 1.0,
                            coin(g, 0.2) ? uniform_int(g, 0, n / 2) : 0);
      for (int j = 0; j < n; ++j) qp.g(j) = normal(g);
      VectorXd lam(k), x0(n);
      for (int j = 0; j < n; ++j) x0(j) = normal(g);
      for (int r = 0; r < k; ++r) lam(r) = uniform(g, 0.1, 2.0);
      VectorXd sum = VectorXd::Zero(n);
      double lb_sum = 0.0;
      for (int r = 0; r < k - 1; ++r) {
        for (int j = 0; j < n; ++j) qp.A(r, j) = normal(g);
        sum += lam(r) * qp.A.row(r).transpose();
      }
      qp.A.row(k - 1) = -sum.transpose() / lam(k - 1);
      for (int r = 0; r < k - 1; ++r) {
        qp.lbA(r) = qp.A.row(r).dot(x0) + normal(g);
        lb_sum += lam(r) * qp.lbA(r);
      }
      // lam_k b_k > -lb_sum.
      qp.lbA(k - 1) = (-lb_sum + uniform(g, 1e-3, 1.0)) / lam(k - 1);
      for (int r = 0; r < k; ++r) {
        if (coin(g, 0.5)) {
          // Write a_r' x >= b_r as -a_r' x <= -b_r.
          qp.A.row(r) *= -1.0;
          qp.ubA(r) = -qp.lbA(r);
          qp.lbA(r) = -kInf;
        }
      }
      for (int r = k; r < m; ++r) {
        for (int j = 0; j < n; ++j) qp.A(r, j) = normal(g);
        const double a = qp.A.row(r).dot(x0);
        qp.lbA(r) = coin(g, 0.2) ? a : a - uniform(g, 0.0, 1.0);
        qp.ubA(r) = coin(g, 0.2) ? qp.lbA(r) : a + uniform(g, 0.0, 1.0);
      }
      // Shuffle the rows.
      Eigen::PermutationMatrix<Eigen::Dynamic> perm(m);
      perm.setIdentity();
      std::shuffle(perm.indices().data(), perm.indices().data() + m, g);
      qp.A = perm * qp.A;
      qp.lbA = perm * qp.lbA;
      qp.ubA = perm * qp.ubA;
      ActiveSetSolver<double> s(n, m);
      const auto& r = s.solve(qp);
      INFO("case " << i << " n " << n << " k " << k << " m " << m << " status "
                   << pathmpc::to_string(r.status) << " iterations " << r.iterations);
      REQUIRE(r.status == QpStatus::infeasible);
      CHECK(r.iterations <= 4 * (n + m) + 20);
      CHECK(r.x.allFinite());
    }
  }
}

TEST_CASE("qp invalid input: NaN, Inf, crossed bounds, wrong sizes", "[qp]") {
  QpProblem<double> base(3, 2);
  base.H.setIdentity();
  base.g << 1, 2, 3;
  base.A << 1, 0, 1, 0, 1, 1;
  base.lbA << -1, -1;
  base.ubA << 1, 1;
  ActiveSetSolver<double> s(3, 2);
  REQUIRE(s.solve(base).status == QpStatus::optimal);
  auto expect_invalid = [&](const QpProblem<double>& qp, const char* what) {
    INFO(what);
    ActiveSetSolver<double> fresh(3, 2);
    const auto& r = fresh.solve(qp);
    CHECK(r.status == QpStatus::invalid_input);
    CHECK(r.x.allFinite());
    // The same through a solver that has a factorisation already.
    const auto& r2 = s.solve(qp);
    CHECK(r2.status == QpStatus::invalid_input);
  };
  const double nan = std::nan("");
  QpProblem<double> q = base;
  q.H(1, 2) = nan;
  expect_invalid(q, "NaN in H");
  q = base;
  q.H(0, 0) = kInf;
  expect_invalid(q, "Inf in H");
  q = base;
  q.g(2) = -kInf;
  expect_invalid(q, "Inf in g");
  q = base;
  q.A(1, 0) = nan;
  expect_invalid(q, "NaN in A");
  q = base;
  q.lb(0) = nan;
  expect_invalid(q, "NaN in lb");
  q = base;
  q.ubA(1) = nan;
  expect_invalid(q, "NaN in ubA");
  q = base;
  q.lb(1) = 2.0;
  q.ub(1) = 1.0;
  expect_invalid(q, "lb > ub");
  q = base;
  q.lbA(0) = 0.5;
  q.ubA(0) = 0.4;
  expect_invalid(q, "lbA > ubA");
  q = base;
  q.lb(2) = kInf;
  q.ub(2) = kInf;
  expect_invalid(q, "lb = +inf");
  q = base;
  q.objective_constant = nan;
  expect_invalid(q, "NaN objective constant");
  QpProblem<double> wrong(4, 2);
  wrong.H.setIdentity();
  expect_invalid(wrong, "wrong n");
  QpProblem<double> wrong_m(3, 1);
  wrong_m.H.setIdentity();
  expect_invalid(wrong_m, "wrong m");
  // After all that, the original problem solves again.
  const auto& r = s.solve(base);
  CHECK(r.status == QpStatus::optimal);
}

TEST_CASE("qp nonconvex H is reported as nonconvex", "[qp]") {
  QpProblem<double> qp(2, 0);
  qp.H << 1, 0, 0, -1;
  qp.lb << -1, -1;
  qp.ub << 1, 1;
  ActiveSetSolver<double> s(2, 0);
  CHECK(s.solve(qp).status == QpStatus::nonconvex);
  qp.H << 1, 2, 2, 1;  // eigenvalues 3, -1
  CHECK(s.solve(qp).status == QpStatus::nonconvex);
  qp.H << -1e-3, 0, 0, 0;
  CHECK(s.solve(qp).status == QpStatus::nonconvex);
  auto g = rng(404);
  for (int i = 0; i < 50; ++i) {
    const int n = uniform_int(g, 2, 40);
    MatrixXd H = random_hessian(g, n, 100.0, 1.0);
    const MatrixXd U = random_orthogonal(g, n);
    H -= uniform(g, 1e-3, 1.0) * U.col(0) * U.col(0).transpose() * 2.0;  // one eigenvalue < 0
    // d'Hd < 0 for d = U.col(0) certifies an eigenvalue below d'Hd (Rayleigh quotient).
    const VectorXd d = U.col(0);
    const double curvature = d.dot(H * d);
    if (curvature > -1e-3) continue;
    QpProblem<double> q(n, 1);
    q.H = H;
    q.A.setOnes();
    q.lbA << -1;
    q.ubA << 1;
    ActiveSetSolver<double> sn(n, 1);
    const auto& r = sn.solve(q);
    INFO("case " << i << " curvature d'Hd " << curvature);
    CHECK(r.status == QpStatus::nonconvex);
    CHECK(r.x.allFinite());
  }
}

TEST_CASE("qp semidefinite H: LP and rank-deficient QPs via proximal iterations", "[qp]") {
  SECTION("a small LP") {
    // max x1 + x2 s.t. x1 + 2 x2 <= 4, 3 x1 + x2 <= 6, x >= 0: x = (1.6, 1.2), f = -2.8.
    QpProblem<double> qp(2, 2);
    qp.g << -1, -1;
    qp.A << 1, 2, 3, 1;
    qp.ubA << 4, 6;
    qp.lb << 0, 0;
    ActiveSetSolver<double> s(2, 2);
    const auto& r = s.solve(qp);
    REQUIRE(r.status == QpStatus::optimal);
    CHECK(r.x(0) == Approx(1.6).epsilon(1e-9));
    CHECK(r.x(1) == Approx(1.2).epsilon(1e-9));
    CHECK(r.objective == Approx(-2.8).epsilon(1e-9));
    CHECK(r.prox_iterations >= 1);
    CHECK(s.prox_weight() > 0.0);
    // Multipliers from the dual LP: y = (0.4, 0.2).
    CHECK(r.y_rows(0) == Approx(0.4).epsilon(1e-7));
    CHECK(r.y_rows(1) == Approx(0.2).epsilon(1e-7));
  }
  SECTION("random rank-deficient QPs with a known optimum value") {
    auto g = rng(505);
    for (int i = 0; i < 300; ++i) {
      KnownQpOptions o;
      o.n = uniform_int(g, 2, 40);
      o.m = uniform_int(g, 0, 60);
      o.rank_deficit = uniform_int(g, 1, o.n);
      o.cond = std::pow(10.0, uniform(g, 0.0, 3.0));
      o.p_active = uniform(g, 0.3, 0.9);
      const KnownQp k = random_known_qp(g, o);
      ActiveSetSolver<double> s(o.n, o.m);
      const auto& r = s.solve(k.qp);
      require_optimal_kkt(k.qp, r, describe(i, o), 1e-7);
      CHECK(objective(k.qp, r.x) == Approx(k.f_star).epsilon(1e-8).margin(1e-8));
    }
  }
}

TEST_CASE("qp singular H whose unpivoted Cholesky factor passes (regression)", "[qp]") {
  // A rank-3 4 x 4 H from the random generator (--rng-seed 12): rounding splits its zero
  // eigenvalue into pivots 2e-8 and 4e-10, so the factor "succeeds"; two variables are free.
  // The solver must notice the poor stationarity and fall back to proximal iterations.
  std::istringstream in(R"(NAME          case15814
ROWS
 N  OBJ
COLUMNS
    C1  OBJ  -0.016961529577548047
    C2  OBJ  1.8061169737761937
    C3  OBJ  -0.43655780239019293
    C4  OBJ  0.60937813948701292
RHS
    RHS  OBJ  1.5202841827576086
BOUNDS
 FR BND  C1
 LO BND  C2  0.12785001886407946
 FR BND  C3
 LO BND  C4  2.6464886444504407
 UP BND  C4  3.1673225098074291
QUADOBJ
    C1  C1  0.20872167154114984
    C2  C1  -0.069936685545047339
    C3  C1  -0.0036189758088605029
    C4  C1  0.0045760676280752199
    C2  C2  0.14983695967164518
    C3  C2  -0.20032006469665325
    C4  C2  -0.14466507234745518
    C3  C3  0.32137924976382348
    C4  C3  0.22817421324457615
    C4  C4  0.27639664723030621
ENDATA
)");
  const auto d = pathmpc::read_qps(in);
  ActiveSetSolver<double> s(4, 0);
  const auto& r = s.solve(d.problem);
  REQUIRE(r.status == QpStatus::optimal);
  const KktErrors e = kkt_errors(d.problem, r.x, r.y_rows, r.y_bounds);
  INFO("primal " << e.primal << " stationarity " << e.stationarity);
  CHECK(e.worst() <= 1e-9);
  CHECK(r.prox_iterations >= 1);
}

TEST_CASE("qp rank-deficient H that cycles after its Cholesky factor passed (regression)", "[qp]") {
  // Case 35618 of the random KKT test at seed 1 (tests/data/qp/SOURCE.md): the cycle guard gives
  // up in the positive definite path; the solver must go on with proximal iterations and reach
  // the optimum the generator constructed.
  const auto d =
      pathmpc::read_qps_file(std::string(PATHMPC_TEST_DATA_DIR) + "/qp/rank_deficient_cycling.qps");
  ActiveSetSolver<double> s(d.problem.num_variables(), d.problem.num_constraints());
  const auto& r = s.solve(d.problem);
  require_optimal_kkt(d.problem, r, "case 35618", 1e-7);
  CHECK(r.prox_iterations >= 1);
  CHECK(objective(d.problem, r.x) == Approx(3.5204561906223559).epsilon(1e-8));
}

TEST_CASE("qp warm start gives the cold solution in fewer iterations", "[qp][warm]") {
  SECTION("MPC-like closed loop") {
    for (int np : {10, 25}) {
      MpcLikeQp mpc(np);
      const int n = np + 2, m = 4 * np;
      ActiveSetSolver<double> warm(n, m), cold(n, m);
      Eigen::Vector3d x0(0.4, 0.0, 0.0);
      long warm_iterations = 0, cold_iterations = 0;
      int steps_with_active = 0, steps_not_worse = 0;
      for (int step = 0; step < 80; ++step) {
        VectorXd lo = VectorXd::Constant(np, -0.3), hi = VectorXd::Constant(np, 0.3);
        for (int k = 0; k < np; ++k) {
          const double sk = 0.025 * (step + k + 1);
          if (sk > 0.8 && sk < 1.0) hi(k) = -0.05;
        }
        mpc.update(x0, lo, hi);
        const std::uint32_t mask = step == 0
                                       ? pathmpc::kQpUpdateAll
                                       : pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
        if (step > 0) warm.set_working_set(mpc.shifted(warm.working_set()));
        const auto& rw = warm.solve(mpc.qp, mask);
        cold.clear_working_set();
        const auto& rc = cold.solve(mpc.qp, mask);
        INFO("np " << np << " step " << step);
        REQUIRE(rw.status == QpStatus::optimal);
        REQUIRE(rc.status == QpStatus::optimal);
        REQUIRE((rw.x - rc.x).cwiseAbs().maxCoeff() <= 1e-9);
        CHECK(rw.objective == Approx(rc.objective).epsilon(1e-12).margin(1e-12));
        CHECK(kkt_errors(mpc.qp, rw.x, rw.y_rows, rw.y_bounds).worst() <= 1e-9);
        if (step > 0) {
          warm_iterations += rw.iterations;
          cold_iterations += rc.iterations;
          steps_with_active += warm.num_active() > 0;
          steps_not_worse += rw.iterations <= rc.iterations;
        }
        x0 = MpcLikeQp::step(x0, rw.x(0));
      }
      std::printf(
          "MPC-like np %d: warm %ld iterations, cold %ld (%d steps with active set, warm "
          "not worse in %d of 79)\n",
          np, warm_iterations, cold_iterations, steps_with_active, steps_not_worse);
      CHECK(steps_with_active > 20);
      CHECK(steps_not_worse >= 70);
      CHECK(2 * warm_iterations < cold_iterations);
    }
  }
  SECTION("perturbed random QPs") {
    auto g = rng(606);
    long warm_total = 0, cold_total = 0;
    for (int i = 0; i < 200; ++i) {
      KnownQpOptions o;
      o.n = uniform_int(g, 5, 40);
      o.m = uniform_int(g, 5, 80);
      o.p_active = 0.6;
      o.p_degenerate = 0.0;
      o.p_tight = 0.0;
      const KnownQp k = random_known_qp(g, o);
      ActiveSetSolver<double> s(o.n, o.m);
      REQUIRE(s.solve(k.qp).status == QpStatus::optimal);
      QpProblem<double> p = k.qp;
      // A nearby problem that stays feasible: g perturbed, constraints moved along with a small
      // shift dx of the variables (x* + dx stays feasible).
      VectorXd dx(o.n);
      for (int j = 0; j < o.n; ++j) {
        p.g(j) += 0.03 * normal(g);
        dx(j) = 0.03 * normal(g);
      }
      const VectorXd adx = k.qp.A * dx;
      p.lb += dx;
      p.ub += dx;
      p.lbA += adx;
      p.ubA += adx;
      const auto& rw = s.solve(p, pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds);
      REQUIRE(rw.status == QpStatus::optimal);
      const VectorXd xw = rw.x;
      const int iw = rw.iterations;
      ActiveSetSolver<double> c(o.n, o.m);
      const auto& rc = c.solve(p);
      REQUIRE(rc.status == QpStatus::optimal);
      INFO("case " << i);
      CHECK((xw - rc.x).cwiseAbs().maxCoeff() <= 1e-8 * (1.0 + rc.x.norm()));
      CHECK(iw <= rc.iterations);
      warm_total += iw;
      cold_total += rc.iterations;
    }
    std::printf("perturbed random QPs: warm %ld iterations, cold %ld\n", warm_total, cold_total);
    CHECK(4 * warm_total < cold_total);
  }
}

TEST_CASE("qp warm start from arbitrary working sets gives the optimum", "[qp][warm]") {
  auto g = rng(707);
  for (int i = 0; i < 500; ++i) {
    KnownQpOptions o;
    o.n = uniform_int(g, 1, 30);
    o.m = uniform_int(g, 0, 60);
    o.cond = std::pow(10.0, uniform(g, 0.0, 4.0));
    o.rank_deficit = coin(g, 0.15) ? uniform_int(g, 1, o.n) : 0;
    const KnownQp k = random_known_qp(g, o);
    ActiveSetSolver<double> s(o.n, o.m);
    ActiveSetSolver<double>::WorkingSet ws(o.n + o.m);
    for (int j = 0; j < o.n + o.m; ++j) {
      // Any values: -1, 0, +1, but also out-of-range ones and sides without a bound.
      ws(j) = static_cast<std::int8_t>(uniform_int(g, -1, 1) * (coin(g, 0.05) ? 7 : 1));
    }
    s.set_working_set(ws);
    const auto& r = s.solve(k.qp);
    require_optimal_kkt(k.qp, r, describe(i, o), 1e-7);
    CHECK(objective(k.qp, r.x) == Approx(k.f_star).epsilon(1e-8).margin(1e-8));
  }
  ActiveSetSolver<double> s(3, 1);
  CHECK_THROWS_AS(s.set_working_set(ActiveSetSolver<double>::WorkingSet::Zero(3)),
                  std::invalid_argument);
}

TEST_CASE(
    "qp warm start a few entries away from the factorised working set (updated, not "
    "refactorised) gives the optimum of a fresh solver",
    "[qp][warm]") {
  // H and A are kept, so the solver drops and appends the differing entries of its factorised
  // working set instead of factorising the requested one afresh; a new solver factorises it
  // afresh. Both must reach the known optimum.
  auto g = rng(717);
  int updated = 0;
  for (int i = 0; i < 400; ++i) {
    KnownQpOptions o;
    o.n = uniform_int(g, 2, 30);
    o.m = uniform_int(g, 0, 60);
    o.cond = std::pow(10.0, uniform(g, 0.0, 3.0));
    o.p_equality = 0.0;  // the update path is for inequality-only problems
    o.p_active = uniform(g, 0.3, 0.9);
    const KnownQp k = random_known_qp(g, o);
    ActiveSetSolver<double> kept(o.n, o.m);
    REQUIRE(kept.solve(k.qp).status == QpStatus::optimal);
    ActiveSetSolver<double>::WorkingSet ws = kept.working_set();
    // Change 1-3 entries: leave, join (either side), or switch sides.
    const int changes = uniform_int(g, 1, 3);
    for (int c = 0; c < changes; ++c) {
      const int j = uniform_int(g, 0, o.n + o.m - 1);
      ws(j) = static_cast<std::int8_t>(ws(j) != 0 ? (coin(g, 0.5) ? 0 : -ws(j))
                                                  : (coin(g, 0.5) ? -1 : 1));
    }
    updated += kept.num_active() > 2 * changes;
    kept.set_working_set(ws);
    const auto& r = kept.solve(k.qp, pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds);
    require_optimal_kkt(k.qp, r, describe(i, o), 1e-7);
    ActiveSetSolver<double> fresh(o.n, o.m);
    fresh.set_working_set(ws);
    const auto& rf = fresh.solve(k.qp);
    REQUIRE(rf.status == QpStatus::optimal);
    CHECK(objective(k.qp, r.x) == Approx(k.f_star).epsilon(1e-8).margin(1e-8));
    CHECK(objective(k.qp, rf.x) == Approx(objective(k.qp, r.x)).epsilon(1e-9).margin(1e-9));
  }
  CHECK(updated > 100);  // most cases take the update path (few changes, many active)
}

TEST_CASE("qp a cold start after clear_working_set() repeats a new solver bit for bit",
          "[qp][warm]") {
  // Semidefinite H (proximal iterations, whose centre could carry over from the previous solve)
  // and positive definite H; kQpUpdateAll, so the factorisation is new as well.
  auto g = rng(727);
  for (int i = 0; i < 60; ++i) {
    KnownQpOptions o;
    o.n = uniform_int(g, 2, 25);
    o.m = uniform_int(g, 0, 40);
    o.rank_deficit = i % 2 == 0 ? uniform_int(g, 1, std::max(1, o.n / 2)) : 0;
    const KnownQp first = random_known_qp(g, o);
    const KnownQp second = random_known_qp(g, o);
    ActiveSetSolver<double> used(o.n, o.m), fresh(o.n, o.m);
    REQUIRE(used.solve(first.qp).status == QpStatus::optimal);
    used.clear_working_set();
    const auto& ru = used.solve(second.qp);
    const auto& rf = fresh.solve(second.qp);
    INFO(describe(i, o));
    REQUIRE(ru.status == rf.status);
    CHECK(ru.iterations == rf.iterations);
    CHECK(ru.prox_iterations == rf.prox_iterations);
    CHECK((ru.x.array() == rf.x.array()).all());
  }
}

TEST_CASE("qp update mask: the kept factorisation gives the same result as a new one", "[qp]") {
  auto g = rng(808);
  KnownQpOptions o;
  o.n = 20;
  o.m = 30;
  const KnownQp k = random_known_qp(g, o);
  ActiveSetSolver<double> s(o.n, o.m);
  REQUIRE(s.solve(k.qp).status == QpStatus::optimal);
  QpProblem<double> p = k.qp;
  for (int step = 0; step < 20; ++step) {
    for (int j = 0; j < o.n; ++j) p.g(j) += 0.3 * normal(g);
    std::uint32_t mask = pathmpc::kQpUpdateGradient;
    if (step % 3 == 1) {
      // Change A, moving the row's bounds with its activity at x* (stays feasible).
      const int r = step % o.m, c = step % o.n;
      p.A(r, c) += 0.1;
      p.lbA(r) += 0.1 * k.x_star(c);
      p.ubA(r) += 0.1 * k.x_star(c);
      mask |= pathmpc::kQpUpdateConstraints | pathmpc::kQpUpdateBounds;
    }
    if (step % 5 == 2) {
      p.H += 0.05 * MatrixXd::Identity(o.n, o.n);
      mask |= pathmpc::kQpUpdateHessian;
    }
    const auto& r = s.solve(p, mask);
    ActiveSetSolver<double> fresh(o.n, o.m);
    const auto& rf = fresh.solve(p);
    REQUIRE(r.status == QpStatus::optimal);
    REQUIRE(rf.status == QpStatus::optimal);
    CHECK((r.x - rf.x).cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + rf.x.norm()));
  }
}

TEST_CASE("qp update mask: a partial mask gives the result of a full one on the same QP", "[qp]") {
  // Each mask bit is meaningful (qp/problem.hpp, docs/formulation.md §14): without Hessian the
  // Cholesky factor is kept, without Constraints (and Hessian) the normals, without Gradient
  // (and Hessian, H positive definite) w = L^-1 g, without Bounds (normals kept) the bounds and
  // their classification. On an unchanged QP, leaving out Gradient and Bounds skips work whose
  // result would be the same: bit-for-bit the solve with those bits set. Leaving out Hessian and
  // Constraints keeps the factorisation of the working set: the same optimum to rounding.
  auto g = rng(812);
  for (int i = 0; i < 60; ++i) {
    KnownQpOptions o;
    o.n = uniform_int(g, 1, 30);
    o.m = uniform_int(g, 0, 50);
    o.cond = std::pow(10.0, uniform(g, 0.0, 3.0));
    o.rank_deficit = coin(g, 0.2) && o.n > 1 ? uniform_int(g, 1, o.n / 2 + 1) : 0;
    o.p_equality = i % 2 == 0 ? 0.0 : 0.2;
    const KnownQp k = random_known_qp(g, o);
    INFO(describe(i, o));
    ActiveSetSolver<double> first(o.n, o.m);
    REQUIRE(first.solve(k.qp).status == QpStatus::optimal);
    ActiveSetSolver<double> full = first, gb = first, none = first;
    const auto& rf = full.solve(k.qp, pathmpc::kQpUpdateAll);
    const auto& rgb = gb.solve(k.qp, pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds);
    const auto& rn = none.solve(k.qp, pathmpc::kQpUpdateNone);
    REQUIRE(rf.status == QpStatus::optimal);
    REQUIRE(rgb.status == QpStatus::optimal);
    REQUIRE(rn.status == QpStatus::optimal);
    CHECK(rn.iterations == rgb.iterations);
    CHECK(rn.prox_iterations == rgb.prox_iterations);
    CHECK(rn.x == rgb.x);
    CHECK(rn.y_rows == rgb.y_rows);
    CHECK(rn.y_bounds == rgb.y_bounds);
    CHECK(none.working_set() == gb.working_set());
    const double tol = o.rank_deficit ? 1e-6 : 1e-9 * std::max(1.0, o.cond);
    CHECK((rn.x - rf.x).cwiseAbs().maxCoeff() <= tol * (1.0 + rf.x.norm()));
  }
  // An MPC-like sequence: the exact mask of each step (Gradient | Bounds, or nothing when the
  // step repeats the QP) against kQpUpdateAll.
  MpcLikeQp p(20);
  ActiveSetSolver<double> exact(22, 80), all(22, 80);
  Eigen::Vector3d x0(0.3, -0.1, 0.05);
  for (int step = 0; step < 40; ++step) {
    const bool repeat = step % 4 == 3;
    if (!repeat) {
      Eigen::VectorXd lo(20), hi(20);
      for (int j = 0; j < 20; ++j) {
        lo(j) = 0.2 * std::sin(0.1 * (step + j)) - 0.1;
        hi(j) = lo(j) + 0.2;
      }
      p.update(x0, lo, hi);
    }
    const std::uint32_t mask = step == 0 ? pathmpc::kQpUpdateAll
                               : repeat  ? pathmpc::kQpUpdateNone
                                         : pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
    const auto& re = exact.solve(p.qp, mask);
    const auto& ra = all.solve(p.qp, pathmpc::kQpUpdateAll);
    REQUIRE(re.status == QpStatus::optimal);
    REQUIRE(ra.status == QpStatus::optimal);
    CHECK((re.x - ra.x).cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + ra.x.norm()));
    if (!repeat) x0 = MpcLikeQp::step(x0, re.x(0));
  }
}

TEST_CASE("qp cycling is reported as QpStatus::cycling, not as an iteration limit", "[qp]") {
  // A float QP found by a throwaway random check: case 867 of 1000 random QPs
  // (generator of the random KKT test, std::mt19937_64 seeded 202), re-solved warm after a
  // perturbation of g. Its working sets keep repeating in the proximal iterations however x is
  // refined; the solver used to report iteration_limit long before max_iterations. Rounding
  // decides whether a vertex cycles, so other compilers or -march flags may solve it: then it
  // must be optimal.
  std::mt19937_64 g(202);
  QpProblem<float> qp, qp2;
  for (int i = 0; i <= 867; ++i) {
    KnownQpOptions o;
    random_size(g, o.n, o.m);
    const double kind = uniform(g, 0.0, 1.0);
    o.cond =
        kind < 0.3 ? std::pow(10.0, uniform(g, 0.0, 8.0)) : std::pow(10.0, uniform(g, 0.0, 2.0));
    o.hscale = std::pow(10.0, uniform(g, -2.0, 2.0));
    if (kind > 0.85 && o.n > 1) o.rank_deficit = uniform_int(g, 1, std::max(1, o.n / 2));
    o.p_equality = uniform(g, 0.0, 0.3);
    o.p_active = uniform(g, 0.1, 0.8);
    o.p_degenerate = uniform(g, 0.0, 0.5);
    const KnownQp k = random_known_qp(g, o);
    qp = cast_qp<float>(k.qp);
    qp2 = qp;
    for (int j = 0; j < o.n; ++j) qp2.g(j) += float(0.01 * normal(g));
  }
  ActiveSetSolver<float> s(qp.num_variables(), qp.num_constraints());
  REQUIRE(s.solve(qp).status == QpStatus::optimal);
  const auto& r = s.solve(qp2);
  INFO("status " << pathmpc::to_string(r.status) << " iterations " << r.iterations << " prox "
                 << r.prox_iterations);
  CHECK((r.status == QpStatus::cycling || r.status == QpStatus::optimal));
  if (r.status == QpStatus::cycling) {
    CHECK(r.iterations < s.settings().max_iterations);
    CHECK(r.prox_iterations < s.settings().max_prox_iterations);
    CHECK_FALSE(pathmpc::usable(r.status));
    // The last iterate and its true residuals, as after iteration_limit.
    CHECK(r.x.allFinite());
    CHECK(std::isfinite(r.primal_residual));
    CHECK(std::isfinite(r.dual_residual));
  }
  std::printf("cycling case: status %s, %d iterations, %d proximal steps\n",
              pathmpc::to_string(r.status), r.iterations, r.prox_iterations);
}

TEST_CASE("qp iteration and time limits return a finite last iterate", "[qp]") {
  auto g = rng(909);
  KnownQpOptions o;
  o.n = 40;
  o.m = 80;
  o.p_active = 0.8;
  const KnownQp k = random_known_qp(g, o);
  {
    ActiveSetSolver<double> full(o.n, o.m);
    REQUIRE(full.solve(k.qp).status == QpStatus::optimal);
    REQUIRE(full.result().iterations > 10);
  }
  QpSettings<double> st;
  st.max_iterations = 5;
  ActiveSetSolver<double> s(o.n, o.m, st);
  const auto& r = s.solve(k.qp);
  CHECK(r.status == QpStatus::iteration_limit);
  CHECK(r.iterations >= 5);
  CHECK(r.x.allFinite());
  CHECK(std::isfinite(r.objective));
  CHECK(std::isfinite(r.primal_residual));
  CHECK(std::isfinite(r.dual_residual));
  // The reported primal residual is the true one of the returned point.
  const KktErrors e = kkt_errors(k.qp, r.x, r.y_rows, r.y_bounds);
  CHECK(e.primal > 0.0);
  // A dual method keeps stationarity while primal feasibility is not reached yet.
  CHECK(e.stationarity <= 1e-9);
  st = {};
  st.time_limit = 1e-9;
  ActiveSetSolver<double> t(o.n, o.m, st);
  const auto& rt = t.solve(k.qp);
  CHECK(rt.status == QpStatus::time_limit);
  CHECK(rt.x.allFinite());
  CHECK(rt.solve_time_us > 0.0);
}

TEMPLATE_TEST_CASE("qp random QPs in float and double", "[qp][random]", float, double) {
  using Scalar = TestType;
  auto g = rng(1001);
  const double tol = double(Tol<Scalar>::loose);
  double worst = 0.0;
  for (int i = 0; i < 400; ++i) {
    KnownQpOptions o;
    o.n = uniform_int(g, 1, 40);
    o.m = uniform_int(g, 0, 60);
    o.cond = std::pow(10.0, uniform(g, 0.0, std::is_same<Scalar, float>::value ? 2.0 : 6.0));
    o.p_tight = 0.0;  // a hair's gap is below float resolution
    const KnownQp k = random_known_qp(g, o);
    const QpProblem<Scalar> qp = cast_qp<Scalar>(k.qp);
    ActiveSetSolver<Scalar> s(o.n, o.m);
    const auto& r = s.solve(qp);
    const bool pass =
        r.status == QpStatus::optimal && kkt_errors(qp, r.x, r.y_rows, r.y_bounds).worst() <= tol;
    // The QP as solved (the cast data, exact in double), for replay.
    const std::string replay =
        pass ? std::string()
             : write_failing_qp(cast_qp<double>(qp),
                                std::string("qp_random_") +
                                    (std::is_same<Scalar, float>::value ? "float" : "double") +
                                    "_seed" + std::to_string(Catch::rngSeed()) + "_case" +
                                    std::to_string(i));
    INFO(replay);
    worst = std::max(worst, require_optimal_kkt(qp, r, describe(i, o), tol));
    // The double problem's optimum, evaluated on the cast data.
    const double f = objective(qp, r.x);
    CHECK(std::abs(f - k.f_star) <= 10 * tol * (1.0 + std::abs(k.f_star)));
  }
  std::printf("random QPs (%s): worst KKT error %.3g\n",
              std::is_same<Scalar, float>::value ? "float" : "double", worst);
}
