// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// The scene generator and the runner of `pathmpc-montecarlo` (montecarlo.hpp). The generator's
// rules are documented in docs/montecarlo.md ("How a scene is generated"); the comments below say
// which rule each piece implements.
#include "montecarlo.hpp"

#include <pathmpc/detail/geometry.hpp>
#include <pathmpc/frenet.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <system_error>
#include <thread>

namespace pathmpc {
namespace tools {
namespace montecarlo {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kStartS = 1.0;            // [m] the start's arc length on the path
constexpr double kMinDistance = 4.0;       // [m] shortest run (scenes without obstacles)
constexpr double kExitLength = 1.0;        // [m] driven after the last obstacle's rear edge
constexpr double kStartRoadMargin = 0.02;  // [m] the body starts this far inside the road
constexpr double kSteerBackHeadingRad = 60 * kDeg;  // the path turns back towards x beyond
const double kMinHeadingCos = std::cos(85 * kDeg);  // the fitted path's heading within +-85 deg
constexpr int kMaxAttempts = 100;                   // redraws before giving up on one element

/// Rounds to 1e-6 so that the scenario file reads well; every check uses the rounded value, so
/// the file is exactly the scene that was checked.
double r6(double v) { return std::round(v * 1e6) / 1e6; }
double r3(double v) { return std::round(v * 1e3) / 1e3; }

/// SplitMix64's finaliser: decorrelates nearby seeds before they seed the engine.
std::uint64_t mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A seeded stream of random numbers that is the same on every platform: std::mt19937_64 is fully
/// specified, the standard distributions are not, so the conversions are ours.
class Random {
 public:
  Random(std::uint64_t seed, std::uint64_t stream) : engine_(mix(mix(seed) ^ mix(~stream))) {}
  double unit() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * unit(); }
  double uniform(const Range& r) { return uniform(r.min, r.max); }
  double symmetric(double half) { return uniform(-half, half); }
  int integer(int lo, int hi) {  // [lo, hi]; the modulo bias is negligible for small ranges
    return lo + static_cast<int>(engine_() % static_cast<std::uint64_t>(hi - lo + 1));
  }
  bool coin() { return (engine_() >> 63) != 0; }

