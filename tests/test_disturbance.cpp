// Offset-free tracking (docs/formulation.md §20): the disturbance estimator against the textbook
// Kalman filter, its gate, freezing and bounds; the disturbances' terms in the stage models
// against a fine integration of the disturbed spatial model; the disturbed steady state; closed
// loops with a steering offset on straights and circles, 1:10 and full size, with the kinematic
// and the dynamic model, against the goal's bounds.
#include "test_helpers.hpp"
#include "test_vehicles.hpp"

#include <pathmpc/controller.hpp>
#include <pathmpc/disturbance_estimator.hpp>
#include <pathmpc/sim/plant.hpp>

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <random>

using namespace pathmpc;

namespace {

using Vec4 = Eigen::Matrix<double, 4, 1>;
using Mat4 = Eigen::Matrix<double, 4, 4>;

// A linear time update z -> M z for the pose rows (the disturbances are constant).
Eigen::Matrix<double, 2, 4> dist_linear_model() {
  Eigen::Matrix<double, 2, 4> m;
  m << 1.0, 0.05, 0.0012, 0.05,  // e_y: + ds e_psi + ds^2/(2l) d_delta + ds d_y
      0.0, 1.0, 0.15, 0.0;       // e_psi: + ds/l d_delta
  return m;
}

}  // namespace

TEST_CASE("disturbance: the estimator is the textbook Kalman filter on a linear model",
          "[disturbance]") {
  DisturbanceSettings<double> ds;
  ds.enabled = true;
  const double ts = 0.05;
  DisturbanceEstimator<double> f(ds, ts);
  const Eigen::Matrix<double, 2, 4> m = dist_linear_model();
  // The reference: z, P by the equations of any textbook (F = [M; 0 I], H = [I 0], Q on the
  // disturbances, R from the pose noise), with a general inverse.
  Mat4 F = Mat4::Identity();
  F.topRows<2>() = m;
  Mat4 Q = Mat4::Zero();
  Q(2, 2) = ds.steer_offset_rate * ds.steer_offset_rate * ts;
  Q(3, 3) = ds.lateral_drift_rate * ds.lateral_drift_rate * ts;
  Eigen::Matrix2d R = Eigen::Matrix2d::Zero();
  R(0, 0) = ds.position_noise * ds.position_noise;
  R(1, 1) = ds.heading_noise * ds.heading_noise;
  Eigen::Matrix<double, 2, 4> H = Eigen::Matrix<double, 2, 4>::Zero();
  H.leftCols<2>().setIdentity();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.005);
  // The truth: a constant offset of 0.03 rad and a drift of -0.01.
  Vec4 truth(0.02, 0.0, 0.03, -0.01);
  Vec4 z;
  Mat4 P;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d y(truth(0) + noise(rng), truth(1) + noise(rng));
    const DisturbanceStatus st = f.update(y(0), y(1), 1.0);
    if (k == 0) {
      // The first measurement has no prediction: frozen, the pose restarted at it.
      CHECK(st == DisturbanceStatus::frozen);
      z << y, 0.0, 0.0;
      P = Mat4::Zero();
      P(0, 0) = R(0, 0);
      P(1, 1) = R(1, 1);
      P(2, 2) = std::pow(ds.max_steer_offset / 3, 2);
      P(3, 3) = std::pow(ds.max_lateral_drift / 3, 2);
    } else {
      REQUIRE(st == DisturbanceStatus::updated);
      const Eigen::Matrix2d S = H * P * H.transpose() + R;
      const Eigen::Matrix<double, 4, 2> K = P * H.transpose() * S.inverse();
      z += K * (y - H * z);
      P = (Mat4::Identity() - K * H) * P;
    }
    CHECK((f.state() - z).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((f.covariance() - P).cwiseAbs().maxCoeff() < 1e-9);
    f.predict([&](const Vec4& x) { return Eigen::Vector2d(m * x); });
    z = F * z;
    P = F * P * F.transpose() + Q;
    truth.head<2>() = m * truth;
  }
  // Converged on the constant disturbances, within the noise's share.
  CHECK(f.estimate().steer_offset == Approx(0.03).margin(0.003));
  CHECK(f.estimate().lateral_drift == Approx(-0.01).margin(0.003));
}

