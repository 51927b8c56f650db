// Tests of the dynamic single-track prediction model (docs/formulation.md §18): its tyre rates
// against CommonRoad's published single-track equations, its spatial form against a time-domain
// integration, its analytic Jacobians against finite differences, its steady state against the
// linear bicycle's closed-form understeer, its blend into the kinematic bicycle, and its
// discretisation against a fine integration.
#include "test_helpers.hpp"

#include <pathmpc/discretise.hpp>
#include <pathmpc/spatial_model.hpp>

#include <cmath>

using namespace pathmpc;

namespace {

// CommonRoad's BMW 320i (parameters_vehicle2 of the CommonRoad vehicle models, vehicleModels
// documentation, "Parameters vehicle 2"): a = l_f, b = l_r, normalised stiffness C_S [1/rad].
struct DynBmw {
  static constexpr double lf = 1.156, lr = 1.422, m = 1093.3, iz = 1791.6, mu = 1.048;
  static constexpr double csf = 20.89, csr = 20.89, g = 9.81;
};

template <typename S>
VehicleParameters<S> dyn_bmw() {
  VehicleParameters<S> p;
  p.wheelbase = S(DynBmw::lf + DynBmw::lr);
  p.width = S(1.61);
  p.length = S(4.51);
  p.rear_overhang = S(0.9);
  p.mass = S(DynBmw::m);
  p.yaw_inertia = S(DynBmw::iz);
  p.cg_to_rear_axle = S(DynBmw::lr);
  p.friction = S(DynBmw::mu);
  // C = mu C_S F_z at the static loads (tuning.md, "Tyres")
  const double l = DynBmw::lf + DynBmw::lr;
  p.cornering_stiffness_front =
      S(DynBmw::mu * DynBmw::csf * DynBmw::m * DynBmw::g * DynBmw::lr / l);
  p.cornering_stiffness_rear = S(DynBmw::mu * DynBmw::csr * DynBmw::m * DynBmw::g * DynBmw::lf / l);
  return p;
}

// CommonRoad's single-track model (vehicle_dynamics_st, vehicleModels documentation, Eq. for
// beta-dot and psi-ddot) at constant speed v with no load transfer (h_cg = 0, a_x = 0), written
// here from the published equations in its own variables: beta at the centre of gravity and the
// yaw rate. Returns (beta_dot, psi_ddot).
Eigen::Vector2d dyn_commonroad_rates(double beta, double yaw_rate, double delta, double v) {
  const double lf = DynBmw::lf, lr = DynBmw::lr, g = DynBmw::g, mu = DynBmw::mu;
  const double csf = DynBmw::csf, csr = DynBmw::csr, m = DynBmw::m, iz = DynBmw::iz;
  const double beta_dot = mu / (v * (lr + lf)) *
                              (csf * g * lr * delta - (csr * g * lf + csf * g * lr) * beta +
                               (csr * g * lf * lr - csf * g * lr * lf) * yaw_rate / v) -
                          yaw_rate;
  const double psi_ddot =
      mu * m / (iz * (lr + lf)) *
      (lf * csf * g * lr * delta + (lr * csr * g * lf - lf * csf * g * lr) * beta -
       (lf * lf * csf * g * lr + lr * lr * csr * g * lf) * yaw_rate / v);
  return {beta_dot, psi_ddot};
}

}  // namespace

TEST_CASE("dynamic model: tyre rates equal CommonRoad's single-track equations",
          "[model][dynamic]") {
  auto g = pathmpc_test::rng(291);
  const SingleTrackDynamics<double> dyn(dyn_bmw<double>(), 2.0);
  for (int i = 0; i < 200; ++i) {
    const double v = pathmpc_test::uniform(g, 2.0, 40.0);  // fully dynamic from the blend speed
    const double beta = pathmpc_test::uniform(g, -0.05, 0.05);
    const double r = pathmpc_test::uniform(g, -0.5, 0.5);
    const double delta = pathmpc_test::uniform(g, -0.1, 0.1);
    const Eigen::Vector2d cr = dyn_commonroad_rates(beta, r, delta, v);
    // The rear-axle centre's lateral velocity: v_y = v beta - l_r r (small angles, as
    // CommonRoad's linear form), and its rate at constant v.
    const auto rt = dyn.rates(v * beta - DynBmw::lr * r, r, delta, v);
    CHECK(rt.yaw_accel == Approx(cr(1)).margin(1e-9));
    CHECK(rt.lateral_accel == Approx(v * cr(0) - DynBmw::lr * cr(1)).margin(1e-9));
    CHECK(rt.heading_rate == Approx(r).margin(1e-12));
  }
}

