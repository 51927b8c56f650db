// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tools/scenario.hpp
/// Scenario files for `pathmpc-sim` and the examples: a JSON description of the vehicle, the
/// path, the road, the start, the speed, the obstacles, the controller, the simulation and the
/// plant (docs/scenario-format.md lists every key with its type, unit and default). The keys of
/// the library's settings structs (vehicle, controller, simulation, plant) are their fields'
/// names plus a unit suffix, read through the structs' settings tables (settings_table.hpp),
/// with the library's own rules.
///
/// Parsing is strict: an unknown key, a value of the wrong type, a value out of range, a duplicate
/// key, a missing or malformed path file all throw ScenarioError, whose key() is the key path
/// ("controller.horizon", "obstacles[1].x_m") and whose what() reads
/// "controller.horizon: must be in [1, 100] (limits::max_horizon), got 0". Every omitted key
/// takes its default: the library's
/// (ControllerSettings, VehicleParameters, sim::PlantSettings default-constructed, which are the
/// thesis's reference scenario) and, for the scenario's own keys, the values below.
///
/// The JSON library (nlohmann) is used only by scenario.cpp; this header needs the core only.

#include <pathmpc/controller.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/sim/closed_loop.hpp>
#include <pathmpc/sim/plant.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pathmpc {
namespace tools {

/// A bad scenario: key() names the offending key path ("" for the file as a whole).
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& key, const std::string& message)
      : std::runtime_error(key.empty() ? message : key + ": " + message),
        key_(key),
        message_(message) {}
  /// The key path, e.g. "obstacles[1].x_m" ("" for the file as a whole).
  const std::string& key() const { return key_; }
  /// What is wrong, without the key.
  const std::string& message() const { return message_; }

 private:
  std::string key_;
  std::string message_;
};

struct PathSpec {
  enum class Source { waypoints, csv };
  Source source{Source::waypoints};
  std::vector<std::array<double, 2>> waypoints{{-1.0, 0.0}, {10.0, 0.0}};  ///< [m]
  std::string csv;       ///< the CSV file as written in the scenario
  std::string csv_path;  ///< resolved (relative to the scenario file's folder)
  bool closed{false};
  double scale{1.0};  ///< multiplies every CSV value, > 0
  /// path.speed_limits_m_s [m/s]: one per waypoint (or CSV row), > 0, +inf (null) for none;
  /// empty: no limits (ReferencePath::set_speed_limits())
  std::vector<double> speed_limits;
};

/// Road edges [m] from the centre line. Unset: the path's track widths when it has them, else
/// kDefaultRoad. Set: overrides the widths on that side.
struct RoadSpec {
  static constexpr double kDefaultRoad = 1.0;
  std::optional<double> left_m;   ///< > 0
  std::optional<double> right_m;  ///< > 0
};

struct StartSpec {
  bool from_pose{false};  ///< true when given as start.pose
  double s_m{0.0};        ///< [m] arc length (open path: in [0, length]; closed: any, wrapped)
  double e_y_m{0.0};      ///< [m] lateral offset, positive left
  double e_psi_deg{0.0};  ///< [deg] heading error, in (-90, 90)
  double x_m{0.0};        ///< start.pose.x_m [m]
  double y_m{0.0};        ///< start.pose.y_m [m]
  double yaw_deg{0.0};    ///< start.pose.yaw_deg [deg]
  /// start.speed_m_s [m/s] >= 0 (longitudinal control only); unset: speed_m_s
  std::optional<double> speed_m_s;
};

struct ObstacleSpec {
  double x_m{0.0};        ///< centre [m] (required)
  double y_m{0.0};        ///< centre [m] (required)
  double length_m{0.14};  ///< along its heading [m], >= 0
  double width_m{0.14};   ///< across its heading [m], >= 0
  double yaw_deg{0.0};    ///< heading [deg]
  /// [s] >= 0: the obstacle is given to the controller (set_obstacles()) from the first control
  /// step at or after this time on; 0: from the start. The metrics count it all the time.
  double appear_time_s{0.0};
};

/// The run's length: the keys of `simulation` that are not the plant's (those are in
/// Scenario::plant). The library's SimulationSettings has no scenario to default to; these are
/// the thesis scenario's.
struct SimulationSpec {
  double distance_m{9.0};   ///< [m] along the path; 0 = a lap (closed) / to the end (open), >= 0
  double max_time_s{60.0};  ///< [s], > 0
  bool measure_steering{false};  ///< the controller gets the plant's wheel angle at every step
  /// the controller gets the plant's yaw rate and rear-axle lateral velocity at every step
  bool measure_motion{false};
  /// [s] >= 0: with longitudinal control the run ends as stopped after this long at standstill
  /// before a closed corridor (0: never; sim::SimulationSettings::stop_time)
  double stop_time_s{2.0};
};

