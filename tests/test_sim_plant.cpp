// Tests of sim/plant.hpp against closed forms: the kinematic bicycle's circle, the rate limit,
// the first-order lag's exponential, the delay line, and the noise's statistics.
#include <pathmpc/sim/plant.hpp>

#include "test_helpers.hpp"

#include <cmath>
#include <string>
#include <vector>

using pathmpc::Pose2;
using pathmpc::sim::Plant;
using pathmpc::sim::PlantSettings;

namespace {
using pathmpc_test::kPi;
}

TEMPLATE_TEST_CASE("plant without lag, delay or noise drives the exact circle", "[sim][plant]",
                   float, double) {
  using S = TestType;
  PlantSettings<S> ps;
  Plant<S> plant(ps);
  const S delta = S(0.3), v = S(0.5), dt = S(0.05);
  const S x0 = S(1), y0 = S(-2), yaw0 = S(0.7);
  plant.reset(Pose2<S>{x0, y0, yaw0}, delta);
  const double l = static_cast<double>(ps.vehicle.wheelbase);
  const double R = l / std::tan(static_cast<double>(delta));
  const double w = static_cast<double>(v) * std::tan(static_cast<double>(delta)) / l;
  for (int k = 1; k <= 200; ++k) {
    plant.step(delta, v, dt);
    const double t = k * static_cast<double>(dt);
    const double yaw = static_cast<double>(yaw0) + w * t;
    // Centre of the circle is R to the left of the start pose.
    const double cx = static_cast<double>(x0) - R * std::sin(static_cast<double>(yaw0));
    const double cy = static_cast<double>(y0) + R * std::cos(static_cast<double>(yaw0));
    const double x = cx + R * std::sin(yaw), y = cy - R * std::cos(yaw);
    const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-10;
    INFO("k = " << k);
    CHECK(static_cast<double>(plant.true_pose().x) == Approx(x).margin(tol));
    CHECK(static_cast<double>(plant.true_pose().y) == Approx(y).margin(tol));
    CHECK(std::remainder(static_cast<double>(plant.true_pose().yaw) - yaw, 2 * kPi) ==
          Approx(0.0).margin(tol));
    CHECK(static_cast<double>(plant.steering()) == Approx(static_cast<double>(delta)));
    CHECK(plant.measured_pose().x == plant.true_pose().x);  // no noise: measurement is exact
  }
  CHECK(static_cast<double>(plant.time()) == Approx(200 * 0.05));
  CHECK(static_cast<double>(plant.distance_travelled()) == Approx(200 * 0.05 * 0.5));
}

TEST_CASE("plant internal step: explicit and default (dt/10) agree on the circle", "[sim][plant]") {
  PlantSettings<double> coarse;
  coarse.internal_step = 0.05;  // one RK4 step per sample
  Plant<double> a(coarse), b;
  a.reset(Pose2<double>{}, 0.4);
  b.reset(Pose2<double>{}, 0.4);
  for (int k = 0; k < 100; ++k) {
    a.step(0.4, 1.0, 0.05);
    b.step(0.4, 1.0, 0.05);
  }
  CHECK(a.true_pose().x == Approx(b.true_pose().x).margin(1e-6));  // RK4 O(h^4): close
  CHECK(a.true_pose().x != b.true_pose().x);                       // but not the same steps
}

TEST_CASE("plant rate limit: the wheel angle changes by at most max_steer_rate * dt",
          "[sim][plant]") {
  PlantSettings<double> ps;
  ps.vehicle.max_steer_rate = kPi / 3;  // pi/60 per 0.05 s sample
  Plant<double> plant(ps);
  plant.reset(Pose2<double>{}, 0.0);
  const double dt = 0.05, step_max = ps.vehicle.max_steer_rate * dt;
  double prev = plant.steering();
  int limited = 0;
  for (int k = 0; k < 60; ++k) {
    const double cmd = (k / 20) % 2 == 0 ? 1.0 : -1.0;  // beyond max_steer: also saturates
    plant.step(cmd, 0.5, dt);
    const double change = plant.steering() - prev;
    CHECK(std::abs(change) <= step_max * (1 + 1e-12));
    if (std::abs(std::abs(change) - step_max) < 1e-12) ++limited;
    CHECK(std::abs(plant.steering()) <= ps.vehicle.max_steer * (1 + 1e-12));
    prev = plant.steering();
  }
  CHECK(limited >= 30);  // it ramps at the limit most of the time
  // After 20 samples at +1 it has reached the saturation 30 deg (10 samples of pi/60).
  Plant<double> p2(ps);
  p2.reset(Pose2<double>{}, 0.0);
  for (int k = 0; k < 20; ++k) p2.step(1.0, 0.5, dt);
  CHECK(p2.steering() == Approx(ps.vehicle.max_steer));
}