TEST_CASE("dynamic model: steady state is the linear bicycle's understeer", "[model][dynamic]") {
  const VehicleParameters<double> p = dyn_bmw<double>();
  const SpatialBicycle<double> model(p, ModelKind::dynamic, 2.0);
  const double l = p.wheelbase, lf = p.cg_to_front_axle(), lr = p.cg_to_rear_axle;
  // Understeer gradient of the linear bicycle (Rajamani, Vehicle Dynamics and Control, Eq.
  // (3.21)): delta = l kappa + K a_y with K = m (l_r / C_f - l_f / C_r) / l.
  const double k_us =
      p.mass * (lr / p.cornering_stiffness_front - lf / p.cornering_stiffness_rear) / l;
  for (double v : {5.0, 12.0, 20.0, 30.0}) {
    for (double kappa : {-0.02, 0.005, 0.05}) {
      if (v * v * std::abs(kappa) > 8) continue;  // within the grip: a_y <= 8 m/s^2
      ModelVector<double> x;
      InputVector<double> u;
      model.steady_state(kappa, v, x, u);
      // To first order in the slip (the crab angle's second-order terms aside).
      CHECK(u(0) == Approx(l * kappa + k_us * v * v * kappa).epsilon(2e-3));
      // The rear axle's crab angle: its velocity (v, v_y) along the path.
      CHECK(x(1) == Approx(-std::atan(x(2) / v)).epsilon(1e-12));
      // The spatial derivative is zero there: the state holds along the circle.
      const ModelVector<double> f = model.model(x, u, kappa, v);
      CHECK(f.cwiseAbs().maxCoeff() < 1e-9);
    }
  }
}

TEMPLATE_TEST_CASE("dynamic model: analytic Jacobians match central finite differences",
                   "[model][dynamic]", float, double) {
  using S = TestType;
  auto g = pathmpc_test::rng(292);
  for (const double tau : {0.0, 0.05}) {
    VehicleParameters<S> p = dyn_bmw<S>();
    p.steer_time_constant = S(tau);
    const SpatialBicycle<S> model(p, ModelKind::dynamic, S(4));
    const Index nx = model.num_states();
    REQUIRE(nx == (tau > 0 ? 5 : 4));
    for (int trial = 0; trial < 60; ++trial) {
      // speeds in and above the blend (2..4 m/s), curvature, offsets and slip in range
      const double v = pathmpc_test::uniform(g, 1.0, 30.0);
      const double kappa = pathmpc_test::uniform(g, -0.05, 0.05);
      Eigen::VectorXd x0(nx);
      x0(0) = pathmpc_test::uniform(g, -1, 1);
      x0(1) = pathmpc_test::uniform(g, -0.3, 0.3);
      if (tau > 0) x0(2) = pathmpc_test::uniform(g, -0.2, 0.2);
      x0(nx - 2) = pathmpc_test::uniform(g, -1, 1);
      x0(nx - 1) = pathmpc_test::uniform(g, -0.5, 0.5);
      const double u0 = pathmpc_test::uniform(g, -0.2, 0.2);
      // the reference: the model in double at perturbed states
      VehicleParameters<double> pd = dyn_bmw<double>();
      pd.steer_time_constant = tau;
      const SpatialBicycle<double> md(pd, ModelKind::dynamic, 4.0);
      auto f = [&](const Eigen::VectorXd& x, double u) {
        ModelVector<double> xm = x;
        InputVector<double> um = InputVector<double>::Constant(1, u);
        return Eigen::VectorXd(md.model(xm, um, kappa, v));
      };
      ModelMatrix<S> jx;
      ModelInputMatrix<S> ju;
      ModelVector<S> xs = x0.cast<S>();
      const InputVector<S> us = InputVector<S>::Constant(1, S(u0));
      const ModelVector<S> fs = model.model(xs, us, S(kappa), S(v), &jx, &ju);
      const Eigen::VectorXd fd = f(x0, u0);
      const double h = 1e-6;
      for (Index c = 0; c < nx; ++c) {
        Eigen::VectorXd xp = x0, xm = x0;
        xp(c) += h;
        xm(c) -= h;
        const Eigen::VectorXd col = (f(xp, u0) - f(xm, u0)) / (2 * h);
        for (Index r = 0; r < nx; ++r)
          CHECK(double(jx(r, c)) ==
                Approx(col(r)).margin(pathmpc_test::tol<S>(1e-6, 2e-3) * (1 + std::abs(col(r)))));
      }
      const Eigen::VectorXd colu = (f(x0, u0 + h) - f(x0, u0 - h)) / (2 * h);
      for (Index r = 0; r < nx; ++r) {
        CHECK(double(ju(r, 0)) ==
              Approx(colu(r)).margin(pathmpc_test::tol<S>(1e-6, 2e-3) * (1 + std::abs(colu(r)))));
        CHECK(double(fs(r)) ==
              Approx(fd(r)).margin(pathmpc_test::tol<S>(1e-12, 1e-4) * (1 + std::abs(fd(r)))));
      }
    }
  }
}

