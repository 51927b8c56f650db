// Tests of the vehicle models, linearisation and discretisation (docs/formulation.md §2, §5-9).
#include "test_helpers.hpp"

#include <pathmpc/bicycle.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/spatial_model.hpp>

using namespace pathmpc;
using pathmpc_test::Tol;

namespace {

// discretise_stage() of the two-state model (no actuator lag) on fixed-size matrices.
void stage2(const SpatialBicycle<double>& model, const SpatialState<double>& xb, double db,
            double kappa, double ds, Discretisation method, Matrix2<double>& A, Vector2<double>& B,
            Vector2<double>& c) {
  ModelMatrix<double> a;
  ModelInputMatrix<double> b;
  ModelVector<double> cc;
  discretise_stage(model, ModelVector<double>(xb),
                   InputVector<double>(InputVector<double>::Constant(1, db)), kappa, ds, 0.5,
                   method, a, b, cc);
  A = a;
  B = b;
  c = cc;
}

}  // namespace

TEMPLATE_TEST_CASE("thesis eq. 12: straight path, fixed point, Euler", "[model][discretise]", float,
                   double) {
  using S = TestType;
  const SpatialBicycle<S> model(S(0.32));
  const S ds = S(0.5) * S(0.05);
  LinearModelSequence<S> seq(5);
  linearise_fixed(model, VectorX<S>::Zero(5).eval(), ds, S(0.5), Discretisation::euler, seq);
  for (Index k = 0; k < 5; ++k) {
    const auto i = static_cast<std::size_t>(k);
    // Exactly [[1, ds], [0, 1]], [0, ds/l], 0: no rounding is involved in these entries.
    CHECK(seq.A[i](0, 0) == S(1));
    CHECK(seq.A[i](0, 1) == ds);
    CHECK(seq.A[i](1, 0) == S(0));
    CHECK(seq.A[i](1, 1) == S(1));
    CHECK(seq.B[i](0) == S(0));
    CHECK(seq.B[i](1) == ds / S(0.32));
    CHECK(seq.c[i].isZero(0));
    const AugmentedStage<S> a = seq.augmented(k);
    CHECK(a.A(2, 2) == S(1));
    CHECK(a.A(0, 2) == S(0));
    CHECK(a.A(1, 2) == ds / S(0.32));
    CHECK(a.A.row(2).head(2).isZero(0));
    CHECK(a.B(2) == S(1));
    CHECK(a.c.isZero(0));
  }
}

TEST_CASE("analytic Jacobians match central finite differences", "[model]") {
  auto g = pathmpc_test::rng(1);
  const SpatialBicycle<double> model(0.32);
  const double h = 1e-6;
  for (int trial = 0; trial < 500; ++trial) {
    const double kappa = pathmpc_test::uniform(g, -1.5, 1.5);
    // Stay inside the validity region 1 - kappa e_y > 0 and |e_psi| < pi/2.
    const double ey = pathmpc_test::uniform(g, -0.5, 0.5);
    const SpatialState<double> x(ey, pathmpc_test::uniform(g, -1.2, 1.2));
    const double delta = pathmpc_test::uniform(g, -0.6, 0.6);
    Matrix2<double> jx;
    Vector2<double> ju;
    model.derivative(x, delta, kappa, &jx, &ju);
    Matrix2<double> fd_x;
    for (int j = 0; j < 2; ++j) {
      SpatialState<double> xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      fd_x.col(j) =
          (model.derivative(xp, delta, kappa) - model.derivative(xm, delta, kappa)) / (2 * h);
    }
    const Vector2<double> fd_u =
        (model.derivative(x, delta + h, kappa) - model.derivative(x, delta - h, kappa)) / (2 * h);
    INFO("trial " << trial << " x " << x.transpose() << " delta " << delta << " kappa " << kappa);
    CHECK((jx - fd_x).norm() <= 1e-7 * std::max(1.0, fd_x.norm()));
    CHECK((ju - fd_u).norm() <= 1e-7 * std::max(1.0, fd_u.norm()));
  }
}

