// Tests of the condensed QP against independent state-space computations (docs/formulation.md
// §13).
#include "test_helpers.hpp"

#include <pathmpc/condense.hpp>

#include <cstdint>
#include <vector>

using namespace pathmpc;

namespace {

using States = MatrixX<double>;

struct RandomProblem {
  LinearModelSequence<double> model;
  Condenser<double>::AugmentedVector xa0;
  StageData<double> data;
  CostWeights<double> weights;
  Index nx{2};  // the model's states: 2, or 3 with the actuator's lag; xa has nx + 1
};

// A random LTV problem of the bicycle, without (nx = 2) or with (nx = 3) the actuator lag.
RandomProblem random_problem(std::mt19937_64& g, Index n, Index per_side = 2, Index nx = 2) {
  RandomProblem p;
  p.nx = nx;
  const SpatialBicycle<double> bike(0.32, nx == 3 ? 0.06 : 0.0);
  VectorX<double> kappa(n);
  MatrixX<double> xb(nx, n), ub(1, n);
  for (Index k = 0; k < n; ++k) {
    kappa(k) = pathmpc_test::uniform(g, -0.5, 0.5);
    ub(0, k) = pathmpc_test::uniform(g, -0.3, 0.3);
    for (Index i = 0; i < nx; ++i) xb(i, k) = pathmpc_test::uniform(g, -0.3, 0.3);
  }
  p.model.resize(n, nx, 1);
  linearise_moving(bike, kappa, xb, ub, 0.025, 0.5, Discretisation::exact, p.model);
  p.xa0.resize(nx + 1);
  p.xa0(0) = pathmpc_test::uniform(g, -0.4, 0.4);
  for (Index i = 1; i <= nx; ++i) p.xa0(i) = pathmpc_test::uniform(g, -0.3, 0.3);
  p.data.resize(n, per_side);
  for (Index k = 0; k < n; ++k) {
    for (Index q = 0; q < 2 * per_side; ++q) {
      const bool left = q >= per_side;
      p.data.body_bound(q, k) =
          left ? ((k % 3 == 0) ? infinity<double>() : pathmpc_test::uniform(g, 0.1, 1.0))
               : pathmpc_test::uniform(g, -1.0, -0.1);
      p.data.body_constant(q, k) = pathmpc_test::uniform(g, -0.2, 0.2);
      p.data.body_gain_e_y(q, k) = pathmpc_test::uniform(g, 0.8, 1.2);
      p.data.body_gain_e_psi(q, k) = pathmpc_test::uniform(g, -0.5, 0.5);
    }
    p.data.steer_reference(k) = pathmpc_test::uniform(g, -0.1, 0.1);
    p.data.e_y_reference(k) = (k % 2 == 0) ? 0.0 : pathmpc_test::uniform(g, -0.2, 0.2);
  }
  p.weights.e_y = pathmpc_test::uniform(g, 0.1, 2);
  p.weights.e_psi = pathmpc_test::uniform(g, 0, 1);
  p.weights.steer = pathmpc_test::uniform(g, 0, 0.5);
  p.weights.steer_rate = pathmpc_test::uniform(g, 0.01, 1);
  p.weights.terminal_e_y = pathmpc_test::uniform(g, 0, 3);
  p.weights.terminal_e_psi = pathmpc_test::uniform(g, 0, 1);
  return p;
}

// Independent forward simulation of the augmented model for increments du.
States simulate(const RandomProblem& p, const VectorX<double>& du) {
  const Index n = p.model.size();
  States x(p.nx + 1, n + 1);
  x.col(0) = p.xa0;
  for (Index k = 0; k < n; ++k) {
    const AugmentedStage<double> s = p.model.augmented(k);
    x.col(k + 1) = s.A * x.col(k) + s.B * du(k) + s.c;
  }
  return x;
}

// The MPC cost written directly in the state space (docs/formulation.md §10).
double state_space_cost(const RandomProblem& p, const VectorX<double>& z) {
  const Index n = p.model.size();
  const States x = simulate(p, z.head(n));
  const CostWeights<double>& w = p.weights;
  double j = 0;
  for (Index k = 1; k <= n; ++k) {
    const double ey = x(0, k) - p.data.e_y_reference(k - 1), epsi = x(1, k);
    const double u = x(p.nx, k) - p.data.steer_reference(k - 1);  // the command
    j += w.e_y * ey * ey + w.e_psi * epsi * epsi + w.steer * u * u +
         w.steer_rate * z(k - 1) * z(k - 1);
  }
  const double ey_n = x(0, n) - p.data.e_y_reference(n - 1);
  j += w.terminal_e_y * ey_n * ey_n + w.terminal_e_psi * x(1, n) * x(1, n);
  for (Index s = n; s < n + 3; ++s) j += w.slack_linear * z(s) + w.slack_quadratic * z(s) * z(s);
  return j;
}

}  // namespace