namespace {

// The single-track model in the time domain at the rear-axle centre, in the global frame,
// written here from its definition (docs/formulation.md §18, Eq. (18.2)-(18.4)): pose (X, Y, psi),
// v_y, r, at constant v with the wheels at delta; the tyres as in dyn_commonroad_rates.
Eigen::Matrix<double, 5, 1> dyn_global_rates(const Eigen::Matrix<double, 5, 1>& y, double delta,
                                             double v) {
  const double vy = y(3), r = y(4), beta = (vy + DynBmw::lr * r) / v;
  const Eigen::Vector2d cr = dyn_commonroad_rates(beta, r, delta, v);
  Eigen::Matrix<double, 5, 1> d;
  d << v * std::cos(y(2)) - vy * std::sin(y(2)), v * std::sin(y(2)) + vy * std::cos(y(2)), r,
      v * cr(0) - DynBmw::lr * cr(1), cr(1);
  return d;
}

}  // namespace

TEST_CASE("dynamic model: the spatial form follows the time-domain motion on a circle",
          "[model][dynamic]") {
  // A circular path of radius R about the origin, counter-clockwise (kappa = 1/R): the Frenet
  // state of a global pose is exact geometry. The spatial model integrated over s must land
  // where the global time-domain model does when it has covered the same path length.
  const double radius = 60, kappa = 1 / radius, v = 18, delta = 0.06;
  const VehicleParameters<double> p = dyn_bmw<double>();
  const SpatialBicycle<double> model(p, ModelKind::dynamic, 2.0);
  // start: on the circle's right of the path by 0.4 m, heading error 0.05, some slip and yaw
  const double ey0 = 0.4, epsi0 = 0.05, vy0 = -0.1, r0 = 0.25;
  auto to_frenet = [&](const Eigen::Matrix<double, 5, 1>& y) {
    const double ang = std::atan2(y(1), y(0));  // the path point's angle; s = R ang
    const double rho = std::hypot(y(0), y(1));
    const double path_heading = ang + pathmpc_test::kPi / 2;
    double epsi = y(2) - path_heading;
    epsi = std::atan2(std::sin(epsi), std::cos(epsi));
    return Eigen::Vector3d(radius * ang, radius - rho, epsi);  // e_y positive to the left
  };
  // global start: path point at angle 0, i.e. (R, 0); left of the path is towards the centre
  Eigen::Matrix<double, 5, 1> y;
  y << radius - ey0, 0, pathmpc_test::kPi / 2 + epsi0, vy0, r0;
  // time domain, RK4, until s = 8 m
  const double h = 1e-4, s_end = 8;
  Eigen::Vector3d q = to_frenet(y);
  while (q(0) < s_end) {
    const auto k1 = dyn_global_rates(y, delta, v);
    const auto k2 = dyn_global_rates(y + h / 2 * k1, delta, v);
    const auto k3 = dyn_global_rates(y + h / 2 * k2, delta, v);
    const auto k4 = dyn_global_rates(y + h * k3, delta, v);
    const Eigen::Matrix<double, 5, 1> next = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    const Eigen::Vector3d qn = to_frenet(next);
    if (qn(0) >= s_end) {  // the last part of the step by linear interpolation in s
      const double f = (s_end - q(0)) / (qn(0) - q(0));
      y = y + f * (next - y);
      break;
    }
    y = next;
    q = qn;
  }
  const Eigen::Vector3d qt = to_frenet(y);
  // spatial, RK4 in s
  ModelVector<double> x(4);
  x << ey0, epsi0, vy0, r0;
  const InputVector<double> u = InputVector<double>::Constant(1, delta);
  const int n = 8000;
  const double ds = s_end / n;
  for (int i = 0; i < n; ++i) {
    const ModelVector<double> k1 = model.model(x, u, kappa, v);
    const ModelVector<double> k2 = model.model(ModelVector<double>(x + ds / 2 * k1), u, kappa, v);
    const ModelVector<double> k3 = model.model(ModelVector<double>(x + ds / 2 * k2), u, kappa, v);
    const ModelVector<double> k4 = model.model(ModelVector<double>(x + ds * k3), u, kappa, v);
    x += ds / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  CHECK(x(0) == Approx(qt(1)).margin(2e-6));
  CHECK(x(1) == Approx(qt(2)).margin(2e-6));
  CHECK(x(2) == Approx(y(3)).margin(2e-6));
  CHECK(x(3) == Approx(y(4)).margin(2e-6));
}

TEST_CASE("dynamic model: below the blend it is the kinematic bicycle, and the blend is smooth",
          "[model][dynamic]") {
  const VehicleParameters<double> p = dyn_bmw<double>();
  const double blend = 3;
  const SpatialBicycle<double> dynamic(p, ModelKind::dynamic, blend);
  const SpatialBicycle<double> kinematic(p.wheelbase);
  auto g = pathmpc_test::rng(293);
  for (int i = 0; i < 50; ++i) {
    const double v = pathmpc_test::uniform(g, 0.05, blend / 2);
    const double kappa = pathmpc_test::uniform(g, -0.1, 0.1);
    const double ey = pathmpc_test::uniform(g, -1, 1), epsi = pathmpc_test::uniform(g, -0.4, 0.4);
    const double delta = pathmpc_test::uniform(g, -0.4, 0.4);
    ModelVector<double> x(4);
    x << ey, epsi, 0.0, v * std::tan(delta) / p.wheelbase;  // the kinematic motion
    const InputVector<double> u = InputVector<double>::Constant(1, delta);
    const ModelVector<double> fd = dynamic.model(x, u, kappa, v);
    const Vector2<double> fk = kinematic.derivative(Vector2<double>(ey, epsi), delta, kappa);
    CHECK(fd(0) == Approx(fk(0)).margin(1e-12));
    CHECK(fd(1) == Approx(fk(1)).margin(1e-12));
    CHECK(std::abs(fd(2)) < 1e-12);  // v_y stays 0 and r at the kinematic yaw rate
    CHECK(std::abs(fd(3)) < 1e-12);
  }
  // lambda: 0 up to blend / 2, 1 from blend, continuous with its slope (cubic smoothstep)
  const SingleTrackDynamics<double>& d = dynamic.dynamics();
  CHECK(d.blend(blend / 2) == 0);
  CHECK(d.blend(blend) == 1);
  const double e = 1e-7;
  for (double v : {blend / 2, blend}) {
    CHECK(std::abs(d.blend(v + e) - d.blend(v - e)) < 1e-12);
    CHECK(std::abs((d.blend(v + 2 * e) - d.blend(v + e)) - (d.blend(v - e) - d.blend(v - 2 * e))) <
          1e-12);
  }
  // the rates are continuous in v across the blend
  for (double v : {blend / 2, 0.75 * blend, blend}) {
    const auto a = d.rates(0.1, 0.2, 0.05, v - e), b = d.rates(0.1, 0.2, 0.05, v + e);
    CHECK(std::abs(a.lateral_accel - b.lateral_accel) < 1e-4);
    CHECK(std::abs(a.yaw_accel - b.yaw_accel) < 1e-4);
    CHECK(std::abs(a.heading_rate - b.heading_rate) < 1e-6);
  }
}

TEMPLATE_TEST_CASE("dynamic model: the zero-order hold is the exact solution of the affine model",
                   "[model][dynamic][discretise]", float, double) {
  using S = TestType;
  auto g = pathmpc_test::rng(294);
  for (const double tau : {0.0, 0.05}) {
    VehicleParameters<S> p = dyn_bmw<S>();
    p.steer_time_constant = S(tau);
    const SpatialBicycle<S> model(p, ModelKind::dynamic, S(2));
    VehicleParameters<double> pd = dyn_bmw<double>();
    pd.steer_time_constant = tau;
    const SpatialBicycle<double> md(pd, ModelKind::dynamic, 2.0);
    const Index nx = model.num_states();
    for (int trial = 0; trial < 10; ++trial) {
      const double v = pathmpc_test::uniform(g, 5, 30),
                   kappa = pathmpc_test::uniform(g, -0.03, 0.03);
      const double ds = v * 0.05;
      ModelVector<double> xb(nx);
      for (Index i = 0; i < nx; ++i) xb(i) = pathmpc_test::uniform(g, -0.1, 0.1);
      const InputVector<double> ub =
          InputVector<double>::Constant(1, pathmpc_test::uniform(g, -0.1, 0.1));
      ModelMatrix<S> A;
      ModelInputMatrix<S> B;
      ModelVector<S> c;
      discretise_stage(model, ModelVector<S>(xb.cast<S>()), InputVector<S>(ub.cast<S>()), S(kappa),
                       S(ds), S(v), Discretisation::exact, A, B, c);
      // the affine model x' = Jx x + Ju u + w about (xb, ub), integrated finely from x0 with u0
      ModelMatrix<double> jx;
      ModelInputMatrix<double> ju;
      const ModelVector<double> f = md.model(xb, ub, kappa, v, &jx, &ju);
      const Eigen::VectorXd w = f - jx * xb - ju * ub;
      Eigen::VectorXd x0(nx);
      for (Index i = 0; i < nx; ++i) x0(i) = pathmpc_test::uniform(g, -0.2, 0.2);
      const double u0 = pathmpc_test::uniform(g, -0.1, 0.1);
      auto rhs = [&](const Eigen::VectorXd& x) {
        return Eigen::VectorXd(jx * x + ju.col(0) * u0 + w);
      };
      Eigen::VectorXd x = x0;
      const int n = 2000;
      const double h = ds / n;
      for (int i = 0; i < n; ++i) {
        const Eigen::VectorXd k1 = rhs(x), k2 = rhs(x + h / 2 * k1), k3 = rhs(x + h / 2 * k2),
                              k4 = rhs(x + h * k3);
        x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      const Eigen::VectorXd zoh = A.template cast<double>() * x0 +
                                  B.template cast<double>().col(0) * u0 + c.template cast<double>();
      for (Index i = 0; i < nx; ++i)
        CHECK(zoh(i) ==
              Approx(x(i)).margin(pathmpc_test::tol<S>(1e-9, 2e-4) * (1 + std::abs(x(i)))));
      // Euler: I + ds Jx, ds Ju, ds w where one step is stable (ds ||Jx||_inf <= 1/2), else on
      // substeps: then within first order of the zero-order hold.
      const ModelMatrix<S> a_zoh = A;
      discretise_stage(model, ModelVector<S>(xb.cast<S>()), InputVector<S>(ub.cast<S>()), S(kappa),
                       S(ds), S(v), Discretisation::euler, A, B, c);
      const bool one_step = jx.cwiseAbs().rowwise().sum().maxCoeff() * ds <= 0.5;
      for (Index i = 0; i < nx; ++i) {
        for (Index j = 0; j < nx; ++j) {
          if (one_step)
            CHECK(double(A(i, j)) == Approx((i == j ? 1.0 : 0.0) + ds * jx(i, j))
                                         .margin(pathmpc_test::tol<S>(1e-12, 1e-4)));
          else
            CHECK(std::abs(double(A(i, j)) - double(a_zoh(i, j))) < 0.1);
        }
        if (one_step)
          CHECK(double(B(i, 0)) == Approx(ds * ju(i, 0)).margin(pathmpc_test::tol<S>(1e-12, 1e-4)));
      }
    }
  }
}