TEST_CASE("disturbance: the estimate is frozen, gated and clamped where documented",
          "[disturbance]") {
  DisturbanceSettings<double> ds;
  ds.enabled = true;
  ds.max_steer_offset = 0.02;
  DisturbanceEstimator<double> f(ds, 0.05);
  const Eigen::Matrix<double, 2, 4> m = dist_linear_model();
  const auto advance = [&](const Vec4& x) { return Eigen::Vector2d(m * x); };
  CHECK(f.update(0.0, 0.0, 1.0) == DisturbanceStatus::frozen);  // no prediction yet
  f.predict(advance);
  CHECK(f.update(0.0, 0.0, 0.1) == DisturbanceStatus::frozen);  // below min_speed (0.2 m/s)
  f.predict(advance);
  f.forget_prediction();  // e.g. a fallback step
  CHECK(f.update(0.0, 0.0, 1.0) == DisturbanceStatus::frozen);
  CHECK(f.estimate().steer_offset == 0.0);
  // A jump of 1 m is no constant disturbance: rejected, the pose restarted at the measurement.
  f.predict(advance);
  CHECK(f.update(1.0, 0.0, 1.0) == DisturbanceStatus::rejected);
  CHECK(f.state()(0) == 1.0);
  CHECK(f.estimate().steer_offset == 0.0);
  // A true offset of 0.05 rad (beyond the bound of 0.02): the estimate stops at the bound and the
  // status says so.
  Vec4 truth(1.0, 0.0, 0.05, 0.0);
  bool clamped = false;
  for (int k = 0; k < 400; ++k) {
    f.predict(advance);
    truth.head<2>() = m * truth;
    const DisturbanceStatus st = f.update(truth(0), truth(1), 1.0);
    clamped = clamped || st == DisturbanceStatus::clamped;
    CHECK(std::abs(f.estimate().steer_offset) <= 0.02);
  }
  CHECK(clamped);
  CHECK(f.estimate().steer_offset == 0.02);
}