TEST_CASE("condensed objective equals the state-space objective", "[condense]") {
  auto g = pathmpc_test::rng(10);
  for (Index nx : {2, 3})
    for (Index n : {1, 2, 5, 20, 37}) {
      const RandomProblem p = random_problem(g, n, 2, nx);
      Condenser<double> c(n, 2, nx);
      QpProblem<double> qp(c.num_variables(), c.num_constraints());
      c.condense(p.model, p.xa0, p.data, p.weights, qp);
      CHECK((qp.H - qp.H.transpose()).norm() == 0.0);
      for (int trial = 0; trial < 20; ++trial) {
        VectorX<double> z = VectorX<double>::Random(n + 3) * 0.1;
        z.tail(3) = z.tail(3).cwiseAbs();
        const double condensed = 0.5 * z.dot(qp.H * z) + qp.g.dot(z) + qp.objective_constant;
        const double direct = state_space_cost(p, z);
        INFO("N = " << n << ", nx = " << nx);
        CHECK(std::abs(condensed - direct) <= 1e-10 * std::max(1.0, std::abs(direct)));
      }
    }
}

TEST_CASE("condensed minimiser equals the sparse equality-constrained KKT solution", "[condense]") {
  auto g = pathmpc_test::rng(11);
  for (Index nxm : {2, 3})
    for (Index n : {1, 3, 10, 25}) {
      const RandomProblem p = random_problem(g, n, 2, nxm);
      Condenser<double> c(n, 2, nxm);
      QpProblem<double> qp(c.num_variables(), c.num_constraints());
      c.condense(p.model, p.xa0, p.data, p.weights, qp);
      const VectorX<double> du_condensed = qp.H.topLeftCorner(n, n).ldlt().solve(-qp.g.head(n));

      // Sparse form: variables y = (xa_1..xa_N, du_0..du_{N-1}); equality rows are the dynamics.
      const Index na = nxm + 1, nx = na * n, ny = nx + n;
      MatrixX<double> W = MatrixX<double>::Zero(ny, ny);
      VectorX<double> lin = VectorX<double>::Zero(ny);
      for (Index k = 1; k <= n; ++k) {
        MatrixX<double> q = MatrixX<double>::Zero(na, na);
        q(0, 0) = p.weights.e_y + (k == n ? p.weights.terminal_e_y : 0.0);
        q(1, 1) = p.weights.e_psi + (k == n ? p.weights.terminal_e_psi : 0.0);
        q(nxm, nxm) = p.weights.steer;  // the command; the wheel angle (nx = 3) has no weight
        W.block(na * (k - 1), na * (k - 1), na, na) = q;
        lin(na * (k - 1) + nxm) = -q(nxm, nxm) * p.data.steer_reference(k - 1);  // (u - uref)^2
        lin(na * (k - 1)) = -q(0, 0) * p.data.e_y_reference(k - 1);              // (e_y - eref)^2
      }
      for (Index k = 0; k < n; ++k) W(nx + k, nx + k) = p.weights.steer_rate;
      MatrixX<double> C = MatrixX<double>::Zero(nx, ny);
      VectorX<double> b = VectorX<double>::Zero(nx);
      for (Index k = 0; k < n; ++k) {
        const AugmentedStage<double> s = p.model.augmented(k);
        C.block(na * k, na * k, na, na).setIdentity();
        if (k > 0) C.block(na * k, na * (k - 1), na, na) = -s.A;
        C.block(na * k, nx + k, na, 1) = -s.B;
        const VectorX<double> start = s.A * VectorX<double>(p.xa0);
        b.segment(na * k, na) = s.c + (k == 0 ? start : VectorX<double>::Zero(na));
      }
      // min y'Wy + 2 lin'y  s.t. C y = b  ->  [2W C'; C 0] [y; nu] = [-2 lin; b].
      MatrixX<double> K = MatrixX<double>::Zero(ny + nx, ny + nx);
      K.topLeftCorner(ny, ny) = 2 * W;
      K.topRightCorner(ny, nx) = C.transpose();
      K.bottomLeftCorner(nx, ny) = C;
      VectorX<double> rhs(ny + nx);
      rhs << -2 * lin, b;
      const VectorX<double> sol = K.fullPivLu().solve(rhs);
      INFO("N = " << n << ", nx = " << nxm);
      CHECK((sol.segment(nx, n) - du_condensed).norm() <=
            1e-9 * std::max(1.0, du_condensed.norm()));
    }
}

