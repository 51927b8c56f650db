// Tests of pathmpc::FrenetProjector and frenet_to_pose: round trips on curved open and closed
// paths, warm-started marching (across the seam), brute-force agreement, statuses, ambiguity,
// settings validation, a real race track, and no allocation in project().
#include <pathmpc/frenet.hpp>
#include <pathmpc/path_csv.hpp>

#include "test_helpers.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <string>
#include <type_traits>

// ---- allocation counter: every operator new of this test program goes through here -----------
// (GCC sees malloc/free inside the replacement operators and warns of a mismatch that is not one.)
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  ++g_allocations;
  return std::malloc(n == 0 ? 1 : n);
}
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

using Catch::Matchers::Contains;
using pathmpc::FrenetProjector;
using pathmpc::FrenetState;
using pathmpc::Index;
using pathmpc::MatrixX;
using pathmpc::Pose2;
using pathmpc::ProjectionSettings;
using pathmpc::ProjectionStatus;
using pathmpc::ReferencePath;

namespace {

using pathmpc_test::kPi;
using pathmpc_test::tol;

template <typename T>
ReferencePath<T> sinusoid(double A = 1.0, double lambda = 2.0, double X = 20.0, double dx = 0.25) {
  const int N = static_cast<int>(std::lround(X / dx)) + 1;
  MatrixX<T> w(N, 2);
  for (int i = 0; i < N; ++i) {
    w(i, 0) = T(dx * i);
    w(i, 1) = T(A * std::sin(dx * i / lambda));
  }
  return ReferencePath<T>(w);
}

template <typename T>
ReferencePath<T> ellipse(double a = 6.0, double b = 3.0, int N = 80) {
  MatrixX<T> w(N, 2);
  for (int i = 0; i < N; ++i) {
    const double t = 2.0 * kPi * i / N;
    w(i, 0) = T(a * std::cos(t));
    w(i, 1) = T(b * std::sin(t));
  }
  return ReferencePath<T>(w, true);
}

/// Signed difference of two arc lengths on a path (closed: the short way round).
template <typename T>
double ds(const ReferencePath<T>& p, double a, double b) {
  double d = a - b;
  if (p.closed()) {
    const double L = double(p.length());
    d = std::remainder(d, L);
  }
  return d;
}

template <typename T>
double pose_error(const Pose2<T>& a, const Pose2<T>& b) {
  return std::hypot(double(a.x) - double(b.x), double(a.y) - double(b.y));
}

/// Round trips f -> pose -> f and pose -> f -> pose on random states inside the validity region.
template <typename T>
void round_trips(const ReferencePath<T>& path, double s_lo, double s_hi, double ey_max,
                 std::uint64_t salt) {
  auto g = pathmpc_test::rng(salt);
  ProjectionSettings<T> settings;
  settings.max_distance = T(2 * ey_max);
  FrenetProjector<T> proj(path, settings);
  const double tp = tol<T>(1e-9, 2e-4);  // [m]
  const double ta = tol<T>(1e-9, 2e-4);  // [rad]
  for (int k = 0; k < 500; ++k) {
    FrenetState<T> f;
    f.s = T(pathmpc_test::uniform(g, s_lo, s_hi));
    f.e_y = T(pathmpc_test::uniform(g, -ey_max, ey_max));
    f.e_psi = T(pathmpc_test::uniform(g, -3.0, 3.0));
    const Pose2<T> pose = pathmpc::frenet_to_pose(path, f);
    proj.reset();  // a global search: no help from the known s
    const auto r = proj.project(pose);
    REQUIRE(r.status == ProjectionStatus::ok);
    CHECK(std::abs(ds(path, double(r.state.s), double(f.s))) <= tp);
    CHECK(std::abs(double(r.state.e_y) - double(f.e_y)) <= tp);
    CHECK(std::abs(pathmpc::wrap_angle(double(r.state.e_psi) - double(f.e_psi))) <= ta);
    CHECK(std::abs(double(r.distance) - std::abs(double(f.e_y))) <= tp);
    // And back: frenet_to_pose(project(p)) == p.
    const Pose2<T> back = pathmpc::frenet_to_pose(path, r.state);
    CHECK(pose_error(back, pose) <= tp);
    CHECK(std::abs(pathmpc::wrap_angle(double(back.yaw) - double(pose.yaw))) <= ta);
    // An explicit warm start near the answer gives the same point.
    const auto r2 = proj.project(pose, T(double(f.s) + pathmpc_test::uniform(g, -1.0, 1.0)));
    REQUIRE(r2.status == ProjectionStatus::ok);
    CHECK_FALSE(r2.used_global_search);
    CHECK(std::abs(ds(path, double(r2.state.s), double(f.s))) <= tp);
  }
}

}  // namespace

