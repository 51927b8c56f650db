// Tests of the steering actuator in the prediction (docs/formulation.md §9, "Steering actuator"):
// the lagged wheel angle as a state of the spatial model, its discretisation, and the
// controller's estimate of it, against closed forms, fine RK4 integrations in s and in t, finite
// differences and the simulated plant.
#include "controller_fixture.hpp"
#include "test_helpers.hpp"

#include <pathmpc/discretise.hpp>
#include <pathmpc/sim/plant.hpp>
#include <pathmpc/spatial_model.hpp>

using namespace pathmpc;
using Catch::Matchers::Contains;

namespace {

using V3 = Eigen::Vector3d;
using M3 = Eigen::Matrix3d;

// One stage of the lagged model as fixed-size matrices.
struct LaggedStage {
  M3 A;
  V3 B, c;
};

LaggedStage lagged_stage(const SpatialBicycle<double>& model, const V3& xb, double ub, double kappa,
                         double ds, double v, Discretisation method) {
  ModelMatrix<double> a;
  ModelInputMatrix<double> b;
  ModelVector<double> c;
  discretise_stage(model, ModelVector<double>(xb),
                   InputVector<double>(InputVector<double>::Constant(1, ub)), kappa, ds, v, method,
                   a, b, c);
  REQUIRE(a.rows() == 3);
  return {a, b, c};
}

// The nonlinear spatial model with the lag, x' = f(x, u) over ds by n RK4 steps in s.
V3 rk4_in_s(const SpatialBicycle<double>& model, V3 x, double u, double kappa, double v, double ds,
            int n = 4000) {
  const InputVector<double> uu = InputVector<double>::Constant(1, u);
  auto f = [&](const V3& y) -> V3 { return model.model(ModelVector<double>(y), uu, kappa, v); };
  const double h = ds / n;
  for (int i = 0; i < n; ++i) {
    const V3 k1 = f(x), k2 = f(x + h / 2 * k1), k3 = f(x + h / 2 * k2), k4 = f(x + h * k3);
    x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return x;
}

}  // namespace

TEST_CASE("steer_actuator_step: the first-order lag's exponential, within the rate limit",
          "[actuator]") {
  const double tau = 0.08, h = 0.005;
  // Not rate-limited: the exact solution of d delta/dt = (u - delta) / tau over h.
  CHECK(steer_actuator_step(0.1, 0.2, tau, 100.0, h) ==
        Approx(0.2 + (0.1 - 0.2) * std::exp(-h / tau)).epsilon(1e-15));
  // Rate-limited: at most max_rate h, towards the command.
  CHECK(steer_actuator_step(0.0, 0.4, tau, 1.0, h) == Approx(1.0 * h).epsilon(1e-15));
  CHECK(steer_actuator_step(0.0, -0.4, tau, 1.0, h) == Approx(-1.0 * h).epsilon(1e-15));
  // tau = 0: the ideal servo jumps to the command within the rate limit.
  CHECK(steer_actuator_step(0.1, 0.102, 0.0, 1.0, h) == 0.102);
  CHECK(steer_actuator_step(0.1, 0.3, 0.0, 1.0, h) == Approx(0.1 + h).epsilon(1e-15));
}

TEST_CASE("the lagged model's Jacobians match central finite differences", "[actuator][model]") {
  auto g = pathmpc_test::rng(41);
  const SpatialBicycle<double> model(0.32, 0.07);
  REQUIRE(model.num_states() == 3);
  for (int trial = 0; trial < 100; ++trial) {
    const V3 x(pathmpc_test::uniform(g, -0.3, 0.3), pathmpc_test::uniform(g, -0.6, 0.6),
               pathmpc_test::uniform(g, -0.4, 0.4));
    const double u = pathmpc_test::uniform(g, -0.5, 0.5);
    const double kappa = pathmpc_test::uniform(g, -1, 1), v = pathmpc_test::uniform(g, 0.2, 3);
    ModelMatrix<double> jx;
    ModelInputMatrix<double> ju;
    const InputVector<double> uu = InputVector<double>::Constant(1, u);
    model.model(ModelVector<double>(x), uu, kappa, v, &jx, &ju);
    const double h = 1e-6;
    for (int j = 0; j < 3; ++j) {
      V3 xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      const V3 fd = (V3(model.model(ModelVector<double>(xp), uu, kappa, v)) -
                     V3(model.model(ModelVector<double>(xm), uu, kappa, v))) /
                    (2 * h);
      for (int i = 0; i < 3; ++i) CHECK(jx(i, j) == Approx(fd(i)).margin(1e-6));
    }
    const V3 fdu = (V3(model.model(ModelVector<double>(x), InputVector<double>::Constant(1, u + h),
                                   kappa, v)) -
                    V3(model.model(ModelVector<double>(x), InputVector<double>::Constant(1, u - h),
                                   kappa, v))) /
                   (2 * h);
    for (int i = 0; i < 3; ++i) CHECK(ju(i, 0) == Approx(fdu(i)).margin(1e-6));
    // Asked for alone, the input Jacobian is the same.
    ModelInputMatrix<double> ju_alone;
    model.model(ModelVector<double>(x), uu, kappa, v, nullptr, &ju_alone);
    CHECK(ju_alone == ju);
    // Without the lag: the two-state model's input Jacobian, asked for alone too.
    const SpatialBicycle<double> plain(0.32);
    Vector2<double> ju2;
    plain.derivative(x.head<2>(), u, kappa, nullptr, &ju2);
    ModelInputMatrix<double> ju_plain;
    plain.model(ModelVector<double>(x.head<2>()), uu, kappa, v, nullptr, &ju_plain);
    CHECK((ju_plain - ju2).norm() == 0.0);
    // The vehicle's rows are the two-state model's with the wheel angle as its input.
    const Vector2<double> f2 = model.derivative(x.head<2>(), x(2), kappa);
    const V3 f = model.model(ModelVector<double>(x), uu, kappa, v);
    CHECK((f.head<2>() - f2).norm() <= 1e-15);
  }
}

TEST_CASE("the lagged spatial model is the time-domain lag seen per metre of path",
          "[actuator][model]") {
  // Independent: integrate (s, e_y, e_psi, delta) in time, d delta/dt = (u - delta) / tau, until
  // s has advanced by ds, and compare with the spatial model integrated over ds.
  const SpatialBicycle<double> model(0.32, 0.06);
  const double kappa = 0.4, v = 0.8, u = 0.25, ds = 0.2;
  const V3 x0(0.1, -0.2, -0.05);
  const V3 spatial = rk4_in_s(model, x0, u, kappa, v, ds);
  using V4 = Eigen::Vector4d;
  auto f = [&](const V4& q) {
    const Eigen::Vector3d d = model.time_derivative(q.head<3>(), q(3), v, kappa);
    return V4(d(0), d(1), d(2), (u - q(3)) / 0.06);
  };
  V4 q(0, x0(0), x0(1), x0(2));
  const double h = 1e-5;
  V4 prev = q;
  while (q(0) < ds) {
    prev = q;
    const V4 k1 = f(q), k2 = f(q + h / 2 * k1), k3 = f(q + h / 2 * k2), k4 = f(q + h * k3);
    q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  const double a = (ds - prev(0)) / (q(0) - prev(0));  // linear interpolation to s = ds
  const V4 at = prev + a * (q - prev);
  CHECK((at.tail<3>() - spatial).norm() <= 1e-8);
}

TEST_CASE("the discretised lag is the exact first-order response on a straight path",
          "[actuator][discretise]") {
  for (const double tau : {0.03, 0.1, 0.3})
    for (const double v : {0.3, 1.0, 8.0})
      for (const auto method : {Discretisation::euler, Discretisation::exact}) {
        const SpatialBicycle<double> model(0.32, tau);
        const double ts = 0.05, ds = v * ts;
        LinearModelSequence<double> seq(1, 3, 1);
        linearise_fixed(model, VectorX<double>::Zero(1).eval(), ds, v, method, seq);
        const double delta0 = 0.12, u = -0.2;
        const V3 x(0.05, 0.02, delta0);
        const V3 next = seq.A[0] * x + seq.B[0] * u + seq.c[0];
        // Closed form: delta(t) = u + (delta0 - u) exp(-t / tau), one sample time per stage.
        INFO("tau " << tau << ", v " << v << ", " << to_string(method));
        CHECK(next(2) == Approx(u + (delta0 - u) * std::exp(-ts / tau)).epsilon(1e-12));
        // The wheel, not the command, turns the vehicle: e_psi moves with delta.
        CHECK(std::abs(seq.A[0](1, 2)) > 0.0);
        if (method == Discretisation::euler) CHECK(seq.B[0](1, 0) == 0.0);
      }
}

TEST_CASE(
    "the augmented ZOH of the lagged model is exact for its affine ODE and close to the "
    "nonlinear model",
    "[actuator][discretise]") {
  auto g = pathmpc_test::rng(42);
  const SpatialBicycle<double> model(0.32, 0.05);
  for (int trial = 0; trial < 30; ++trial) {
    const double kappa = pathmpc_test::uniform(g, -1, 1), v = pathmpc_test::uniform(g, 0.3, 2);
    const V3 xb(pathmpc_test::uniform(g, -0.2, 0.2), pathmpc_test::uniform(g, -0.3, 0.3),
                pathmpc_test::uniform(g, -0.3, 0.3));
    const double ub = pathmpc_test::uniform(g, -0.3, 0.3), ds = v * 0.05;
    const LaggedStage st = lagged_stage(model, xb, ub, kappa, ds, v, Discretisation::exact);
    // (a) Exact for the affine model x' = Jx x + Ju u + w: a fine RK4 of it.
    ModelMatrix<double> jxd;
    ModelInputMatrix<double> jud;
    const InputVector<double> ubv = InputVector<double>::Constant(1, ub);
    const V3 f = model.model(ModelVector<double>(xb), ubv, kappa, v, &jxd, &jud);
    const M3 jx = jxd;
    const V3 ju = jud;
    const V3 w = f - jx * xb - ju * ub;
    const V3 x0 = xb + V3(0.01, -0.02, 0.03);
    const double u = ub + 0.02;
    V3 x = x0;
    const int n = 4000;
    const double h = ds / n;
    auto fl = [&](const V3& y) { return V3(jx * y + ju * u + w); };
    for (int i = 0; i < n; ++i) {
      const V3 k1 = fl(x), k2 = fl(x + h / 2 * k1), k3 = fl(x + h / 2 * k2), k4 = fl(x + h * k3);
      x += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    CHECK((st.A * x0 + st.B * u + st.c - x).norm() <= 1e-12);
    // (b) Against the nonlinear model from the linearisation point: the error of the linear
    // prediction comes from the curvature of f over the stage, O(ds^2).
    double prev = 0;
    for (int level = 0; level < 3; ++level) {
      const double d = ds / double(1 << level);
      const LaggedStage s = lagged_stage(model, xb, ub, kappa, d, v, Discretisation::exact);
      const double err = (s.A * xb + s.B * ub + s.c - rk4_in_s(model, xb, ub, kappa, v, d)).norm();
      // At least second order (the stiff lag, ds g = 1 here, converges faster before the
      // asymptotic regime).
      if (level > 0 && prev > 1e-11) CHECK(err / prev <= 0.31);
      prev = err;
    }
  }
}

TEST_CASE(
    "with the lag, Euler's vehicle rows are forward Euler and the fixed point is an "
    "equilibrium",
    "[actuator][discretise]") {
  const SpatialBicycle<double> lagged(0.32, 0.08), plain(0.32);
  const double ds = 0.04, v = 0.8;
  VectorX<double> kappa(3);
  kappa << 0.0, 0.5, -1.2;
  LinearModelSequence<double> with(3, 3, 1), without(3);
  linearise_fixed(lagged, kappa, ds, v, Discretisation::euler, with);
  linearise_fixed(plain, kappa, ds, v, Discretisation::euler, without);
  for (std::size_t i = 0; i < 3; ++i) {
    // The two-state model's B is the lagged model's column of the wheel angle.
    CHECK((with.A[i].topLeftCorner(2, 2) - without.A[i]).norm() == 0.0);
    CHECK((with.A[i].block(0, 2, 2, 1) - without.B[i]).norm() == 0.0);
    // At x = (0, 0, atan(l kappa)) with u = atan(l kappa) nothing moves.
    const double d = std::atan(0.32 * kappa(Index(i)));
    const V3 x(0, 0, d);
    const V3 next = with.A[i] * x + with.B[i] * d + with.c[i];
    CHECK((next - x).norm() <= 1e-15);
  }
}

TEST_CASE("SpatialBicycle validates the steering time constant", "[actuator][model]") {
  CHECK_THROWS_WITH(SpatialBicycle<double>(0.32, -0.1), Contains("steer_time_constant"));
  CHECK_THROWS_WITH(SpatialBicycle<double>(0.32, std::nan("")), Contains("steer_time_constant"));
  VehicleParameters<double> v;
  v.steer_time_constant = -1;
  CHECK_THROWS_WITH(v.validate(), Contains("VehicleParameters.steer_time_constant"));
  CHECK(SpatialBicycle<double>(0.32).num_states() == 2);
  CHECK(SpatialBicycle<double>(0.32, 0.01).num_states() == 3);
}

TEST_CASE("the controller's wheel estimate is the plant's wheel angle, through the dead time",
          "[actuator][controller]") {
  // Independent: the simulated plant integrates its own actuator (sim/plant.hpp); the controller
  // sees only its commands. With the same lag, rate limit and delay both must agree.
  for (const int delay : {0, 2}) {
    INFO("delay " << delay);
    VehicleParameters<double> v;
    v.steer_time_constant = 0.08;
    ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
    s.delay_steps = delay;
    MpcController<double> c(v, pathmpc_test::thesis_path<double>(), s);
    c.set_obstacles(pathmpc_test::thesis_obstacles<double>());
    sim::PlantSettings<double> ps;
    ps.vehicle = v;
    ps.delay_steps = delay;
    sim::Plant<double> plant(ps);
    plant.reset(Pose2<double>{0, 0.3, 0}, 0.0);
    double largest = 0;
    for (int i = 0; i < 200; ++i) {
      // A new path (the same one) keeps the vehicle's state; an unusable measured angle is
      // rejected, and the step reports (and keeps) the estimate.
      if (i == 10) c.set_path(pathmpc_test::thesis_path<double>());
      const bool bad_measurement = i == 20;
      const StepResult<double>& r = bad_measurement
                                        ? c.step(plant.measured_pose(), 0.5, std::nan(""))
                                        : c.step(plant.measured_pose(), 0.5);
      CHECK(usable(r.status) == !bad_measurement);
      CHECK(r.wheel_angle == Approx(plant.steering()).margin(1e-12));
      largest = std::max(largest, std::abs(plant.steering()));
      plant.step(r.steering, 0.5, s.sample_time);
    }
    CHECK(largest > 0.1);  // the wheels did turn
  }
}

TEST_CASE("a measured wheel angle starts the prediction; without a lag it is only reported",
          "[actuator][controller]") {
  const double tau = 0.08, ts = 0.05;
  VehicleParameters<double> v;
  v.steer_time_constant = tau;
  const ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
  MpcController<double> c(v, pathmpc_test::thesis_path<double>(), s);
  const Pose2<double> pose{0, 0.2, 0};
  for (const double measured : {-0.3, 0.0, 0.25}) {
    c.reset(0.1);
    const StepResult<double>& r = c.step(pose, 0.5, measured);
    REQUIRE(usable(r.status));
    CHECK(r.wheel_angle == measured);
    // Stage 0 of the fixed linearisation on a straight path: the lag's exact response from the
    // measured angle towards the first command over one sample time.
    CHECK(r.predicted_wheel_angle(0) ==
          Approx(r.steering + (measured - r.steering) * std::exp(-ts / tau)).margin(1e-9));
  }
  // Clamped to the steering limit; a non-finite angle is rejected.
  c.reset();
  CHECK(c.step(pose, 0.5, 2.0).wheel_angle == v.max_steer);
  CHECK(c.step(pose, 0.5, std::nan("")).status == ControllerStatus::invalid_input);

  // tau = 0: the model has no actuator state; the angle changes nothing but the report.
  MpcController<double> a(VehicleParameters<double>{}, pathmpc_test::thesis_path<double>(), s);
  MpcController<double> b(VehicleParameters<double>{}, pathmpc_test::thesis_path<double>(), s);
  for (int i = 0; i < 5; ++i) {
    const Pose2<double> p{0.025 * i, 0.2 - 0.01 * i, 0};
    const double ua = a.step(p, 0.5).steering;
    const StepResult<double>& rb = b.step(p, 0.5, 0.3);
    CHECK(rb.steering == ua);
    CHECK(rb.wheel_angle == 0.3);
  }
}

TEST_CASE("with the lag the command increments are bounded by the actuator's rate",
          "[actuator][controller]") {
  const double tau = 0.05, rate = 0.5, ts = 0.05;  // rate Ts = 0.025 rad, below du_max = pi/60
  VehicleParameters<double> v;
  v.steer_time_constant = tau;
  v.max_steer_rate = rate;
  ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
  MpcController<double> c(v, pathmpc_test::thesis_path<double>(), s);
  const double step_limit = rate * ts, q = std::exp(-ts / tau);
  double largest = 0;
  double prev = 0;
  for (int i = 0; i < 10; ++i) {
    const StepResult<double>& r = c.step(Pose2<double>{0.025 * i, 0.4, 0}, 0.5);
    REQUIRE(usable(r.status));
    largest = std::max(largest, std::abs(r.steering_increment));
    // The lag's linear response filters increments of at most rate Ts: |u - delta| never leaves
    // max(|u_prev - delta_0| + rate Ts, rate Ts / (1 - q)) after a command, so the predicted
    // wheel moves by at most (1 - q) times that per stage (docs/formulation.md §9).
    const double e0 = std::abs(prev - r.wheel_angle) + step_limit;
    const double bound = std::max((1 - q) * e0, step_limit) + 1e-12;
    double wheel = r.wheel_angle;
    for (Index k = 0; k < s.horizon; ++k) {
      CHECK(std::abs(r.predicted_wheel_angle(k) - wheel) <= bound);
      wheel = r.predicted_wheel_angle(k);
    }
    prev = r.steering;
  }
  CHECK(largest == Approx(step_limit).epsilon(1e-12));  // the converted limit binds

  // The fallbacks keep it too: a QP starved of iterations fails on most steps here.
  ControllerSettings<double> starved = s;
  starved.qp.max_iterations = 1;
  MpcController<double> f(v, pathmpc_test::thesis_path<double>(), starved);
  int fallbacks = 0;
  for (int i = 0; i < 30; ++i) {
    const StepResult<double>& r = f.step(Pose2<double>{0.025 * i, 0.4 - 0.01 * i, 0.1}, 0.5);
    fallbacks += usable(r.status) ? 0 : 1;
    CHECK(std::abs(r.steering_increment) <= step_limit * (1 + 1e-12));
  }
  CHECK(fallbacks > 0);
}

TEST_CASE("float and double agree with the lag modelled", "[actuator][controller][float]") {
  // The same closed loop in both scalars (the plant lags as the model says): the float
  // controller's commands stay within 1e-3 rad of the double one's.
  auto run = [](auto scalar) {
    using S = decltype(scalar);
    VehicleParameters<S> v;
    v.steer_time_constant = S(0.08);
    ControllerSettings<S> s = pathmpc_test::thesis_settings<S>();
    s.delay_steps = 1;
    MpcController<S> c(v, pathmpc_test::thesis_path<S>(), s);
    c.set_obstacles(pathmpc_test::thesis_obstacles<S>());
    sim::PlantSettings<S> ps;
    ps.vehicle = v;
    ps.delay_steps = 1;
    sim::Plant<S> plant(ps);
    plant.reset(Pose2<S>{S(0), S(0.2), S(0)}, S(0));
    std::vector<double> commands;
    for (int i = 0; i < 150; ++i) {
      const StepResult<S>& r = c.step(plant.measured_pose(), S(0.5));
      REQUIRE(usable(r.status));
      commands.push_back(double(r.steering));
      plant.step(r.steering, S(0.5), s.sample_time);
    }
    return commands;
  };
  const std::vector<double> d = run(0.0), f = run(0.0f);
  double largest = 0;
  for (std::size_t i = 0; i < d.size(); ++i) largest = std::max(largest, std::abs(d[i] - f[i]));
  CHECK(largest <= 1e-3);
}

// A steering lag far below the sample time (tau = 1e-30 s, 1e-300 s, the
// denormals, all accepted by VehicleParameters::validate()) made the exact discretisation's
// exponential overflow (and 1/tau itself overflows below ~1e-308): every step was
// invalid_input. Every tau > 0 now gives finite stages that tend to the model without lag.
TEST_CASE("a tiny steering lag discretises to finite stages that tend to the lag-free model",
          "[actuator][discretise]") {
  const double v = 0.5, ds = v * 0.05, l = 0.32;
  const SpatialBicycle<double> plain(l);
  // tau = 1e-9 s (g ds = 5e7) is a stiff lag the exponential still handles; the tiny ones differ
  // from it by about ds |d e_psi' / d delta| / (g ds) < 1e-8.
  const SpatialBicycle<double> reference_lag(l, 1e-9);
  auto g = pathmpc_test::rng(27);
  for (const double tau : {1e-12, 1e-30, 1e-300, 1e-310, std::numeric_limits<double>::denorm_min()})
    for (const auto method : {Discretisation::euler, Discretisation::exact}) {
      INFO("tau " << tau << ", " << to_string(method));
      const SpatialBicycle<double> model(l, tau);
      // The fixed point (steady state of the curvature): against the model without lag.
      for (const double kappa : {0.0, 0.7, -1.5}) {
        LinearModelSequence<double> with(1, 3, 1), without(1);
        const VectorX<double> k = VectorX<double>::Constant(1, kappa);
        linearise_fixed(model, k, ds, v, method, with);
        linearise_fixed(plain, k, ds, v, method, without);
        REQUIRE(with.A[0].allFinite());
        REQUIRE(with.B[0].allFinite());
        REQUIRE(with.c[0].allFinite());
        // The wheel is at its command at the end of the stage, and the vehicle's rows are the
        // lag-free ones with the command in the wheel's place.
        CHECK(std::abs(with.A[0](2, 2)) <= 1e-12);
        CHECK(with.B[0](2, 0) == Approx(1.0).epsilon(1e-12));
        CHECK(std::abs(with.c[0](2)) <= 1e-12);
        CHECK((with.A[0].topLeftCorner(2, 2) - without.A[0]).norm() <= 1e-9);
        CHECK((with.c[0].head(2) - without.c[0]).norm() <= 1e-9);
        if (method == Discretisation::exact) {
          CHECK(with.A[0].block(0, 2, 2, 1).norm() <= 1e-9);  // the wheel's start is forgotten
          CHECK((with.B[0].topRows(2) - without.B[0]).norm() <= 1e-9);
        } else {
          CHECK((with.A[0].block(0, 2, 2, 1) - without.B[0]).norm() == 0.0);
        }
      }
      // Off the fixed point (a moving linearisation: command and wheel differ): finite and
      // within 1e-7 of the stiff but representable lag (the exponential's own rounding at
      // g ds = 5e7 is about 1e-8).
      for (int trial = 0; trial < 20; ++trial) {
        const double kappa = pathmpc_test::uniform(g, -1, 1);
        const V3 xb(pathmpc_test::uniform(g, -0.2, 0.2), pathmpc_test::uniform(g, -0.3, 0.3),
                    pathmpc_test::uniform(g, -0.3, 0.3));
        const double ub = pathmpc_test::uniform(g, -0.3, 0.3);
        const LaggedStage st = lagged_stage(model, xb, ub, kappa, ds, v, method);
        const LaggedStage ref = lagged_stage(reference_lag, xb, ub, kappa, ds, v, method);
        REQUIRE(st.A.allFinite());
        REQUIRE(st.B.allFinite());
        REQUIRE(st.c.allFinite());
        CHECK((st.A - ref.A).norm() <= 1e-7);
        CHECK((st.B - ref.B).norm() <= 1e-7);
        CHECK((st.c - ref.c).norm() <= 1e-7);
      }
    }
  // float: its own bound on the rate (1/tau overflows below ~3e-39).
  const SpatialBicycle<float> model_f(0.32f, 1e-30f), plain_f(0.32f);
  LinearModelSequence<float> with_f(1, 3, 1), without_f(1);
  const VectorX<float> k_f = VectorX<float>::Constant(1, 0.7f);
  linearise_fixed(model_f, k_f, 0.025f, 0.5f, Discretisation::exact, with_f);
  linearise_fixed(plain_f, k_f, 0.025f, 0.5f, Discretisation::exact, without_f);
  CHECK(with_f.A[0].allFinite());
  CHECK((with_f.A[0].topLeftCorner(2, 2) - without_f.A[0]).norm() <= 1e-5f);
  CHECK((with_f.B[0].topRows(2) - without_f.B[0]).norm() <= 1e-5f);
}

TEST_CASE(
    "the thesis scenario with a tiny steering lag and the exact discretisation never falls "
    "back",
    "[actuator][controller]") {
  for (const double tau : {1e-30, 1e-300, std::numeric_limits<double>::denorm_min()})
    for (const auto method : {Discretisation::exact, Discretisation::euler}) {
      INFO("tau " << tau << ", " << to_string(method));
      ControllerSettings<double> s = pathmpc_test::thesis_settings<double>();
      s.discretisation = method;
      s.linearisation =
          method == Discretisation::exact ? Linearisation::moving : Linearisation::fixed;
      VehicleParameters<double> vehicle;
      vehicle.steer_time_constant = tau;
      MpcController<double> c(vehicle, pathmpc_test::thesis_path<double>(), s);
      c.set_obstacles(pathmpc_test::thesis_obstacles<double>());
      sim::PlantSettings<double> ps;
      ps.vehicle = vehicle;
      sim::Plant<double> plant(ps);
      plant.reset(Pose2<double>{0, 0, 0});
      int unusable = 0;
      for (int k = 0; k < 400; ++k) {  // 10 m at 0.5 m/s: past all three obstacles
        const StepResult<double>& r = c.step(plant.measured_pose(), 0.5);
        if (!usable(r.status)) ++unusable;
        plant.step(r.steering, 0.5, s.sample_time);
      }
      CHECK(unusable == 0);
      CHECK(plant.true_pose().x > 9.0);
    }
}