TEST_CASE("float Jacobians agree with the double ones", "[model]") {
  auto g = pathmpc_test::rng(2);
  const SpatialBicycle<double> md(0.32);
  const SpatialBicycle<float> mf(0.32f);
  for (int trial = 0; trial < 200; ++trial) {
    const double kappa = pathmpc_test::uniform(g, -1, 1);
    const SpatialState<double> x(pathmpc_test::uniform(g, -0.4, 0.4),
                                 pathmpc_test::uniform(g, -1, 1));
    const double delta = pathmpc_test::uniform(g, -0.5, 0.5);
    Matrix2<double> jd;
    Vector2<double> ud;
    Matrix2<float> jf;
    Vector2<float> uf;
    md.derivative(x, delta, kappa, &jd, &ud);
    mf.derivative(x.cast<float>(), float(delta), float(kappa), &jf, &uf);
    CHECK((jf.cast<double>() - jd).norm() <= 1e-5 * std::max(1.0, jd.norm()));
    CHECK((uf.cast<double>() - ud).norm() <= 1e-5 * std::max(1.0, ud.norm()));
  }
}

TEMPLATE_TEST_CASE("RK4 bicycle follows the exact circle of constant steering", "[model][bicycle]",
                   float, double) {
  using S = TestType;
  const KinematicBicycle<S> car;
  const S delta = S(0.2), v = S(0.5), dt = S(0.01);
  const S radius = car.parameters().wheelbase / std::tan(delta);
  const S omega = v / radius;
  BicycleState<S> x = BicycleState<S>::Zero();
  const int steps = 400;
  for (int i = 0; i < steps; ++i) x = car.rk4_step(x, delta, v, dt);
  const S t = dt * S(steps);
  // Closed form from the origin heading +x: centre (0, R).
  const S tol = std::is_same_v<S, float> ? S(1e-4) : S(1e-9);
  CHECK(std::abs(x(0) - radius * std::sin(omega * t)) <= tol);
  CHECK(std::abs(x(1) - radius * (S(1) - std::cos(omega * t))) <= tol);
  CHECK(std::abs(x(2) - omega * t) <= tol);
}

TEST_CASE("vehicle parameters are validated with a message naming the field", "[model][bicycle]") {
  using Catch::Matchers::Contains;
  VehicleParameters<double> p;
  p.wheelbase = 0;
  CHECK_THROWS_WITH(KinematicBicycle<double>(p), Contains("wheelbase"));
  p = {};
  p.max_steer = 2.0;
  CHECK_THROWS_WITH(KinematicBicycle<double>(p), Contains("max_steer"));
  p = {};
  p.width = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(KinematicBicycle<double>(p), Contains("width"));
  p = {};
  p.max_steer_rate = -1;
  CHECK_THROWS_WITH(KinematicBicycle<double>(p), Contains("max_steer_rate"));
  p = {};
  p.rear_overhang = 1.0;
  CHECK_THROWS_WITH(KinematicBicycle<double>(p), Contains("rear_overhang"));
  CHECK_THROWS_WITH(SpatialBicycle<double>(-0.3), Contains("wheelbase"));
  CHECK_NOTHROW(KinematicBicycle<double>(VehicleParameters<double>{}));
}

namespace {
// Curvature profile used to compare the spatial and time-domain models on a curved path.
double test_kappa(double s) { return 0.6 * std::sin(0.8 * s) + 0.2; }
// Near the path's steady-state steering, so the vehicle stays in the validity region.
double test_steer(double s) { return std::atan(0.32 * test_kappa(s)) + 0.05 * std::cos(1.3 * s); }
}  // namespace

