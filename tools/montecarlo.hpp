// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tools/montecarlo.hpp
/// The Monte Carlo generator and runner behind `pathmpc-montecarlo` (docs/montecarlo.md): seeded
/// random closed-loop scenes (a smooth random path, a road, 0..6 rectangular obstacles that always
/// leave a free gap, a random start and speed, and one plant-mismatch class), each expressed as
/// scenario JSON text (docs/scenario-format.md) and run by tools::run_scenario().
///
/// A scene is identified by (class, seed). Its geometry (path, road, obstacles, start, speed)
/// depends on the seed only, so the classes see the same scenes and differ by their mismatch
/// alone; the mismatch is drawn from a second stream of the same seed. The dynamic classes draw
/// their geometry from the same stream at the scale of GeneratorSettings::vehicle: their scenes
/// are the same in both, and differ from the other classes'. The random numbers come
/// from std::mt19937_64 with our own conversions to real numbers (the standard distributions are
/// implementation-defined), so a scene is the same on every platform and for any thread count.
///
/// This library is meant to be scripted (later, from Python): everything the command does is a
/// function here; the command only parses arguments and writes files.

#include "runner.hpp"
#include "scenario.hpp"

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace pathmpc {
namespace tools {
namespace montecarlo {

/// How the simulated plant differs from the controller's model.
enum class MismatchClass {
  ideal,           ///< ideal actuator, no mismatch
  wheelbase,       ///< the plant's wheelbase is off by a random percentage
  lag,             ///< first-order steering lag + a delay, both declared to the controller
  delay,           ///< a plant command delay, declared to the controller or not
  noise,           ///< measurement noise on the lateral position and the yaw
  lag_unmodelled,  ///< as lag, but the controller's model has no lag (the delay is declared)
  /// longitudinal control at a cruise speed; an obstacle or a road closure appears ahead at a
  /// control step, from well beyond the braking distance to inside it (docs/montecarlo.md)
  surprise,
  /// the dynamic single-track plant (tyres that slip) at speed, longitudinal control, the
  /// controller with the dynamic model (formulation §18); the vehicle and the scene's scale from
  /// GeneratorSettings::vehicle (docs/montecarlo.md, "The dynamic classes")
  dynamic,
  /// the dynamic class's scenes and plant, the controller with the kinematic model: what the
  /// dynamic model buys
  dynamic_kinematic,
  /// the surprise class's road closures (wall, gaps), each at a distance a stop can make, with a
  /// first-order lag of the acceleration (VehicleParameters::accel_time_constant) in the plant,
  /// declared to the controller (docs/montecarlo.md, "The accel_lag classes")
  accel_lag,
  /// accel_lag's scenes, the lag not declared (the controller's model has none): what declaring
  /// it buys
  accel_lag_unmodelled,
  // The classes below have fixed values: a class's value picks its mismatch stream
  // (docs/montecarlo.md, "How a scene is generated"), so it must not move when classes are added.
  /// the ideal class's scenes with a steering offset in the plant (plant.steer_offset_deg)
  bias = 20,
  /// the delay class's plant delay of the seed, declared to the controller
  delay_declared = 21,
  /// the delay class's plant delay of the seed, not declared to the controller
  delay_undeclared = 22,
};

/// The vehicle and the scene scale of the dynamic classes (docs/montecarlo.md, "The dynamic
/// classes"); the other classes always drive the 1:10 car at --speed.
enum class VehicleSize {
  small,  ///< the 1:10 car (VehicleParameters' defaults: F1TENTH's tyres) at 2-5 m/s
  full,   ///< CommonRoad's BMW 320i at 8-25 m/s, the scene's lengths scaled to it
};
/// "small", "full".
const char* to_string(VehicleSize v);
/// The size named `name`, or nothing.
std::optional<VehicleSize> parse_vehicle_size(const std::string& name);
/// The vehicle of the dynamic classes at `size`: the controller's and the plant's
/// (docs/montecarlo.md, "The dynamic classes", and docs/tuning.md "Tyres").
VehicleParameters<double> dynamic_vehicle(VehicleSize size);

/// All classes, in the documented order.
const std::vector<MismatchClass>& all_classes();
/// "ideal", "wheelbase", "lag", "delay", "noise", "lag_unmodelled", "surprise", "dynamic",
/// "dynamic_kinematic", "accel_lag", "accel_lag_unmodelled", "bias", "delay_declared",
/// "delay_undeclared".
const char* to_string(MismatchClass c);
/// The class named `name`, or nothing.
std::optional<MismatchClass> parse_class(const std::string& name);

/// A closed interval [min, max] to draw from uniformly.
struct Range {
  double min{0};
  double max{0};
};

/// What the generator draws and how (every field is a command-line option; docs/montecarlo.md).
struct GeneratorSettings {
  // Scene geometry.
  Range speed_m_s{0.3, 0.8};
  Range road_half_width_m{0.5, 0.8};  ///< left and right drawn independently
  int min_obstacles{0};
  int max_obstacles{6};
  Range obstacle_size_m{0.08, 0.30};   ///< length and width drawn independently
  double obstacle_offset_m{0.25};      ///< |lateral offset of its centre| <= this
  Range obstacle_spacing_m{1.0, 3.5};  ///< free distance along the path between obstacles
  double gap_extra_m{0.10};            ///< the free gap is >= width + 2 margin + this
  double manoeuvre_radius_m{1.5};      ///< radius of the S-curve of the spacing rule
  double min_turn_radius_m{2.0};       ///< of the path (>= 2x the vehicle's own: 0.55 m)
  double waypoint_spacing_m{1.0};
  double start_offset_m{0.25};     ///< |start e_y| <= this
  double start_heading_deg{15.0};  ///< |start e_psi| <= this
  // Mismatch classes.
  double wheelbase_error_pct{10.0};    ///< wheelbase: plant = l (1 + u), |u| <= this %
  Range lag_s{0.03, 0.10};             ///< lag, lag_unmodelled: the plant's steering time constant
  int max_delay_steps{2};              ///< lag, lag_unmodelled and delay: 0..this steps
  Range noise_e_y_m{0.0, 0.01};        ///< noise: plant.noise_lateral_m
  Range noise_yaw_deg{0.0, 1.0};       ///< noise: plant.noise_yaw_deg
  Range surprise_speed_m_s{0.5, 3.0};  ///< surprise: the cruise (and start) speed
  /// surprise: the distance from the body's front to the obstacle when it appears, as a multiple
  /// of the braking distance at max_decel from the cruise speed
  Range surprise_distance_factor{0.2, 3.0};
  /// accel_lag, accel_lag_unmodelled: the plant's acceleration time constant [s]
  Range accel_lag_s{0.1, 0.5};
  /// dynamic, dynamic_kinematic: the vehicle, its speed range and the scene's scale
  VehicleSize vehicle{VehicleSize::small};
  /// dynamic, dynamic_kinematic: the single-track plant's tyres (plant.tyre)
  sim::TyreModel tyre{sim::TyreModel::linear};
  /// bias: the magnitude of the plant's steering offset [deg], its sign drawn separately
  Range steer_offset_deg{0.5, 3.0};
  /// every class: the controller's disturbance estimator (controller.disturbance.enabled)
  bool estimator{false};
  // Controller.
  int horizon{35};
  double safety_margin_m{0.02};

  /// @throws std::invalid_argument whose message starts with the option's name ("--speed: ...").
  void validate() const;
};

/// One generated scene: what was drawn, and the scenario that expresses it.
struct Scene {
  MismatchClass mismatch{MismatchClass::ideal};
  std::uint64_t seed{0};
  double speed_m_s{0};
  double road_left_m{0};
  double road_right_m{0};
  int obstacles{0};
  double distance_m{0};             ///< run distance along the path
  double wheelbase_error_pct{0};    ///< plant wheelbase error [%]
  double steer_time_constant_s{0};  ///< plant lag [s]
  bool lag_declared{false};         ///< the controller's model has the plant's lag
  int plant_delay_steps{0};
  int controller_delay_steps{0};  ///< the delay declared to (compensated by) the controller
  double noise_e_y_m{0};
  double noise_yaw_deg{0};
  double steer_offset_deg{0};  ///< bias: the plant's steering offset [deg], either sign
  bool estimator{false};       ///< the controller's disturbance estimator is on
  /// surprise: "obstacle" (one box in the lane), "wall", "gaps_2" or "gaps_3" (two or three
  /// boxes side by side, the gaps narrower than the car); "" in the other classes
  std::string surprise_kind;
  double surprise_appear_time_s{0};  ///< surprise: when the obstacles appear [s]
  double surprise_distance_m{0};     ///< surprise: the drawn distance ahead of the front [m]
  /// the vehicle: small in every class but the dynamic ones, where GeneratorSettings::vehicle
  VehicleSize vehicle{VehicleSize::small};
  /// the single-track plant's tyres (the dynamic classes); none: the kinematic plant
  std::optional<sim::TyreModel> tyre;
  double accel_time_constant_s{0};  ///< accel_lag classes: the plant's acceleration lag [s]
  double safety_margin_m{0};        ///< the controller's safety margin [m] (GeneratorSettings')
  bool accel_lag_declared{false};   ///< the controller's model has the plant's acceleration lag
  std::string scenario_json;        ///< the scene in the scenario file format
};

/// How a surprise scene went (docs/montecarlo.md, "The surprise class"), measured from the log:
/// at the first control step after the obstacles appeared, the free distance d along the path
/// from the body's front to the obstacles' nearest point in the body's lane (the lateral extent of
/// its corners; of their whole outlines when none meets it) and the true speed v; a stop exists
/// when v^2 / (2 max_decel) + safety margin + 0.02 m <= d.
struct SurpriseOutcome {
  double speed_m_s{0};      ///< v
  double distance_m{0};     ///< d
  bool stop_exists{false};  ///< braking at max_decel from that step stops before the obstacle
  /// [m/s] the true speed when the body first touched an obstacle; none without contact
  std::optional<double> impact_speed_m_s;
  /// [m/s] braking at max_decel from that step, with 5 mm of the distance and 0.05 m/s allowed:
  /// sqrt(max(v^2 - 2 max_decel (d - 0.005), 0)) + 0.05
  double impact_speed_bound_m_s{0};
  Index emergency_steps{0};  ///< steps with status emergency_braking
  /// a collision where a stop exists, an impact above the bound, a collision or a closure
  /// inside the braking distance without emergency_braking, or a body corner off the road
  bool failure{false};
};

/// Generates scene (mismatch, seed). Deterministic: the same arguments give the same scene.
/// @throws std::invalid_argument when settings.validate() does.
Scene generate_scene(const GeneratorSettings& settings, MismatchClass mismatch, std::uint64_t seed);

/// The worst margin to the road edges over a run (negative = outside): sim::Metrics'
/// min_road_margin_m and reference_point_min_road_margin_m (definitions: sim/metrics.hpp).
struct RoadMargins {
  double body_m{0};       ///< the body rectangle's corners
  double reference_m{0};  ///< the rear-axle centre
};

/// What one scene gave.
struct SceneOutcome {
  Scene scene;
  bool completed{false};
  std::string termination;
  Index body_collisions{0};                     ///< metrics.collisions (the body)
  Index reference_collisions{0};                ///< metrics.reference_point_collisions
  std::optional<double> body_clearance_m;       ///< metrics.min_clearance_m; none w/o obstacles
  std::optional<double> reference_clearance_m;  ///< metrics.reference_point_min_clearance_m
  RoadMargins road{};
  bool body_road_departure{false};       ///< metrics.road_departure (road.body_m < 0)
  bool reference_road_departure{false};  ///< road.reference_m < 0 or the run left the road
  bool nan{false};                       ///< a non-finite command or pose was logged
  Index steps{0};
  std::map<std::string, Index> status_counts;
  Index unusable_steps{0};  ///< steps whose status is a failure (usable() false)
  double solve_time_max_us{0};
  double wall_time_s{0};
  double max_abs_e_y_m{0};        ///< metrics.max_abs_e_y_m: the largest |e_y| of the rows
  double peak_grip_usage{0};      ///< metrics.peak_grip_usage (0 with the kinematic plant)
  double peak_lat_accel_m_s2{0};  ///< metrics.peak_lat_accel_m_s2
  double time_s{0};               ///< metrics.time_s: the run's simulated time
  /// [m] the mean true e_y of the rows of the run's last second (its steady offset, where the
  /// run ends on its exit leg settled: docs/montecarlo.md); 0 without rows
  double end_e_y_m{0};
  std::string error;  ///< non-empty when the run threw (then nothing else is valid)
  std::optional<SurpriseOutcome> surprise;  ///< the surprise class only
  /// metrics.stop_clearance_m: the body's distance to the nearest obstacle when the run ended
  /// stopped (the accel_lag classes' measure); none otherwise
  std::optional<double> stop_clearance_m;
};

/// Parses the scene's scenario, runs it and evaluates it. Never throws: a failure of the run is
/// recorded in `error` (and counts as not completed).
SceneOutcome run_scene(const Scene& scene);

/// A batch: `scenes_per_class` scenes per class, seeds base_seed .. base_seed + n - 1.
struct BatchSettings {
  /// The most scenes per class (--scenes): an outcome keeps its scenario text (about 4.5 kB),
  /// so that 6 classes x 20000 outcomes stay near 0.5 GiB.
  static constexpr int kMaxScenesPerClass = 20000;
  /// The most worker threads (--jobs).
  static constexpr int kMaxJobs = 256;

  GeneratorSettings generator{};
  std::vector<MismatchClass> classes{all_classes()};
  int scenes_per_class{100};  ///< 0..kMaxScenesPerClass
  /// The first seed, 0..2^64 - 1; the last one, base_seed + scenes_per_class - 1, must not pass
  /// 2^64 - 1 (every seed of a batch is then one that --write-scenario takes)
  std::uint64_t base_seed{1};
  int jobs{2};  ///< worker threads, 1..kMaxJobs (fewer when the system cannot start more)

  /// @throws std::invalid_argument whose message starts with the option's name ("--jobs: ..."),
  ///   also for generator.validate().
  void validate() const;
};

/// Called after each finished scene with the number done and the total (from any thread, under a
/// lock).
using BatchProgress = std::function<void(int done, int total)>;

/// Generates and runs the batch on `jobs` threads. The outcomes come in (class, seed) order
/// whatever the thread count. When the system cannot start a thread (std::thread throws
/// std::system_error: a process or thread limit) the batch runs on the threads started so far,
/// the calling one included, with the same outcomes. Test hook: the environment variable
/// PATHMPC_TEST_THREAD_LIMIT=K makes the start of more than K extra threads fail so.
/// @throws std::invalid_argument when batch.validate() does.
std::vector<SceneOutcome> run_batch(const BatchSettings& batch, const BatchProgress& progress = {});

/// The rows of DIR/scenes.csv with a header line. timings = false leaves the timing column
/// empty, so that two runs compare byte for byte.
std::string scenes_csv(const std::vector<SceneOutcome>& outcomes, bool timings = true);

/// DIR/summary.json: per class and overall rates, the worst seeds, the command line. timings =
/// false writes the wall time per scene as null (as scenes_csv).
std::string summary_json(const std::vector<SceneOutcome>& outcomes, const std::string& command_line,
                         bool timings = true, int indent = 2);

/// The properties --fail-on can assert; names as in docs/montecarlo.md.
enum class Property {
  body_collision,
  reference_collision,
  body_road_departure,
  reference_road_departure,
  incomplete,
  nan,
  unusable_status,
  error,
  surprise_failure,  ///< SurpriseOutcome::failure
};
const std::vector<Property>& all_properties();
const char* to_string(Property p);
std::optional<Property> parse_property(const std::string& name);
/// True when the outcome shows the property.
bool shows(const SceneOutcome& outcome, Property p);

}  // namespace montecarlo
}  // namespace tools
}  // namespace pathmpc