TEMPLATE_TEST_CASE("disturbance: the stage terms are the disturbed model's over a stage",
                   "[disturbance][model]", float, double) {
  using S = TestType;
  // Each model (kinematic, with the lag, dynamic, dynamic with the lag), each discretisation:
  // the coefficients of (d_delta, d_y) in c_k against forward differences of a fine RK4
  // integration of the disturbed spatial model dx/ds = f(x, u + d_delta) + d_y e_1 over one stage
  // from the linearisation point (docs/formulation.md §20, Eq. (20.1), (20.3)).
  for (const bool dynamic : {false, true}) {
    for (const double tau : {0.0, 0.08}) {
      for (const Discretisation method : {Discretisation::euler, Discretisation::exact}) {
        VehicleParameters<S> p;
        p.steer_time_constant = S(tau);
        const SpatialBicycle<S> model(p, dynamic ? ModelKind::dynamic : ModelKind::kinematic,
                                      S(0.3));
        const S kappa = S(0.4), ds = S(0.04), v = S(1.0);
        ModelVector<S> xb;
        InputVector<S> ub;
        model.steady_state(kappa, v, xb, ub);
        LinearModelSequence<S> seq(1, model.num_states(), 1);
        discretise_stage(model, xb, ub, kappa, ds, v, method, seq.A[0], seq.B[0], seq.c[0]);
        const ModelVector<S> c0 = seq.c[0];
        const Index nx = model.num_states();
        const auto flow = [&](double d_delta, double d_y) {
          Eigen::VectorXd x = xb.template cast<double>();
          VehicleParameters<double> pd;
          pd.steer_time_constant = tau;
          const SpatialBicycle<double> md(pd, dynamic ? ModelKind::dynamic : ModelKind::kinematic,
                                          0.3);
          InputVector<double> u(1);
          u(0) = double(ub(0)) + d_delta;
          const auto f = [&](const Eigen::VectorXd& y) {
            ModelVector<double> yy = y;
            ModelVector<double> r = md.model(yy, u, double(kappa), double(v));
            r(0) += d_y;
            return Eigen::VectorXd(r);
          };
          const int n = 400;
          const double h = double(ds) / n;
          for (int i = 0; i < n; ++i) {
            const Eigen::VectorXd k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2),
                                  k4 = f(x + h * k3);
            x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
          }
          return x;
        };
        const double e = 1e-6;
        const Eigen::VectorXd base = flow(0, 0);
        const Eigen::VectorXd by_offset = (flow(e, 0) - base) / e;
        const Eigen::VectorXd by_drift = (flow(0, e) - base) / e;
        for (int col = 0; col < 2; ++col) {
          Disturbance<S> unit;
          (col == 0 ? unit.steer_offset : unit.lateral_drift) = S(1);
          LinearModelSequence<S> s2 = seq;
          add_disturbance(unit, ds, method, s2);
          // Euler with the lag moves e_psi by the command only a stage later (its B has no e_psi
          // entry): first order, so its offset column is compared for the other models only.
          if (method == Discretisation::euler && tau > 0 && col == 0) continue;
          const Eigen::VectorXd& ref = col == 0 ? by_offset : by_drift;
          // Euler is first order in ds: its coefficients are within O(ds^2) of the flow's.
          const double tol = (method == Discretisation::euler ? 0.05 : 2e-3) * ref.norm() +
                             (std::is_same_v<S, float> ? 2e-5 : 1e-8);
          for (Index r = 0; r < nx; ++r) {
            INFO("dynamic " << dynamic << " tau " << tau << " " << to_string(method) << " column "
                            << col << " row " << r);
            CHECK(std::abs(double(s2.c[0](r) - c0(r)) - ref(r)) <= tol);
          }
        }
      }
    }
  }
}

TEMPLATE_TEST_CASE("disturbance: the disturbed steady state holds the disturbed model still",
                   "[disturbance][model]", float, double) {
  using S = TestType;
  for (const bool dynamic : {false, true}) {
    for (const double tau : {0.0, 0.08}) {
      VehicleParameters<S> p;
      p.steer_time_constant = S(tau);
      SpatialBicycle<S> model(p, dynamic ? ModelKind::dynamic : ModelKind::kinematic, S(0.3));
      model.set_disturbance(Disturbance<S>{S(0.03), S(-0.02)});
      for (const double kappa : {0.0, 0.5, -1.2}) {
        LateralMotion<S> motion;
        S e_psi;
        const S u = model.disturbed_steady_state(S(kappa), S(1), motion, &e_psi);
        ModelVector<S> x(model.num_states());
        x.setZero();
        // The wheel state (the lag's) is the road wheels' angle: the command plus the offset.
        model.write_state(S(0), e_psi, u + S(0.03), motion, x);
        InputVector<S> uu(1);
        uu(0) = u + S(0.03);  // the offset acts as a shift of the command
        ModelVector<S> f = model.model(x, uu, S(kappa), S(1));
        f(0) += S(-0.02);
        INFO("dynamic " << dynamic << " tau " << tau << " kappa " << kappa);
        CHECK(f.cwiseAbs().maxCoeff() < (std::is_same_v<S, float> ? 2e-5 : 1e-12));
        CHECK(double(e_psi) < (dynamic ? 0.03 : 0.0200001));  // against the drift, -atan(d_y)
      }
    }
  }
}

