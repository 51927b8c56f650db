// The acceleration actuator's first-order lag (docs/formulation.md §17, "Acceleration actuator"):
// the longitudinal states' spatial model and its Jacobians against finite differences, the
// stage's discretisation against the matrix exponential and fine RK4 integrations of the
// time-domain model, the estimate against the lag's closed form, the braking distance against a
// brute-force integration, whether a stop is possible, and closed-loop stops before a wall with
// the lag declared and undeclared, judged from the final pose and the wall's geometry.
#include <pathmpc/detail/expm.hpp>
#include <pathmpc/sim.hpp>

#include "test_helpers.hpp"

#include <cmath>
#include <cstdio>
#include <vector>

using namespace pathmpc;

namespace {

// dy/dt of the time-domain actuator and vehicle: y = (s, v, alpha), d alpha/dt = (a - alpha) /
// tau, dv/dt = alpha, ds/dt = v.
Eigen::Vector3d lag_time_derivative(const Eigen::Vector3d& y, double a, double tau) {
  return Eigen::Vector3d(y(1), y(2), (a - y(2)) / tau);
}

// One classical RK4 step of lag_time_derivative over h.
Eigen::Vector3d lag_rk4(const Eigen::Vector3d& y, double a, double tau, double h) {
  const Eigen::Vector3d k1 = lag_time_derivative(y, a, tau);
  const Eigen::Vector3d k2 = lag_time_derivative(y + h / 2 * k1, a, tau);
  const Eigen::Vector3d k3 = lag_time_derivative(y + h / 2 * k2, a, tau);
  const Eigen::Vector3d k4 = lag_time_derivative(y + h * k3, a, tau);
  return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
}

ReferencePath<double> accel_lag_road(double length) {
  MatrixX<double> wp(2, 2);
  wp << -1.0, 0.0, length, 0.0;
  const VectorX<double> w = VectorX<double>::Constant(2, 1.0);
  return ReferencePath<double>(wp, w, w);
}

ControllerSettings<double> accel_lag_settings(double cruise) {
  ControllerSettings<double> cs;
  cs.horizon = 35;
  cs.safety_margin = 0.02;
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = cruise;
  return cs;
}

}  // namespace

TEMPLATE_TEST_CASE("accel lag: the longitudinal model's Jacobians match finite differences",
                   "[accel_lag][model]", float, double) {
  using S = TestType;
  std::mt19937_64 g = pathmpc_test::rng(301);
  for (int trial = 0; trial < 200; ++trial) {
    const double e = pathmpc_test::uniform(g, 0.02, 200.0);
    const double alpha = pathmpc_test::uniform(g, -6.0, 3.0);
    const double a = pathmpc_test::uniform(g, -6.0, 3.0);
    const double tau = pathmpc_test::uniform(g, 0.05, 2.0);
    Eigen::Matrix<S, 2, 2> jy;
    Eigen::Matrix<S, 2, 1> ja;
    accel_lag_derivative<S>(Eigen::Matrix<S, 2, 1>(S(e), S(alpha)), S(a), S(tau), &jy, &ja);
    // Central differences of the double model, a step relative to each variable.
    auto f = [&](double ee, double al, double aa) {
      return accel_lag_derivative<double>(Eigen::Vector2d(ee, al), aa, tau);
    };
    const double he = 1e-6 * e, ha = 1e-6 * (1 + std::abs(alpha)), hu = 1e-6 * (1 + std::abs(a));
    const Eigen::Vector2d de = (f(e + he, alpha, a) - f(e - he, alpha, a)) / (2 * he);
    const Eigen::Vector2d dal = (f(e, alpha + ha, a) - f(e, alpha - ha, a)) / (2 * ha);
    const Eigen::Vector2d du = (f(e, alpha, a + hu) - f(e, alpha, a - hu)) / (2 * hu);
    const double rel = pathmpc_test::tol<S>(1e-6, 1e-4);
    for (int r = 0; r < 2; ++r) {
      CHECK(std::abs(double(jy(r, 0)) - de(r)) <= rel * (1 + std::abs(de(r))));
      CHECK(std::abs(double(jy(r, 1)) - dal(r)) <= rel * (1 + std::abs(dal(r))));
      CHECK(std::abs(double(ja(r)) - du(r)) <= rel * (1 + std::abs(du(r))));
    }
  }
}