TEMPLATE_TEST_CASE("round trip pose <-> Frenet on an open sinusoid", "[frenet]", float, double) {
  using T = TestType;
  const auto path = sinusoid<T>();  // |kappa| <= A / lambda^2 = 0.25: radius >= 4 m
  round_trips(path, 0.5, double(path.length()) - 0.5, 1.5, 1);
}

TEMPLATE_TEST_CASE("round trip pose <-> Frenet on a closed ellipse, also across the seam",
                   "[frenet]", float, double) {
  using T = TestType;
  const auto path = ellipse<T>();  // |kappa| <= a / b^2 = 2/3: radius >= 1.5 m
  round_trips(path, 0.0, double(path.length()), 0.6, 2);
  round_trips(path, -0.7, 0.7, 0.6, 3);  // s around the seam, negative s included
}

TEMPLATE_TEST_CASE("random poses: project then frenet_to_pose returns the pose", "[frenet]", float,
                   double) {
  using T = TestType;
  const auto path = sinusoid<T>();
  ProjectionSettings<T> settings;
  settings.max_distance = T(1.5);
  FrenetProjector<T> proj(path, settings);
  auto g = pathmpc_test::rng(4);
  for (int k = 0; k < 500; ++k) {
    // Poses within 1.2 m above/below the curve y = sin(x / 2), any heading.
    const double x = pathmpc_test::uniform(g, 1.0, 19.0);
    Pose2<T> pose;
    pose.x = T(x);
    pose.y = T(std::sin(x / 2.0) + pathmpc_test::uniform(g, -1.2, 1.2));
    pose.yaw = T(pathmpc_test::uniform(g, -kPi, kPi));
    const auto r = proj.project(pose);
    REQUIRE(r.status == ProjectionStatus::ok);
    const Pose2<T> back = pathmpc::frenet_to_pose(path, r.state);
    CHECK(pose_error(back, pose) <= tol<T>(1e-9, 2e-4));
    CHECK(std::abs(pathmpc::wrap_angle(double(back.yaw) - double(pose.yaw))) <=
          tol<T>(1e-12, 1e-6));
  }
}

TEMPLATE_TEST_CASE("warm-started projection of a pose marching along the path", "[frenet]", float,
                   double) {
  using T = TestType;
  const double tp = tol<T>(1e-9, 2e-4);
  SECTION("closed ellipse, three laps across the seam") {
    const auto path = ellipse<T>();
    FrenetProjector<T> proj(path);
    const double L = double(path.length());
    int global = 0;
    for (int k = 0; k < int(3 * L / 0.3); ++k) {
      FrenetState<T> f;
      f.s = T(0.3 * k);  // unwrapped: several laps
      f.e_y = T(0.5 * std::sin(0.1 * k));
      f.e_psi = T(0.3 * std::cos(0.05 * k));
      const Pose2<T> pose = pathmpc::frenet_to_pose(path, f);
      const auto r = proj.project(pose);
      REQUIRE(r.status == ProjectionStatus::ok);
      global += r.used_global_search ? 1 : 0;
      CHECK(r.state.s >= T(0));
      CHECK(r.state.s < path.length());
      CHECK(std::abs(ds(path, double(r.state.s), double(f.s))) <= tp);
      CHECK(std::abs(double(r.state.e_y) - double(f.e_y)) <= tp);
      CHECK(pose_error(pathmpc::frenet_to_pose(path, r.state), pose) <= tp);
      CHECK(r.iterations <= proj.settings().max_iterations);
    }
    CHECK(global == 1);  // only the first call, which has no warm start
  }
  SECTION("open sinusoid, start to end") {
    const auto path = sinusoid<T>();
    FrenetProjector<T> proj(path);
    int global = 0;
    for (double s = 0.1; s < double(path.length()) - 0.1; s += 0.25) {
      const FrenetState<T> f{T(s), T(0.8 * std::cos(s)), T(0.1)};
      const Pose2<T> pose = pathmpc::frenet_to_pose(path, f);
      const auto r = proj.project(pose);
      REQUIRE(r.status == ProjectionStatus::ok);
      global += r.used_global_search ? 1 : 0;
      CHECK(std::abs(double(r.state.s) - s) <= tp);
      CHECK(pose_error(pathmpc::frenet_to_pose(path, r.state), pose) <= tp);
    }
    CHECK(global == 1);
  }
}

