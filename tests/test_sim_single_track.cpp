// Tests of sim/single_track.hpp and sim::Plant with PlantModel::single_track against an
// independent transcription of CommonRoad's single-track model and the linear bicycle's closed
// forms.
//
// The reference: M. Althoff, M. Koschi, S. Manzinger, "CommonRoad: Composable benchmarks for
// motion planning on roads", and its vehicle models' documentation ("CommonRoad: Vehicle Models",
// TUM, vehicleModels_commonRoad.pdf, section "Single-Track Model"; the same equations in
// commonroad-vehicle-models, PYTHON/vehiclemodels/vehicle_dynamics_st.py). State x1..x7 = s_x,
// s_y, delta, v, psi, psi_dot, beta at the centre of gravity; inputs u1 = steering velocity,
// u2 = longitudinal acceleration; parameters C_Sf, C_Sr [1/rad], l_f, l_r, h_cg, m, I_z, mu and
// g = 9.81. Its kinematic branch below 0.1 m/s is not transcribed: the comparisons run at speeds
// far above it.
//
// The model is written in small angles (beta for atan, cos delta = 1, the forces perpendicular
// to the velocity), the plant in the full angles: the two agree to first order in the angles
// (checked directly on the derivatives), and on the manoeuvres in the linear range to within
// the second-order terms, which the tolerances bound.
#include <pathmpc/sim/plant.hpp>
#include <pathmpc/sim/single_track.hpp>

#include "heap_counter.hpp"
#include "test_helpers.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

using pathmpc::Pose2;
using pathmpc::VehicleParameters;
using pathmpc::sim::Plant;
using pathmpc::sim::PlantModel;
using pathmpc::sim::PlantSettings;
using pathmpc::sim::SingleTrack;
using pathmpc::sim::TyreModel;