TEMPLATE_TEST_CASE("plant lag: first-order response with the set time constant", "[sim][plant]",
                   float, double) {
  using S = TestType;
  PlantSettings<S> ps;
  ps.vehicle.steer_time_constant = S(0.1);
  ps.vehicle.max_steer_rate = S(100);  // rate limit inactive
  Plant<S> plant(ps);
  const S start = S(-0.1), target = S(0.3);
  plant.reset(Pose2<S>{}, start);
  const double tol = std::is_same<S, float>::value ? 1e-6 : 1e-13;
  for (int k = 1; k <= 40; ++k) {
    plant.step(target, S(0.5), S(0.05));
    const double t = 0.05 * k;
    const double expected = 0.3 + (-0.1 - 0.3) * std::exp(-t / 0.1);
    CHECK(static_cast<double>(plant.steering()) == Approx(expected).margin(tol));
  }
  // At t = tau it has covered 1 - 1/e of the way (checked with a 0.1 s sample).
  Plant<S> p2(ps);
  p2.reset(Pose2<S>{}, S(0));
  p2.step(target, S(0.5), S(0.1));
  CHECK(static_cast<double>(p2.steering()) == Approx(0.3 * (1 - std::exp(-1.0))).margin(10 * tol));
}

TEST_CASE("plant lag with rate limit: the slew never exceeds the rate", "[sim][plant]") {
  PlantSettings<double> ps;
  ps.vehicle.steer_time_constant = 0.02;  // fast lag: the rate limit dominates early
  ps.vehicle.max_steer_rate = 1.0;
  Plant<double> plant(ps);
  plant.reset(Pose2<double>{}, 0.0);
  double prev = 0.0;
  for (int k = 0; k < 20; ++k) {
    plant.step(0.5, 0.5, 0.05);
    CHECK(plant.steering() - prev <= 1.0 * 0.05 + 1e-12);
    prev = plant.steering();
  }
  CHECK(prev == Approx(0.5).margin(1e-6));  // and still converges to the target
}

TEST_CASE("plant delay: a command acts exactly d samples after it is issued", "[sim][plant]") {
  for (const int d : {0, 1, 3}) {
    PlantSettings<double> ps;
    ps.delay_steps = d;
    ps.vehicle.max_steer_rate = 100.0;  // the ideal servo reaches every command in one sample
    Plant<double> plant(ps);
    const double initial = 0.05;
    plant.reset(Pose2<double>{}, initial);
    std::vector<double> cmds;
    for (int k = 0; k < 12; ++k) {
      const double cmd = 0.01 * (k + 1) * ((k % 2) ? -1 : 1);
      cmds.push_back(cmd);
      plant.step(cmd, 0.5, 0.05);
      const double expected = k < d ? initial : cmds[static_cast<std::size_t>(k - d)];
      INFO("d = " << d << ", k = " << k);
      CHECK(plant.steering() == Approx(expected));
      CHECK(plant.applied_command() == Approx(expected));
    }
    // reset() refills the buffer with the new initial steering.
    plant.reset(Pose2<double>{}, -0.02);
    plant.step(0.2, 0.5, 0.05);
    CHECK(plant.steering() == Approx(d == 0 ? 0.2 : -0.02));
  }
}

