// detail::WorkingSetFactorization on its own (docs/formulation.md §14, "Factorisation updates"):
// after random appends and removals Q keeps orthonormal columns, Q R equals the stacked normals,
// the solves with R agree with dense references (normal equations, Eigen's triangular solves),
// and a linearly dependent normal leaves a zero remainder. Float and double; the references are
// computed in double with coefficient-wise products (lazyProduct: no matrix-product kernels to
// compile for a few 30 x 30 checks). detail::PackedRows (A x over sorted rows, skipping zero
// blocks) against the dense product, entry by entry, on MPC-like staircase patterns, random
// sparsity and dense rows.
#include "test_helpers.hpp"

#include <pathmpc/qp/detail/packed_rows.hpp>
#include <pathmpc/qp/detail/working_set_factorization.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <limits>
#include <random>
#include <vector>

using pathmpc::Index;

namespace {

template <typename Scalar>
using Vec = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
template <typename Scalar>
using Mat = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
using VecD = Vec<double>;
using MatD = Mat<double>;

/// A random unit vector (the solver's normals are normalised).
template <typename Scalar>
Vec<Scalar> random_unit(std::mt19937_64& g, Index n) {
  std::normal_distribution<double> d(0.0, 1.0);
  Vec<Scalar> c(n);
  for (Index i = 0; i < n; ++i) c(i) = Scalar(d(g));
  return c / c.norm();
}

/// Reference model: the normals in the order they joined.
template <typename Scalar>
struct Stacked {
  std::vector<Vec<Scalar>> cols;
  Mat<Scalar> matrix(Index n) const {
    Mat<Scalar> C(n, static_cast<Index>(cols.size()));
    for (std::size_t k = 0; k < cols.size(); ++k) C.col(static_cast<Index>(k)) = cols[k];
    return C;
  }
};

/// Q orthonormal, R upper triangular, Q R = C.
template <typename Scalar>
void check_factors(const pathmpc::detail::WorkingSetFactorization<Scalar>& f,
                   const Stacked<Scalar>& ref, double tol) {
  const Index n = f.dimension(), q = f.size();
  REQUIRE(q == static_cast<Index>(ref.cols.size()));
  if (q == 0) return;
  const MatD Qq = f.Q().leftCols(q).template cast<double>();
  const MatD Rq =
      f.R().topLeftCorner(q, q).template cast<double>().template triangularView<Eigen::Upper>();
  const MatD I = MatD::Identity(q, q);
  CHECK((Qq.transpose().lazyProduct(Qq) - I).cwiseAbs().maxCoeff() <= tol);
  CHECK((Qq.lazyProduct(Rq) - ref.matrix(n).template cast<double>()).cwiseAbs().maxCoeff() <= tol);
  for (Index i = 0; i < q; ++i) CHECK(f.R()(i, i) > Scalar(0));  // Gram–Schmidt: rho > 0
}

template <typename Scalar>
void random_updates(std::uint64_t salt, double tol) {
  auto g = pathmpc_test::rng(salt);
  for (int trial = 0; trial < 20; ++trial) {
    const Index n = std::uniform_int_distribution<Index>(1, 30)(g);
    pathmpc::detail::WorkingSetFactorization<Scalar> f(n);
    Stacked<Scalar> ref;
    for (int step = 0; step < 4 * n; ++step) {
      const bool add = f.size() == 0 || (!f.full() && std::bernoulli_distribution(0.6)(g));
      if (add) {
        const Vec<Scalar> c = random_unit<Scalar>(g, n);
        const Scalar rho = f.project(c);
        // h and z split c into its parts inside and outside the span.
        const Index q = f.size();
        const VecD back = f.Q().leftCols(q).template cast<double>().lazyProduct(
                              f.coefficients().head(q).template cast<double>()) +
                          f.remainder().template cast<double>();
        CHECK((back - c.template cast<double>()).cwiseAbs().maxCoeff() <= tol);
        CHECK(double(std::abs(rho - f.remainder().norm())) <= tol);
        if (!(rho > Scalar(10) * Scalar(tol))) continue;  // (nearly) dependent: not appended
        f.append(rho);
        ref.cols.push_back(c);
      } else {
        const Index k = std::uniform_int_distribution<Index>(0, f.size() - 1)(g);
        f.remove(k);
        ref.cols.erase(ref.cols.begin() + static_cast<std::ptrdiff_t>(k));
      }
      check_factors(f, ref, tol);
    }
  }
}

}  // namespace

TEMPLATE_TEST_CASE("working-set factorisation: random appends and removals keep Q R = C", "[qp]",
                   float, double) {
  using Scalar = TestType;
  random_updates<Scalar>(1501, sizeof(Scalar) == 4 ? 2e-5 : 1e-13);
}