TEMPLATE_TEST_CASE("projection agrees with brute-force dense sampling", "[frenet]", float, double) {
  using T = TestType;
  const auto open = sinusoid<T>(1.5, 1.5, 15.0, 0.3);
  const auto closed = ellipse<T>(5.0, 2.0, 50);
  auto g = pathmpc_test::rng(7);
  for (const ReferencePath<T>* path : {&open, &closed}) {
    FrenetProjector<T> proj(*path);
    const double L = double(path->length());
    const double step = 1e-3;  // [m] brute-force sampling
    const int M = static_cast<int>(L / step);
    for (int k = 0; k < 40; ++k) {
      // A random point near the path: a random path point moved by up to 0.8 m in any direction.
      const auto c = path->position(T(pathmpc_test::uniform(g, 0.3, L - 0.3)));
      const double ang = pathmpc_test::uniform(g, -kPi, kPi),
                   rad = pathmpc_test::uniform(g, 0, 0.8);
      const Pose2<T> pose{T(double(c.x()) + rad * std::cos(ang)),
                          T(double(c.y()) + rad * std::sin(ang)), T(0)};
      double best = 1e300, s_best = 0;
      for (int i = 0; i <= M; ++i) {
        const double s = L * i / M;
        const auto q = path->position(T(s));
        const double d = std::hypot(double(q.x()) - double(pose.x), double(q.y()) - double(pose.y));
        if (d < best) {
          best = d;
          s_best = s;
        }
      }
      proj.reset();
      const auto r = proj.project(pose);
      if (r.status != ProjectionStatus::ok) {
        // Only an open path's ends can be beyond; the points are chosen away from them.
        FAIL("status " << pathmpc::to_string(r.status));
      }
      // The sampled minimum is never below the true one d*, and a sample lies within step/2 of
      // the foot: best^2 <= d*^2 + (step/2)^2 (1 + |kappa| d*)^2, with |kappa| d* < 1 here.
      const double d = double(r.distance);
      CHECK(d <= best + tol<T>(1e-12, 1e-5));
      CHECK(d * d >= best * best - step * step - tol<T>(1e-12, 1e-5));
      // The same foot point (up to the sampling step; a near-tie would be a legitimate miss,
      // these random points are not within the path's medial axis region).
      CHECK(std::abs(ds(*path, double(r.state.s), s_best)) <= 2 * step + tol<T>(0, 1e-4));
    }
  }
}