 private:
  std::mt19937_64 engine_;
};

enum Stream : std::uint64_t { kGeometry = 1, kMismatch = 2 };

/// The rectangle of an obstacle in the path frame: the ranges of s and e_y its outline covers.
struct FrenetExtent {
  double s_min{0}, s_max{0}, e_min{0}, e_max{0};
};

/// Samples the outline (5 points per edge) and projects every point; on a path whose radius is
/// >= min_turn_radius (>> the obstacle) this is exact to well below a millimetre.
FrenetExtent frenet_extent(FrenetProjector<double>& projector, const ObstacleSpec& o, double s0) {
  const pathmpc::detail::OrientedRectangle<double> rect{o.x_m, o.y_m, o.length_m, o.width_m,
                                                        o.yaw_deg * kDeg};
  const auto corners = pathmpc::detail::rectangle_corners(rect);
  FrenetExtent e{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                 std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (std::size_t c = 0; c < 4; ++c) {
    const Vector2<double>& a = corners[c];
    const Vector2<double>& b = corners[(c + 1) % 4];
    for (int k = 0; k < 5; ++k) {
      const Vector2<double> p = a + (b - a) * (k / 5.0);
      const ProjectionResult<double> r = projector.project(Pose2<double>{p.x(), p.y(), 0.0}, s0);
      e.s_min = std::min(e.s_min, r.state.s);
      e.s_max = std::max(e.s_max, r.state.s);
      e.e_min = std::min(e.e_min, r.state.e_y);
      e.e_max = std::max(e.e_max, r.state.e_y);
    }
  }
  return e;
}

/// The nearest arc length of the obstacle's outline within the lateral band [e_low, e_high] (the
/// body's lane): the outline sampled densely (50 points per edge), each piece between two samples
/// clipped to the band, linear between them; +inf when the outline does not meet the band. On a
/// curve a straight face's far ends lie nearer in arc length than its part in the lane.
double nearest_in_lane(FrenetProjector<double>& projector, const ObstacleSpec& o, double s0,
                       double e_low, double e_high) {
  const pathmpc::detail::OrientedRectangle<double> rect{o.x_m, o.y_m, o.length_m, o.width_m,
                                                        o.yaw_deg * kDeg};
  const auto corners = pathmpc::detail::rectangle_corners(rect);
  constexpr int per_edge = 50;
  std::array<double, 2> previous{0, 0};
  double nearest = std::numeric_limits<double>::infinity();
  for (int q = 0; q <= 4 * per_edge; ++q) {
    const Vector2<double>& a = corners[std::size_t(q / per_edge) % 4];
    const Vector2<double>& b = corners[std::size_t(q / per_edge + 1) % 4];
    const Vector2<double> p = a + (b - a) * ((q % per_edge) / double(per_edge));
    const FrenetState<double> f = projector.project(Pose2<double>{p.x(), p.y(), 0.0}, s0).state;
    const std::array<double, 2> here{f.s, f.e_y};
    if (q > 0) {
      // The piece previous-here within the band: its ends clamped to the band's offsets.
      const double lo = std::max(e_low, std::min(previous[1], here[1]));
      const double hi = std::min(e_high, std::max(previous[1], here[1]));
      const double span = here[1] - previous[1];
      for (const double e : {lo, hi}) {
        if (lo > hi) break;
        const double t = std::abs(span) > 0 ? (e - previous[1]) / span : 0.0;
        nearest =
            std::min(nearest, previous[0] + std::clamp(t, 0.0, 1.0) * (here[0] - previous[0]));
      }
    }
    previous = here;
  }
  return nearest;
}

/// The random path: equally spaced waypoints whose turn (curvature) is a bounded random walk, so
/// that it varies smoothly and the fitted spline follows it: curvature within 0.7 /
/// min_turn_radius, changed by at most half of that per waypoint, and steered back once the heading
/// is more than 60 deg off the x axis (so the path never turns back on itself: x grows along it).
/// The fitted spline is then checked every 5 cm (|curvature| <= 1 / min_turn_radius, heading within
/// +-85 deg of x); a path that fails is redrawn with a smaller bound.
struct PathDraw {
  std::vector<std::array<double, 2>> waypoints;
  ReferencePath<double> path;
};

/// The waypoints of one draw of the random walk.
MatrixX<double> walk_waypoints(Random& rng, double spacing, int n, double max_curvature) {
  MatrixX<double> xy(n, 2);
  double x = 0, y = 0, heading = 0, curvature = 0;
  for (int i = 0; i < n; ++i) {
    xy(i, 0) = r6(x);
    xy(i, 1) = r6(y);
    double change = rng.symmetric(0.5 * max_curvature);
    if (std::abs(heading) > kSteerBackHeadingRad)
      change -= std::copysign(0.5 * max_curvature, heading);
    curvature = std::clamp(curvature + change, -max_curvature, max_curvature);
    // The chord of an arc of this curvature over one spacing.
    x += spacing * std::cos(heading + 0.5 * curvature * spacing);
    y += spacing * std::sin(heading + 0.5 * curvature * spacing);
    heading += curvature * spacing;
  }
  return xy;
}

/// True when the fitted path keeps the curvature bound and the heading limit.
bool path_acceptable(const ReferencePath<double>& path, double min_turn_radius) {
  for (double s = 0; s <= path.length(); s += 0.05) {
    const PathPoint<double> p = path.evaluate(s);
    if (std::abs(p.curvature) * min_turn_radius > 1.0 || std::cos(p.heading) < kMinHeadingCos)
      return false;
  }
  return true;
}

PathDraw draw_path(Random& rng, const GeneratorSettings& g, double length, double road_left,
                   double road_right) {
  const double d = g.waypoint_spacing_m;
  const int n = static_cast<int>(std::ceil(length / d)) + 1;
  double max_curvature = 0.7 / g.min_turn_radius_m;
  for (int attempt = 0;; ++attempt) {
    const MatrixX<double> xy = walk_waypoints(rng, d, n, max_curvature);
    const VectorX<double> wr = VectorX<double>::Constant(n, road_right);
    const VectorX<double> wl = VectorX<double>::Constant(n, road_left);
    PathDraw p;
    p.path = ReferencePath<double>(xy, wr, wl, false);  // as scenario.cpp fits it
    if (path_acceptable(p.path, g.min_turn_radius_m)) {
      for (int i = 0; i < n; ++i) p.waypoints.push_back({xy(i, 0), xy(i, 1)});
      return p;
    }
    if (attempt >= 3) max_curvature *= 0.8;  // deterministic, and ends: a straight path passes
  }
}

/// The corridor band of the rear-axle centre beside an obstacle on its free side, as its middle:
/// between the obstacle + half the width + the margin and the road edge - half the width.
struct Passage {
  double s_max{0};   ///< [m] where the obstacle ends along the path
  double middle{0};  ///< [m] e_y of the middle of the free band
};

struct ObstacleDraw {
  ObstacleSpec spec;
  FrenetExtent extent;
  Passage passage;
};

/// The free-gap rule: the wider side between the obstacle and the road edge must be >= vehicle
/// width + 2 safety margin + gap_extra. Returns the passage on that side, or nothing.
std::optional<Passage> free_passage(const FrenetExtent& e, const GeneratorSettings& g,
                                    const VehicleParameters<double>& vehicle, double road_left,
                                    double road_right) {
  const double required = vehicle.width + 2 * g.safety_margin_m + g.gap_extra_m;
  const double gap_left = road_left - e.e_max;
  const double gap_right = e.e_min + road_right;
  if (std::max(gap_left, gap_right) < required) return std::nullopt;
  const double clear = vehicle.width / 2 + g.safety_margin_m;
  Passage p;
  p.s_max = e.s_max;
  p.middle = gap_left >= gap_right ? 0.5 * ((e.e_max + clear) + (road_left - vehicle.width / 2))
                                   : 0.5 * ((e.e_min - clear) + (-road_right + vehicle.width / 2));
  return p;
}

/// The spacing rule: between the rear edge of one obstacle (or the start) and the front edge of
/// the next there must be room for the body (its length) plus an S-curve of radius
/// manoeuvre_radius from one passage's middle to the other's: 2 sqrt(R |delta e|).
double required_spacing(const GeneratorSettings& g, const VehicleParameters<double>& vehicle,
                        double lateral_change) {
  return vehicle.length + 2 * std::sqrt(g.manoeuvre_radius_m * std::abs(lateral_change));
}

ObstacleSpec obstacle_at(const ReferencePath<double>& path, double s, double offset, double length,
                         double width, double relative_yaw_deg) {
  const Pose2<double> centre = frenet_to_pose(path, FrenetState<double>{s, offset, 0.0});
  ObstacleSpec o;
  o.x_m = r6(centre.x);
  o.y_m = r6(centre.y);
  o.length_m = r6(length);
  o.width_m = r6(width);
  o.yaw_deg = r6(std::remainder(centre.yaw / kDeg + relative_yaw_deg, 360.0));
  return o;
}

/// Draws the next obstacle after `previous`, or nothing after kMaxAttempts failed draws. Its size,
/// yaw (relative to the path) and offset are drawn, and the free distance from the previous
/// passage; the distance is raised to the spacing rule's minimum, the obstacle moved there, and
/// both rules checked again on its final (rounded) geometry.
std::optional<ObstacleDraw> draw_obstacle(Random& rng, const GeneratorSettings& g,
                                          const ReferencePath<double>& path,
                                          FrenetProjector<double>& projector,
                                          const VehicleParameters<double>& vehicle,
                                          const Passage& previous, double road_left,
                                          double road_right) {
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    const double length = rng.uniform(g.obstacle_size_m);
    const double width = rng.uniform(g.obstacle_size_m);
    const double yaw = rng.uniform(-90.0, 90.0);
    const double offset = rng.symmetric(g.obstacle_offset_m);
    const double free = rng.uniform(g.obstacle_spacing_m);
    const double half_diagonal = 0.5 * std::hypot(length, width);
    double s = previous.s_max + free + half_diagonal;
    ObstacleDraw d;
    for (int nudge = 0; nudge < 20; ++nudge) {
      d.spec = obstacle_at(path, s, offset, length, width, yaw);
      d.extent = frenet_extent(projector, d.spec, s);
      const std::optional<Passage> passage =
          free_passage(d.extent, g, vehicle, road_left, road_right);
      if (!passage) break;  // redraw: no side is wide enough
      d.passage = *passage;
      const double needed =
          std::max(free, required_spacing(g, vehicle, d.passage.middle - previous.middle));
      const double missing = needed - (d.extent.s_min - previous.s_max);
      if (missing <= 0) return d;
      s += missing + 1e-3;  // move it back along the path and check again
    }
  }
  return std::nullopt;
}

/// The start: e_y and e_psi drawn, redrawn until every body corner is kStartRoadMargin inside the
/// road (a centred, aligned start after kMaxAttempts).
StartSpec draw_start(Random& rng, const GeneratorSettings& g, const VehicleParameters<double>& v,
                     const ReferencePath<double>& path, FrenetProjector<double>& projector,
                     double start_s = kStartS) {
  StartSpec st;
  st.s_m = start_s;
  for (int attempt = 0; attempt < kMaxAttempts; ++attempt) {
    st.e_y_m = r6(rng.symmetric(g.start_offset_m));
    st.e_psi_deg = r6(rng.symmetric(g.start_heading_deg));
    const Pose2<double> pose =
        frenet_to_pose(path, FrenetState<double>{st.s_m, st.e_y_m, st.e_psi_deg * kDeg});
    const auto body = pathmpc::detail::rectangle_corners(
        pathmpc::detail::vehicle_footprint(pose, v.length, v.width, v.rear_overhang));
    bool inside = true;
    for (const Vector2<double>& c : body) {
      const FrenetState<double> f =
          projector.project(Pose2<double>{c.x(), c.y(), 0.0}, st.s_m).state;
      inside = inside && f.e_y <= path.width_left(f.s) - kStartRoadMargin &&
               f.e_y >= -path.width_right(f.s) + kStartRoadMargin;
    }
    if (inside) return st;
  }
  st.e_y_m = st.e_psi_deg = 0;
  return st;
}

/// The longest path a scene can need: the start, the obstacles at their largest spacing and size,
/// the exit, and a tail so the horizon never runs off the end.
double path_length_bound(const GeneratorSettings& g) {
  const VehicleParameters<double> v{};
  const double widest_road = 2 * g.road_half_width_m.max;
  const double spacing = std::max(g.obstacle_spacing_m.max, required_spacing(g, v, widest_road));
  const double obstacle = std::sqrt(2.0) * g.obstacle_size_m.max;
  const double per_obstacle = spacing + obstacle + 0.1;  // + the nudges of draw_obstacle
  const double tail = g.horizon * g.speed_m_s.max * ControllerSettings<double>{}.sample_time + 1.0;
  const double obstacles_need = kStartS + g.max_obstacles * per_obstacle +
                                std::max(kMinDistance, v.length + kExitLength) + tail;
  // The surprise class: its obstacles at their farthest, the exit, and its horizon's tail.
  const double v_max = g.surprise_speed_m_s.max;
  const double surprise_need = kStartS + v_max * 1.0 + v.length +
                               g.surprise_distance_factor.max * v_max * v_max / (2 * v.max_decel) +
                               0.3 + kExitLength + g.horizon * v_max * 0.05 + 1.0;
  return std::max(obstacles_need, surprise_need);
}

}  // namespace

const std::vector<MismatchClass>& all_classes() {
  static const std::vector<MismatchClass> classes{MismatchClass::ideal,
                                                  MismatchClass::wheelbase,
                                                  MismatchClass::lag,
                                                  MismatchClass::delay,
                                                  MismatchClass::noise,
                                                  MismatchClass::lag_unmodelled,
                                                  MismatchClass::surprise,
                                                  MismatchClass::dynamic,
                                                  MismatchClass::dynamic_kinematic,
                                                  MismatchClass::accel_lag,
                                                  MismatchClass::accel_lag_unmodelled,
                                                  MismatchClass::bias,
                                                  MismatchClass::delay_declared,
                                                  MismatchClass::delay_undeclared};
  return classes;
}

const char* to_string(VehicleSize v) { return v == VehicleSize::full ? "full" : "small"; }

std::optional<VehicleSize> parse_vehicle_size(const std::string& name) {
  if (name == "small") return VehicleSize::small;
  if (name == "full") return VehicleSize::full;
  return std::nullopt;
}

VehicleParameters<double> dynamic_vehicle(VehicleSize size) {
  VehicleParameters<double> v{};  // small: the 1:10 car, F1TENTH's tyres (tuning.md "Tyres")
  if (size == VehicleSize::full) {
    // CommonRoad's BMW 320i (parameters_vehicle2; tuning.md "Tyres"): its wheelbase, centre of
    // gravity, mass, inertia and tyres; its body 4.51 x 1.61 m with the rear axle 0.9 m ahead
    // of the rear bumper.
    v.wheelbase = 2.5789;
    v.cg_to_rear_axle = 1.4227;
    v.mass = 1093.3;
    v.yaw_inertia = 1791.6;
    v.cg_height = 0.6137;
    v.cornering_stiffness_front = 129697;
    v.cornering_stiffness_rear = 105400;
    v.friction = 1.0489;
    v.width = 1.61;
    v.length = 4.51;
    v.rear_overhang = 0.9;
    v.max_steer = 0.9;
    v.max_steer_rate = 1.0;
    v.max_decel = 5;
  }
  v.max_accel = 2;
  v.max_lat_accel = 4;  // well inside the grip mu g = 10.3 m/s^2
  return v;
}

const char* to_string(MismatchClass c) {
  switch (c) {
    case MismatchClass::ideal:
      return "ideal";
    case MismatchClass::wheelbase:
      return "wheelbase";
    case MismatchClass::lag:
      return "lag";
    case MismatchClass::delay:
      return "delay";
    case MismatchClass::noise:
      return "noise";
    case MismatchClass::lag_unmodelled:
      return "lag_unmodelled";
    case MismatchClass::surprise:
      return "surprise";
    case MismatchClass::dynamic:
      return "dynamic";
    case MismatchClass::dynamic_kinematic:
      return "dynamic_kinematic";
    case MismatchClass::accel_lag:
      return "accel_lag";
    case MismatchClass::accel_lag_unmodelled:
      return "accel_lag_unmodelled";
    case MismatchClass::bias:
      return "bias";
    case MismatchClass::delay_declared:
      return "delay_declared";
    case MismatchClass::delay_undeclared:
      return "delay_undeclared";
  }
  return "unknown";
}

std::optional<MismatchClass> parse_class(const std::string& name) {
  for (MismatchClass c : all_classes())
    if (name == to_string(c)) return c;
  return std::nullopt;
}

void GeneratorSettings::validate() const {
  auto fail = [](const char* option, const std::string& rule) {
    throw std::invalid_argument(fmt::format("{}: {}", option, rule));
  };
  auto range = [&](const char* option, const Range& r, double lo, double hi) {
    if (!(r.min >= lo && r.min <= r.max && r.max <= hi))
      fail(option,
           fmt::format("must satisfy {} <= MIN <= MAX <= {}, got {},{}", lo, hi, r.min, r.max));
  };
  auto number = [&](const char* option, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) fail(option, fmt::format("must be in [{}, {}], got {}", lo, hi, v));
  };
  range("--speed", speed_m_s, 0.05, 5.0);
  if (!(speed_m_s.min > 0)) fail("--speed", "MIN must be > 0");
  // before the road width, whose rule uses it (a NaN radius is then named as such)
  number("--min-turn-radius", min_turn_radius_m, 0.6, 1000.0);
  range("--road-half-width", road_half_width_m, 0.3, 5.0);
  if (!(road_half_width_m.max < 0.8 * min_turn_radius_m))  // else the road's inner edge folds
    fail("--road-half-width", fmt::format("MAX must be < 0.8 x --min-turn-radius ({}), got {}",
                                          min_turn_radius_m, road_half_width_m.max));
  if (!(min_obstacles >= 0 && min_obstacles <= max_obstacles && max_obstacles <= 20))
    fail("--obstacles", fmt::format("must satisfy 0 <= MIN <= MAX <= 20, got {},{}", min_obstacles,
                                    max_obstacles));
  range("--obstacle-size", obstacle_size_m, 0.01, 1.0);
  number("--obstacle-offset", obstacle_offset_m, 0.0, 2.0);
  range("--obstacle-spacing", obstacle_spacing_m, 0.0, 20.0);
  number("--gap-extra", gap_extra_m, 0.0, 2.0);
  number("--manoeuvre-radius", manoeuvre_radius_m, 0.0, 100.0);
  number("--waypoint-spacing", waypoint_spacing_m, 0.2, 10.0);
  number("--start-offset", start_offset_m, 0.0, 2.0);
  number("--start-heading", start_heading_deg, 0.0, 45.0);
  number("--wheelbase-error", wheelbase_error_pct, 0.0, 50.0);
  range("--lag", lag_s, 0.0, 1.0);
  if (!(max_delay_steps >= 0 && max_delay_steps <= 100))
    fail("--max-delay", fmt::format("must be in [0, 100], got {}", max_delay_steps));
  range("--noise-e-y", noise_e_y_m, 0.0, 0.5);
  range("--noise-yaw", noise_yaw_deg, 0.0, 20.0);
  if (!(horizon >= 1 && horizon <= limits::max_horizon))
    fail("--horizon", fmt::format("must be in [1, {}], got {}", limits::max_horizon, horizon));
  number("--safety-margin", safety_margin_m, 0.0, 1.0);
  range("--surprise-speed", surprise_speed_m_s, 0.1, 5.0);
  range("--surprise-distance", surprise_distance_factor, 0.0, 10.0);
  range("--accel-lag", accel_lag_s, 0.0, limits::max_accel_time_constant);
  if (vehicle != VehicleSize::small && vehicle != VehicleSize::full)
    fail("--vehicle", "must be small or full");
  if (tyre != sim::TyreModel::linear && tyre != sim::TyreModel::magic_formula)
    fail("--tyre", "must be linear or magic_formula");
  // within PlantSettings::steer_offset's bound of 0.2 rad (11.46 deg)
  range("--steer-offset", steer_offset_deg, 0.0, 10.0);
}

