// Closed loop with the dynamic single-track prediction model (docs/formulation.md §18) against the
// simulator's single-track plant (§19): laps of Monza and Spielberg at road and racing speeds for
// a full-size car (CommonRoad's BMW 320i) and the 1:10 car (F1TENTH's), against the point-mass
// lap-time bound, with the kinematic model on the same runs for comparison; a start from rest to
// 20 m/s and back to a stop through the model's low-speed blend.
#include "lap_bound.hpp"
#include "test_helpers.hpp"
#include "test_vehicles.hpp"

#include <pathmpc/controller.hpp>
#include <pathmpc/path_csv.hpp>
#include <pathmpc/sim/closed_loop.hpp>
#include <pathmpc/sim/metrics.hpp>

#include <cstdio>
#include <string>

using namespace pathmpc;

namespace {

// F1TENTH's 1:10 car (its gym's defaults; the library's default tyre parameters on its own
// wheelbase), its steering rate 3.2 rad/s and limit 0.4189 rad.
VehicleParameters<double> dcl_f1tenth() {
  VehicleParameters<double> p;
  p.wheelbase = 0.3302;
  p.cg_to_rear_axle = 0.17145;
  p.cornering_stiffness_front = 94.27;
  p.cornering_stiffness_rear = 100.95;
  p.width = 0.27;
  p.length = 0.51;
  p.rear_overhang = 0.09;
  p.max_steer = 0.4189;
  p.max_steer_rate = 3.2;
  p.steer_time_constant = 0.05;
  p.max_lat_accel = 4;
  p.max_accel = 2;
  p.max_decel = 5;
  return p;
}

struct DclRun {
  sim::Metrics<double> metrics;
  double bound{0};
};

// One lap from rest with longitudinal control, Np 40, moving, exact, the wheel angle and the
// lateral motion measured.
DclRun dcl_lap(const char* track, double scale, const VehicleParameters<double>& vehicle,
               double cruise, ModelKind model, sim::TyreModel tyre) {
  const ReferencePath<double> path = load_path_csv<double>(
      std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/" + track + ".csv", true, scale);
  ControllerSettings<double> cs;
  cs.horizon = 40;
  cs.linearisation = Linearisation::moving;
  cs.discretisation = Discretisation::exact;
  cs.model = model;
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = cruise;
  cs.projection.max_distance = 100 * scale;
  cs.projection.search_window = 4 * cruise * cs.sample_time;
  MpcController<double> c(vehicle, path, cs);
  sim::PlantSettings<double> ps;
  ps.vehicle = vehicle;
  ps.model = sim::PlantModel::single_track;
  ps.tyre = tyre;
  sim::Plant<double> plant(ps);
  const auto p0 = path.evaluate(0);
  plant.reset(Pose2<double>{p0.x, p0.y, p0.heading}, 0.0, 0.0);
  c.reset(0.0);
  sim::SimulationSettings<double> ss;
  ss.max_time = 4 * path.length() / cruise + 60;
  ss.measure_steering = true;
  ss.measure_motion = true;
  const sim::SimulationLog<double> log = sim::run_closed_loop(c, plant, c.path(), ss);
  DclRun r;
  r.metrics = sim::compute_metrics(log, c.path(), {}, {}, vehicle, cs.horizon, cs.stage_length());
  r.bound = pathmpc_test::point_mass_lap_time(path, cruise, vehicle.max_lat_accel,
                                              vehicle.max_accel, vehicle.max_decel, 0.0);
  std::printf(
      "[dynamic] %s x%g at %g m/s, %s model, %s tyres: max |e_y| %.3f m, lap %.2f s (bound %.2f, "
      "ratio %.3f), peak a_y %.2f m/s^2, peak grip usage %.3f, outcome %s\n",
      track, scale, cruise, to_string(model), to_string(tyre), r.metrics.max_abs_e_y_m,
      r.metrics.time_s, r.bound, r.metrics.time_s / r.bound, r.metrics.peak_lat_accel_m_s2,
      r.metrics.peak_grip_usage, r.metrics.outcome.c_str());
  return r;
}

}  // namespace

TEST_CASE("dynamic model: laps with tyres at road and racing speeds",
          "[.lap][dynamic][closed_loop]") {
  struct Case {
    const char* track;
    double scale;
    VehicleParameters<double> vehicle;
    double cruise;
    double max_e_y;          // the goal's bound with the dynamic model
    bool compare_kinematic;  // also run the kinematic model (reported, and no better)
  };
  const VehicleParameters<double> bmw = pathmpc_test::bmw320i<double>();
  for (const Case& lc :
       {Case{"Monza", 1.0, bmw, 20, 0.10, true}, Case{"Monza", 1.0, bmw, 25, 0.15, false},
        Case{"Spielberg", 1.0, bmw, 20, 0.10, false},
        Case{"Monza", 0.1, dcl_f1tenth(), 4, 0.03, true}}) {
    INFO(lc.track << " x" << lc.scale << " at " << lc.cruise << " m/s");
    const DclRun d = dcl_lap(lc.track, lc.scale, lc.vehicle, lc.cruise, ModelKind::dynamic,
                             sim::TyreModel::linear);
    CHECK(d.metrics.outcome == "completed");
    CHECK_FALSE(d.metrics.road_departure);
    CHECK(d.metrics.max_abs_e_y_m <= lc.max_e_y);
    CHECK(d.metrics.time_s >= d.bound);  // nothing beats the bound
    CHECK(d.metrics.time_s <= 1.05 * d.bound);
    if (lc.compare_kinematic) {
      const DclRun k = dcl_lap(lc.track, lc.scale, lc.vehicle, lc.cruise, ModelKind::kinematic,
                               sim::TyreModel::linear);
      CHECK(k.metrics.max_abs_e_y_m > 3 * d.metrics.max_abs_e_y_m);
    }
  }
}

TEST_CASE("dynamic model: saturating tyres stay within their grip at the documented limits",
          "[.lap][dynamic][closed_loop]") {
  const DclRun d = dcl_lap("Monza", 1.0, pathmpc_test::bmw320i<double>(), 20, ModelKind::dynamic,
                           sim::TyreModel::magic_formula);
  CHECK(d.metrics.outcome == "completed");
  CHECK_FALSE(d.metrics.road_departure);
  CHECK(d.metrics.peak_grip_usage < 1.0);
  CHECK(d.metrics.max_abs_e_y_m <= 0.15);
}

TEMPLATE_TEST_CASE("dynamic model: from rest to 20 m/s and back to a stop without a jump",
                   "[dynamic][closed_loop]", float, double) {
  using S = TestType;
  // A road that starts on a 60 m circle (the car turns while it passes the blend from the
  // kinematic model, 1-2 m/s) and runs straight for 500 m to a wall that closes it.
  const int arc_points = 16;
  MatrixX<S> wp(arc_points + 2, 2);
  const S radius = S(60);
  for (int i = 0; i < arc_points; ++i) {
    const S ang = S(i) / S(arc_points - 1) * S(pathmpc_test::kPi / 2);
    wp.row(i) << radius * std::sin(ang), radius * (S(1) - std::cos(ang));
  }
  wp.row(arc_points) << radius, radius + S(250);
  wp.row(arc_points + 1) << radius, radius + S(500);
  const VectorX<S> w = VectorX<S>::Constant(wp.rows(), S(4));
  const ReferencePath<S> path(wp, w, w);
  const VehicleParameters<S> car = pathmpc_test::bmw320i<S>();
  ControllerSettings<S> cs;
  cs.horizon = 40;
  cs.linearisation = Linearisation::moving;
  cs.discretisation = Discretisation::exact;
  cs.model = ModelKind::dynamic;
  cs.safety_margin = S(0.5);
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = S(20);
  cs.projection.search_window = S(5);
  MpcController<S> c(car, path, cs);
  const auto end = path.evaluate(path.length() - S(10));
  c.set_obstacles({Obstacle<S>{end.x, end.y, S(1), S(8), end.heading}});
  sim::PlantSettings<S> ps;
  ps.vehicle = car;
  ps.model = sim::PlantModel::single_track;
  sim::Plant<S> plant(ps);
  // At rest with the wheels at the circle's steady steering: what the command does next is the
  // blend's doing, not a start-up transient.
  const S steer0 = std::atan(car.wheelbase / radius);
  plant.reset(Pose2<S>{S(0), S(0), S(0)}, steer0, S(0));
  c.reset(steer0);
  sim::SimulationSettings<S> ss;
  ss.max_time = S(120);
  ss.measure_steering = true;
  ss.measure_motion = true;
  const sim::SimulationLog<S> log = sim::run_closed_loop(c, plant, c.path(), ss);
  REQUIRE(log.stopped);
  S top = 0, max_jump_blend = 0, max_accel_jump = 0, worst_e_y = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    const auto& r = log.rows[k];
    REQUIRE(std::isfinite(r.steering_command));
    CHECK((r.status == "optimal" || r.status == "relaxed"));
    top = std::max(top, r.speed);
    worst_e_y = std::max(worst_e_y, std::abs(r.e_y));
    if (k == 0) continue;
    const S du = std::abs(r.steering_command - log.rows[k - 1].steering_command);
    if (r.speed > S(0.5) && r.speed < S(3)) max_jump_blend = std::max(max_jump_blend, du);
    max_accel_jump =
        std::max(max_accel_jump, std::abs(r.accel_command - log.rows[k - 1].accel_command));
  }
  CAPTURE(top, max_jump_blend, max_accel_jump, worst_e_y);
  CHECK(top >= S(19));
  // The command moves smoothly through the blend (both ways): on the 60 m circle the steady
  // steering is 0.043 rad; no step changes it by more than a tenth of that in double (measured
  // 0.0024 rad). float's QP settles the start-up transient in a kink of three steps just above
  // the blend (measured 0.0103 rad at 2.2-2.6 m/s), a quarter of that steering.
  CHECK(max_jump_blend <= S(pathmpc_test::tol<S>(0.0043, 0.011)));
  CHECK(worst_e_y <= S(0.1));
  CHECK(plant.speed() <= cs.longitudinal.standstill_speed);
}