TEMPLATE_TEST_CASE("statuses: too far, before start, beyond end, invalid input", "[frenet]", float,
                   double) {
  using T = TestType;
  const double tp = tol<T>(1e-12, 1e-5);
  MatrixX<T> w(2, 2);
  w << T(0), T(0), T(10), T(0);
  const ReferencePath<T> line(w);
  FrenetProjector<T> proj(line);  // max_distance 1 m
  SECTION("too far from the path") {
    const auto r = proj.project(Pose2<T>{T(5), T(3), T(0)});
    CHECK(r.status == ProjectionStatus::too_far_from_path);
    CHECK(std::abs(double(r.distance) - 3.0) <= tp);
    CHECK(std::abs(double(r.state.s) - 5.0) <= tp);  // the best state is still reported
    CHECK(std::abs(double(r.state.e_y) - 3.0) <= tp);
    CHECK_FALSE(proj.has_warm_start());  // not a usable result
    const auto e = ellipse<T>();
    FrenetProjector<T> pe(e);
    const auto c = pe.project(Pose2<T>{T(0), T(0), T(0)});  // centre: 3 m from the ellipse
    CHECK(c.status == ProjectionStatus::too_far_from_path);
    CHECK(std::abs(double(c.distance) - 3.0) <= 1e-4);
  }
  SECTION("before the start of an open path") {
    const Pose2<T> pose{T(-0.5), T(0.3), T(0.2)};
    const auto r = proj.project(pose);
    CHECK(r.status == ProjectionStatus::before_start);
    CHECK(std::abs(double(r.state.s) + 0.5) <= tp);  // on the start tangent, behind the start
    CHECK(std::abs(double(r.state.e_y) - 0.3) <= tp);
    CHECK(std::abs(double(r.state.e_psi) - 0.2) <= tp);
    CHECK(std::abs(double(r.distance) - std::hypot(0.5, 0.3)) <= tp);  // to the start point
    CHECK(pose_error(pathmpc::frenet_to_pose(line, r.state), pose) <= tp);
    // Farther than max_distance from the start point: too far takes precedence.
    CHECK(proj.project(Pose2<T>{T(-2), T(0.5), T(0)}).status ==
          ProjectionStatus::too_far_from_path);
  }
  SECTION("beyond the end of an open path") {
    const Pose2<T> pose{T(10.4), T(-0.2), T(0)};
    const auto r = proj.project(pose, T(9));
    CHECK(r.status == ProjectionStatus::beyond_end);
    CHECK(std::abs(double(r.state.s) - 10.4) <= tp);
    CHECK(std::abs(double(r.state.e_y) + 0.2) <= tp);
    CHECK(pose_error(pathmpc::frenet_to_pose(line, r.state), pose) <= tp);
    // A curved path: a pose beyond the end along the end tangent, offset to the left.
    const auto sine = sinusoid<T>();
    FrenetProjector<T> ps(sine);
    const FrenetState<T> f{sine.length() + T(0.4), T(0.3), T(-0.1)};
    const Pose2<T> p2 = pathmpc::frenet_to_pose(sine, f);
    const auto r2 = ps.project(p2);
    CHECK(r2.status == ProjectionStatus::beyond_end);
    CHECK(std::abs(double(r2.state.s) - double(f.s)) <= tol<T>(1e-12, 1e-4));
    CHECK(std::abs(double(r2.state.e_y) - 0.3) <= tol<T>(1e-12, 1e-4));
    CHECK(pose_error(pathmpc::frenet_to_pose(sine, r2.state), p2) <= tol<T>(1e-12, 1e-4));
  }
  SECTION("NaN or Inf input") {
    const T nan = std::numeric_limits<T>::quiet_NaN();
    const T inf = std::numeric_limits<T>::infinity();
    REQUIRE(proj.project(Pose2<T>{T(2), T(0.1), T(0)}).status == ProjectionStatus::ok);
    const T warm = proj.warm_start();
    CHECK(proj.project(Pose2<T>{nan, T(0), T(0)}).status == ProjectionStatus::invalid_input);
    CHECK(proj.project(Pose2<T>{T(1), inf, T(0)}).status == ProjectionStatus::invalid_input);
    CHECK(proj.project(Pose2<T>{T(1), T(0), nan}).status == ProjectionStatus::invalid_input);
    CHECK(proj.project(Pose2<T>{T(1), T(0), T(0)}, nan).status == ProjectionStatus::invalid_input);
    CHECK(proj.warm_start() == warm);  // unchanged by the failures
    proj.reset();
    CHECK(proj.project(Pose2<T>{nan, T(0), T(0)}).status == ProjectionStatus::invalid_input);
  }
}

TEST_CASE("to_string names every status", "[frenet]") {
  CHECK(std::string(pathmpc::to_string(ProjectionStatus::ok)) == "ok");
  CHECK(std::string(pathmpc::to_string(ProjectionStatus::too_far_from_path)) ==
        "too_far_from_path");
  CHECK(std::string(pathmpc::to_string(ProjectionStatus::before_start)) == "before_start");
  CHECK(std::string(pathmpc::to_string(ProjectionStatus::beyond_end)) == "beyond_end");
  CHECK(std::string(pathmpc::to_string(ProjectionStatus::invalid_input)) == "invalid_input");
}