namespace {

/// The mismatch of a class, from its own stream of the seed (so the geometry does not depend on
/// the class).
void draw_mismatch(Scene& scene, const GeneratorSettings& g) {
  Random rng(scene.seed, kMismatch + 16 * static_cast<std::uint64_t>(scene.mismatch));
  switch (scene.mismatch) {
    case MismatchClass::ideal:
      break;
    case MismatchClass::wheelbase:
      scene.wheelbase_error_pct = r6(rng.symmetric(g.wheelbase_error_pct));
      break;
    case MismatchClass::lag:
    case MismatchClass::lag_unmodelled:
      scene.steer_time_constant_s = r6(rng.uniform(g.lag_s));
      scene.plant_delay_steps = rng.integer(0, g.max_delay_steps);
      scene.controller_delay_steps = scene.plant_delay_steps;  // declared
      scene.lag_declared = scene.mismatch == MismatchClass::lag;
      break;
    case MismatchClass::delay:
      scene.plant_delay_steps = rng.integer(0, g.max_delay_steps);
      scene.controller_delay_steps = rng.coin() ? scene.plant_delay_steps : 0;
      break;
    case MismatchClass::noise:
      scene.noise_e_y_m = r6(rng.uniform(g.noise_e_y_m));
      scene.noise_yaw_deg = r6(rng.uniform(g.noise_yaw_deg));
      break;
    case MismatchClass::surprise:
      break;  // draw_surprise()
    case MismatchClass::dynamic:
    case MismatchClass::dynamic_kinematic:
      break;  // the plant's model is the mismatch: dynamic_scene()
    case MismatchClass::accel_lag:
    case MismatchClass::accel_lag_unmodelled:
      break;  // draw_surprise(), whose distance depends on the lag
    case MismatchClass::bias: {
      const double magnitude = r6(rng.uniform(g.steer_offset_deg));
      scene.steer_offset_deg = rng.coin() ? magnitude : -magnitude;
      break;
    }
    case MismatchClass::delay_declared:
    case MismatchClass::delay_undeclared: {
      // The delay class's draw from the delay class's stream: seed for seed the same plant delay
      // as there, with the declaration fixed instead of drawn (its coin is not used).
      Random delay(scene.seed, kMismatch + 16 * static_cast<std::uint64_t>(MismatchClass::delay));
      scene.plant_delay_steps = delay.integer(0, g.max_delay_steps);
      scene.controller_delay_steps =
          scene.mismatch == MismatchClass::delay_declared ? scene.plant_delay_steps : 0;
      break;
    }
  }
}

/// The accel_lag classes: longitudinal stops before road closures with the acceleration's lag.
bool accel_lag_class(MismatchClass c) {
  return c == MismatchClass::accel_lag || c == MismatchClass::accel_lag_unmodelled;
}

constexpr double kSurpriseAppearTime = 1.0;  // [s] when the surprise obstacles appear
constexpr double kSurpriseDepth = 0.3;       // [m] their length along the path
constexpr const char* kSurpriseKinds[] = {"obstacle", "wall", "gaps_2", "gaps_3"};

/// A box on the path: its rear face's centre at (s, e_y), kSurpriseDepth long along the path's
/// heading there, `width` across.
ObstacleSpec box_on_path(const ReferencePath<double>& path, double s, double e_y, double width) {
  const double centre = s + 0.5 * kSurpriseDepth;
  const Pose2<double> p = frenet_to_pose(path, FrenetState<double>{centre, e_y, 0.0});
  ObstacleSpec o;
  o.x_m = r6(p.x);
  o.y_m = r6(p.y);
  o.length_m = kSurpriseDepth;
  o.width_m = r6(width);
  o.yaw_deg = r6(p.yaw / kDeg);
  o.appear_time_s = kSurpriseAppearTime;
  return o;
}

/// The surprise class (docs/montecarlo.md, "The surprise class"): a cruise speed, and obstacles
/// that appear at kSurpriseAppearTime at a distance ahead of the body's front drawn as a multiple
/// of the braking distance: one box in the lane, a wall across the road, or two or three boxes
/// side by side across it whose gaps (0 to 0.19 m) are narrower than the 0.2 m car. The vehicle
/// starts on the path, aligned, at the cruise speed, so that it is at s_0 + v t when they appear.
/// The accel_lag classes (docs/montecarlo.md, "The accel_lag classes") draw the closures only,
/// the plant's acceleration lag tau_a, and a distance from the braking distance through that lag
/// (from an acceleration of 0) plus the safety margin and 3 cm to one braking distance at once
/// more; both classes draw from accel_lag's stream, so that they see the same scenes.
std::vector<ObstacleSpec> draw_surprise(Scene& scene, const GeneratorSettings& g,
                                        const ReferencePath<double>& path) {
  const bool lagged = accel_lag_class(scene.mismatch);
  const MismatchClass stream = lagged ? MismatchClass::accel_lag : scene.mismatch;
  Random rng(scene.seed, kMismatch + 16 * static_cast<std::uint64_t>(stream));
  const VehicleParameters<double> v{};
  scene.speed_m_s = r3(rng.uniform(g.surprise_speed_m_s));
  const int kind = lagged ? rng.integer(1, 3) : rng.integer(0, 3);
  scene.surprise_kind = kSurpriseKinds[kind];
  const double braking = scene.speed_m_s * scene.speed_m_s / (2 * v.max_decel);
  if (lagged) {
    scene.accel_time_constant_s = r6(rng.uniform(g.accel_lag_s));
    scene.accel_lag_declared = scene.mismatch == MismatchClass::accel_lag;
    VehicleParameters<double> lagging = v;
    lagging.accel_time_constant = scene.accel_time_constant_s;
    ControllerSettings<double> cs;
    cs.longitudinal.enabled = true;
    cs.longitudinal.cruise_speed = scene.speed_m_s;
    const double through_lag =
        LongitudinalPlanner<double>(lagging, cs).braking_distance(scene.speed_m_s, 0.0);
    scene.surprise_distance_m =
        r6(through_lag + g.safety_margin_m + 0.03 + rng.uniform(0.0, 1.0) * braking);
  } else {
    scene.surprise_distance_m = r6(rng.uniform(g.surprise_distance_factor) * braking);
  }
  scene.surprise_appear_time_s = kSurpriseAppearTime;
  const double face = kStartS + scene.speed_m_s * kSurpriseAppearTime +
                      (v.length - v.rear_overhang) + scene.surprise_distance_m;
  const double left = scene.road_left_m + 0.2, right = scene.road_right_m + 0.2;  // past the edges
  std::vector<ObstacleSpec> out;
  if (kind == 0) {
    out.push_back(box_on_path(path, face, rng.symmetric(0.1), rng.uniform(0.1, 0.3)));
    return out;
  }
  // Boundaries across the road, right to left: the edges and each gap's two sides.
  std::vector<double> cuts{-right};
  const int gaps = kind - 1;
  const double middle = rng.symmetric(0.1);
  for (int i = 0; i < gaps; ++i) {
    const double centre = gaps == 1 ? middle : middle + (i == 0 ? -0.25 : 0.25);
    const double gap = rng.uniform(0.0, 0.19);
    cuts.push_back(centre - gap / 2);
    cuts.push_back(centre + gap / 2);
  }
  cuts.push_back(left);
  for (std::size_t i = 0; i + 1 < cuts.size(); i += 2)
    out.push_back(box_on_path(path, face, 0.5 * (cuts[i] + cuts[i + 1]), cuts[i + 1] - cuts[i]));
  return out;
}

/// The scene as a scenario (the file format's writer, scenario_to_json, makes it text): what
/// the scene draws, the rest at the scenario format's defaults.
std::string scenario_text(const Scene& scene, const GeneratorSettings& g, const PathDraw& path,
                          const StartSpec& start, const std::vector<ObstacleSpec>& obstacles) {
  Scenario sc;
  sc.name = fmt::format("mc-{}-{}", to_string(scene.mismatch), scene.seed);

  sc.path.waypoints = path.waypoints;
  sc.road.left_m = scene.road_left_m;
  sc.road.right_m = scene.road_right_m;
  sc.start = start;
  sc.speed_m_s = scene.speed_m_s;
  sc.obstacles = obstacles;
  sc.controller.horizon = g.horizon;
  sc.controller.safety_margin = g.safety_margin_m;
  sc.controller.delay_steps = scene.controller_delay_steps;
  if (scene.mismatch == MismatchClass::surprise || accel_lag_class(scene.mismatch)) {
    sc.controller.longitudinal.enabled = true;
    sc.controller.longitudinal.cruise_speed = scene.speed_m_s;
  }
  sc.simulation.distance_m = scene.distance_m;
  // Three times the nominal time: a run that needs longer has stalled.
  sc.simulation.max_time_s = r3(3 * scene.distance_m / scene.speed_m_s + 5.0);
  sim::PlantSettings<double>& plant = sc.plant;
  plant.delay_steps = scene.plant_delay_steps;
  plant.vehicle.steer_time_constant = scene.steer_time_constant_s;
  if (scene.lag_declared) sc.vehicle.steer_time_constant = scene.steer_time_constant_s;
  plant.vehicle.accel_time_constant = scene.accel_time_constant_s;
  if (scene.accel_lag_declared) sc.vehicle.accel_time_constant = scene.accel_time_constant_s;
  plant.vehicle.wheelbase = r6(sc.vehicle.wheelbase * (1 + scene.wheelbase_error_pct / 100));
  plant.noise_lateral = scene.noise_e_y_m;
  plant.noise_yaw = radians_from_degrees(scene.noise_yaw_deg);  // as the parser converts it
  plant.seed = scene.seed;
  plant.steer_offset = radians_from_degrees(scene.steer_offset_deg);
  sc.controller.disturbance.enabled = scene.estimator;
  return scenario_to_json(sc) + "\n";
}

/// The dynamic classes' scale (docs/montecarlo.md, "The dynamic classes"): the generator's rules
/// with lengths, speeds and the controller's horizon for the vehicle of `size`.
struct DynamicScale {
  GeneratorSettings rules;
  double sample_time{0};   ///< [s] Ts
  double start_s{0};       ///< [m] the start's arc length
  double min_distance{0};  ///< [m] the shortest run
  double exit_length{0};   ///< [m] driven after the last obstacle's rear edge
  /// the spacing rule's S-curve radius is this x v^2 / max_lat_accel at the scene's cruise v
  double manoeuvre_factor{1.5};
  double lateral_headroom{0.2};  ///< longitudinal.lateral_headroom
  /// [m] controller.road_margin: the full-size car's body corners crossed the edges by up to
  /// 17 mm between the stage nodes without one (docs/reliability.md, "The dynamic classes")
  double road_margin{0};
};

DynamicScale dynamic_scale(VehicleSize size) {
  DynamicScale d;
  GeneratorSettings& g = d.rules;
  if (size == VehicleSize::small) {
    g.speed_m_s = {2.0, 5.0};
    g.road_half_width_m = {0.6, 1.0};
    g.obstacle_size_m = {0.1, 0.4};
    g.obstacle_offset_m = 0.3;
    g.obstacle_spacing_m = {3.0, 10.0};
    g.gap_extra_m = 0.2;
    g.min_turn_radius_m = 3.0;
    g.waypoint_spacing_m = 1.5;
    g.start_offset_m = 0.1;
    g.start_heading_deg = 5.0;
    g.horizon = 40;
    g.safety_margin_m = 0.05;
    d.sample_time = 0.05;
    d.start_s = 1.0;
    d.min_distance = 40.0;
    d.exit_length = 3.0;
  } else {
    g.speed_m_s = {8.0, 25.0};
    g.road_half_width_m = {2.5, 4.0};
    g.obstacle_size_m = {0.5, 2.0};
    g.obstacle_offset_m = 1.5;
    g.obstacle_spacing_m = {20.0, 80.0};
    g.gap_extra_m = 1.0;
    g.min_turn_radius_m = 25.0;
    g.waypoint_spacing_m = 10.0;
    g.start_offset_m = 0.5;
    g.start_heading_deg = 3.0;
    g.horizon = 40;
    g.safety_margin_m = 0.3;
    d.sample_time = 0.1;
    d.start_s = 5.0;
    d.min_distance = 400.0;
    d.exit_length = 20.0;
    d.road_margin = 0.1;
  }
  return d;
}

/// The dynamic classes' path length: the start, the obstacles at their largest spacing and size,
/// the exit, the horizon's reach and the braking distance from the cruise speed, which the speed
/// profile looks beyond the horizon (formulation §17).
double dynamic_path_length_bound(const DynamicScale& d, const VehicleParameters<double>& v) {
  const GeneratorSettings& g = d.rules;
  const double widest_road = 2 * g.road_half_width_m.max;
  const double spacing = std::max(g.obstacle_spacing_m.max, required_spacing(g, v, widest_road));
  const double obstacle = std::sqrt(2.0) * g.obstacle_size_m.max;
  const double per_obstacle = spacing + obstacle + 0.1 * g.waypoint_spacing_m;
  const double v_max = g.speed_m_s.max;
  const double tail =
      g.horizon * v_max * d.sample_time + v_max * v_max / (2 * v.max_decel) + g.waypoint_spacing_m;
  return d.start_s + g.max_obstacles * per_obstacle +
         std::max(d.min_distance, v.length + d.exit_length) + tail;
}

/// A dynamic-class scene (docs/montecarlo.md, "The dynamic classes"): the generator's rules at
/// the vehicle's scale, the geometry from the seed's geometry stream (so dynamic and
/// dynamic_kinematic see the same scenes), the single-track plant, longitudinal control.
void dynamic_scene(const GeneratorSettings& user, Scene& scene) {
  DynamicScale d = dynamic_scale(user.vehicle);
  GeneratorSettings& g = d.rules;
  const VehicleParameters<double> v = dynamic_vehicle(user.vehicle);
  scene.vehicle = user.vehicle;
  scene.tyre = user.tyre;
  Random rng(scene.seed, kGeometry);
  scene.speed_m_s = r3(rng.uniform(g.speed_m_s));
  scene.road_left_m = r3(rng.uniform(g.road_half_width_m));
  scene.road_right_m = r3(rng.uniform(g.road_half_width_m));
  const int wanted = rng.integer(g.min_obstacles, g.max_obstacles);
  // The S-curve of the spacing rule is driven at the cruise speed within the lateral limit.
  g.manoeuvre_radius_m =
      r6(d.manoeuvre_factor * scene.speed_m_s * scene.speed_m_s / v.max_lat_accel);
  const PathDraw path =
      draw_path(rng, g, dynamic_path_length_bound(d, v), scene.road_left_m, scene.road_right_m);
  ProjectionSettings<double> ps;
  ps.max_distance = std::numeric_limits<double>::infinity();
  FrenetProjector<double> projector(path.path, ps);
  StartSpec start = draw_start(rng, g, v, path.path, projector, d.start_s);
  std::vector<ObstacleSpec> obstacles;
  Passage previous{start.s_m, start.e_y_m};
  for (int i = 0; i < wanted; ++i) {
    const std::optional<ObstacleDraw> o = draw_obstacle(rng, g, path.path, projector, v, previous,
                                                        scene.road_left_m, scene.road_right_m);
    if (!o) break;
    obstacles.push_back(o->spec);
    previous = o->passage;
  }
  scene.obstacles = static_cast<int>(obstacles.size());
  scene.distance_m =
      r3(std::max(d.min_distance, previous.s_max - start.s_m + v.length + d.exit_length));
  // From the lowest cruise speed of the range, which every corner of the path allows
  // (v^2 / min_turn_radius <= max_lat_accel); the speed profile accelerates to the cruise.
  start.speed_m_s = g.speed_m_s.min;

  Scenario sc;
  sc.name = fmt::format("mc-{}-{}", to_string(scene.mismatch), scene.seed);
  sc.vehicle = v;
  sc.path.waypoints = path.waypoints;
  sc.road.left_m = scene.road_left_m;
  sc.road.right_m = scene.road_right_m;
  sc.start = start;
  sc.speed_m_s = scene.speed_m_s;
  sc.obstacles = obstacles;
  ControllerSettings<double>& c = sc.controller;
  c.horizon = g.horizon;
  c.sample_time = d.sample_time;
  c.safety_margin = g.safety_margin_m;
  c.model = scene.mismatch == MismatchClass::dynamic ? ModelKind::dynamic : ModelKind::kinematic;
  c.discretisation = Discretisation::exact;  // tuning.md "Dynamic model"
  c.linearisation = Linearisation::moving;
  c.longitudinal.enabled = true;
  c.longitudinal.cruise_speed = scene.speed_m_s;
  c.longitudinal.lateral_headroom = d.lateral_headroom;
  c.road_margin = d.road_margin;
  c.disturbance.enabled = scene.estimator;
  sc.simulation.distance_m = scene.distance_m;
  sc.simulation.measure_motion = true;
  sc.simulation.max_time_s = r3(3 * scene.distance_m / start.speed_m_s.value() + 5.0);
  sc.plant.vehicle = v;
  sc.plant.model = sim::PlantModel::single_track;
  sc.plant.tyre = user.tyre;
  sc.plant.seed = scene.seed;
  scene.scenario_json = scenario_to_json(sc) + "\n";
}

}  // namespace

