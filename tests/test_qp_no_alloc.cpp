// ActiveSetSolver::solve() allocates nothing: every heap allocation of the process is counted
// (heap_counter.hpp: malloc and its kin, so Eigen's allocations and operator new alike), around
// solve() only.
#include "heap_counter.hpp"

#include "test_qp_common.hpp"

#include <pathmpc/qp.hpp>

using namespace pathmpc_test;
using pathmpc::ActiveSetSolver;
using pathmpc::QpStatus;

namespace {

/// Solves and counts the heap allocations made inside solve().
template <typename Scalar>
QpStatus solve_without_allocation(ActiveSetSolver<Scalar>& solver,
                                  const pathmpc::QpProblem<Scalar>& qp, std::uint32_t mask,
                                  long& allocations) {
  const long before = heap_allocations();
  const QpStatus status = solver.solve(qp, mask).status;
  allocations = heap_allocations() - before;
  return status;
}

}  // namespace

TEST_CASE("the heap counter sees every kind of allocation", "[qp][alloc]") {
  // Guards against a no-allocation test that cannot fail. Each count is taken before the
  // assertion that checks it (Catch may allocate).
  REQUIRE(heap_counting_available());
  long before = heap_allocations();
  static int* volatile sink = nullptr;  // keeps the allocation from being optimised away
  sink = new int(3);
  delete sink;
  const long by_new = heap_allocations() - before;
  CHECK(by_new == 1);
  // Eigen allocates with std::malloc, not operator new.
  before = heap_allocations();
  double sum = -1.0;
  {
    Eigen::VectorXd v(1000);
    v.setZero();
    sum = v.sum();
  }
  const long by_eigen = heap_allocations() - before;
  CHECK(sum == 0.0);
  CHECK(by_eigen == 1);
  // Code compiled in another file (the shared instances of the solver) is counted too.
  before = heap_allocations();
  ActiveSetSolver<double> solver;
  solver.reserve(10, 10);
  const long by_reserve = heap_allocations() - before;
  CHECK(by_reserve > 0);
}

TEMPLATE_TEST_CASE("qp solve() does not allocate", "[qp][alloc]", float, double) {
  using Scalar = TestType;
  auto g = rng(1201);
  SECTION("random QPs: positive definite, semidefinite (proximal), warm and cold") {
    for (int i = 0; i < 60; ++i) {
      KnownQpOptions o;
      o.n = uniform_int(g, 1, 60);
      o.m = uniform_int(g, 0, 120);
      o.cond = std::pow(10.0, uniform(g, 0.0, 2.0));
      o.rank_deficit = coin(g, 0.3) ? uniform_int(g, 1, o.n) : 0;
      o.p_tight = 0.0;
      const KnownQp k = random_known_qp(g, o);
      const auto qp = cast_qp<Scalar>(k.qp);
      ActiveSetSolver<Scalar> solver(o.n, o.m);
      long allocations = -1;
      INFO("case " << i << " n " << o.n << " m " << o.m);
      REQUIRE(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, allocations) ==
              QpStatus::optimal);
      CHECK(allocations == 0);
      // Warm start on a changed gradient, a set working set, a cleared one.
      auto qp2 = qp;
      qp2.g *= Scalar(1.1);
      CHECK(solve_without_allocation(solver, qp2, pathmpc::kQpUpdateGradient, allocations) ==
            QpStatus::optimal);
      CHECK(allocations == 0);
      solver.clear_working_set();
      CHECK(solve_without_allocation(solver, qp2, pathmpc::kQpUpdateGradient, allocations) ==
            QpStatus::optimal);
      CHECK(allocations == 0);
      // The same QP again with nothing marked as changed (w = L^-1 g and the bounds' kinds kept).
      CHECK(solve_without_allocation(solver, qp2, pathmpc::kQpUpdateNone, allocations) ==
            QpStatus::optimal);
      CHECK(allocations == 0);
    }
  }
  SECTION("failures: infeasible, nonconvex, invalid input, limits") {
    pathmpc::QpProblem<Scalar> qp(3, 2);
    qp.H.setIdentity();
    qp.A << 1, 1, 0, 1, 1, 0;
    qp.lbA << 1, -pathmpc::infinity<Scalar>();
    qp.ubA << pathmpc::infinity<Scalar>(), 0;
    ActiveSetSolver<Scalar> solver(3, 2);
    long allocations = -1;
    CHECK(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, allocations) ==
          QpStatus::infeasible);
    CHECK(allocations == 0);
    qp.H(2, 2) = -1;
    CHECK(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, allocations) ==
          QpStatus::nonconvex);
    CHECK(allocations == 0);
    qp.H(2, 2) = std::numeric_limits<Scalar>::quiet_NaN();
    CHECK(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, allocations) ==
          QpStatus::invalid_input);
    CHECK(allocations == 0);
    pathmpc::QpProblem<Scalar> wrong(4, 2);
    CHECK(solve_without_allocation(solver, wrong, pathmpc::kQpUpdateAll, allocations) ==
          QpStatus::invalid_input);
    CHECK(allocations == 0);
    pathmpc::QpSettings<Scalar> st;
    st.max_iterations = 1;
    st.time_limit = 10.0;
    ActiveSetSolver<Scalar> limited(3, 2, st);
    qp.H.setIdentity();
    qp.g << 5, 5, 5;
    qp.lbA << -1, -1;
    qp.ubA << 1, 1;
    qp.lb.setConstant(-0.1);
    CHECK(solve_without_allocation(limited, qp, pathmpc::kQpUpdateAll, allocations) ==
          QpStatus::iteration_limit);
    CHECK(allocations == 0);
  }
  SECTION("Maros-Meszaros problems: proximal weight lowered (QSCAGR7) and raised (VALUES)") {
    for (const char* name : {"QSCAGR7", "VALUES", "QAFIRO"}) {
      const auto data = pathmpc::read_qps_file(std::string(PATHMPC_TEST_DATA_DIR) +
                                               "/maros_meszaros/" + name + ".SIF");
      const auto qp = cast_qp<Scalar>(data.problem);
      ActiveSetSolver<Scalar> solver(qp.num_variables(), qp.num_constraints());
      long allocations = -1;
      INFO(name);
      const QpStatus st = solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, allocations);
      if (std::is_same<Scalar, double>::value) CHECK(st == QpStatus::optimal);
      CHECK(allocations == 0);
    }
  }
  SECTION("MPC-like sequence with shifted working sets") {
    MpcLikeQp mpc(25);
    const auto qp0 = cast_qp<Scalar>(mpc.qp);
    ActiveSetSolver<Scalar> solver(mpc.np + 2, 4 * mpc.np);
    Eigen::Vector3d x0(0.4, 0.0, 0.0);
    typename ActiveSetSolver<Scalar>::WorkingSet shifted(4 * mpc.np + mpc.np + 2);
    for (int step = 0; step < 30; ++step) {
      mpc.update(x0, VectorXd::Constant(mpc.np, -0.3), VectorXd::Constant(mpc.np, 0.3));
      const auto qp = cast_qp<Scalar>(mpc.qp);
      if (step > 0) {
        shifted = mpc.shifted(solver.working_set());
        solver.set_working_set(shifted);
      }
      long allocations = -1;
      const std::uint32_t mask =
          step == 0 ? pathmpc::kQpUpdateAll : pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
      REQUIRE(solve_without_allocation(solver, qp, mask, allocations) == QpStatus::optimal);
      CHECK(allocations == 0);
      x0 = MpcLikeQp::step(x0, double(solver.result().x(0)));
    }
  }
}