TEST_CASE("the layout's indices are distinct and shifting moves every stage entry by one",
          "[condense]") {
  // Brute force: label every working-set entry by what it is (kind, stage) from the layout's
  // own index functions, check the labels cover 0..n+m-1 exactly once, then check that the shift
  // gives each stage k the entry of stage k+1 of the same kind and leaves the rest alone.
  for (const Index per_side : {1, 2, 3})
    for (Index n : {1, 2, 7, 25}) {
      const OcpLayout L(n, per_side);
      REQUIRE(L.num_variables() == n + 3);
      REQUIRE(L.num_constraints() == (2 + 2 * per_side) * n);
      const Index size = L.working_set_size();
      std::vector<int> kind(std::size_t(size), -1), stage(std::size_t(size), -1);
      auto label = [&](Index i, int k, Index s) {
        REQUIRE(i >= 0);
        REQUIRE(i < size);
        CHECK(kind[std::size_t(i)] == -1);  // no index used twice
        kind[std::size_t(i)] = k;
        stage[std::size_t(i)] = int(s);
      };
      for (Index k = 0; k < n; ++k) {
        label(L.increment(k), 0, k);
        label(L.working_set_row(L.row(RowGroup::steer_upper, k)), 1, k);
        label(L.working_set_row(L.row(RowGroup::steer_lower, k)), 2, k);
        for (Index q = 0; q < L.body_points(); ++q)
          label(L.working_set_row(L.body_row(q, k)), 20 + int(q), k);
      }
      label(L.steer_slack(), 10, -1);
      label(L.near_corridor_slack(), 11, -1);
      label(L.corridor_slack(), 12, -1);
      for (Index i = 0; i < size; ++i) CHECK(kind[std::size_t(i)] != -1);  // every index used
      // Entries: a value per index, so that the shift's source can be read back.
      Eigen::Matrix<std::int8_t, Eigen::Dynamic, 1> ws(size), out(size);
      for (Index i = 0; i < size; ++i) ws(i) = std::int8_t(i % 100);
      L.shift_working_set(ws, out);
      for (Index i = 0; i < size; ++i) {
        const int k = kind[std::size_t(i)], s = stage[std::size_t(i)];
        Index source = i;  // slacks and the last stage keep their own entries
        if (s >= 0 && s + 1 < n)
          for (Index j = 0; j < size; ++j)
            if (kind[std::size_t(j)] == k && stage[std::size_t(j)] == s + 1) source = j;
        CHECK(out(i) == ws(source));
      }
    }
  CHECK_THROWS_WITH(OcpLayout(0),
                    Catch::Matchers::Contains("OcpLayout: horizon must be >= 1, got 0"));
  CHECK_THROWS_WITH(OcpLayout(3, 0),
                    Catch::Matchers::Contains("OcpLayout: points_per_side must be >= 1, got 0"));
}