namespace {

constexpr double st_g = 9.81;

/// A car in CommonRoad's parameters.
struct StCar {
  const char* name;
  double lf, lr, m, iz, h, mu, csf, csr;  // [m], [m], [kg], [kg m^2], [m], -, [1/rad], [1/rad]
  double length, width;                   // [m] body, for VehicleParameters
  double l() const { return lf + lr; }
};

/// CommonRoad's parameters_vehicle2 (BMW 320i), as its single-track model takes them: lf = a,
/// lr = b, h = h_s, m, I_z, mu = p_dy1 = 1.0489, C_Sf = C_Sr = -p_ky1 / p_dy1 = 21.92 / 1.0489
/// (commonroad-vehicle-models, parameters_vehicle2; US units converted there).
const StCar st_bmw{"BMW 320i",         1.1561957064, 1.4227170936, 1093.295233467405,
                   1791.599530012286,  0.61373004,   1.0489,       20.898083706740398,
                   20.898083706740398, 4.508,        1.610};
/// F1TENTH's 1:10 car (f1tenth_gym's defaults).
const StCar st_f1tenth{"F1TENTH", 0.15875, 0.17145, 3.74, 0.04712, 0.074,
                       1.0489,    4.718,   5.4562,  0.58, 0.31};

/// The plant's VehicleParameters of a car: C [N/rad] = mu C_S F_z,static (tuning.md, "Tyres"),
/// the steering rate far beyond what the manoeuvres ask (not limiting), no lag.
template <typename S>
VehicleParameters<S> st_vehicle(const StCar& c) {
  VehicleParameters<S> v;
  v.wheelbase = S(c.l());
  v.cg_to_rear_axle = S(c.lr);
  v.mass = S(c.m);
  v.yaw_inertia = S(c.iz);
  v.cg_height = S(c.h);
  v.friction = S(c.mu);
  v.cornering_stiffness_front = S(c.mu * c.csf * c.m * st_g * c.lr / c.l());
  v.cornering_stiffness_rear = S(c.mu * c.csr * c.m * st_g * c.lf / c.l());
  v.length = S(c.length);
  v.width = S(c.width);
  v.max_steer = S(0.5);
  v.max_steer_rate = S(1000);
  v.max_accel = S(5);
  v.max_decel = S(8);
  return v;
}

using StX = std::array<double, 7>;

/// CommonRoad's single-track right-hand side f(x, u) (dynamic branch), transcribed from the
/// documentation's equations.
StX st_commonroad_rhs(const StX& x, double u1, double u2, const StCar& p) {
  const double g = st_g, lf = p.lf, lr = p.lr, h = p.h, m = p.m, I = p.iz, mu = p.mu;
  const double csf = p.csf, csr = p.csr;
  const double zf = g * lr - u2 * h, zr = g * lf + u2 * h;  // the loads per m / l
  StX f;
  f[0] = x[3] * std::cos(x[6] + x[4]);
  f[1] = x[3] * std::sin(x[6] + x[4]);
  f[2] = u1;
  f[3] = u2;
  f[4] = x[5];
  f[5] = -mu * m / (x[3] * I * (lr + lf)) * (lf * lf * csf * zf + lr * lr * csr * zr) * x[5] +
         mu * m / (I * (lr + lf)) * (lr * csr * zr - lf * csf * zf) * x[6] +
         mu * m / (I * (lr + lf)) * lf * csf * zf * x[2];
  f[6] = (mu / (x[3] * x[3] * (lr + lf)) * (csr * zr * lr - csf * zf * lf) - 1) * x[5] -
         mu / (x[3] * (lr + lf)) * (csr * zr + csf * zf) * x[6] +
         mu / (x[3] * (lr + lf)) * (csf * zf) * x[2];
  return f;
}

/// The u2 that makes the rear axle's longitudinal speed v cos(beta) change at a_x (what the
/// plant prescribes): d/dt (v cos beta) = u2 cos beta - v sin beta f7 = a_x with f7 affine in u2.
double st_u2_for(const StX& x, double a_x, const StCar& p) {
  const double f0 = st_commonroad_rhs(x, 0, 0, p)[6];
  const double f1 = st_commonroad_rhs(x, 0, 1, p)[6] - f0;
  const double sb = std::sin(x[6]), cb = std::cos(x[6]);
  return (a_x + x[3] * sb * f0) / (cb - x[3] * sb * f1);
}

/// One RK4 step of the reference with the wheel angle x[2] held (u1 = 0).
void st_reference_step(StX& x, double a_x, double h, const StCar& p) {
  auto f = [&](const StX& y) { return st_commonroad_rhs(y, 0.0, st_u2_for(y, a_x, p), p); };
  auto add = [](const StX& a, const StX& b, double s) {
    StX r;
    for (int i = 0; i < 7; ++i) r[i] = a[i] + s * b[i];
    return r;
  };
  const StX k1 = f(x), k2 = f(add(x, k1, h / 2)), k3 = f(add(x, k2, h / 2)), k4 = f(add(x, k3, h));
  for (int i = 0; i < 7; ++i) x[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

/// The largest differences between the plant and the reference over a manoeuvre.
struct StDiff {
  double position{0}, yaw{0}, yaw_rate{0}, lateral_velocity{0}, speed{0};
};

/// Runs the plant (PlantModel::single_track, linear tyres) and the reference side by side:
/// `steer(t)` is the wheel angle of the sample starting at t (held over it, as the plant's ideal
/// servo does), `accel(t)` the longitudinal acceleration (0: step() at the constant speed v0).
template <typename S, typename Steer, typename Accel>
StDiff st_compare(const StCar& car, double v0, double duration, Steer steer, Accel accel,
                  TyreModel tyre = TyreModel::linear) {
  PlantSettings<S> ps;
  ps.vehicle = st_vehicle<S>(car);
  ps.model = PlantModel::single_track;
  ps.tyre = tyre;
  Plant<S> plant(ps);
  plant.reset(Pose2<S>{}, S(0), S(v0));
  StX x{car.lr, 0, 0, v0, 0, 0, 0};  // straight ahead: the CG l_r ahead of the rear axle
  const double dt = 0.01;
  const int ref_steps = 20;
  StDiff d;
  const int n = static_cast<int>(std::lround(duration / dt));
  for (int k = 0; k < n; ++k) {
    const double t = k * dt, delta = steer(t), a = accel(t);
    if (a == 0)
      plant.step(S(delta), S(v0), S(dt));
    else
      plant.drive(S(delta), S(a), S(dt));
    x[2] = delta;
    for (int i = 0; i < ref_steps; ++i) st_reference_step(x, a, dt / ref_steps, car);
    const Pose2<S> pose = plant.true_pose();
    const double xr = x[0] - car.lr * std::cos(x[4]), yr = x[1] - car.lr * std::sin(x[4]);
    d.position = std::max(d.position, std::hypot(double(pose.x) - xr, double(pose.y) - yr));
    d.yaw =
        std::max(d.yaw, std::abs(std::remainder(double(pose.yaw) - x[4], 2 * pathmpc_test::kPi)));
    d.yaw_rate = std::max(d.yaw_rate, std::abs(double(plant.yaw_rate()) - x[5]));
    const double vy_rear = x[3] * std::sin(x[6]) - car.lr * x[5];
    d.lateral_velocity =
        std::max(d.lateral_velocity, std::abs(double(plant.lateral_velocity()) - vy_rear));
    d.speed = std::max(d.speed, std::abs(double(plant.speed()) - x[3] * std::cos(x[6])));
  }
  return d;
}

/// The linear bicycle's understeer gradient K [rad / (m/s^2)]: delta = l / R + K a_y in a steady
/// turn, K = (m / l) (l_r / C_f - l_f / C_r) with C in N/rad.
double st_understeer_gradient(const StCar& c) {
  const double cf = c.mu * c.csf * c.m * st_g * c.lr / c.l();
  const double cr = c.mu * c.csr * c.m * st_g * c.lf / c.l();
  return c.m / c.l() * (c.lr / cf - c.lf / cr);
}

}  // namespace

TEST_CASE("single-track derivative equals CommonRoad's to first order in the angles",
          "[sim][single_track]") {
  for (const StCar& car : {st_bmw, st_f1tenth}) {
    const SingleTrack<double> model(st_vehicle<double>(car), TyreModel::linear);
    const double v = car.lr > 1 ? 20.0 : 4.0;
    for (const double a_x : {0.0, -3.0}) {
      double previous = 0;
      for (const double eps : {1e-2, 1e-3}) {
        // a state with all angles of order eps: beta, r l / v and delta
        const double beta = 0.7 * eps, r = -0.4 * eps * v / car.l(), delta = 1.3 * eps;
        StX x{0, 0, delta, v, 0, r, beta};
        // the reference's speed changes at u2; the plant's v_x = v cos beta at a_x: the same
        // to first order, so pass the u2 that makes them equal
        const double u2 = st_u2_for(x, a_x, car);
        const StX f = st_commonroad_rhs(x, 0, u2, car);
        // the reference's d/dt of v_y = v sin beta and of r
        const double dvy_ref = f[3] * std::sin(beta) + v * std::cos(beta) * f[6];
        const auto d =
            model.lateral_derivative(v * std::cos(beta), v * std::sin(beta), r, delta, a_x);
        const double scale = std::abs(dvy_ref) + std::abs(f[5]);
        const double rel = (std::abs(d(0) - dvy_ref) + std::abs(d(1) - f[5])) / scale;
        INFO(car.name << " a_x " << a_x << " eps " << eps);
        CHECK(rel < 5 * eps * eps);                    // the second-order terms only
        if (previous > 0) CHECK(rel < previous / 50);  // and they shrink as eps^2
        previous = rel;
      }
    }
  }
}

namespace {

/// A reference manoeuvre in the linear range (lateral acceleration about 3 m/s^2 at most).
struct StManoeuvre {
  const char* name;
  const StCar* car;
  double speed, duration, delta;  // [m/s], [s], [rad]: the step's or the sine's amplitude
  enum Kind { step, sine, brake } kind;
  double tol_position, tol_yaw, tol_yaw_rate, tol_lateral_velocity;  // [m], [rad], [rad/s], [m/s]
};

/// The manoeuvres, with tolerances about three times the differences measured (double): the
/// second-order terms that CommonRoad's small angles drop (delta^2 / 2 of the front force's
/// projection, the slip angles' atan, the forces taken perpendicular to the velocity).
const StManoeuvre st_manoeuvres[] = {
    // step steer at t = 0.5 s (BMW) or 0.2 s (F1TENTH)
    {"BMW step 0.02 rad at 20 m/s", &st_bmw, 20, 4, 0.02, StManoeuvre::step, 5e-3, 1.5e-4, 5e-5,
     1e-4},
    {"F1TENTH step 0.06 rad at 4 m/s", &st_f1tenth, 4, 3, 0.06, StManoeuvre::step, 0.03, 6e-3,
     2.5e-3, 5e-4},
    // sine steer: BMW at 0.7 Hz (about its yaw resonance), F1TENTH at 1.5 Hz
    {"BMW sine 0.02 rad at 25 m/s", &st_bmw, 25, 5, 0.02, StManoeuvre::sine, 3e-3, 5e-5, 2e-4,
     6e-4},
    {"F1TENTH sine 0.06 rad at 4 m/s", &st_f1tenth, 4, 3, 0.06, StManoeuvre::sine, 2e-3, 3e-4,
     1.5e-3, 3e-4},
    // a steady turn, then braking at 3 m/s^2 (load transfer): BMW from t = 2 s, F1TENTH 0.5 s
    {"BMW brake in a 0.02 rad turn from 20 m/s", &st_bmw, 20, 4, 0.02, StManoeuvre::brake, 5e-3,
     1.5e-4, 5e-5, 1e-4},
    {"F1TENTH brake in a 0.06 rad turn from 4 m/s", &st_f1tenth, 4, 1.5, 0.06, StManoeuvre::brake,
     5e-3, 2e-3, 2.5e-3, 5e-4},
};

template <typename S>
StDiff st_run(const StManoeuvre& m, double delta, TyreModel tyre = TyreModel::linear) {
  const bool full = m.car->lr > 1;
  const double two_pi = 2 * pathmpc_test::kPi, onset = full ? 0.5 : 0.2;
  const double brake_at = full ? 2.0 : 0.5, freq = full ? 0.7 : 1.5;
  const StManoeuvre::Kind kind = m.kind;
  auto steer = [=](double t) {
    if (kind == StManoeuvre::step) return t < onset ? 0.0 : delta;
    if (kind == StManoeuvre::sine) return delta * std::sin(two_pi * freq * t);
    return delta;
  };
  auto accel = [=](double t) {
    return kind == StManoeuvre::brake && t >= brake_at - 1e-9 ? -3.0 : 0.0;
  };
  return st_compare<S>(*m.car, m.speed, m.duration, steer, accel, tyre);
}

}  // namespace

TEMPLATE_TEST_CASE(
    "single-track plant follows CommonRoad's model: step steer, sine steer, "
    "braking in a turn",
    "[sim][single_track]", float, double) {
  using S = TestType;
  const bool is_float = std::is_same<S, float>::value;
  for (const StManoeuvre& m : st_manoeuvres) {
    const StDiff d = st_run<S>(m, m.delta);
    INFO(m.name << ": position " << d.position << " m, yaw " << d.yaw << " rad, yaw rate "
                << d.yaw_rate << " rad/s, lateral velocity " << d.lateral_velocity << " m/s, speed "
                << d.speed << " m/s");
    // float: the position's rounding over 80 m of RK4 steps
    CHECK(d.position < m.tol_position + (is_float ? 2e-3 : 0.0));
    CHECK(d.yaw < m.tol_yaw + (is_float ? 2e-5 : 0.0));
    CHECK(d.yaw_rate < m.tol_yaw_rate + (is_float ? 1e-5 : 0.0));
    CHECK(d.lateral_velocity < m.tol_lateral_velocity + (is_float ? 2e-5 : 0.0));
    CHECK(d.speed < (is_float ? 2e-3 : 1e-9));  // the reference's v cos(beta) follows a_x
    if (!is_float) {
      // second order: at half the wheel angle the differences fall by about 2^3 (of the
      // yaw rate of order delta; a first-order error would halve)
      const StDiff half = st_run<S>(m, m.delta / 2);
      INFO("at half the angle: yaw rate " << half.yaw_rate << ", lateral velocity "
                                          << half.lateral_velocity);
      CHECK(half.yaw_rate < d.yaw_rate / 5);
      CHECK(half.lateral_velocity < d.lateral_velocity / 5);
    }
  }
}

TEMPLATE_TEST_CASE("single-track plant: steady circle against the linear bicycle's closed form",
                   "[sim][single_track]", float, double) {
  using S = TestType;
  for (const StCar& car : {st_bmw, st_f1tenth}) {
    const bool full = car.lr > 1;
    PlantSettings<S> ps;
    ps.vehicle = st_vehicle<S>(car);
    ps.model = PlantModel::single_track;
    const double K = st_understeer_gradient(car);
    // the understeer gradient measured from two speeds at the same wheel angle
    const double delta = full ? 0.015 : 0.04;
    const double speeds[2] = {full ? 10.0 : 2.0, full ? 25.0 : 4.0};
    double r_ss[2];
    for (int i = 0; i < 2; ++i) {
      Plant<S> plant(ps);
      plant.reset(Pose2<S>{}, S(delta), S(speeds[i]));
      for (int k = 0; k < 800; ++k) plant.step(S(delta), S(speeds[i]), S(0.01));
      const double v = speeds[i], r = double(plant.yaw_rate());
      r_ss[i] = r;
      const double a_y = v * r;
      // closed form: r = v delta / (l + K v^2); the rear slip alpha_r = m a_y l_f / (l C_r)
      const double r_closed = v * delta / (car.l() + K * v * v);
      const double cr = car.mu * car.csr * car.m * st_g * car.lf / car.l();
      const double alpha_r = car.m * a_y * car.lf / (car.l() * cr);
      INFO(car.name << " at " << v << " m/s: a_y " << a_y);
      // second-order terms: delta^2 / 2 of the force's projection and the slip's atan
      CHECK(r == Approx(r_closed).epsilon(2 * delta * delta + 1e-5));
      CHECK(double(plant.lateral_velocity()) ==
            Approx(-v * std::tan(alpha_r)).epsilon(5 * delta * delta + 1e-3));
      // the grip used: a_y / (mu g) on both axles in a steady turn without load transfer
      CHECK(double(plant.grip_usage()) == Approx(a_y / (car.mu * st_g)).epsilon(2 * delta + 1e-4));
    }
    // K from the steady state at the higher speed, delta = l r / v + K v r; and from the
    // change of the radius between the two speeds at the same wheel angle:
    // delta = l / R_i + K v_i^2 / R_i (R_i = v_i / r_i)
    const double k_meas = (delta - car.l() * r_ss[1] / speeds[1]) / (speeds[1] * r_ss[1]);
    const double inv_r0 = r_ss[0] / speeds[0], inv_r1 = r_ss[1] / speeds[1];
    const double k_pair = car.l() * (inv_r0 - inv_r1) /
                          (speeds[1] * speeds[1] * inv_r1 - speeds[0] * speeds[0] * inv_r0);
    INFO(car.name << ": K closed form " << K << ", measured " << k_meas << " (one speed), "
                  << k_pair << " (two speeds)");
    CHECK(k_pair == Approx(K).margin(3e-5 + 0.02 * std::abs(K)));
    // BMW: C_Sf = C_Sr, so neutral steer (K = 0); the terms of second order give ~1e-5
    CHECK(k_meas == Approx(K).margin(3e-5 + 0.02 * std::abs(K)));
  }
}

TEST_CASE("magic formula: the linear tyre at small slip, the grip mu F_z at its peak",
          "[sim][single_track]") {
  const double C = 80000, fzs = 5000, mu = 1.0489;
  for (const double load : {fzs, 0.6 * fzs, 1.3 * fzs}) {
    const double linear_slope = C * load / fzs;
    for (const double alpha : {1e-4, -5e-4, 1e-3}) {
      const double lin =
          pathmpc::sim::tyre_lateral_force(TyreModel::linear, alpha, load, C, fzs, mu);
      const double mf =
          pathmpc::sim::tyre_lateral_force(TyreModel::magic_formula, alpha, load, C, fzs, mu);
      CHECK(lin == Approx(linear_slope * alpha).epsilon(1e-12));
      // F = D sin(Cs atan(B alpha)) = B Cs D alpha (1 - O((B alpha)^2))
      const double b_alpha = C / (1.3 * mu * fzs) * std::abs(alpha);
      CHECK(mf == Approx(lin).epsilon(2 * b_alpha * b_alpha));
    }
    // the largest force over a fine sweep of slip angles is mu F_z, at the documented peak
    double best = 0, at = 0;
    for (int i = 1; i <= 200000; ++i) {
      const double alpha = i * 1e-5;  // to 2 rad
      const double force =
          pathmpc::sim::tyre_lateral_force(TyreModel::magic_formula, alpha, load, C, fzs, mu);
      if (force > best) best = force, at = alpha;
    }
    CHECK(best <= mu * load * (1 + 1e-12));
    CHECK(best == Approx(mu * load).epsilon(1e-9));
    CHECK(at == Approx(SingleTrack<double>::magic_formula_peak_slip(C, fzs, mu)).margin(2e-5));
    // odd in the slip angle
    CHECK(pathmpc::sim::tyre_lateral_force(TyreModel::magic_formula, -0.05, load, C, fzs, mu) ==
          -pathmpc::sim::tyre_lateral_force(TyreModel::magic_formula, 0.05, load, C, fzs, mu));
  }
  CHECK(pathmpc::sim::tyre_lateral_force(TyreModel::magic_formula, 0.1, 0.0, C, fzs, mu) == 0);
  CHECK(pathmpc::sim::tyre_lateral_force(TyreModel::linear, 0.1, -10.0, C, fzs, mu) == 0);
}

TEMPLATE_TEST_CASE(
    "single-track plant: magic formula equals linear in the linear range, "
    "saturates beyond",
    "[sim][single_track]", float, double) {
  using S = TestType;
  // small slip (a_y about 1 m/s^2): the two tyre models agree closely
  {
    const StDiff d = st_compare<S>(
        st_f1tenth, 3.0, 2.0, [](double t) { return t < 0.2 ? 0.0 : 0.03; },
        [](double) { return 0.0; }, TyreModel::magic_formula);
    CHECK(d.position < 0.01);
    CHECK(d.yaw_rate < 5e-3);
  }
  // far beyond the grip: the linear tyre demands more than mu F_z, the magic formula holds it
  for (const TyreModel tyre : {TyreModel::linear, TyreModel::magic_formula}) {
    PlantSettings<S> ps;
    ps.vehicle = st_vehicle<S>(st_f1tenth);
    ps.model = PlantModel::single_track;
    ps.tyre = tyre;
    Plant<S> plant(ps);
    plant.reset(Pose2<S>{}, S(0), S(6));
    double usage = 0, force_share = 0;
    for (int k = 0; k < 200; ++k) {
      plant.step(S(0.35), S(6), S(0.01));
      usage = std::max(usage, double(plant.grip_usage()));
      const auto& st = plant.single_track();
      const auto f =
          st.forces(st.state().v_x, st.state().v_y, st.state().yaw_rate, plant.steering(), S(0));
      force_share = std::max(
          {force_share, std::abs(double(f.force_front)) / (st_f1tenth.mu * double(f.load_front)),
           std::abs(double(f.force_rear)) / (st_f1tenth.mu * double(f.load_rear))});
      REQUIRE(std::isfinite(double(plant.true_pose().x)));
    }
    INFO(to_string(tyre) << ": largest |F_y| / (mu F_z) " << force_share);
    if (tyre == TyreModel::linear) {
      CHECK(usage > 1.5);
      CHECK(force_share > 1.5);
    } else {
      CHECK(usage <= 1.0);
      CHECK(usage == Approx(1.0));  // a tyre slides: at or beyond its peak
      CHECK(force_share <= 1.0 + 1e-6);
    }
  }
}

TEMPLATE_TEST_CASE("single-track plant: from rest to speed and back to a stop, no NaN, no chatter",
                   "[sim][single_track]", float, double) {
  using S = TestType;
  for (const StCar& car : {st_bmw, st_f1tenth}) {
    for (const TyreModel tyre : {TyreModel::linear, TyreModel::magic_formula}) {
      PlantSettings<S> ps;
      ps.vehicle = st_vehicle<S>(car);
      ps.model = PlantModel::single_track;
      ps.tyre = tyre;
      Plant<S> plant(ps);
      plant.reset(Pose2<S>{S(1), S(2), S(0.3)}, S(0.2), S(0));
      const double delta = 0.2, dt = 0.02, l = car.l();
      // standing still: nothing moves
      for (int k = 0; k < 5; ++k) plant.step(S(delta), S(0), S(dt));
      CHECK(double(plant.true_pose().x) == Approx(1.0));
      CHECK(double(plant.yaw_rate()) == 0);
      CHECK(double(plant.lateral_velocity()) == 0);
      double r_prev = 0, dr_prev = 0;
      int sign_changes = 0;
      const int drive_steps = 75, brake_steps = 150;
      for (int k = 0; k < drive_steps + brake_steps; ++k) {
        const double a = k < drive_steps ? 1.0 : -1.0;  // to 1.5 m/s and back to 0
        plant.drive(S(delta), S(a), S(dt));
        const double r = double(plant.yaw_rate()), vy = double(plant.lateral_velocity());
        INFO(car.name << " " << to_string(tyre) << " k " << k << " v " << double(plant.speed()));
        REQUIRE(std::isfinite(r));
        REQUIRE(std::isfinite(vy));
        REQUIRE(std::isfinite(double(plant.true_pose().x)));
        REQUIRE(std::isfinite(double(plant.grip_usage())));
        // the yaw rate follows v tan(delta) / l (the speed changes by a dt per sample): its
        // change per sample stays within that of the kinematic bicycle, with margin for the
        // slip's build-up, and it does not oscillate
        const double dr = r - r_prev;
        CHECK(std::abs(dr) <= 1.5 * std::abs(a) * dt * std::tan(delta) / l + 1e-6);
        if (std::abs(dr) > 1e-9 && std::abs(dr_prev) > 1e-9 && (dr > 0) != (dr_prev > 0))
          ++sign_changes;
        if (std::abs(dr) > 1e-9) dr_prev = dr;
        r_prev = r;
      }
      CHECK(sign_changes <= 1);  // up, then down: one turn at the start of braking
      CHECK(double(plant.speed()) == 0);
      CHECK(double(plant.yaw_rate()) == 0);
      CHECK(double(plant.lateral_velocity()) == 0);
      const Pose2<S> stopped = plant.true_pose();
      for (int k = 0; k < 5; ++k) plant.drive(S(delta), S(-1), S(dt));
      CHECK(plant.true_pose().x == stopped.x);
      CHECK(plant.true_pose().y == stopped.y);
    }
  }
}

TEST_CASE("single-track plant: the swept check's arcs between internal steps stay on the motion",
          "[sim][single_track]") {
  // A step steer's transient: the arc through two consecutive internal-step poses against the
  // pose a plant with internal steps half as long reaches in the middle.
  for (const StCar& car : {st_bmw, st_f1tenth}) {
    const double v = car.lr > 1 ? 25.0 : 5.0, delta = car.lr > 1 ? 0.03 : 0.1, dt = 0.05;
    PlantSettings<double> ps;
    ps.vehicle = st_vehicle<double>(car);
    ps.model = PlantModel::single_track;
    PlantSettings<double> fine = ps;
    fine.internal_step = dt / 20;  // the default is dt / 10
    Plant<double> a(ps), b(fine);
    a.reset(Pose2<double>{}, 0, v);
    b.reset(Pose2<double>{}, 0, v);
    double worst = 0;
    for (int k = 0; k < 20; ++k) {
      Pose2<double> start = a.true_pose();
      a.step(delta, v, dt);
      b.step(delta, v, dt);
      const auto& pa = a.substep_poses();
      const auto& pb = b.substep_poses();
      REQUIRE(pa.size() == 10);
      REQUIRE(pb.size() == 20);
      for (std::size_t i = 0; i < pa.size(); ++i) {
        const Pose2<double> from = i == 0 ? start : pa[i - 1];
        // the arc of detail/swept.hpp: chord turned by half the heading change
        const double dpsi = std::remainder(pa[i].yaw - from.yaw, 2 * pathmpc_test::kPi);
        const double cx = pa[i].x - from.x, cy = pa[i].y - from.y;
        const double half = dpsi / 2,
                     ratio = std::abs(half) > 0 ? std::sin(half / 2) / std::sin(half) : 0.5;
        const double turn = -half / 2, c = std::cos(turn), s = std::sin(turn);
        const double mx = from.x + ratio * (c * cx - s * cy),
                     my = from.y + ratio * (s * cx + c * cy);
        const Pose2<double>& mid = pb[2 * i];
        // the body's corners: the heading's error times the reach, plus the position's
        const double reach = car.length;
        const double yaw_err =
            std::abs(std::remainder(from.yaw + half - mid.yaw, 2 * pathmpc_test::kPi));
        worst = std::max(worst, std::hypot(mx - mid.x, my - mid.y) + reach * yaw_err);
      }
    }
    INFO(car.name << ": worst body-point deviation " << worst << " m");
    CHECK(worst < 1e-3);
  }
}

TEMPLATE_TEST_CASE("kinematic plant: yaw rate, no lateral velocity, the grip its motion needs",
                   "[sim][single_track]", float, double) {
  using S = TestType;
  PlantSettings<S> ps;  // the default model: kinematic
  REQUIRE(ps.model == PlantModel::kinematic);
  REQUIRE(ps.tyre == TyreModel::linear);
  Plant<S> plant(ps);
  const S delta = S(0.25), v = S(1.2);
  plant.reset(Pose2<S>{}, delta);
  CHECK(plant.grip_usage() == 0);
  plant.step(delta, v, S(0.05));
  const double l = double(ps.vehicle.wheelbase);
  const double r = double(v) * std::tan(double(delta)) / l;
  CHECK(double(plant.yaw_rate()) == Approx(r).epsilon(1e-5));
  CHECK(double(plant.measured_yaw_rate()) == double(plant.yaw_rate()));
  CHECK(plant.lateral_velocity() == 0);
  CHECK(plant.measured_lateral_velocity() == 0);
  // a_y = v r; the front axle carries l_r / l of it on l_r / l of the weight: a_y / (mu g)
  CHECK(double(plant.grip_usage()) ==
        Approx(double(v) * r / (double(ps.vehicle.friction) * st_g)).epsilon(1e-5));
  // braking at 3 m/s^2 moves load to the front: the rear axle's share of its grip grows to
  // a_y (l_f / l) / (mu (g l_f - 3 h) / l), largest in the first internal step (the fastest,
  // at its mean speed v - 3 h_int / 2)
  Plant<S> braking(ps);
  braking.reset(Pose2<S>{}, delta, v);
  braking.drive(delta, S(-3), S(0.05));
  const double v1 = double(v) - 3 * 0.005 / 2, lf = l - double(ps.vehicle.cg_to_rear_axle);
  const double a_y = v1 * v1 * std::tan(double(delta)) / l;
  CHECK(double(braking.grip_usage()) ==
        Approx(a_y / (double(ps.vehicle.friction) * (st_g - 3 * double(ps.vehicle.cg_height) / lf)))
            .epsilon(1e-4));
}

TEST_CASE("plant: yaw-rate and lateral-velocity noise, drawn after the pose's and the speed's",
          "[sim][single_track]") {
  PlantSettings<double> quiet;
  quiet.model = PlantModel::single_track;
  quiet.noise_lateral = 0.01;
  quiet.noise_yaw = 0.01;
  quiet.noise_speed = 0.05;
  PlantSettings<double> noisy = quiet;
  noisy.noise_yaw_rate = 0.02;
  noisy.noise_lateral_velocity = 0.03;
  Plant<double> a(quiet), b(noisy);
  a.reset(Pose2<double>{}, 0.1, 2.0);
  b.reset(Pose2<double>{}, 0.1, 2.0);
  // the first measurement draws the pose's and the speed's noise first (later ones follow on
  // from b's extra draws)
  CHECK(a.measured_pose().x == b.measured_pose().x);
  CHECK(a.measured_pose().yaw == b.measured_pose().yaw);
  CHECK(a.measured_speed() == b.measured_speed());
  const int n = 4000;
  double sum_r = 0, sum_r2 = 0, sum_v = 0, sum_v2 = 0;
  for (int k = 0; k < n; ++k) {
    const double delta = 0.1 * std::sin(0.01 * k);
    a.drive(delta, 0.0, 0.02);
    b.drive(delta, 0.0, 0.02);
    REQUIRE(a.true_pose().x == b.true_pose().x);   // the noise does not touch the motion
    CHECK(a.measured_yaw_rate() == a.yaw_rate());  // no noise of its own
    CHECK(a.measured_lateral_velocity() == a.lateral_velocity());
    const double er = b.measured_yaw_rate() - b.yaw_rate();
    const double ev = b.measured_lateral_velocity() - b.lateral_velocity();
    sum_r += er, sum_r2 += er * er, sum_v += ev, sum_v2 += ev * ev;
  }
  CHECK(std::abs(sum_r / n) < 4 * 0.02 / std::sqrt(n));
  CHECK(std::abs(sum_v / n) < 4 * 0.03 / std::sqrt(n));
  CHECK(std::sqrt(sum_r2 / n) == Approx(0.02).epsilon(0.05));
  CHECK(std::sqrt(sum_v2 / n) == Approx(0.03).epsilon(0.05));
  noisy.noise_yaw_rate = -1;
  CHECK_THROWS_WITH(Plant<double>(noisy), Catch::Contains("PlantSettings.noise_yaw_rate"));
}

TEST_CASE("single-track plant: step() and drive() allocate nothing", "[sim][single_track]") {
  PlantSettings<double> ps;
  ps.model = PlantModel::single_track;
  ps.tyre = TyreModel::magic_formula;
  Plant<double> plant(ps);
  plant.reset(Pose2<double>{}, 0.0, 0.0);
  plant.drive(0.1, 1.0, 0.05);  // the substep storage is sized by the first step
  const long before = pathmpc_test::heap_allocations();
  for (int k = 0; k < 50; ++k) plant.drive(0.2, 1.0, 0.05);
  for (int k = 0; k < 50; ++k) plant.step(-0.2, 2.0, 0.05);
  CHECK(pathmpc_test::heap_allocations() == before);
  CHECK(std::isfinite(plant.grip_usage()));
}