/// A setting that the scenario does not give but the tool derives from it (docs/scenario-format.md
/// "Settings the tool derives"): reported in summary.json and, where it departs from the
/// library's default, in a note on stderr.
struct DerivedSetting {
  std::string name;           ///< the ControllerSettings field, e.g. "projection.max_distance"
  double value{0};            ///< what the controller gets
  double library_default{0};  ///< what a default-constructed ControllerSettings has
  std::string rule;           ///< how value was derived, in words
  bool integer{false};        ///< a count (written as an integer)
};

/// A key of the previous release that the file (or a --set) used: still accepted, with this
/// warning, until the next release (docs/scenario-format.md "Renamed keys"). The parser only
/// collects them; pathmpc-sim prints each on stderr.
struct ScenarioWarning {
  std::string key;      ///< the old key, e.g. "controller.max_steer_step_rad"
  std::string new_key;  ///< its name now, e.g. "controller.max_steer_increment_deg"
  std::string message;  ///< the warning in words, naming both
};

/// A parsed scenario with every default filled in and the path fitted. The controller, vehicle
/// and plant sections are the library's own structs in SI units (angles in radians): the file's
/// keys are converted once, at the JSON boundary, and every omitted key keeps the default of a
/// default-constructed library struct.
struct Scenario {
  std::string name;  ///< default: the file's stem ("scenario" for a string)
  std::string file;  ///< the scenario file ("" when parsed from a string)
  /// The controller's model of the vehicle (vehicle.*; max_steer_deg, max_steer_rate_deg_s in
  /// radians).
  VehicleParameters<double> vehicle{};
  PathSpec path{};
  RoadSpec road{};
  StartSpec start{};
  /// [m/s], > 0: the constant speed, or with controller.longitudinal the cruise speed
  double speed_m_s{0.5};
  std::vector<ObstacleSpec> obstacles{};
  /// controller.* with the derived settings (`derived`) applied by the parser; a Scenario filled
  /// in code keeps the library's values until it goes through scenario_to_json() and the parser
  /// (as pathmpc-montecarlo's scenes do).
  ControllerSettings<double> controller{};
  /// plant.*: the simulated vehicle; plant.vehicle is `vehicle` but for the keys that the plant
  /// section's `vehicle` object gives (model mismatch, e.g. plant.vehicle.wheelbase_m).
  sim::PlantSettings<double> plant{};
  SimulationSpec simulation{};
  /// The controller settings the tool derived (applied to `controller`).
  std::vector<DerivedSetting> derived{};
  /// Renamed keys the file or the overrides used, one warning per key.
  std::vector<ScenarioWarning> warnings{};

  /// The fitted path (with the road edges as its widths: path.hpp's width_left/right).
  ReferencePath<double> reference_path{};
  /// The CSV had track widths (they bound the corridor where `road` does not override them).
  bool path_has_track_widths{false};

  /// [m] how far the run goes along the path from the start's arc length start_s (resolves
  /// distance_m == 0: a lap of a closed path, the rest of an open one).
  double run_distance(double start_s) const;
};

/// [rad] of an angle in degrees, converted as the parser converts every `_deg` key (d pi / 180),
/// for code that fills a Scenario itself and writes it with scenario_to_json().
double radians_from_degrees(double degrees);

/// Parses scenario JSON text. Relative file names are resolved against base_dir; `source` names
/// the text in messages and gives the default name (its stem).
/// @throws ScenarioError for any bad input (see the file comment).
Scenario parse_scenario(const std::string& json_text, const std::string& base_dir = ".",
                        const std::string& source = "");

/// Reads and parses a scenario file (relative paths inside it are relative to its folder).
/// `overrides` are "key.path=JSON value" assignments applied before parsing (pathmpc-sim --set),
/// e.g. "controller.horizon=35" or "controller.linearisation=\"moving\"" (a bare word that is
/// not JSON is taken as a string).
/// @throws ScenarioError (key "" and "cannot open ..." for a missing file).
Scenario load_scenario(const std::string& file, const std::vector<std::string>& overrides = {});

/// `name` made a single file-name component: every byte other than ASCII letters, digits and
/// "-_.+=," becomes '_', a leading '.' gets a '_' before it (so never "", "." or ".."), at most
/// 100 bytes. pathmpc-sim's default output folder is pathmpc-sim-out/<safe_file_name(name)>, which
/// therefore never leaves pathmpc-sim-out/.
std::string safe_file_name(const std::string& name);

/// The scenario with every value resolved, as JSON text (the file format; reparses to the same).
std::string scenario_to_json(const Scenario& scenario, int indent = 2);

/// The reference tables of the keys that the library's settings structs give the file (vehicle,
/// controller and its nested objects, simulation, plant), in Markdown, from the structs' settings
/// tables (settings_table.hpp): key, field, type, unit, default, rule, meaning; each table between
/// marker comments. docs/scenario-format.md holds them verbatim (a ctest compares them);
/// `pathmpc-sim --describe-settings` prints them.
std::string settings_reference_markdown();

}  // namespace tools
}  // namespace pathmpc