TEST_CASE("plant noise: seeded, reproducible, zero mean, the set standard deviation",
          "[sim][plant]") {
  PlantSettings<double> ps;
  ps.noise_lateral = 0.005;
  ps.noise_yaw = 0.5 * kPi / 180;
  ps.seed = 42;
  Plant<double> a(ps), b(ps);
  auto other = ps;
  other.seed = 43;
  Plant<double> c(other);
  const Pose2<double> start{1.0, 2.0, 2.5};
  a.reset(start, 0.1);
  b.reset(start, 0.1);
  c.reset(start, 0.1);
  const int n = 20000;
  double sum_lat = 0, sum_lat2 = 0, sum_yaw = 0, sum_yaw2 = 0, max_along = 0;
  bool all_same = true, differs = false;
  std::vector<double> first;
  for (int k = 0; k < n; ++k) {
    a.step(0.1, 0.5, 0.05);
    b.step(0.1, 0.5, 0.05);
    c.step(0.1, 0.5, 0.05);
    const auto& t = a.true_pose();
    const auto& m = a.measured_pose();
    all_same = all_same && m.x == b.measured_pose().x && m.y == b.measured_pose().y &&
               m.yaw == b.measured_pose().yaw;
    differs = differs || m.x != c.measured_pose().x;
    const double dx = m.x - t.x, dy = m.y - t.y;
    const double lat = -std::sin(t.yaw) * dx + std::cos(t.yaw) * dy;
    const double along = std::cos(t.yaw) * dx + std::sin(t.yaw) * dy;
    const double dyaw = std::remainder(m.yaw - t.yaw, 2 * kPi);
    max_along = std::max(max_along, std::abs(along));
    sum_lat += lat;
    sum_lat2 += lat * lat;
    sum_yaw += dyaw;
    sum_yaw2 += dyaw * dyaw;
    if (k < 5) first.push_back(m.x);
  }
  CHECK(all_same);
  CHECK(differs);
  CHECK(max_along < 1e-12);  // the position noise is purely lateral
  const double mean_lat = sum_lat / n, mean_yaw = sum_yaw / n;
  const double sd_lat = std::sqrt(sum_lat2 / n - mean_lat * mean_lat);
  const double sd_yaw = std::sqrt(sum_yaw2 / n - mean_yaw * mean_yaw);
  // Standard error of the mean is sd / sqrt(n) ~ 0.7 % of sd; of the sd ~ 0.5 %.
  CHECK(std::abs(mean_lat) < 4 * ps.noise_lateral / std::sqrt(n));
  CHECK(std::abs(mean_yaw) < 4 * ps.noise_yaw / std::sqrt(n));
  CHECK(sd_lat == Approx(ps.noise_lateral).epsilon(0.03));
  CHECK(sd_yaw == Approx(ps.noise_yaw).epsilon(0.03));
  // reset() reseeds: the same sequence again.
  a.reset(start, 0.1);
  for (int k = 0; k < 5; ++k) {
    a.step(0.1, 0.5, 0.05);
    CHECK(a.measured_pose().x == first[static_cast<std::size_t>(k)]);
  }
}