TEST_CASE("spatial model in s and time model in t give the same trajectory", "[model]") {
  const SpatialBicycle<double> model(0.32);
  const double v = 0.8;
  // Spatial integration in s with RK4, carrying time t as a third state (t' = dt/ds).
  using V3 = Eigen::Vector3d;
  auto fs = [&](double s, const V3& z) {
    const SpatialState<double> x = z.head<2>();
    V3 d;
    d.head<2>() = model.derivative(x, test_steer(s), test_kappa(s));
    d(2) = model.time_per_distance(x, v, test_kappa(s));
    return d;
  };
  V3 z(0.1, -0.05, 0.0);  // e_y, e_psi, t
  const double s_end = 4.0;
  const int ns = 4000;
  const double hs = s_end / ns;
  for (int i = 0; i < ns; ++i) {
    const double s = i * hs;
    const V3 k1 = fs(s, z), k2 = fs(s + hs / 2, z + hs / 2 * k1),
             k3 = fs(s + hs / 2, z + hs / 2 * k2), k4 = fs(s + hs, z + hs * k3);
    z += hs / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const double t_end = z(2);
  // Time integration of (s, e_y, e_psi) up to t_end, steering as the same function of s.
  auto ft = [&](const V3& q) {
    return model.time_derivative(q, test_steer(q(0)), v, test_kappa(q(0)));
  };
  V3 q(0.0, 0.1, -0.05);
  const int nt = 8000;
  const double ht = t_end / nt;
  for (int i = 0; i < nt; ++i) {
    const V3 k1 = ft(q), k2 = ft(q + ht / 2 * k1), k3 = ft(q + ht / 2 * k2), k4 = ft(q + ht * k3);
    q += ht / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  INFO("e_y " << z(0) << " e_psi " << z(1) << " t " << t_end);
  REQUIRE(std::abs(z(1)) < 0.5);  // the comparison is meaningful only inside the validity region
  CHECK(std::abs(q(0) - s_end) <= 1e-9);
  CHECK(std::abs(q(1) - z(0)) <= 1e-9);
  CHECK(std::abs(q(2) - z(1)) <= 1e-9);
}

TEST_CASE("Frenet time model matches the global bicycle on a circular path", "[model]") {
  // Path: counter-clockwise circle of radius R about the origin, starting at (R, 0).
  // Frenet coordinates in closed form: s = R * angle, e_y = R - |p| (left = towards the centre).
  const double R = 3.0, v = 1.0, delta = 0.08;
  const KinematicBicycle<double> car;
  const SpatialBicycle<double> model(0.32);
  BicycleState<double> x(R + 0.2, 0.0, pi<double>() / 2 + 0.1);
  Eigen::Vector3d q(0.0, -0.2, 0.1);
  const double dt = 1e-3;
  for (int i = 0; i < 3000; ++i) {
    x = car.rk4_step(x, delta, v, dt);
    auto f = [&](const Eigen::Vector3d& y) { return model.time_derivative(y, delta, v, 1.0 / R); };
    const Eigen::Vector3d k1 = f(q), k2 = f(q + dt / 2 * k1), k3 = f(q + dt / 2 * k2),
                          k4 = f(q + dt * k3);
    q += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const double angle = std::atan2(x(1), x(0));
  const double s_ref = R * (angle < 0 ? angle + 2 * pi<double>() : angle);
  CHECK(std::abs(q(0) - s_ref) <= 1e-8);
  CHECK(std::abs(q(1) - (R - x.head<2>().norm())) <= 1e-8);
  CHECK(std::abs(wrap_angle(q(2) - (x(2) - (angle + pi<double>() / 2)))) <= 1e-8);
}

TEMPLATE_TEST_CASE("the delay predictor integrate_time matches the closed form on a straight path",
                   "[model]", float, double) {
  // kappa = 0 and a held steering: the yaw rate w = v tan(delta) / l is constant, so
  //   e_psi(t) = e_psi0 + w t,  e_y(t) = e_y0 + (v / w) (cos e_psi0 - cos e_psi(t)),
  //   s(t) = s0 + (v / w) (sin e_psi(t) - sin e_psi0).
  using S = TestType;
  const SpatialBicycle<S> model(S(0.32));
  const auto straight = [](S) { return S(0); };
  const S v = S(0.8), dt = S(0.05);
  for (const S delta : {S(-0.3), S(0.05), S(0.4)}) {
    const Eigen::Matrix<S, 3, 1> q0(S(1.5), S(-0.2), S(0.3));
    const Eigen::Matrix<S, 3, 1> q = model.integrate_time(q0, delta, v, dt, straight);
    const double w = double(v) * std::tan(double(delta)) / 0.32, t = double(dt);
    const double psi = double(q0(2)) + w * t;
    const double tol = std::is_same<S, float>::value ? 2e-6 : 1e-9;  // RK4, 4 steps of 12.5 ms
    CHECK(std::abs(double(q(2)) - psi) <= tol);
    CHECK(std::abs(double(q(1)) -
                   (double(q0(1)) + double(v) / w * (std::cos(double(q0(2))) - std::cos(psi)))) <=
          tol);
    CHECK(std::abs(double(q(0)) -
                   (double(q0(0)) + double(v) / w * (std::sin(psi) - std::sin(double(q0(2)))))) <=
          tol);
  }
}

TEST_CASE("the delay predictor integrate_time converges to the global bicycle on a circle",
          "[model]") {
  // Circle of radius R (as above); one sample of 0.1 s, 4 RK4 substeps vs the global bicycle
  // integrated with 1000 steps: the error of RK4 is O(h^4), here well below 1e-7 m.
  const double R = 3.0, v = 1.0, delta = 0.08, dt = 0.1;
  const KinematicBicycle<double> car;
  const SpatialBicycle<double> model(0.32);
  BicycleState<double> x(R + 0.2, 0.0, pi<double>() / 2 + 0.1);
  for (int i = 0; i < 1000; ++i) x = car.rk4_step(x, delta, v, dt / 1000);
  const Eigen::Vector3d q = model.integrate_time(Eigen::Vector3d(0.0, -0.2, 0.1), delta, v, dt,
                                                 [&](double) { return 1.0 / R; });
  const double angle = std::atan2(x(1), x(0));
  CHECK(std::abs(q(0) - R * angle) <= 1e-7);
  CHECK(std::abs(q(1) - (R - x.head<2>().norm())) <= 1e-7);
  CHECK(std::abs(wrap_angle(q(2) - (x(2) - (angle + pi<double>() / 2)))) <= 1e-7);
}

TEST_CASE("ZOH is exact for the linear model and agrees with Euler as ds -> 0", "[discretise]") {
  auto g = pathmpc_test::rng(3);
  const SpatialBicycle<double> model(0.32);
  for (int trial = 0; trial < 50; ++trial) {
    const double kappa = pathmpc_test::uniform(g, -1, 1);
    const SpatialState<double> xb(pathmpc_test::uniform(g, -0.3, 0.3),
                                  pathmpc_test::uniform(g, -0.5, 0.5));
    const double db = pathmpc_test::uniform(g, -0.4, 0.4);
    const double ds = pathmpc_test::uniform(g, 0.01, 0.3);
    Matrix2<double> A, Ae, jx;
    Vector2<double> B, c, Be, ce, ju;
    stage2(model, xb, db, kappa, ds, Discretisation::exact, A, B, c);
    // Independent: integrate the affine ODE x' = Jx x + Ju u + w with a fine RK4.
    const Vector2<double> f = model.derivative(xb, db, kappa, &jx, &ju);
    const Vector2<double> w = f - jx * xb - ju * db;
    const Vector2<double> x0(pathmpc_test::uniform(g, -0.5, 0.5),
                             pathmpc_test::uniform(g, -0.5, 0.5));
    const double u = pathmpc_test::uniform(g, -0.5, 0.5);
    Vector2<double> x = x0;
    const int n = 2000;
    const double h = ds / n;
    auto fl = [&](const Vector2<double>& y) { return (jx * y + ju * u + w).eval(); };
    for (int i = 0; i < n; ++i) {
      const Vector2<double> k1 = fl(x), k2 = fl(x + h / 2 * k1), k3 = fl(x + h / 2 * k2),
                            k4 = fl(x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    CHECK((A * x0 + B * u + c - x).norm() <= 1e-12);
    // Euler differs from ZOH by O(ds^2): halving ds quarters the difference.
    double prev = 0;
    for (int level = 0; level < 4; ++level) {
      const double d = ds / double(1 << level);
      stage2(model, xb, db, kappa, d, Discretisation::exact, A, B, c);
      stage2(model, xb, db, kappa, d, Discretisation::euler, Ae, Be, ce);
      const double err = (A - Ae).norm() + (B - Be).norm() + (c - ce).norm();
      CHECK(err <= 2.0 * d * d * (jx.norm() + 1) * (jx.norm() + ju.norm() + w.norm() + 1));
      if (level > 0 && prev > 1e-12) CHECK(err / prev == Approx(0.25).margin(0.05));
      prev = err;
    }
  }
}

TEMPLATE_TEST_CASE("linearisation is exact at the operating point", "[discretise]", float, double) {
  using S = TestType;
  auto g = pathmpc_test::rng(4);
  const SpatialBicycle<S> model(S(0.32));
  const Index n = 8;
  VectorX<S> kappa(n), db(n);
  MatrixX<S> xb(2, n);
  for (Index k = 0; k < n; ++k) {
    kappa(k) = S(pathmpc_test::uniform(g, -0.8, 0.8));
    db(k) = S(pathmpc_test::uniform(g, -0.4, 0.4));
    xb.col(k) << S(pathmpc_test::uniform(g, -0.3, 0.3)), S(pathmpc_test::uniform(g, -0.4, 0.4));
  }
  const S ds = S(0.04);
  LinearModelSequence<S> seq(n), fixed(n), moving_eq(n);
  linearise_moving(model, kappa, xb, MatrixX<S>(db.transpose()), ds, S(1), Discretisation::euler,
                   seq);
  for (Index k = 0; k < n; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const SpatialState<S> x = xb.col(k);
    // Euler of the nonlinear model at the operating point itself.
    const SpatialState<S> expected = x + ds * model.derivative(x, db(k), kappa(k));
    const Vector2<S> predicted = seq.A[i] * x + seq.B[i] * db(k) + seq.c[i];
    CHECK((predicted - expected).norm() <= Tol<S>::tight * 10);
  }
  // Moving linearisation about the path's steady state equals the fixed one.
  VectorX<S> steady(n);
  for (Index k = 0; k < n; ++k) steady(k) = model.steady_state_steering(kappa(k));
  for (auto method : {Discretisation::euler, Discretisation::exact}) {
    linearise_fixed(model, kappa, ds, S(1), method, fixed);
    linearise_moving(model, kappa, MatrixX<S>(MatrixX<S>::Zero(2, n)),
                     MatrixX<S>(steady.transpose()), ds, S(1), method, moving_eq);
    for (std::size_t i = 0; i < std::size_t(n); ++i) {
      CHECK(fixed.A[i] == moving_eq.A[i]);
      CHECK(fixed.B[i] == moving_eq.B[i]);
      CHECK(fixed.c[i] == moving_eq.c[i]);
      // The steady state is an equilibrium: x = 0 with delta_bar stays at 0.
      const Vector2<S> next = fixed.B[i] * steady(Index(i)) + fixed.c[i];
      CHECK(next.norm() <= Tol<S>::tight * 10);
    }
  }
}

// linearise_fixed() copies the previous stage when the curvature repeats (a straight or circular
// stretch); every stage must still equal its own discretisation, as linearise_moving() computes
// it about the same steady state, for runs of equal curvatures, a sign change and -0.
TEMPLATE_TEST_CASE("a repeated curvature gives each stage its own discretisation", "[discretise]",
                   float, double) {
  using S = TestType;
  const SpatialBicycle<S> model(S(0.32));
  VectorX<S> kappa(9);
  kappa << S(0), S(0), S(-0.0), S(0.4), S(0.4), S(-0.4), S(-0.4), S(-0.4), S(0.1);
  const Index n = kappa.size();
  VectorX<S> steady(n);
  for (Index k = 0; k < n; ++k) steady(k) = model.steady_state_steering(kappa(k));
  for (auto method : {Discretisation::euler, Discretisation::exact}) {
    LinearModelSequence<S> fixed(n), each(n);
    linearise_fixed(model, kappa, S(0.04), S(1), method, fixed);
    linearise_moving(model, kappa, MatrixX<S>(MatrixX<S>::Zero(2, n)),
                     MatrixX<S>(steady.transpose()), S(0.04), S(1), method, each);
    for (std::size_t i = 0; i < std::size_t(n); ++i) {
      CHECK(fixed.A[i] == each.A[i]);
      CHECK(fixed.B[i] == each.B[i]);
      CHECK(fixed.c[i] == each.c[i]);
    }
  }
}