TEST_CASE("settings are validated with the field and value in the message", "[frenet]") {
  ProjectionSettings<double> s;
  CHECK_NOTHROW(s.validate());
  s.max_distance = 0;
  CHECK_THROWS_WITH(
      s.validate(),
      Contains("ProjectionSettings.max_distance: must be > 0 (inf: no check), got 0"));
  s.max_distance = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(
      s.validate(),
      Contains("ProjectionSettings.max_distance: must be > 0 (inf: no check), got nan"));
  s.max_distance = std::numeric_limits<double>::infinity();  // allowed: no distance check
  CHECK_NOTHROW(s.validate());
  s.search_window = -1;
  CHECK_THROWS_WITH(s.validate(),
                    Contains("ProjectionSettings.search_window: must be finite and > 0, got -1"));
  s.search_window = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(s.validate(),
                    Contains("ProjectionSettings.search_window: must be finite and > 0, got inf"));
  s.search_window = 2;
  s.max_iterations = 0;
  CHECK_THROWS_WITH(s.validate(), Contains("ProjectionSettings.max_iterations: must be in [1, 100] "
                                           "(limits::max_projection_iterations), got 0"));
  const auto path = ellipse<double>();
  CHECK_THROWS_AS(FrenetProjector<double>(path, s), std::invalid_argument);
  const ReferencePath<double> empty;
  CHECK_THROWS_WITH(FrenetProjector<double>(empty), Contains("the path is empty"));
}

TEST_CASE("an ambiguous pose keeps the warm-start branch", "[frenet]") {
  // A thin ellipse: the centre is 1 m from both long sides (at s = L/4 and 3L/4).
  const auto path = ellipse<double>(6.0, 1.0, 120);
  ProjectionSettings<double> st;
  st.max_distance = 2.0;
  FrenetProjector<double> proj(path, st);
  const double L = path.length();
  const Pose2<double> centre{0.0, 0.0, 0.0};
  const auto top = proj.project(centre, 0.25 * L + 0.5);
  const auto bottom = proj.project(centre, 0.75 * L - 0.5);
  REQUIRE(top.status == ProjectionStatus::ok);
  REQUIRE(bottom.status == ProjectionStatus::ok);
  CHECK(std::abs(top.state.s - 0.25 * L) <= 1e-9);
  CHECK(std::abs(bottom.state.s - 0.75 * L) <= 1e-9);
  // Driving counter-clockwise, the inside (the centre) is on the left of both sides.
  CHECK(top.state.e_y == Approx(1.0).margin(1e-6));
  CHECK(bottom.state.e_y == Approx(1.0).margin(1e-6));
  CHECK_FALSE(top.used_global_search);
  CHECK_FALSE(bottom.used_global_search);
}

TEST_CASE("global fallback, reset and set_path", "[frenet]") {
  const auto path = ellipse<double>();
  const double L = path.length();
  FrenetProjector<double> proj(path);
  const Pose2<double> p0 = pathmpc::frenet_to_pose(path, FrenetState<double>{1.0, 0.1, 0.0});
  const Pose2<double> far = pathmpc::frenet_to_pose(path, FrenetState<double>{0.5 * L, -0.2, 0.0});
  REQUIRE(proj.project(p0).used_global_search);  // no warm start yet
  CHECK_FALSE(proj.project(p0).used_global_search);
  // A jump half a lap away: the local window cannot hold it, the global scan finds it.
  const auto r = proj.project(far);
  CHECK(r.status == ProjectionStatus::ok);
  CHECK(r.used_global_search);
  CHECK(std::abs(r.state.s - 0.5 * L) <= 1e-9);
  CHECK(std::abs(r.state.e_y + 0.2) <= 1e-9);
  // Without the fallback the same jump is a failure that leaves the warm start alone.
  ProjectionSettings<double> local_only;
  local_only.global_fallback = false;
  FrenetProjector<double> lp(path, local_only);
  const auto a = lp.project(p0, 1.0);
  REQUIRE(a.status == ProjectionStatus::ok);
  const auto b = lp.project(far);
  CHECK(b.status == ProjectionStatus::too_far_from_path);
  CHECK_FALSE(b.used_global_search);
  CHECK(lp.warm_start() == a.state.s);
  // reset(): the next call searches globally.
  proj.reset();
  CHECK_FALSE(proj.has_warm_start());
  CHECK(proj.project(p0).used_global_search);
  // set_path(): new path, warm start forgotten.
  const auto other = sinusoid<double>();
  proj.set_path(other);
  CHECK_FALSE(proj.has_warm_start());
  CHECK(&proj.path() == &other);
  const Pose2<double> q = pathmpc::frenet_to_pose(other, FrenetState<double>{7.0, 0.3, 0.0});
  const auto rq = proj.project(q);
  CHECK(rq.status == ProjectionStatus::ok);
  CHECK(std::abs(rq.state.s - 7.0) <= 1e-9);
}

