// ActiveSetSolver::solve() allocates nothing: Eigen's run-time malloc check (an eigen_assert that
// throws) and a count of global operator new calls, both around solve() only.
#define EIGEN_RUNTIME_NO_MALLOC
#include <stdexcept>
#define eigen_assert(x)                                             \
  do {                                                              \
    if (!(x)) throw std::runtime_error("eigen_assert failed: " #x); \
  } while (false)

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_news{0};
}  // namespace

// AddressSanitizer brings its own operator new / delete (and reports a mismatch against these
// replacements), so under ASan only Eigen's malloc check runs; the count runs in the plain build.
#if defined(__SANITIZE_ADDRESS__)
#define PATHMPC_COUNT_NEW 0
#else
#define PATHMPC_COUNT_NEW 1
namespace {
// Out of line, so that the compiler does not pair the std::malloc / std::free inside with the
// new / delete expressions of the standard library (-Wmismatched-new-delete).
[[gnu::noinline]] void* counted_allocate(std::size_t size) {
  ++g_news;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void counted_release(void* p) noexcept { std::free(p); }
}  // namespace

// Counting replacements of the global allocation functions (this executable only).
void* operator new(std::size_t size) { return counted_allocate(size); }
void* operator new[](std::size_t size) { return counted_allocate(size); }
void operator delete(void* p) noexcept { counted_release(p); }
void operator delete[](void* p) noexcept { counted_release(p); }
void operator delete(void* p, std::size_t) noexcept { counted_release(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_release(p); }
#endif

#include "test_qp_common.hpp"

#include <pathmpc/qp.hpp>

using namespace pathmpc_test;
using pathmpc::ActiveSetSolver;
using pathmpc::QpStatus;

namespace {

/// Solves with heap allocation forbidden (Eigen) and counts operator new calls.
template <typename Scalar>
QpStatus solve_without_allocation(ActiveSetSolver<Scalar>& solver,
                                  const pathmpc::QpProblem<Scalar>& qp, std::uint32_t mask,
                                  long& news) {
  const long before = g_news.load();
  Eigen::internal::set_is_malloc_allowed(false);
  QpStatus status = QpStatus::invalid_input;
  try {
    status = solver.solve(qp, mask).status;
  } catch (...) {
    Eigen::internal::set_is_malloc_allowed(true);
    throw;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  news = g_news.load() - before;
  return status;
}

}  // namespace

TEST_CASE("qp no-allocation check is armed", "[qp][alloc]") {
  // Guard against a test that cannot fail: an Eigen heap allocation must throw here ...
  Eigen::internal::set_is_malloc_allowed(false);
  bool threw = false;
  try {
    Eigen::VectorXd v(1000);
    v.setZero();
  } catch (const std::runtime_error&) {
    threw = true;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(threw);
  // ... and operator new must be counted.
#if PATHMPC_COUNT_NEW
  const long before = g_news.load();
  static int* volatile sink = nullptr;  // keeps the allocation from being optimised away
  sink = new int(3);
  delete sink;
  CHECK(g_news.load() - before == 1);
#else
  WARN("operator new is not counted under AddressSanitizer (Eigen's malloc check still runs)");
#endif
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
      long news = -1;
      INFO("case " << i << " n " << o.n << " m " << o.m);
      REQUIRE(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, news) ==
              QpStatus::optimal);
      CHECK(news == 0);
      // Warm start on a changed gradient, a set working set, a cleared one.
      auto qp2 = qp;
      qp2.g *= Scalar(1.1);
      CHECK(solve_without_allocation(solver, qp2, pathmpc::kQpUpdateGradient, news) ==
            QpStatus::optimal);
      CHECK(news == 0);
      solver.clear_working_set();
      CHECK(solve_without_allocation(solver, qp2, pathmpc::kQpUpdateGradient, news) ==
            QpStatus::optimal);
      CHECK(news == 0);
      // The same QP again with nothing marked as changed (w = L^-1 g and the bounds' kinds kept).
      CHECK(solve_without_allocation(solver, qp2, pathmpc::kQpUpdateNone, news) ==
            QpStatus::optimal);
      CHECK(news == 0);
    }
  }
  SECTION("failures: infeasible, nonconvex, invalid input, limits") {
    pathmpc::QpProblem<Scalar> qp(3, 2);
    qp.H.setIdentity();
    qp.A << 1, 1, 0, 1, 1, 0;
    qp.lbA << 1, -pathmpc::infinity<Scalar>();
    qp.ubA << pathmpc::infinity<Scalar>(), 0;
    ActiveSetSolver<Scalar> solver(3, 2);
    long news = -1;
    CHECK(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, news) ==
          QpStatus::infeasible);
    CHECK(news == 0);
    qp.H(2, 2) = -1;
    CHECK(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, news) == QpStatus::nonconvex);
    CHECK(news == 0);
    qp.H(2, 2) = std::numeric_limits<Scalar>::quiet_NaN();
    CHECK(solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, news) ==
          QpStatus::invalid_input);
    CHECK(news == 0);
    pathmpc::QpProblem<Scalar> wrong(4, 2);
    CHECK(solve_without_allocation(solver, wrong, pathmpc::kQpUpdateAll, news) ==
          QpStatus::invalid_input);
    CHECK(news == 0);
    pathmpc::QpSettings<Scalar> st;
    st.max_iterations = 1;
    st.time_limit = 10.0;
    ActiveSetSolver<Scalar> limited(3, 2, st);
    qp.H.setIdentity();
    qp.g << 5, 5, 5;
    qp.lbA << -1, -1;
    qp.ubA << 1, 1;
    qp.lb.setConstant(-0.1);
    CHECK(solve_without_allocation(limited, qp, pathmpc::kQpUpdateAll, news) ==
          QpStatus::iteration_limit);
    CHECK(news == 0);
  }
  SECTION("Maros-Meszaros problems: proximal weight lowered (QSCAGR7) and raised (VALUES)") {
    for (const char* name : {"QSCAGR7", "VALUES", "QAFIRO"}) {
      const auto data = pathmpc::read_qps_file(std::string(PATHMPC_TEST_DATA_DIR) +
                                               "/maros_meszaros/" + name + ".SIF");
      const auto qp = cast_qp<Scalar>(data.problem);
      ActiveSetSolver<Scalar> solver(qp.num_variables(), qp.num_constraints());
      long news = -1;
      INFO(name);
      const QpStatus st = solve_without_allocation(solver, qp, pathmpc::kQpUpdateAll, news);
      if (std::is_same<Scalar, double>::value) CHECK(st == QpStatus::optimal);
      CHECK(news == 0);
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
      long news = -1;
      const std::uint32_t mask =
          step == 0 ? pathmpc::kQpUpdateAll : pathmpc::kQpUpdateGradient | pathmpc::kQpUpdateBounds;
      REQUIRE(solve_without_allocation(solver, qp, mask, news) == QpStatus::optimal);
      CHECK(news == 0);
      x0 = MpcLikeQp::step(x0, double(solver.result().x(0)));
    }
  }
}