TEST_CASE("friction ellipse: the speed profile's corners and braking stay within the grip",
          "[dynamic][longitudinal]") {
  // A straight of 60 m into a 25 m circle; low grip (mu 0.5: 4.41 m/s^2 with the 10 % margin)
  // and a lateral limit above it, so that the ellipse is what bounds the corner and the braking
  // into it.
  const int arc = 24;
  MatrixX<double> wp(arc + 1, 2);
  wp.row(0) << -60.0, 0.0;
  for (int i = 0; i < arc; ++i) {
    const double a = double(i) / (arc - 1) * pathmpc_test::kPi;
    wp.row(i + 1) << 25.0 * std::sin(a), 25.0 * (1 - std::cos(a));
  }
  const VectorX<double> w = VectorX<double>::Constant(wp.rows(), 4.0);
  const ReferencePath<double> path(wp, w, w);
  VehicleParameters<double> car = pathmpc_test::bmw320i<double>();
  car.friction = 0.5;
  car.max_lat_accel = 8;
  car.max_decel = 8;
  ControllerSettings<double> cs;
  cs.horizon = 60;
  cs.model = ModelKind::dynamic;
  cs.discretisation = Discretisation::euler;  // the stages' curvature at their start: the nodes'
  cs.longitudinal.enabled = true;
  cs.longitudinal.cruise_speed = 25;
  auto profile = [&](bool ellipse) {
    ControllerSettings<double> s = cs;
    s.longitudinal.friction_limit = ellipse;
    MpcController<double> c(car, path, s);
    const StepResult<double>& r = c.step(Pose2<double>{-50.0, 0.0, 0.0}, 25.0);
    REQUIRE(usable(r.status));
    return std::make_pair(r.speed_limit, r.predicted_s);
  };
  const auto [on, nodes] = profile(true);
  const auto off = profile(false).first;
  const double grip = 0.5 * 9.81 * 0.9, ds = cs.stage_length();
  bool braked_harder_without = false;
  for (Index k = 0; k + 1 < on.size(); ++k) {
    const double kappa = std::abs(path.curvature(nodes(k))),
                 kappa_next = std::abs(path.curvature(nodes(k + 1)));
    CHECK(on(k) <= off(k) + 1e-9);
    CHECK(on(k) * on(k) * kappa <= grip * (1 + 1e-9));
    // Braking from node k to k + 1 within what the grip leaves beside the lateral acceleration
    // at k + 1 (the ellipse: a_x^2 + a_y^2 <= grip^2).
    const double a_y = on(k + 1) * on(k + 1) * kappa_next;
    const double decel = (on(k) * on(k) - on(k + 1) * on(k + 1)) / (2 * ds);
    CHECK(decel <= std::sqrt(std::max(grip * grip - a_y * a_y, 0.0)) + 1e-6);
    const double decel_off = (off(k) * off(k) - off(k + 1) * off(k + 1)) / (2 * ds);
    const double a_y_off = off(k + 1) * off(k + 1) * kappa_next;
    if (decel_off * decel_off + a_y_off * a_y_off > 1.2 * grip * grip) braked_harder_without = true;
  }
  CHECK(braked_harder_without);  // without the ellipse the profile leaves it
}