Scene generate_scene(const GeneratorSettings& g, MismatchClass mismatch, std::uint64_t seed) {
  g.validate();
  Scene scene;
  scene.mismatch = mismatch;
  scene.seed = seed;
  scene.estimator = g.estimator;
  if (mismatch == MismatchClass::dynamic || mismatch == MismatchClass::dynamic_kinematic) {
    dynamic_scene(g, scene);
    return scene;
  }
  Random rng(seed, kGeometry);
  scene.speed_m_s = r3(rng.uniform(g.speed_m_s));
  scene.road_left_m = r3(rng.uniform(g.road_half_width_m));
  scene.road_right_m = r3(rng.uniform(g.road_half_width_m));
  const int wanted = rng.integer(g.min_obstacles, g.max_obstacles);
  const PathDraw path =
      draw_path(rng, g, path_length_bound(g), scene.road_left_m, scene.road_right_m);
  ProjectionSettings<double> ps;
  ps.max_distance = std::numeric_limits<double>::infinity();  // report, never reject
  FrenetProjector<double> projector(path.path, ps);
  const StartSpec start = draw_start(rng, g, VehicleParameters<double>{}, path.path, projector);

  std::vector<ObstacleSpec> obstacles;
  Passage previous{start.s_m, start.e_y_m};
  for (int i = 0; i < wanted; ++i) {
    const std::optional<ObstacleDraw> d =
        draw_obstacle(rng, g, path.path, projector, VehicleParameters<double>{}, previous,
                      scene.road_left_m, scene.road_right_m);
    if (!d) break;  // documented: fewer obstacles (the count is in the outputs)
    obstacles.push_back(d->spec);
    previous = d->passage;
  }
  const VehicleParameters<double> v{};
  StartSpec from = start;
  scene.safety_margin_m = g.safety_margin_m;
  if (mismatch == MismatchClass::surprise || accel_lag_class(mismatch)) {
    // The seed's path and road, the class's own obstacles, an aligned start on the path.
    obstacles = draw_surprise(scene, g, path.path);
    from.e_y_m = from.e_psi_deg = 0;
    from.speed_m_s = scene.speed_m_s;
    previous.s_max = kStartS + scene.speed_m_s * kSurpriseAppearTime + v.length +
                     scene.surprise_distance_m + kSurpriseDepth;
  }
  scene.obstacles = static_cast<int>(obstacles.size());
  scene.distance_m = r3(std::max(kMinDistance, previous.s_max - from.s_m + v.length + kExitLength));
  draw_mismatch(scene, g);
  scene.scenario_json = scenario_text(scene, g, path, from, obstacles);
  return scene;
}