TEST_CASE("constraint rows reproduce the predicted body-point offsets and steering", "[condense]") {
  auto g = pathmpc_test::rng(12);
  const Index n = 15, per_side = 3;
  const Index nx = GENERATE(2, 3);  // without and with the actuator's lag
  const RandomProblem p = random_problem(g, n, per_side, nx);
  Condenser<double> c(n, per_side, nx);
  const Index u_row = nx;  // the command's row of the augmented state
  INFO("nx = " << nx);
  QpProblem<double> qp(c.num_variables(), c.num_constraints());
  c.condense(p.model, p.xa0, p.data, p.weights, qp);
  const States free_response = simulate(p, VectorX<double>::Zero(n));
  VectorX<double> z = VectorX<double>::Random(n + 3) * 0.05;
  z.tail(3).setZero();
  const States x = simulate(p, z.head(n));
  const VectorX<double> az = qp.A * z;
  States predicted(nx + 1, n);
  c.predict(z, predicted);
  const OcpLayout& L = c.layout();
  using G = RowGroup;
  // The body points' offsets computed here from the states: e_p = const + gain_e_y e_y +
  // gain_e_psi e_psi, the definition in StageData.
  auto point_offset = [&](const States& xs, Index q, Index k) {
    return p.data.body_constant(q, k) + p.data.body_gain_e_y(q, k) * xs(0, k + 1) +
           p.data.body_gain_e_psi(q, k) * xs(1, k + 1);
  };
  for (Index k = 0; k < n; ++k) {
    const double tol = 1e-12;
    // Slacks loosen their own group's rows only: -1 on the upper rows, +1 on the lower rows.
    CHECK(qp.A(L.row(G::steer_upper, k), L.steer_slack()) == -1.0);
    CHECK(qp.A(L.row(G::steer_lower, k), L.steer_slack()) == 1.0);
    CHECK(qp.A(L.row(G::steer_lower, k), L.corridor_slack()) == 0.0);
    const double du_k = x(u_row, k + 1) - free_response(u_row, k + 1);
    CHECK(std::abs(az(L.row(G::steer_upper, k)) - du_k) <= tol);
    CHECK(std::abs(az(L.row(G::steer_lower, k)) - du_k) <= tol);
    CHECK(std::abs(qp.ubA(L.row(G::steer_upper, k)) -
                   (p.data.max_steer - free_response(u_row, k + 1))) <= tol);
    double violation = std::max(std::abs(x(u_row, k + 1)) - p.data.max_steer, 0.0);
    for (Index c = 0; c < 2 * per_side; ++c) {
      const Index r = L.body_row(c, k);
      const bool left = c >= per_side;  // the right side's points first
      CHECK(qp.A(r, L.steer_slack()) == 0.0);
      // Each stage's rows have their stage's corridor slack, near or far, and not the other.
      const Index own = k < OcpLayout::kNearStages ? L.near_corridor_slack() : L.corridor_slack();
      const Index other = own == L.corridor_slack() ? L.near_corridor_slack() : L.corridor_slack();
      CHECK(L.corridor_slack(k) == own);
      CHECK(qp.A(r, own) == (left ? -1.0 : 1.0));
      CHECK(qp.A(r, other) == 0.0);
      // The row's value is the point's change from the free response; its bound is the
      // corridor minus the point's free response, so the row bounds the true point offset.
      CHECK(std::abs(az(r) - (point_offset(x, c, k) - point_offset(free_response, c, k))) <= tol);
      if (left) {
        CHECK(std::isinf(qp.lbA(r)));
        if (std::isinf(p.data.body_bound(c, k)))
          CHECK(std::isinf(qp.ubA(r)));
        else
          CHECK(std::abs(qp.ubA(r) -
                         (p.data.body_bound(c, k) - point_offset(free_response, c, k))) <= tol);
        violation = std::max(violation, point_offset(x, c, k) - p.data.body_bound(c, k));
      } else {
        CHECK(std::isinf(qp.ubA(r)));
        CHECK(std::abs(qp.lbA(r) - (p.data.body_bound(c, k) - point_offset(free_response, c, k))) <=
              tol);
        violation = std::max(violation, p.data.body_bound(c, k) - point_offset(x, c, k));
      }
    }
    CHECK((predicted.col(k) - x.col(k + 1)).norm() <= tol);
    CHECK(c.stage_violation(predicted, p.data, k) == Approx(violation).margin(1e-12));
  }
  CHECK(qp.lb(L.steer_slack()) == 0.0);
  CHECK(qp.lb(L.corridor_slack()) == 0.0);
  CHECK(qp.lb(L.near_corridor_slack()) == 0.0);
  CHECK(qp.ub(L.increment(0)) == p.data.max_steer_increment);
  CHECK(qp.lb(L.increment(n - 1)) == -p.data.max_steer_increment);
}