TEMPLATE_TEST_CASE("project() and evaluate() do not allocate", "[frenet]", float, double) {
  using T = TestType;
  const auto path = ellipse<T>();
  FrenetProjector<T> proj(path);
  const Pose2<T> p0 = pathmpc::frenet_to_pose(path, FrenetState<T>{T(1), T(0.1), T(0)});
  const Pose2<T> p1 = pathmpc::frenet_to_pose(path, FrenetState<T>{T(20), T(0.1), T(0)});
  const long before = g_allocations.load();
  T acc = 0;
  acc += proj.project(p0).state.s;                          // global (first)
  acc += proj.project(p0).state.s;                          // local
  acc += proj.project(p1).state.s;                          // local fails, global
  acc += proj.project(p1, T(3)).state.s;                    // explicit guess
  acc += proj.project(Pose2<T>{T(0), T(0), T(0)}).state.s;  // too far
  acc += path.evaluate(T(3)).x + path.frame(T(-4)).x + path.position(T(100)).x();
  acc += pathmpc::frenet_to_pose(path, FrenetState<T>{T(2), T(0.1), T(0)}).x;
  const long after = g_allocations.load();
  CHECK(after == before);
  CHECK(std::isfinite(acc));
}

TEMPLATE_TEST_CASE("real track: Monza waypoints project onto the path with e_y ~ 0", "[frenet]",
                   float, double) {
  using T = TestType;
  const std::string file = std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/Monza.csv";
  for (double scale : {0.1, 1.0}) {
    const auto data = pathmpc::read_path_csv_file<T>(file, T(scale));
    const ReferencePath<T> path(data.xy, true);
    ProjectionSettings<T> settings;
    settings.search_window = T(10 * scale);  // waypoints are 5 m (scale 1) apart
    FrenetProjector<T> marching(path, settings), fresh(path, settings);
    const double t_ey = tol<T>(1e-9, 5e-4) * scale * 10;  // float: coordinates up to ~1 km
    int global = 0;
    for (Index i = 0; i < data.xy.rows(); ++i) {
      const Pose2<T> pose{data.xy(i, 0), data.xy(i, 1), T(0)};
      const auto r = marching.project(pose);
      REQUIRE(r.status == ProjectionStatus::ok);
      global += r.used_global_search ? 1 : 0;
      CHECK(std::abs(double(r.state.e_y)) <= t_ey);
      CHECK(std::abs(ds(path, double(r.state.s), double(path.waypoint_s(i)))) <= t_ey * 10);
      if (i % 50 == 0) {  // a global search from scratch finds the same point
        fresh.reset();
        const auto g = fresh.project(pose);
        REQUIRE(g.status == ProjectionStatus::ok);
        CHECK(std::abs(ds(path, double(g.state.s), double(r.state.s))) <= t_ey * 10);
      }
    }
    CHECK(global == 1);
  }
}

TEST_CASE("projection timing (informational)", "[.][timing]") {
  const std::string file = std::string(PATHMPC_TEST_DATA_DIR) + "/tracks/Monza.csv";
  const auto path = pathmpc::load_path_csv<double>(file, true, 0.1);
  FrenetProjector<double> proj(path);
  const int M = 200000;
  double acc = 0;
  std::vector<Pose2<double>> poses(M);
  for (int i = 0; i < M; ++i) {
    poses[i] = pathmpc::frenet_to_pose(
        path, FrenetState<double>{0.0025 * i, 0.2 * std::sin(0.01 * i), 0.1});
  }
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < M; ++i) acc += proj.project(poses[i]).state.s;
  auto t1 = std::chrono::steady_clock::now();
  std::printf("warm-started project: %.1f ns per call\n",
              std::chrono::duration<double, std::nano>(t1 - t0).count() / M);
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 2000; ++i) {
    proj.reset();
    acc += proj.project(poses[i * 97]).state.s;
  }
  t1 = std::chrono::steady_clock::now();
  std::printf("global project (Monza 1:10, %ld pieces): %.1f us per call (checksum %g)\n",
              static_cast<long>(path.num_segments()),
              std::chrono::duration<double, std::micro>(t1 - t0).count() / 2000, acc);
  SUCCEED();
}