namespace {

bool finite_row(const sim::SimulationRow<double>& r) {
  return std::isfinite(r.steering_command) && std::isfinite(r.steering_actual) &&
         std::isfinite(r.x) && std::isfinite(r.y) && std::isfinite(r.yaw);
}

/// True when the body at `pose` overlaps one of the run's obstacles.
bool touches(const RunResult& run, const VehicleParameters<double>& body,
             const Pose2<double>& pose) {
  const auto box =
      pathmpc::detail::vehicle_footprint(pose, body.length, body.width, body.rear_overhang);
  for (const Obstacle<double>& o : run.obstacles) {
    const pathmpc::detail::OrientedRectangle<double> r{o.x, o.y, o.length, o.width, o.yaw};
    if (pathmpc::detail::rectangle_rectangle_signed_distance(box, r) < 0) return true;
  }
  return false;
}

/// The true speed [m/s] when the body first touches an obstacle in the sample of row `from` or
/// later, or none. The motion is the one the metrics measure: each row's pose, then its sample's
/// trace poses (the plant's internal steps), joined by the arcs the plant drove
/// (detail/swept.hpp), each looked at on 10 sub-samples; the speed is linear in time within a
/// sample (exact while the acceleration is constant over it).
std::optional<double> impact_speed(const RunResult& run, const VehicleParameters<double>& body,
                                   std::size_t from) {
  const auto& rows = run.log.rows;
  const auto& trace = run.log.trace;
  std::size_t next = 0;
  while (next < trace.size() && trace[next].row < static_cast<Index>(from)) ++next;
  for (std::size_t k = from; k + 1 < rows.size(); ++k) {
    const auto& a = rows[k];
    const auto& b = rows[k + 1];
    Pose2<double> knot{a.x, a.y, a.yaw};
    double t = a.t;
    for (;; ++next) {
      const bool in_sample = next < trace.size() && trace[next].row == static_cast<Index>(k);
      const Pose2<double> end = in_sample
                                    ? Pose2<double>{trace[next].x, trace[next].y, trace[next].yaw}
                                    : Pose2<double>{b.x, b.y, b.yaw};
      const double t_end = in_sample ? trace[next].t : b.t;
      const pathmpc::detail::ArcPiece<double> piece = pathmpc::detail::arc_piece(knot, end);
      for (int j = 0; j < 10; ++j) {
        if (!touches(run, body, piece.at(j / 10.0))) continue;
        const double at = t + (t_end - t) * (j / 10.0);
        return a.speed + (at - a.t) / (b.t - a.t) * (b.speed - a.speed);
      }
      knot = end;
      t = t_end;
      if (!in_sample) break;
    }
  }
  return std::nullopt;
}

/// [m/s] the surprise class's impact speed bound above braking at max_decel from the first step
constexpr double kImpactSpeedAllowance = 0.05;
/// [m] the distance that bound allows (surprise_outcome())
constexpr double kImpactDistanceAllowance = 0.005;

/// The surprise class's judgement (SurpriseOutcome, docs/montecarlo.md).
SurpriseOutcome surprise_outcome(const Scenario& sc, const RunResult& run,
                                 const SceneOutcome& out) {
  SurpriseOutcome u;
  const auto& rows = run.log.rows;
  const double t_appear = out.scene.surprise_appear_time_s;
  std::size_t first = 0;
  while (first < rows.size() && rows[first].t < t_appear - 1e-9) ++first;
  const VehicleParameters<double>& car = sc.plant.vehicle;
  const double a = car.max_decel;
  if (first < rows.size()) {
    // The nearest point of the obstacles along the path, from their outlines.
    ProjectionSettings<double> ps;
    ps.max_distance = std::numeric_limits<double>::infinity();
    FrenetProjector<double> projector(sc.reference_path, ps);
    // From the body's foremost corner (on a curve the inner one reaches furthest along the path)
    // to the obstacles' nearest point in its lane (the corners' lateral extent), or of their
    // whole outlines when none meets the lane.
    const auto& row = rows[first];
    const auto body = pathmpc::detail::rectangle_corners(pathmpc::detail::vehicle_footprint(
        Pose2<double>{row.x, row.y, row.yaw}, car.length, car.width, car.rear_overhang));
    double front = -std::numeric_limits<double>::infinity();
    double lane_low = std::numeric_limits<double>::infinity(), lane_high = -lane_low;
    for (const Vector2<double>& c : body) {
      const FrenetState<double> f =
          projector.project(Pose2<double>{c.x(), c.y(), 0.0}, row.s).state;
      front = std::max(front, f.s);
      lane_low = std::min(lane_low, f.e_y);
      lane_high = std::max(lane_high, f.e_y);
    }
    double nearest = std::numeric_limits<double>::infinity(), whole = nearest;
    for (const ObstacleSpec& o : sc.obstacles) {
      whole = std::min(whole, frenet_extent(projector, o, row.s).s_min);
      nearest = std::min(nearest, nearest_in_lane(projector, o, row.s, lane_low, lane_high));
    }
    if (!std::isfinite(nearest)) nearest = whole;
    u.speed_m_s = row.speed;
    u.distance_m = nearest - front;
    const double braking = u.speed_m_s * u.speed_m_s / (2 * a);
    u.stop_exists = braking + sc.controller.safety_margin + 0.02 <= u.distance_m;
    // The path frame's distance is exact on a constant curve; where the curvature changes over
    // the braking distance the body's corners advance along the path a few millimetres more or
    // less than its rear axle: the bound allows kImpactDistanceAllowance of it. Near the braking
    // distance the impact speed sqrt(2 max_decel x) grows fast with such an error x (0.11 m/s for
    // 1.5 mm at 4 m/s^2), faster than the speed allowance alone covers.
    const double reach = std::max(u.distance_m - kImpactDistanceAllowance, 0.0);
    u.impact_speed_bound_m_s =
        std::sqrt(std::max(u.speed_m_s * u.speed_m_s - 2 * a * reach, 0.0)) + kImpactSpeedAllowance;
    u.impact_speed_m_s = impact_speed(run, car, first == 0 ? 0 : first - 1);
  }
  const auto it = out.status_counts.find("emergency_braking");
  u.emergency_steps = it == out.status_counts.end() ? 0 : it->second;
  const bool hit = u.impact_speed_m_s.has_value() || out.body_collisions > 0;
  const bool closure = out.scene.surprise_kind != "obstacle";
  const bool no_stop = !u.stop_exists && u.distance_m < u.speed_m_s * u.speed_m_s / (2 * a);
  u.failure = (hit && u.stop_exists) ||
              (u.impact_speed_m_s && *u.impact_speed_m_s > u.impact_speed_bound_m_s) ||
              (hit && u.emergency_steps == 0) || (closure && no_stop && u.emergency_steps == 0) ||
              out.body_road_departure || out.reference_road_departure || !out.error.empty() ||
              first >= rows.size();
  return u;
}

void evaluate(const RunResult& run, SceneOutcome& out) {
  const sim::Metrics<double>& m = run.metrics;
  out.completed = m.completed;
  out.termination = m.termination;
  out.body_collisions = m.collisions;
  out.reference_collisions = m.reference_point_collisions;
  out.body_clearance_m = m.min_clearance_m;
  out.reference_clearance_m = m.reference_point_min_clearance_m;
  // Every scene has a road (road_left_m / road_right_m): the margins are set unless the run
  // logged no row, which then counts as on the road.
  out.road.body_m = m.min_road_margin_m.value_or(infinity<double>());
  out.road.reference_m = m.reference_point_min_road_margin_m.value_or(infinity<double>());
  out.body_road_departure = m.road_departure;
  // The closed loop ends before logging a row with the rear-axle centre off the road; its
  // termination says so.
  out.reference_road_departure =
      m.reference_point_road_departure || m.termination.rfind("left the road", 0) == 0;
  out.nan = false;
  for (const sim::SimulationRow<double>& r : run.log.rows) out.nan = out.nan || !finite_row(r);
  out.steps = m.steps;
  out.status_counts = m.status_counts;
  out.unusable_steps = 0;
  for (const auto& kv : m.status_counts)
    if (kv.first != "optimal" && kv.first != "relaxed" && kv.first != "suboptimal" &&
        kv.first != "emergency_braking")
      out.unusable_steps += kv.second;  // the failures: usable(status) is false
  out.solve_time_max_us = m.solve_time_max_us;
  out.wall_time_s = run.wall_time_s;
  out.max_abs_e_y_m = m.max_abs_e_y_m;
  out.peak_grip_usage = m.peak_grip_usage;
  out.peak_lat_accel_m_s2 = m.peak_lat_accel_m_s2;
  out.time_s = m.time_s;
  const auto& rows = run.log.rows;
  double sum = 0;
  int n = 0;
  for (auto r = rows.rbegin(); r != rows.rend() && r->t >= rows.back().t - 1.0 - 1e-9; ++r, ++n)
    sum += r->e_y;
  out.end_e_y_m = n > 0 ? sum / n : 0.0;
}

}  // namespace