TEMPLATE_TEST_CASE("time-invariant reuse gives bit-for-bit the QP of a full rebuild", "[condense]",
                   float, double) {
  using S = TestType;
  const Index n = 20;
  const SpatialBicycle<S> bike(S(0.32));
  LinearModelSequence<S> model(n);
  linearise_fixed(bike, VectorX<S>::Zero(n).eval(), S(0.025), S(0.5), Discretisation::euler, model);
  StageData<S> data(n);
  CostWeights<S> w;
  Condenser<S> reused(n);
  QpProblem<S> qp1(n + 3, 6 * n);  // 2 points per side: (2 + 4) N rows
  typename Condenser<S>::AugmentedVector x0(3);
  x0 << S(0.4), S(0.0), S(0.0);
  CHECK(reused.condense(model, x0, data, w, qp1) == kQpUpdateAll);
  // A later step: new state and corridor, same model and weights -> only g and bounds refreshed.
  typename Condenser<S>::AugmentedVector x1(3);
  x1 << S(0.35), S(-0.05), S(-0.02);
  data.set_corridor(7, -infinity<S>(), S(0.1));
  data.set_corridor(9, S(-0.3), infinity<S>());
  const std::uint32_t mask = reused.condense(model, x1, data, w, qp1);
  CHECK(mask == (kQpUpdateGradient | kQpUpdateBounds));
  Condenser<S> fresh(n);
  QpProblem<S> qp2(n + 3, 6 * n);
  CHECK(fresh.condense(model, x1, data, w, qp2) == kQpUpdateAll);
  CHECK(qp1.H == qp2.H);
  CHECK(qp1.A == qp2.A);
  CHECK(qp1.g == qp2.g);
  CHECK(qp1.lb == qp2.lb);
  CHECK(qp1.ub == qp2.ub);
  CHECK(qp1.lbA == qp2.lbA);
  CHECK(qp1.ubA == qp2.ubA);
  CHECK(qp1.objective_constant == qp2.objective_constant);
  // A corner's constant moves its bound only; its gains are rows of A and force the rebuild, as
  // does a weight.
  data.body_constant(2, 4) = S(0.3);
  CHECK(reused.condense(model, x1, data, w, qp1) == (kQpUpdateGradient | kQpUpdateBounds));
  data.body_gain_e_psi(2, 4) = S(0.3);
  CHECK(reused.condense(model, x1, data, w, qp1) == kQpUpdateAll);
  CHECK(fresh.condense(model, x1, data, w, qp2) == kQpUpdateAll);
  CHECK(qp1.A == qp2.A);
  CHECK(qp1.ubA == qp2.ubA);
  w.steer_rate = S(0.2);
  CHECK(reused.condense(model, x1, data, w, qp1) == kQpUpdateAll);
}

TEST_CASE("cost weights are validated", "[condense]") {
  using Catch::Matchers::Contains;
  CostWeights<double> w;
  w.steer_rate = 0;
  CHECK_THROWS_WITH(w.validate(), Contains("steer_rate"));
  w = {};
  w.e_y = -1;
  CHECK_THROWS_WITH(w.validate(), Contains("e_y"));
  w = {};
  w.slack_linear = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(w.validate(), Contains("slack_linear"));
  CHECK_THROWS_WITH(Condenser<double>(0), Contains("horizon"));
  CHECK_THROWS_WITH(Condenser<double>(5, 2, 7), Contains("7 states"));
}