namespace {

struct OffsetRun {
  double steady{0};    // [m] largest |e_y| over the 5 s before the offset's step
  double settle{0};    // [s] after the step, the last time |e_y| was above 1 mm
  double estimate{0};  // [rad] the steering offset's estimate at the end
};

// A 2 degree steering offset (the road wheels at the actuator's angle + 2 deg; the wheel sensor
// reads the actuator's), doubled at t_step, on a straight or a circle of radius `radius`.
OffsetRun offset_run(bool full, ModelKind model, bool curve, bool estimator, bool slip_plant) {
  const double v = full ? 20.0 : 1.0, radius = full ? 200.0 : 3.0;
  const double t_step = full ? 20.0 : 15.0, t_end = t_step + (full ? 10.0 : 8.0);
  MatrixX<double> wp;
  if (curve) {
    const int n = 400;
    wp.resize(n, 2);
    for (int i = 0; i < n; ++i) {
      const double a = 2 * pi<double>() * i / n;
      wp(i, 0) = radius * std::sin(a);
      wp(i, 1) = radius - radius * std::cos(a);
    }
  } else {
    wp.resize(2, 2);
    wp << -1.0, 0.0, v * t_end + 50.0, 0.0;
  }
  const ReferencePath<double> path(wp, curve);
  VehicleParameters<double> vehicle =
      full ? pathmpc_test::bmw320i<double>() : VehicleParameters<double>{};
  if (!full) vehicle.steer_time_constant = 0.05;
  ControllerSettings<double> s;
  s.model = model;
  s.disturbance.enabled = estimator;
  s.horizon = full ? 40 : 25;
  s.linearisation = Linearisation::moving;
  s.discretisation = Discretisation::exact;
  s.projection.max_distance = 20;
  s.projection.search_window = 4 * v * s.sample_time;
  MpcController<double> mpc(vehicle, path, s);
  sim::PlantSettings<double> ps;
  ps.vehicle = vehicle;
  ps.model = slip_plant ? sim::PlantModel::single_track : sim::PlantModel::kinematic;
  sim::Plant<double> plant(ps);
  const double wheel0 = std::atan(vehicle.wheelbase * (curve ? 1 / radius : 0.0));
  plant.reset(Pose2<double>{0, 0, 0}, wheel0, v);
  mpc.reset(wheel0);
  const double b = 2 * pi<double>() / 180;
  OffsetRun out;
  for (int k = 0; k * s.sample_time < t_end; ++k) {
    const double t = k * s.sample_time, bias = t < t_step ? b : 2 * b;
    Measurement<double> m;
    m.pose = plant.measured_pose();
    m.speed = v;
    m.wheel_angle = plant.steering() - bias;  // the actuator's angle
    if (full) {
      m.yaw_rate = plant.yaw_rate();
      m.lateral_velocity = plant.lateral_velocity();
    }
    const StepResult<double>& r = mpc.step(m);
    REQUIRE(usable(r.status));
    if (t > t_step - 5 && t < t_step) out.steady = std::max(out.steady, std::abs(r.frenet.e_y));
    if (t >= t_step && std::abs(r.frenet.e_y) > 1e-3) out.settle = t - t_step;
    // The offset as a shift of the command: the actuator tracks command + offset, its angle is
    // the road wheels' (equal to a wheel offset behind the actuator, docs/formulation.md §20).
    plant.step(r.steering + bias, v, s.sample_time);
  }
  out.estimate = mpc.disturbance().steer_offset;
  std::printf(
      "[disturbance] %s %s model, %s, estimator %s: steady |e_y| %.4f mm, under 1 mm %.2f s "
      "after the step, estimate %.4f rad\n",
      full ? "full size at 20 m/s" : "1:10 at 1 m/s", to_string(model),
      curve ? "circle" : "straight", estimator ? "on" : "off", out.steady * 1e3, out.settle,
      out.estimate);
  return out;
}

}  // namespace

TEST_CASE("disturbance: a steering offset leaves no steady error, 1:10 at 1 m/s",
          "[disturbance][closed_loop]") {
  for (const ModelKind model : {ModelKind::kinematic, ModelKind::dynamic}) {
    for (const bool curve : {false, true}) {
      const OffsetRun on = offset_run(false, model, curve, true, true);
      CHECK(on.steady <= 0.5e-3);
      CHECK(on.settle <= 3.0);
      CHECK(on.estimate == Approx(4 * pi<double>() / 180).margin(0.002));
    }
  }
  // Without the estimator the offset stays (the thesis's controller has no integral action).
  CHECK(offset_run(false, ModelKind::kinematic, false, false, true).steady > 5e-3);
}