// Found by tests/fuzz (fuzz_path_csv, regressions/path_csv/projection_hairpin_missed.csv): the
// path turns back towards the pose inside the neighbour interval of the best global sample, so g
// has the same sign at both ends of it; the projection used to return the sample itself (0.17 m
// away, not a stationary point) for a pose lying exactly on the path.
TEST_CASE("global search finds a point on the path next to a hairpin", "[frenet]") {
  pathmpc::MatrixX<double> wp(4, 2);
  wp << 1.0, 0.1, 4.0, 2.0, 3.0, 0.9, 4.0, 1.2;
  const pathmpc::ReferencePath<double> path(wp);
  const double s = 0.5 * path.length();
  const pathmpc::PathPoint<double> on = path.evaluate(s);
  pathmpc::FrenetProjector<double> projector(path);
  const auto r = projector.project(pathmpc::Pose2<double>{on.x, on.y, on.heading});
  CHECK(r.status == pathmpc::ProjectionStatus::ok);
  CHECK(r.distance < 1e-9);
  CHECK(std::abs(r.state.s - s) < 1e-9);
  CHECK(std::abs(r.state.e_y) < 1e-9);
}

TEST_CASE("usable(ProjectionStatus): a state on the path or on its end tangents", "[frenet]") {
  using pathmpc::ProjectionStatus;
  CHECK(usable(ProjectionStatus::ok));
  CHECK(usable(ProjectionStatus::before_start));
  CHECK(usable(ProjectionStatus::beyond_end));
  CHECK_FALSE(usable(ProjectionStatus::too_far_from_path));
  CHECK_FALSE(usable(ProjectionStatus::invalid_input));
}

// wrap_angle() returns an angle already in (-pi, pi] exactly (the fmod round trip rounded small
// angles) and maps others into it, equal modulo 2 pi to a long double reference.
TEMPLATE_TEST_CASE("wrap_angle keeps angles in range and wraps the others", "[frenet]", float,
                   double) {
  using S = TestType;
  const S pi = pathmpc::pi<S>();
  for (const S a : {S(0), S(1e-30), S(-1e-30), S(0.3), S(-2.5), pi, std::nextafter(-pi, S(0))})
    CHECK(pathmpc::wrap_angle(a) == a);
  CHECK(pathmpc::wrap_angle(-pi) == pi);
  const long double two_pi = 2 * 3.14159265358979323846264338327950288L;
  for (const S a : {S(4), S(-4), S(7.5), S(-100.25), S(1e4), S(2) * pi, S(-3) * pi}) {
    const S w = pathmpc::wrap_angle(a);
    INFO("a = " << a << ", wrapped " << w);
    CHECK((w > -pi && w <= pi));
    const long double turns = ((long double)a - (long double)w) / two_pi;
    const long double per_unit = std::is_same<S, float>::value ? 1e-6L : 1e-15L;
    CHECK(std::abs(turns - std::round(turns)) <= per_unit * (1 + std::abs((long double)a)));
  }
}

// frenet_to_pose() (from the unit tangent) against the pose from the heading's sine and cosine of
// ReferencePath::evaluate(), on a curved path and beyond its ends.
TEMPLATE_TEST_CASE("frenet_to_pose agrees with the heading's sine and cosine", "[frenet]", float,
                   double) {
  using S = TestType;
  pathmpc::MatrixX<S> wp(9, 2);
  for (int i = 0; i < 9; ++i) wp.row(i) << S(i), S(std::sin(0.8 * i));
  const pathmpc::ReferencePath<S> path(wp);
  const double tol = std::is_same<S, float>::value ? 2e-5 : 1e-12;
  for (double s = -0.5; s <= double(path.length()) + 0.5; s += 0.37) {
    const pathmpc::FrenetState<S> f{S(s), S(0.3 * std::cos(s)), S(0.4 * std::sin(2 * s))};
    const pathmpc::Pose2<S> p = pathmpc::frenet_to_pose(path, f);
    const pathmpc::PathPoint<S> e = path.evaluate(f.s);
    const double h = double(e.heading);
    INFO("s = " << s);
    CHECK(std::abs(double(p.x) - (double(e.x) - double(f.e_y) * std::sin(h))) <= tol);
    CHECK(std::abs(double(p.y) - (double(e.y) + double(f.e_y) * std::cos(h))) <= tol);
    CHECK(std::abs(pathmpc::wrap_angle(double(p.yaw) - (h + double(f.e_psi)))) <= tol);
  }
}