SceneOutcome run_scene(const Scene& scene) {
  SceneOutcome out;
  out.scene = scene;
  try {
    const Scenario sc = parse_scenario(
        scene.scenario_json, ".", fmt::format("mc-{}-{}", to_string(scene.mismatch), scene.seed));
    const RunResult run = run_scenario(sc);
    evaluate(run, out);
    if (scene.mismatch == MismatchClass::surprise) out.surprise = surprise_outcome(sc, run, out);
    if (run.metrics.outcome == "stopped") out.stop_clearance_m = run.metrics.stop_clearance_m;
  } catch (const std::exception& e) {
    out.error = e.what();
    out.termination = "error: " + out.error;
  }
  return out;
}

void BatchSettings::validate() const {
  generator.validate();
  if (!(scenes_per_class >= 0 && scenes_per_class <= kMaxScenesPerClass))
    throw std::invalid_argument(
        fmt::format("--scenes: must be in [0, {}], got {}", kMaxScenesPerClass, scenes_per_class));
  if (!(jobs >= 1 && jobs <= kMaxJobs))
    throw std::invalid_argument(fmt::format("--jobs: must be in [1, {}], got {}", kMaxJobs, jobs));
  const std::uint64_t last_seed = std::numeric_limits<std::uint64_t>::max();
  if (scenes_per_class > 0 &&
      base_seed > last_seed - static_cast<std::uint64_t>(scenes_per_class - 1))
    throw std::invalid_argument(fmt::format(
        "--seed: the last seed, BASE + scenes - 1, must be <= {}, got BASE = {} with {} scenes",
        last_seed, base_seed, scenes_per_class));
}