TEST_CASE("disturbance: a steering offset leaves no steady error, full size at 20 m/s",
          "[disturbance][closed_loop]") {
  // The dynamic model against the single-track plant; the kinematic model against the kinematic
  // plant (at 20 m/s it does not hold a car with tyres at all: docs/formulation.md §18).
  for (const bool curve : {false, true}) {
    for (const ModelKind model : {ModelKind::dynamic, ModelKind::kinematic}) {
      const OffsetRun on = offset_run(true, model, curve, true, model == ModelKind::dynamic);
      CHECK(on.steady <= 0.5e-3);
      CHECK(on.settle <= 5.0);
    }
  }
  CHECK(offset_run(true, ModelKind::dynamic, false, false, true).steady > 5e-3);
}

TEST_CASE("disturbance: frozen at standstill, after a projection failure, and kept by reset()",
          "[disturbance][controller]") {
  MatrixX<double> wp(2, 2);
  wp << 0.0, 0.0, 20.0, 0.0;
  const ReferencePath<double> path(wp);
  ControllerSettings<double> s;
  s.disturbance.enabled = true;
  s.longitudinal.enabled = true;
  s.longitudinal.cruise_speed = 1.0;
  MpcController<double> c(VehicleParameters<double>{}, path, s);
  c.set_disturbance(Disturbance<double>{0.02, -0.01});
  const Disturbance<double> set = c.disturbance();
  // At rest the pose says nothing of the disturbances: every step frozen, the estimate kept.
  for (int k = 0; k < 5; ++k) {
    const StepResult<double>& r = c.step(Pose2<double>{1.0, 0.01, 0.0}, 0.0);
    CHECK(r.disturbance_status == DisturbanceStatus::frozen);
    CHECK(r.disturbance.steer_offset == set.steer_offset);
  }
  // Moving: the first step has no prediction (frozen); the estimate updates once the steering
  // has been steady for the calm time (0.5 s: within 11 steps).
  double x = 1.0;
  CHECK(c.step(Pose2<double>{x, 0.01, 0.0}, 1.0).disturbance_status == DisturbanceStatus::frozen);
  DisturbanceStatus st = DisturbanceStatus::frozen;
  for (int k = 0; k < 11 && st != DisturbanceStatus::updated; ++k)
    st = c.step(Pose2<double>{x += 0.05, 0.01, 0.0}, 1.0).disturbance_status;
  CHECK(st == DisturbanceStatus::updated);
  x += 0.05;
  // Far from the path: projection_failed, and the step after it is frozen too.
  const Disturbance<double> before = c.disturbance();
  CHECK(c.step(Pose2<double>{x, 50.0, 0.0}, 1.0).status == ControllerStatus::projection_failed);
  CHECK(c.step(Pose2<double>{x + 0.05, 0.01, 0.0}, 1.0).disturbance_status ==
        DisturbanceStatus::frozen);
  CHECK(c.disturbance().steer_offset == before.steer_offset);
  c.reset();
  CHECK(c.disturbance().steer_offset == before.steer_offset);  // the vehicle's, kept
  c.reset_disturbance();
  CHECK(c.disturbance().steer_offset == 0.0);
  CHECK_THROWS_WITH(c.set_disturbance(Disturbance<double>{0.5, 0.0}),
                    Catch::Contains("steer_offset must be finite and within +/- 0.1"));
  MpcController<double> off(VehicleParameters<double>{}, path, ControllerSettings<double>{});
  CHECK_THROWS_WITH(off.set_disturbance(Disturbance<double>{}), Catch::Contains("is off"));
  CHECK(off.step(Pose2<double>{1.0, 0.0, 0.0}, 1.0).disturbance_status == DisturbanceStatus::off);
}