TEMPLATE_TEST_CASE("working-set factorisation: solves match dense references", "[qp]", float,
                   double) {
  using Scalar = TestType;
  const double tol = sizeof(Scalar) == 4 ? 1e-3 : 1e-10;
  auto g = pathmpc_test::rng(1502);
  std::normal_distribution<double> d(0.0, 1.0);
  const Index n = 12;
  pathmpc::detail::WorkingSetFactorization<Scalar> f(n);
  Stacked<Scalar> ref;
  // Eight appends, two removals, three more appends: q = 9.
  for (int i = 0; i < 8; ++i) {
    ref.cols.push_back(random_unit<Scalar>(g, n));
    f.append(f.project(ref.cols.back()));
  }
  for (Index k : {Index(2), Index(5)}) {
    f.remove(k);
    ref.cols.erase(ref.cols.begin() + k);
  }
  for (int i = 0; i < 3; ++i) {
    ref.cols.push_back(random_unit<Scalar>(g, n));
    f.append(f.project(ref.cols.back()));
  }
  const Index q = f.size();
  REQUIRE(q == 9);
  const MatD C = ref.matrix(n).template cast<double>();
  const MatD Rd = f.R().topLeftCorner(q, q).template cast<double>();
  Vec<Scalar> b(n), e(q);
  for (Index i = 0; i < n; ++i) b(i) = Scalar(d(g));
  for (Index i = 0; i < q; ++i) e(i) = Scalar(d(g));
  const VecD bd = b.template cast<double>(), ed = e.template cast<double>();
  auto scale = [](const VecD& v) { return 1.0 + v.cwiseAbs().maxCoeff(); };
  auto err = [](const auto& u, const VecD& ref) {
    return (u.template cast<double>() - ref).cwiseAbs().maxCoeff();
  };

  // Least squares min |C a - b|: a = R^-1 Q'b, against the normal equations C'C a = C'b.
  Vec<Scalar> a = Vec<Scalar>::Zero(n);
  a.head(q) = f.Q().leftCols(q).transpose().lazyProduct(b);
  f.solve_r(a);
  const VecD a_ref = C.transpose().lazyProduct(C).eval().llt().solve(C.transpose().lazyProduct(bd));
  CHECK(err(a.head(q), a_ref) <= tol * scale(a_ref));

  // R^-1 and R^-T against Eigen's triangular solves of the dense R.
  Vec<Scalar> x = Vec<Scalar>::Zero(n), y = Vec<Scalar>::Zero(n);
  x.head(q) = e;
  y.head(q) = e;
  f.solve_r(x);
  f.solve_rt(y);
  const VecD x_ref = Rd.template triangularView<Eigen::Upper>().solve(ed);
  const VecD y_ref = Rd.transpose().template triangularView<Eigen::Lower>().solve(ed);
  CHECK(err(x.head(q), x_ref) <= tol * scale(x_ref));
  CHECK(err(y.head(q), y_ref) <= tol * scale(y_ref));

  // v = Q R^-T e is the least-norm solution of C' v = e (the solver's v on the working set).
  Vec<Scalar> v(n);
  f.multiply_q(y, v);
  CHECK((C.transpose().lazyProduct(v.template cast<double>()) - ed).cwiseAbs().maxCoeff() <=
        tol * scale(ed));

  // The last forward-substitution step equals the full solve's last entry.
  CHECK(double(std::abs(f.solve_rt_last(y, e(q - 1)) - y(q - 1))) <= tol * scale(y_ref));

  // A forward substitution resumed after a solved prefix (what a removal at position k leaves
  // of y = R^-T e) gives the full solve's entries, bit for bit: the same operations.
  for (const Index k : {Index(0), Index(3), q - 1, q}) {
    Vec<Scalar> z = Vec<Scalar>::Zero(n);
    z.head(k) = y.head(k);
    z.segment(k, q - k) = e.segment(k, q - k);
    f.solve_rt_from(z, k);
    INFO("prefix " << k);
    CHECK(z.head(q) == y.head(q));
  }

  // An empty factorisation: Q y = 0.
  pathmpc::detail::WorkingSetFactorization<Scalar> empty(n);
  Vec<Scalar> w = Vec<Scalar>::Ones(n);
  empty.multiply_q(y, w);
  CHECK(w.isZero(0));
}

TEMPLATE_TEST_CASE("working-set factorisation: a dependent normal has a zero remainder", "[qp]",
                   float, double) {
  using Scalar = TestType;
  const Scalar zero_tol = pathmpc::QpDefaultTolerances<Scalar>::zero;
  auto g = pathmpc_test::rng(1503);
  std::normal_distribution<double> d(0.0, 1.0);
  const Index n = 10;
  pathmpc::detail::WorkingSetFactorization<Scalar> f(n);
  Stacked<Scalar> ref;
  for (int i = 0; i < 4; ++i) {
    ref.cols.push_back(random_unit<Scalar>(g, n));
    const Scalar rho = f.project(ref.cols.back());
    REQUIRE(rho > zero_tol);
    f.append(rho);
  }
  // A combination of the active normals: rho below the solver's dependence threshold zero_tol.
  Vec<Scalar> c =
      Scalar(d(g)) * ref.cols[0] + Scalar(d(g)) * ref.cols[1] + Scalar(d(g)) * ref.cols[3];
  c /= c.norm();
  CHECK_FALSE(f.project(c) > zero_tol);
  // Its coefficients h = Q'c reproduce it: c = Q h.
  const Vec<Scalar> back = f.Q().leftCols(4).lazyProduct(f.coefficients().head(4));
  CHECK(double((back - c).cwiseAbs().maxCoeff()) <= 10.0 * double(zero_tol));
  // After the first normal is removed, the same c is independent again, and the removed
  // direction gives the remainder back (restore_removed_direction after remove, as in an
  // addition with a partial step).
  f.remove(0);
  const Scalar rho = f.restore_removed_direction();
  CHECK(rho > zero_tol);
  CHECK(double(std::abs(rho - f.project(c))) <= 10.0 * double(zero_tol));
  // A full factorisation (q = n) reports full().
  pathmpc::detail::WorkingSetFactorization<Scalar> sq(3);
  for (int i = 0; i < 3; ++i) sq.append(sq.project(random_unit<Scalar>(g, 3)));
  CHECK(sq.full());
  CHECK_FALSE(sq.project(random_unit<Scalar>(g, 3)) > zero_tol);
  sq.clear();
  CHECK(sq.size() == 0);
}