namespace {

/// PATHMPC_TEST_THREAD_LIMIT (run_batch's test hook): the extra threads that may start, or -1.
int thread_limit_for_tests() {
  const char* v = std::getenv("PATHMPC_TEST_THREAD_LIMIT");
  if (v == nullptr || *v == '\0') return -1;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  return *end == '\0' && n >= 0 && n <= BatchSettings::kMaxJobs ? static_cast<int>(n) : -1;
}

}  // namespace

std::vector<SceneOutcome> run_batch(const BatchSettings& batch, const BatchProgress& progress) {
  batch.validate();
  struct Job {
    MismatchClass mismatch;
    std::uint64_t seed;
  };
  std::vector<Job> jobs;
  for (MismatchClass c : batch.classes)
    for (int i = 0; i < batch.scenes_per_class; ++i)
      jobs.push_back({c, batch.base_seed + static_cast<std::uint64_t>(i)});
  std::vector<SceneOutcome> outcomes(jobs.size());
  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  int done = 0;
  auto worker = [&]() {
    for (std::size_t k = next++; k < jobs.size(); k = next++) {
      // Each scene depends on its (class, seed) only: the order of the workers does not matter.
      outcomes[k] = run_scene(generate_scene(batch.generator, jobs[k].mismatch, jobs[k].seed));
      std::lock_guard<std::mutex> lock(progress_mutex);
      ++done;
      if (progress) progress(done, static_cast<int>(jobs.size()));
    }
  };
  const int threads = std::min<int>(batch.jobs, std::max<int>(1, static_cast<int>(jobs.size())));
  // An exception of a worker (from `progress`) stops the others and is rethrown here, after every
  // thread has been joined (one escaping a std::thread, or a joinable one destroyed, terminates).
  std::exception_ptr error;
  auto guarded_worker = [&]() {
    try {
      worker();
    } catch (...) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      if (!error) error = std::current_exception();
      next = jobs.size();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(threads));
  const int limit = thread_limit_for_tests();
  try {
    for (int t = 1; t < threads; ++t) {
      if (limit >= 0 && t > limit)
        throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again),
                                "PATHMPC_TEST_THREAD_LIMIT");
      pool.emplace_back(guarded_worker);
    }
  } catch (const std::system_error&) {
    // No more threads (a process or thread limit): the ones started, and this one, do the rest.
  }
  guarded_worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return outcomes;
}

}  // namespace montecarlo
}  // namespace tools
}  // namespace pathmpc