TEST_CASE("plant settings validation names the field and the value", "[sim][plant]") {
  auto message = [](const PlantSettings<double>& ps) {
    try {
      ps.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  PlantSettings<double> ps;
  CHECK(message(ps) == "no exception");
  ps.delay_steps = -2;
  CHECK_THAT(message(ps), Catch::Contains("PlantSettings.delay_steps") && Catch::Contains("-2"));
  ps = {};
  ps.internal_step = -0.01;
  CHECK_THAT(message(ps),
             Catch::Contains("PlantSettings.internal_step") && Catch::Contains("-0.01"));
  ps = {};
  ps.vehicle.steer_time_constant = std::nan("");
  CHECK_THAT(message(ps), Catch::Contains("VehicleParameters.steer_time_constant"));
  ps = {};
  ps.noise_lateral = -1;
  CHECK_THAT(message(ps), Catch::Contains("PlantSettings.noise_lateral"));
  ps = {};
  ps.noise_yaw = -0.5;
  CHECK_THAT(message(ps), Catch::Contains("PlantSettings.noise_yaw") && Catch::Contains("-0.5"));
  ps = {};
  ps.vehicle.wheelbase = 0;
  CHECK_THAT(message(ps), Catch::Contains("VehicleParameters.wheelbase"));
  ps.delay_steps = -1;
  CHECK_THROWS_AS(Plant<double>(ps), std::invalid_argument);
  Plant<double> plant;
  CHECK_THROWS_WITH(plant.step(0.0, 0.5, 0.0), Catch::Contains("dt"));
  CHECK_THROWS_WITH(plant.step(std::nan(""), 0.5, 0.05), Catch::Contains("command"));
  CHECK_THROWS_AS(plant.reset(Pose2<double>{std::nan(""), 0, 0}), std::invalid_argument);
}

// Hardening: internal_step = 1e-12 s passed validate() and then overflowed the int count of
// internal steps (dt / h = 5e10; UBSan: float-cast-overflow). It is checked against the step.
TEST_CASE("plant internal step too short for the sample time is a setting error", "[sim][plant]") {
  PlantSettings<double> ps;
  ps.internal_step = 1e-12;
  CHECK_NOTHROW(ps.validate());  // alone it is a valid length
  CHECK_THROWS_WITH(ps.validate(0.05), Catch::Contains("PlantSettings.internal_step") &&
                                           Catch::Contains("1e-12") &&
                                           Catch::Contains("dt = 0.05 s"));
  Plant<double> plant(ps);
  CHECK_THROWS_WITH(plant.step(0.1, 0.5, 0.05), Catch::Contains("PlantSettings.internal_step"));
  // The bound is dt / 1e5 (limits::max_plant_internal_steps; it was 1e6, about 0.5 s per step):
  // just inside it the step runs (1e5 internal steps of 5e-7 s here).
  ps.internal_step = 0.05 / 1e5 * 1.0000001;
  CHECK_NOTHROW(ps.validate(0.05));
  ps.internal_step = 0.05 / 1e5 * 0.99;
  CHECK_THROWS_WITH(ps.validate(0.05), Catch::Contains("must be >= dt / 100000 = 5e-07 s"));
  ps.internal_step = 0.05 / 1e6 * 1.0000001;  // 1e6 steps: accepted before
  CHECK_THROWS(ps.validate(0.05));
}

TEST_CASE("plant drive(): the acceleration's first-order lag, its limits and the stop at 0",
          "[sim][plant]") {
  PlantSettings<double> ps;
  ps.vehicle.accel_time_constant = 0.3;
  ps.internal_step = 1e-4;
  Plant<double> plant(ps);
  plant.reset(Pose2<double>{0, 0, 0}, 0.0, 1.0);
  // a(t) = 1.5 (1 - exp(-t / tau)), v(t) = 1 + 1.5 (t - tau (1 - exp(-t / tau))), straight ahead.
  const double tau = 0.3, a_cmd = 1.5;
  double t = 0;
  for (int k = 0; k < 20; ++k) {
    plant.drive(0.0, a_cmd, 0.05);
    t += 0.05;
    const double e = std::exp(-t / tau);
    CHECK(plant.acceleration() == Approx(a_cmd * (1 - e)).margin(1e-3));
    CHECK(plant.speed() == Approx(1 + a_cmd * (t - tau * (1 - e))).margin(1e-3));
    // x = integral of v: 1 t + 1.5 (t^2/2 - tau t + tau^2 (1 - e)).
    const double x = t + a_cmd * (t * t / 2 - tau * t + tau * tau * (1 - e));
    CHECK(plant.true_pose().x == Approx(x).margin(1e-3));
    CHECK(plant.distance_travelled() == Approx(x).margin(1e-3));
  }
  // A command beyond max_accel is clamped to it; braking ends at standstill, not in reverse.
  PlantSettings<double> quick;
  Plant<double> car(quick);
  car.reset(Pose2<double>{0, 0, 0}, 0.0, 0.5);
  car.drive(0.0, 100.0, 0.1);
  CHECK(car.acceleration() == Approx(quick.vehicle.max_accel));
  CHECK(car.speed() == Approx(0.5 + 0.1 * quick.vehicle.max_accel));
  for (int k = 0; k < 20; ++k) car.drive(0.0, -100.0, 0.1);
  CHECK(car.speed() == 0.0);
  CHECK(car.acceleration() == 0.0);
  const double x_stop = car.true_pose().x;
  car.drive(0.0, -1.0, 0.1);
  CHECK(car.true_pose().x == x_stop);
  CHECK_THROWS_AS(car.drive(0.0, std::nan(""), 0.1), std::invalid_argument);
  CHECK_THROWS_AS(car.reset(Pose2<double>{0, 0, 0}, 0.0, -1.0), std::invalid_argument);
}

TEMPLATE_TEST_CASE("plant steering offset: a zero command drives the circle of the offset",
                   "[sim][plant]", float, double) {
  // The road wheels stand at the actuator's angle + b: with the actuator at 0 the kinematic
  // bicycle drives the circle of radius l / tan(b), while steering() reports 0.
  using S = TestType;
  PlantSettings<S> ps;
  ps.steer_offset = S(2 * kPi / 180);
  Plant<S> plant(ps);
  plant.reset(Pose2<S>{}, S(0));
  const double l = static_cast<double>(ps.vehicle.wheelbase);
  const double b = static_cast<double>(ps.steer_offset);
  const double R = l / std::tan(b), v = 1.0, dt = 0.05;
  for (int k = 1; k <= 100; ++k) {
    plant.step(S(0), S(v), S(dt));
    const double yaw = v * k * dt / R;  // the centre is R to the left of the start
    const double tol = std::is_same<S, float>::value ? 2e-4 : 1e-10;
    INFO("k = " << k);
    CHECK(static_cast<double>(plant.true_pose().x) == Approx(R * std::sin(yaw)).margin(tol));
    CHECK(static_cast<double>(plant.true_pose().y) == Approx(R - R * std::cos(yaw)).margin(tol));
    CHECK(plant.steering() == S(0));
    CHECK(static_cast<double>(plant.road_wheel_angle()) == Approx(b));
    CHECK(static_cast<double>(plant.yaw_rate()) == Approx(v * std::tan(b) / l));
  }
}

TEST_CASE("plant steering offset: the motion of a plant whose command is shifted by the offset",
          "[sim][plant]") {
  // Independent check: a plant with offset b under commands c_k moves exactly as a plant without
  // offset under c_k + b started at the wheel angle + b (within the limits, where the
  // saturation does not act), for both vehicle models, with and without the lag.
  using pathmpc::sim::PlantModel;
  const double b = -0.035;
  for (const PlantModel model : {PlantModel::kinematic, PlantModel::single_track}) {
    for (const double tau : {0.0, 0.08}) {
      INFO("model " << pathmpc::sim::to_string(model) << ", tau " << tau);
      PlantSettings<double> with, without;
      with.model = without.model = model;
      with.vehicle.steer_time_constant = without.vehicle.steer_time_constant = tau;
      with.steer_offset = b;
      Plant<double> a(with), c(without);
      const double start = 0.1, v = 2.0;
      a.reset(Pose2<double>{0.5, -1.0, 0.3}, start, v);
      c.reset(Pose2<double>{0.5, -1.0, 0.3}, start + b, v);
      for (int k = 0; k < 200; ++k) {
        const double command = 0.3 * std::sin(0.05 * k);  // within +-(30 deg - |b|)
        a.step(command, v, 0.05);
        c.step(command + b, v, 0.05);
        INFO("k = " << k);
        REQUIRE(a.true_pose().x == Approx(c.true_pose().x).margin(1e-9));
        REQUIRE(a.true_pose().y == Approx(c.true_pose().y).margin(1e-9));
        REQUIRE(a.true_pose().yaw == Approx(c.true_pose().yaw).margin(1e-9));
        REQUIRE(a.steering() + b == Approx(c.steering()).margin(1e-12));
        REQUIRE(a.road_wheel_angle() == Approx(c.road_wheel_angle()).margin(1e-12));
        REQUIRE(a.yaw_rate() == Approx(c.yaw_rate()).margin(1e-9));
        REQUIRE(a.lateral_velocity() == Approx(c.lateral_velocity()).margin(1e-9));
      }
    }
  }
}

TEST_CASE("plant steering offset: its bound is |b| <= 0.2 rad, named on violation",
          "[sim][plant]") {
  PlantSettings<double> ps;
  ps.steer_offset = 0.2;
  CHECK_NOTHROW(ps.validate());
  ps.steer_offset = -0.2;
  CHECK_NOTHROW(ps.validate());
  for (const double bad : {0.21, -0.25, std::nan("")}) {
    ps.steer_offset = bad;
    CHECK_THROWS_WITH(ps.validate(), Catch::Contains("PlantSettings.steer_offset"));
  }
}