namespace {

/// A random m x n matrix with one of several zero patterns: 0 dense, 1 condensed-MPC-like
/// (blocks of stage-lower-triangular rows plus a slack column), 2 random entries zero with
/// probability 0.7, 3 mostly zero with some empty rows and columns.
MatD random_pattern(std::mt19937_64& g, Index m, Index n, int pattern) {
  std::normal_distribution<double> d(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  MatD A = MatD::Zero(m, n);
  const Index stages = std::max<Index>(1, n - 1);
  for (Index i = 0; i < m; ++i) {
    for (Index j = 0; j < n; ++j) {
      bool nonzero = true;
      if (pattern == 1) nonzero = j <= i % stages || j == n - 1;
      if (pattern == 2) nonzero = u(g) < 0.3;
      if (pattern == 3) nonzero = i % 5 != 2 && j % 4 != 1 && u(g) < 0.15;
      if (nonzero) A(i, j) = d(g);
    }
  }
  return A;
}

}  // namespace

TEMPLATE_TEST_CASE("packed rows: A x over sorted rows equals the dense product", "[qp]", float,
                   double) {
  using Scalar = TestType;
  auto g = pathmpc_test::rng(61);
  std::normal_distribution<double> d(0.0, 1.0);
  std::uniform_int_distribution<int> size(1, 120);
  pathmpc::detail::PackedRows<Scalar> packed;
  int used = 0, cases = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Index m = size(g), n = size(g) / 3 + 1;
    const int pattern = trial % 4;
    const MatD A = random_pattern(g, m, n, pattern);
    packed.reserve(m, n);
    packed.build(A.cast<Scalar>());
    const double nnz = double((A.array() != 0.0).count());
    if (pattern == 0) CHECK_FALSE(packed.used());  // dense rows are not worth sorting
    if (!packed.used()) continue;
    ++used;
    for (int rep = 0; rep < 3; ++rep) {
      VecD x(n);
      for (Index j = 0; j < n; ++j) x(j) = rep == 2 && j % 3 == 0 ? 0.0 : d(g);  // some x_j = 0
      Vec<Scalar> out = Vec<Scalar>::Constant(m, Scalar(99));  // every entry must be written
      packed.multiply(x.cast<Scalar>(), out);
      const VecD ref = A.lazyProduct(x);
      const double scale = 1.0 + A.cwiseAbs().lazyProduct(x.cwiseAbs()).maxCoeff();
      INFO("trial " << trial << " m " << m << " n " << n << " nnz " << nnz);
      CHECK((out.template cast<double>() - ref).cwiseAbs().maxCoeff() <=
            64.0 * double(std::numeric_limits<Scalar>::epsilon()) * scale);
      ++cases;
    }
  }
  CHECK(cases == 3 * used);
  // Condensed MPC rows (the thesis scenario's QPs: 8 blocks of np stage-lower-triangular rows, each
  // with one of three slack columns) are worth it at a long horizon. (At np = 20 the groups of the
  // first and of the slack columns span all rows: 86 % of A, the dense product is used.)
  for (const Index np : {100}) {
    const Index n = np + 3, m = 8 * np;
    MatD A = MatD::Zero(m, n);
    for (Index i = 0; i < m; ++i) {
      for (Index j = 0; j <= i % np; ++j) A(i, j) = d(g);
      A(i, np + (i / np) % 3) = d(g);
    }
    packed.reserve(m, n);
    packed.build(A.cast<Scalar>());
    INFO("np " << np);
    REQUIRE(packed.used());
    VecD x(n);
    for (Index j = 0; j < n; ++j) x(j) = d(g);
    Vec<Scalar> out(m);
    packed.multiply(x.cast<Scalar>(), out);
    const double scale = 1.0 + A.cwiseAbs().lazyProduct(x.cwiseAbs()).maxCoeff();
    CHECK((out.template cast<double>() - A.lazyProduct(x)).cwiseAbs().maxCoeff() <=
          64.0 * double(std::numeric_limits<Scalar>::epsilon()) * scale);
  }
}