TEMPLATE_TEST_CASE(
    "accel lag: the stage is the zero-order hold of the model at its steady point, and the "
    "exact response at a constant speed",
    "[accel_lag][discretise]", float, double) {
  using S = TestType;
  for (const double ds : {0.01, 0.05, 0.5, 4.5})
    for (const double lag : {0.005, 0.03, 0.3, 3.0, 300.0}) {
      CAPTURE(ds, lag);
      const AccelLagStage<S> st = accel_lag_stage(S(ds), S(lag));
      // The Jacobian of (E, alpha; a) at alpha = a, where the E column vanishes: [0 1 | 0;
      // 0 -1/L | 1/L], held over ds (the augmented exponential, in double).
      Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
      m(0, 1) = ds;
      m(1, 1) = -ds / lag;
      m(1, 2) = ds / lag;
      const Eigen::Matrix3d e = detail::expm<double, 3>(m);
      const double rel = pathmpc_test::tol<S>(1e-10, 2e-5);
      const double tiny = pathmpc_test::tol<S>(1e-300, 1e-30);  // exp(-ds / L) underflows
      CHECK(std::abs(double(st.energy_alpha) - e(0, 1)) <= rel * std::abs(e(0, 1)));
      CHECK(std::abs(double(st.energy_accel) - e(0, 2)) <= rel * std::abs(e(0, 2)) + tiny);
      CHECK(std::abs(double(st.alpha_alpha) - e(1, 1)) <= rel * std::abs(e(1, 1)) + tiny);
      CHECK(std::abs(double(st.alpha_accel) - e(1, 2)) <= rel * std::abs(e(1, 2)));
      // The two inputs' shares sum to the whole stage (E rises by ds a at alpha = a).
      CHECK(std::abs(double(st.energy_alpha + st.energy_accel) - ds) <= rel * ds);
      // A fine RK4 in time at the speed v held (the stage's own assumption; tau = L / v): from
      // alpha_0 = 1.5 under a = -4 over the ds / v the stage takes.
      const double v = 2.0, tau = lag / v, alpha0 = 1.5, a = -4.0;
      Eigen::Vector3d y(0.0, 0.0, alpha0);  // (s, E - E_0 = integral of v alpha dt, alpha)
      const int steps = 20000;
      const double h = ds / v / steps;
      for (int i = 0; i < steps; ++i) {
        auto f = [&](const Eigen::Vector3d& z) {
          return Eigen::Vector3d(v, v * z(2), (a - z(2)) / tau);
        };
        const Eigen::Vector3d k1 = f(y), k2 = f(y + h / 2 * k1), k3 = f(y + h / 2 * k2),
                              k4 = f(y + h * k3);
        y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      const double de = double(st.energy_alpha) * alpha0 + double(st.energy_accel) * a;
      const double alpha1 = double(st.alpha_alpha) * alpha0 + double(st.alpha_accel) * a;
      const double tol = pathmpc_test::tol<S>(1e-9, 2e-5);
      CHECK(std::abs(de - y(1)) <= tol * (1 + std::abs(y(1))));
      CHECK(std::abs(alpha1 - y(2)) <= tol * 6);
    }
}

TEST_CASE("accel lag: the stage against a fine RK4 of the time-domain model, the speed changing",
          "[accel_lag][discretise]") {
  // The stage takes the lag's rate at its start's speed; the true vehicle's speed changes over
  // the stage by dv, which changes the lag's rate per metre by about dv / v: the stage's error is
  // bounded by that share of its change.
  for (const double v0 : {20.0, 5.0, 1.0})
    for (const double alpha0 : {0.0, -4.0, 1.0}) {
      const double tau = 0.3, a = -4.0, ds = 0.05 * v0;
      CAPTURE(v0, alpha0);
      // RK4 in time, the last step cut where s reaches ds.
      Eigen::Vector3d y(0.0, v0, alpha0);
      const double h = 1e-5;
      while (true) {
        const Eigen::Vector3d next = lag_rk4(y, a, tau, h);
        if (next(0) >= ds) {
          double lo = 0, hi = h;  // bisection on the step length
          for (int i = 0; i < 60; ++i) {
            const double mid = 0.5 * (lo + hi);
            (lag_rk4(y, a, tau, mid)(0) < ds ? lo : hi) = mid;
          }
          y = lag_rk4(y, a, tau, 0.5 * (lo + hi));
          break;
        }
        y = next;
      }
      const AccelLagStage<double> st = accel_lag_stage(ds, tau * v0);
      const double e1 = 0.5 * v0 * v0 + st.energy_alpha * alpha0 + st.energy_accel * a;
      const double alpha1 = st.alpha_alpha * alpha0 + st.alpha_accel * a;
      const double dv = std::abs(y(1) - v0), dalpha = std::abs(y(2) - alpha0);
      CHECK(std::abs(alpha1 - y(2)) <= dalpha * dv / v0 + 1e-9);
      CHECK(std::abs(e1 - 0.5 * y(1) * y(1)) <= ds * dalpha * dv / v0 + 1e-9);
      if (alpha0 == a) {  // settled: alpha stays a, E changes by ds a exactly
        CHECK(std::abs(alpha1 - a) <= 1e-12);
        CHECK(std::abs(e1 - 0.5 * y(1) * y(1)) <= 1e-9);
      }
    }
}

TEMPLATE_TEST_CASE("accel lag: append_energy_state places E and alpha after the lateral states",
                   "[accel_lag][discretise]", float, double) {
  using S = TestType;
  const SpatialBicycle<S> model(S(0.32), S(0.05));
  VectorX<S> kappa(3);
  kappa << S(0), S(0.4), S(-0.3);
  const S ds = S(0.04);
  const std::vector<S> lag_length{S(0.02), S(0.3), S(5)};
  for (const Discretisation method : {Discretisation::euler, Discretisation::exact}) {
    LinearModelSequence<S> lateral(3, 3, 1), full(3, 5, 2);
    linearise_fixed(model, kappa, ds, S(0.8), method, lateral);
    append_energy_state(
        lateral, ds, [&](Index k) { return lag_length[std::size_t(k)]; }, full);
    for (std::size_t k = 0; k < 3; ++k) {
      CHECK(full.A[k].topLeftCorner(3, 3) == lateral.A[k]);
      CHECK(full.A[k].block(0, 3, 3, 2).isZero());
      CHECK(full.A[k].block(3, 0, 2, 3).isZero());
      CHECK(full.B[k].col(0).head(3) == lateral.B[k]);
      CHECK(full.B[k].col(0).tail(2).isZero());
      CHECK(full.B[k].col(1).head(3).isZero());
      CHECK(full.c[k].head(3) == lateral.c[k]);
      CHECK(full.c[k].tail(2).isZero());
      const AccelLagStage<S> st = accel_lag_stage(ds, lag_length[k]);
      CHECK(full.A[k](3, 3) == S(1));
      CHECK(full.A[k](3, 4) == st.energy_alpha);
      CHECK(full.A[k](4, 3) == S(0));
      CHECK(full.A[k](4, 4) == st.alpha_alpha);
      CHECK(full.B[k](3, 1) == st.energy_accel);
      CHECK(full.B[k](4, 1) == st.alpha_accel);
    }
  }
}

TEMPLATE_TEST_CASE("accel lag: the estimate follows the lag's closed form under a held command",
                   "[accel_lag][estimator]", float, double) {
  using S = TestType;
  VehicleParameters<S> v;
  v.accel_time_constant = S(0.3);
  const S ts = S(0.05);
  AccelerationEstimator<S> est(v, ts, S(0.02));
  const double alpha0 = 1.5, a = -4.0;
  est.reset(S(alpha0));
  for (int k = 1; k <= 60; ++k) {
    est.acting(S(a));
    est.update(S(1));  // moving
    const double expected = a + (alpha0 - a) * std::exp(-k * 0.05 / 0.3);
    CHECK(std::abs(double(est.accel()) - expected) <= pathmpc_test::tol<S>(1e-12, 2e-5) * 6);
  }
  // At rest a braking estimate is 0 (the plant does not decelerate at standstill).
  est.acting(S(-4));
  est.update(S(0));
  CHECK(est.accel() == S(0));
  // Without the lag the estimate is the command.
  VehicleParameters<S> none;
  AccelerationEstimator<S> at_once(none, ts, S(0.02));
  at_once.acting(S(1.25));
  at_once.update(S(1));
  CHECK(at_once.accel() == S(1.25));
}

TEST_CASE("accel lag: the braking distance against a brute-force integration of the lag",
          "[accel_lag][longitudinal]") {
  VehicleParameters<double> v;
  v.accel_time_constant = 0.3;
  v.max_decel = 4.0;
  ControllerSettings<double> cs = accel_lag_settings(3.0);
  const LongitudinalPlanner<double> planner(v, cs);
  for (const auto& [v0, alpha0] : std::vector<std::pair<double, double>>{{1.0, 0.0},
                                                                         {3.0, 0.0},
                                                                         {0.3, -2.0},
                                                                         {2.0, 1.5},
                                                                         {20.0, 0.0},
                                                                         {0.05, 0.0},
                                                                         {1.0, -4.0}}) {
    CAPTURE(v0, alpha0);
    // RK4 in time under the command -max_decel until the speed crosses 0, the last step cut there.
    Eigen::Vector3d y(0.0, v0, alpha0);
    const double h = 1e-5;
    while (true) {
      const Eigen::Vector3d next = lag_rk4(y, -4.0, 0.3, h);
      if (next(1) <= 0) {
        double lo = 0, hi = h;
        for (int i = 0; i < 60; ++i) {
          const double mid = 0.5 * (lo + hi);
          (lag_rk4(y, -4.0, 0.3, mid)(1) > 0 ? lo : hi) = mid;
        }
        y = lag_rk4(y, -4.0, 0.3, 0.5 * (lo + hi));
        break;
      }
      y = next;
    }
    CHECK(std::abs(planner.braking_distance(v0, alpha0) - y(0)) <= 1e-7 * (1 + y(0)));
  }
  // From alpha = 0, about v tau - a tau^2 / 2 more than without it (docs/formulation.md §17,
  // "Safe stop"), the limit for t* >> tau of the exact distance, which the brute force above
  // checks; at 3 m/s t* = 3.5 tau, and the neglected term c tau e^{-t*/tau} (c = a tau) is 11 mm.
  const double extra = planner.braking_distance(3.0, 0.0) - 9.0 / 8.0;
  const double neglected = 1.2 * 0.3 * std::exp(-(3.0 + 1.2) / 4.0 / 0.3);
  CHECK(extra >= 3.0 * 0.3 - 4.0 * 0.09 / 2);
  CHECK(extra <= 3.0 * 0.3 - 4.0 * 0.09 / 2 + 1.1 * neglected);
  VehicleParameters<double> none = v;
  none.accel_time_constant = 0;
  CHECK(LongitudinalPlanner<double>(none, cs).braking_distance(3.0, 0.0) == 9.0 / 8.0);
}

TEST_CASE("accel lag: the speed while braking against a brute-force integration of the lag",
          "[accel_lag][longitudinal]") {
  VehicleParameters<double> v;
  v.accel_time_constant = 0.3;
  v.max_decel = 4.0;
  const LongitudinalPlanner<double> planner(v, accel_lag_settings(3.0));
  for (const auto& [v0, alpha0] : std::vector<std::pair<double, double>>{
           {1.0, 0.0}, {3.0, 0.0}, {2.0, 1.5}, {0.3, -2.0}, {20.0, 0.0}}) {
    CAPTURE(v0, alpha0);
    const double total = planner.braking_distance(v0, alpha0);
    // RK4 in time under the command -max_decel; the speed where the distance crosses each mark,
    // linear within the 1e-5 s step.
    std::vector<double> marks;
    for (const double f : {0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99}) marks.push_back(f * total);
    Eigen::Vector3d y(0.0, v0, alpha0);
    std::size_t next = 0;
    while (next < marks.size() && y(1) > 0) {
      const Eigen::Vector3d after = lag_rk4(y, -4.0, 0.3, 1e-5);
      while (next < marks.size() && after(0) >= marks[next]) {
        const double w = after(0) > y(0) ? (marks[next] - y(0)) / (after(0) - y(0)) : 0.0;
        CAPTURE(marks[next]);
        CHECK(std::abs(planner.braking_speed(v0, alpha0, marks[next]) -
                       (y(1) + w * (after(1) - y(1)))) <= 1e-6 * (1 + v0));
        ++next;
      }
      y = after;
    }
    CHECK(next == marks.size());
    CHECK(planner.braking_speed(v0, alpha0, total * 1.01) == 0.0);  // stopped before it
  }
  VehicleParameters<double> none = v;
  none.accel_time_constant = 0;
  CHECK(LongitudinalPlanner<double>(none, accel_lag_settings(3.0)).braking_speed(3.0, 0.0, 0.5) ==
        std::sqrt(9.0 - 2 * 4.0 * 0.5));
}

TEST_CASE("accel lag: the step reports the actual acceleration the plant has",
          "[accel_lag][longitudinal]") {
  // From 0.5 m/s towards a 2 m/s cruise through a 0.3 s lag: the controller's estimate from its
  // own commands against the simulated actuator's state (sim::Plant, exact exponential).
  const ReferencePath<double> path = accel_lag_road(12);
  VehicleParameters<double> v;
  v.accel_time_constant = 0.3;
  MpcController<double> c(v, path, accel_lag_settings(2.0));
  sim::PlantSettings<double> ps;
  ps.vehicle = v;
  sim::Plant<double> plant(ps);
  plant.reset(Pose2<double>{0, 0, 0}, 0.0, 0.5);
  double largest = 0;
  for (int k = 0; k < 40; ++k) {
    const StepResult<double>& r = c.step(plant.measured_pose(), plant.speed());
    REQUIRE(usable(r.status));
    CHECK(std::abs(r.actual_acceleration - plant.acceleration()) <= 1e-9);
    largest = std::max(largest, r.actual_acceleration);
    plant.drive(r.steering, r.acceleration, c.settings().sample_time);
  }
  CHECK(largest > 0.5);  // it did accelerate: the check saw the lag at work
  VehicleParameters<double> none = v;
  none.accel_time_constant = 0;
  MpcController<double> without(none, path, accel_lag_settings(2.0));
  const double first = without.step(Pose2<double>{0, 0, 0}, 0.5).acceleration;
  CHECK(without.step(Pose2<double>{0.025, 0, 0}, 0.5).actual_acceleration == first);
}

TEST_CASE("accel lag: a wall nearer than the lag's braking distance is an emergency",
          "[accel_lag][emergency]") {
  // At 2 m/s braking at 4 m/s^2 takes 0.5 m at once, 0.92 m through a 0.3 s lag from 0. A wall
  // whose inflated start lies 0.7 m before the front leaves a stop without the lag, none with it.
  const ReferencePath<double> path = accel_lag_road(12);
  ControllerSettings<double> cs = accel_lag_settings(2.0);
  VehicleParameters<double> v;
  const double front = v.length - v.rear_overhang;
  const double face = front + cs.safety_margin + 0.7;
  const std::vector<Obstacle<double>> wall = {{face + 0.15, 0.0, 0.3, 2.4, 0.0}};
  for (const double tau : {0.0, 0.3}) {
    CAPTURE(tau);
    v.accel_time_constant = tau;
    MpcController<double> c(v, path, cs);
    c.set_obstacles(wall);
    const StepResult<double>& r = c.step(Pose2<double>{0, 0, 0}, 2.0);
    CHECK(usable(r.status));
    CHECK((r.status == ControllerStatus::emergency_braking) == (tau > 0));
    if (tau > 0) {
      // The predicted speed is the braking's through the lag: slower to fall than at once, and
      // 0 at the lag's braking distance (0.92 m) rather than at 0.5 m.
      const double ds = r.ds;
      for (Index k = 0; k < r.predicted_speed.size(); ++k) {
        const double at_once = std::sqrt(std::max(4.0 - 8.0 * (k + 1) * ds, 0.0));
        if ((k + 1) * ds < 0.9) CHECK(r.predicted_speed(k) > at_once);
        if ((k + 1) * ds > 0.95) CHECK(r.predicted_speed(k) == 0.0);
      }
    }
  }
}

TEST_CASE(
    "accel lag: declared, a stop before a wall lands at the safety margin; undeclared, it "
    "overshoots",
    "[accel_lag][closed_loop]") {
  const ReferencePath<double> path = accel_lag_road(12);
  const double tau = 0.3;
  for (const double cruise : {1.0, 2.0}) {
    const ControllerSettings<double> cs = accel_lag_settings(cruise);
    VehicleParameters<double> declared;
    declared.accel_time_constant = tau;
    const double front = declared.length - declared.rear_overhang;
    const double face = 5.0;  // the wall's near face, across the whole road
    const std::vector<Obstacle<double>> wall = {{face + 0.15, 0.0, 0.3, 2.4, 0.0}};
    double clearance[2];
    for (const bool declare : {true, false}) {
      VehicleParameters<double> model = declared;
      model.accel_time_constant = declare ? tau : 0.0;
      MpcController<double> c(model, path, cs);
      sim::PlantSettings<double> ps;
      ps.vehicle = declared;  // the plant lags in both runs
      sim::Plant<double> plant(ps);
      plant.reset(Pose2<double>{0, 0, 0}, 0.0, cruise);
      c.set_obstacles(wall);
      sim::SimulationSettings<double> ss;
      ss.distance = 9;
      ss.max_time = 20;
      ss.stop_time = 1.5;
      const sim::SimulationLog<double> log = sim::run_closed_loop(c, plant, path, ss);
      // The front's distance to the wall's face at the end, from the true pose (straight road
      // along x: the front is `front` ahead of the rear axle).
      const Pose2<double>& end = plant.true_pose();
      const double gap = face - (end.x + front * std::cos(end.yaw));
      clearance[declare ? 0 : 1] = gap;
      std::printf(
          "[accel_lag] cruise %.1f m/s, lag %s: final speed %.3f m/s, clearance %.4f m "
          "(margin %.2f m)\n",
          cruise, declare ? "declared" : "undeclared", plant.speed(), gap, cs.safety_margin);
      CHECK(plant.speed() <= cs.longitudinal.standstill_speed);
    }
    CHECK(std::abs(clearance[0] - cs.safety_margin) <= 0.02);
    // Undeclared, the braking starts a lag late: about v tau - a tau^2 / 2 further (0.12 m at
    // 1 m/s), which the controller notices only as the speed fails to fall.
    CHECK(clearance[1] < cs.safety_margin - 0.03);
    CHECK(clearance[1] < clearance[0] - 0.03);
  }
}

TEST_CASE("accel lag: the plant delays the acceleration command as it does the steering",
          "[accel_lag][sim][plant]") {
  sim::PlantSettings<double> ps;
  ps.delay_steps = 2;
  sim::Plant<double> plant(ps);
  plant.reset(Pose2<double>{0, 0, 0}, 0.0, 1.0);
  const double ts = 0.05;
  // Commands 1.0, 0.5, then -1.0 from the third sample on: the speed sees 0, 0, 1.0, 0.5, -1, ...
  const std::vector<double> commands{1.0, 0.5, -1.0, -1.0, -1.0};
  const std::vector<double> acting{0.0, 0.0, 1.0, 0.5, -1.0};
  double v = 1.0;
  for (std::size_t k = 0; k < commands.size(); ++k) {
    plant.drive(0.0, commands[k], ts);
    v += acting[k] * ts;
    CHECK(std::abs(plant.speed() - v) <= 1e-12);
    CHECK(plant.acceleration() == acting[k]);
  }
  // Two samples of step() (the speed held at 2 m/s) fill the queue with no command: the drive()
  // after them is not acted on by the -1.0 commands from before them.
  plant.step(0.0, 2.0, ts);
  plant.step(0.0, 2.0, ts);
  plant.drive(0.0, 0.5, ts);
  CHECK(plant.acceleration() == 0.0);
  CHECK(std::abs(plant.speed() - 2.0) <= 1e-12);
  plant.drive(0.0, 0.5, ts);
  plant.drive(0.0, 0.5, ts);
  CHECK(plant.acceleration() == 0.5);  // the first drive()'s command, two samples on
}

TEST_CASE("accel lag: the controller predicts the start's speed through the queued accelerations",
          "[accel_lag][controller]") {
  // Straight ahead, on the path: the plan's start lies where the queued commands take the vehicle,
  // s_0 = s + sum over the queue of (v_j Ts + a_j Ts^2 / 2) with v_j + 1 = v_j + a_j Ts (without
  // the lag), and through the lag's closed form with it (v_j+1 = v_j + integral of alpha).
  const ReferencePath<double> path = accel_lag_road(30);
  for (const double tau : {0.0, 0.3}) {
    CAPTURE(tau);
    ControllerSettings<double> cs = accel_lag_settings(2.0);
    cs.delay_steps = 3;
    VehicleParameters<double> v;
    v.accel_time_constant = tau;
    MpcController<double> c(v, path, cs);
    const double ts = cs.sample_time, v0 = 1.0;
    std::vector<double> queue(3, 0.0);  // reset(): the queue holds 0
    double alpha = 0;                   // the actual acceleration at the measurement
    double acting = 0;                  // the command that acted over the last sample
    for (int k = 0; k < 6; ++k) {
      // The estimate at this measurement: the last one through the lag by the command that acted.
      if (k > 0) alpha = tau > 0 ? acting + (alpha - acting) * std::exp(-ts / tau) : acting;
      const StepResult<double>& r = c.step(Pose2<double>{0, 0, 0}, v0);
      REQUIRE(usable(r.status));
      double s = 0, speed = v0, a = tau > 0 ? alpha : 0.0;
      for (const double cmd : queue) {
        double dv = cmd * ts;
        if (tau > 0) dv = cmd * ts + (a - cmd) * tau * (1 - std::exp(-ts / tau));
        const double next = speed + dv;
        s += 0.5 * (speed + next) * ts;  // the pose moves at the sample's mean speed
        speed = next;
        a = tau > 0 ? cmd + (a - cmd) * std::exp(-ts / tau) : cmd;
      }
      // The measured s of the pose (0, 0) on a path starting at x = -1 is 1.
      CHECK(std::abs(r.predicted_start.s - (1.0 + s)) <= 1e-9);
      acting = queue.front();
      queue.erase(queue.begin());
      queue.push_back(r.acceleration);
    }
  }
}
