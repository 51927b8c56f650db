// Tests of the scenario-file parser of pathmpc-sim (tools/scenario.hpp): every key and its
// default, the alternative forms of path and start, overrides, the round trip, and every class of
// bad input (unknown key, wrong type, out of range, missing file, malformed CSV) with its message.
// Also the fmt formatters of include/pathmpc/format.hpp (this test links fmt).
#include "scenario.hpp"

#include <pathmpc/controller.hpp>
#include <pathmpc/format.hpp>

#include "test_helpers.hpp"

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

using Catch::Matchers::Contains;
using Catch::Matchers::Equals;
using Catch::Matchers::StartsWith;
using pathmpc::Discretisation;
using pathmpc::Linearisation;
using pathmpc::tools::load_scenario;
using pathmpc::tools::parse_scenario;
using pathmpc::tools::PathSpec;
using pathmpc::tools::Scenario;
using pathmpc::tools::scenario_to_json;
using pathmpc::tools::ScenarioError;
using pathmpc_test::kPi;

namespace fs = std::filesystem;

namespace {

/// A scratch folder for files written by one test, removed afterwards.
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    dir_ = fs::temp_directory_path() /
           ("pathmpc_test_scenario_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::string path() const { return dir_.string(); }

 private:
  fs::path dir_;
};

/// Parses and expects a ScenarioError whose what() is exactly `message`; returns its key().
std::string error_of(const std::string& text, const std::string& base = ".") {
  try {
    parse_scenario(text, base, "test.json");
  } catch (const ScenarioError& e) {
    return std::string(e.key()) + " | " + e.what();
  }
  return "(no error)";
}

}  // namespace

TEST_CASE("Omitted keys take the thesis scenario's defaults", "[scenario]") {
  const Scenario s = parse_scenario("{}", ".", "dir/thesis.json");
  CHECK(s.name == "thesis");
  // The thesis's vehicle, in SI units: the file's degrees become radians.
  CHECK(s.vehicle.wheelbase == 0.32);
  CHECK(s.vehicle.width == 0.20);
  CHECK(s.vehicle.length == 0.45);
  CHECK(s.vehicle.rear_overhang == 0.065);
  CHECK(s.vehicle.max_steer == Approx(kPi / 6).epsilon(1e-15));
  CHECK(s.vehicle.max_steer_rate == Approx(kPi / 3).epsilon(1e-15));
  CHECK(s.plant.vehicle.steer_time_constant == 0.0);
  CHECK(s.path.source == PathSpec::Source::waypoints);
  REQUIRE(s.path.waypoints.size() == 2);
  CHECK(s.path.waypoints[0][0] == -1.0);
  CHECK(s.path.waypoints[1][0] == 10.0);
  CHECK_FALSE(s.path.closed);
  CHECK(s.reference_path.length() == Approx(11.0).epsilon(1e-14));
  CHECK(s.reference_path.width_left(3.0) == 1.0);
  CHECK(s.reference_path.width_right(3.0) == 1.0);
  CHECK_FALSE(s.path_has_track_widths);
  CHECK_FALSE(s.road.left_m.has_value());
  CHECK_FALSE(s.start.from_pose);
  CHECK(s.start.s_m == 0.0);
  CHECK(s.start.e_y_m == 0.0);
  CHECK(s.start.e_psi_deg == 0.0);
  CHECK(s.speed_m_s == 0.5);
  CHECK(s.obstacles.empty());
  CHECK(s.controller.sample_time == 0.05);
  CHECK(s.controller.horizon == 25);
  CHECK(s.controller.weights.e_y == 0.8);
  CHECK(s.controller.weights.e_psi == 0.03);
  CHECK(s.controller.weights.steer == 0.0015);
  CHECK(s.controller.weights.steer_rate == 0.1);
  CHECK(s.controller.weights.slack_linear == 1000.0);
  CHECK(s.controller.weights.slack_quadratic == 100.0);
  CHECK(s.controller.max_steer_increment == Approx(kPi / 60).epsilon(1e-15));
  CHECK(s.controller.linearisation == Linearisation::fixed);
  CHECK(s.controller.discretisation == Discretisation::euler);
  CHECK(s.controller.safety_margin == 0.0);
  CHECK(s.controller.delay_steps == 0);
  CHECK(s.controller.steer_reference_from_curvature);
  CHECK(s.controller.qp.max_iterations == 500);
  CHECK(s.controller.min_speed == 0.05);
  CHECK(s.controller.corridor.turn_weight == 1.0);
  CHECK(s.controller.corridor.relevance_distance == 5.0);
  CHECK(s.controller.corridor.center_tolerance == 1e-3);
  CHECK(s.controller.corridor.boundary_samples == 8);
  CHECK(s.controller.corridor.match_tolerance == 0.05);
  CHECK(s.controller.corridor.use_path_widths);
  CHECK(s.simulation.distance_m == 9.0);
  CHECK(s.simulation.max_time_s == 60.0);
  CHECK(s.plant.delay_steps == 0);
  CHECK(s.plant.vehicle.wheelbase == 0.32);  // simulation.plant_wheelbase_m: vehicle's
  CHECK(s.plant.vehicle.max_steer == s.vehicle.max_steer);
  CHECK(s.plant.noise_lateral == 0.0);
  CHECK(s.plant.noise_yaw == 0.0);
  CHECK(s.plant.seed == 20180601u);
  CHECK(s.run_distance(0.0) == 9.0);
}

TEST_CASE("A scenario with every section parses with every key", "[scenario]") {
  const std::string text = R"({
    "name": "thesis-obstacles",
    "vehicle": {"wheelbase_m": 0.32, "width_m": 0.20, "length_m": 0.45,
                "max_steer_deg": 30.0, "max_steer_rate_deg_s": 60.0, "steer_time_constant_s": 0.0},
    "path": {"waypoints": [[-1.0, 0.0], [10.0, 0.0]], "closed": false},
    "road": {"left_m": 1.0, "right_m": 1.0},
    "start": {"s_m": 0.0, "e_y_m": 0.0, "e_psi_deg": 0.0},
    "speed_m_s": 0.5,
    "obstacles": [{"x_m": 2.0, "y_m": 0.03, "length_m": 0.14, "width_m": 0.14, "yaw_deg": 0.0}],
    "controller": {"sample_time_s": 0.05, "horizon": 25,
                   "weights": {"e_y": 0.8, "e_psi": 0.03, "steer": 0.0015, "steer_rate": 0.1,
                               "slack_linear": 1000.0},
                   "max_steer_increment_deg": 3, "linearisation": "fixed",
                   "discretisation": "euler", "safety_margin_m": 0.0, "delay_steps": 0},
    "simulation": {"distance_m": 9.0, "max_time_s": 60.0},
    "plant": {"delay_steps": 0, "vehicle": {"wheelbase_m": 0.32}, "noise_lateral_m": 0.0,
              "noise_yaw_deg": 0.0, "seed": 1}
  })";
  const Scenario s = parse_scenario(text);
  CHECK(s.name == "thesis-obstacles");
  REQUIRE(s.obstacles.size() == 1);
  CHECK(s.obstacles[0].x_m == 2.0);
  CHECK(s.obstacles[0].y_m == 0.03);
  CHECK(s.controller.max_steer_increment == 3 * kPi / 180);
  CHECK(s.warnings.empty());
  CHECK(*s.road.left_m == 1.0);
  CHECK(s.plant.vehicle.wheelbase == 0.32);
  CHECK(s.plant.seed == 1u);
}

TEST_CASE("Every key is read into its field with its unit", "[scenario]") {
  const std::string text = R"({
    "name": "all-keys",
    "vehicle": {"wheelbase_m": 0.3, "width_m": 0.25, "length_m": 0.5, "rear_overhang_m": 0.07,
                "max_steer_deg": 25.0, "max_steer_rate_deg_s": 90.0, "steer_time_constant_s": 0.05},
    "path": {"waypoints": [[0, 0], [5, 1], [10, 0]], "closed": false},
    "road": {"left_m": 0.8, "right_m": 1.2},
    "start": {"s_m": 0.5, "e_y_m": -0.4, "e_psi_deg": 5.0},
    "speed_m_s": 1.0,
    "obstacles": [{"x_m": 2.0, "y_m": 0.03}, {"x_m": 4, "y_m": -0.03, "length_m": 0.2,
                  "width_m": 0.1, "yaw_deg": 45}],
    "controller": {"sample_time_s": 0.1, "horizon": 35,
                   "weights": {"e_y": 1.0, "e_psi": 0.0, "steer": 0.5, "steer_rate": 0.2,
                               "slack_linear": 500, "slack_quadratic": 10, "terminal_e_y": 2,
                               "terminal_e_psi": 3, "speed": 1.5, "accel": 0.25,
                               "accel_rate": 0.125},
                   "max_steer_increment_deg": 2, "linearisation": "moving",
                   "discretisation": "exact", "safety_margin_m": 0.02, "delay_steps": 1,
                   "body_points_per_side": 4, "steer_reference_from_curvature": false,
                   "relaxed_threshold": 0.002, "max_obstacles": 80, "min_speed_m_s": 0.2,
                   "projection": {"max_distance_m": 2.5, "search_window_m": 3.5,
                                  "max_iterations": 30, "global_fallback": false},
                   "qp": {"primal_tol": 1e-8, "dual_tol": 2e-8, "zero_tol": 1e-11,
                          "max_iterations": 50, "time_limit_s": 0.5, "prox_eps": 1e-5,
                          "prox_eps_min": 1e-9, "max_prox_iterations": 200,
                          "nonconvex_tol": 1e-4, "prox_eps_raise": 5, "prox_slow_ratio": 0.25,
                          "prox_slow_steps": 4, "prox_eps_shrink": 0.125},
                   "longitudinal": {"enabled": false, "stage_length_m": 0.25,
                                    "max_accel_increment_m_s2": 0,
                                    "standstill_speed_m_s": 0.03},
                   "corridor": {"turn_weight": 2.5, "relevance_distance_m": 3.0,
                                "center_tolerance_m": 0.002, "boundary_samples": 12,
                                "match_tolerance_m": 0.1, "use_path_widths": false,
                                "preview_distance_m": 0.5, "preview_clearance_m": 0.03}},
    "simulation": {"distance_m": 0, "max_time_s": 30.0, "measure_steering": true,
                   "stop_time_s": 1.25},
    "plant": {"vehicle": {"wheelbase_m": 0.352, "steer_time_constant_s": 0.12},
              "internal_step_s": 0.001, "delay_steps": 2, "noise_lateral_m": 0.005,
              "noise_yaw_deg": 0.5, "seed": 18446744073709551615}
  })";
  const Scenario s = parse_scenario(text);
  CHECK(s.name == "all-keys");
  CHECK(s.vehicle.wheelbase == 0.3);
  CHECK(s.vehicle.width == 0.25);
  CHECK(s.vehicle.length == 0.5);
  CHECK(s.vehicle.rear_overhang == 0.07);
  CHECK(s.vehicle.max_steer == 25.0 * kPi / 180.0);
  CHECK(s.vehicle.max_steer_rate == 90.0 * kPi / 180.0);
  CHECK(s.vehicle.steer_time_constant == 0.05);        // the controller's model
  CHECK(s.plant.vehicle.steer_time_constant == 0.12);  // plant.vehicle.steer_time_constant_s
  CHECK(s.simulation.measure_steering);
  // The plant's vehicle is the controller's but for the wheelbase and the lag.
  CHECK(s.plant.vehicle.width == 0.25);
  CHECK(s.plant.vehicle.max_steer == s.vehicle.max_steer);
  CHECK(s.plant.vehicle.max_steer_rate == s.vehicle.max_steer_rate);
  REQUIRE(s.path.waypoints.size() == 3);
  CHECK(s.path.waypoints[1][1] == 1.0);
  CHECK(s.reference_path.num_waypoints() == 3);
  CHECK(*s.road.left_m == 0.8);
  CHECK(*s.road.right_m == 1.2);
  CHECK(s.reference_path.width_left(2.0) == Approx(0.8));
  CHECK(s.reference_path.width_right(2.0) == Approx(1.2));
  CHECK(s.start.s_m == 0.5);
  CHECK(s.start.e_y_m == -0.4);
  CHECK(s.start.e_psi_deg == 5.0);
  CHECK(s.speed_m_s == 1.0);
  REQUIRE(s.obstacles.size() == 2);
  CHECK(s.obstacles[0].length_m == 0.14);  // default
  CHECK(s.obstacles[0].width_m == 0.14);
  CHECK(s.obstacles[1].length_m == 0.2);
  CHECK(s.obstacles[1].width_m == 0.1);
  CHECK(s.obstacles[1].yaw_deg == 45.0);
  const auto& c = s.controller;
  CHECK(c.sample_time == 0.1);
  CHECK(c.horizon == 35);
  CHECK(c.weights.e_y == 1.0);
  CHECK(c.weights.e_psi == 0.0);
  CHECK(c.weights.steer == 0.5);
  CHECK(c.weights.steer_rate == 0.2);
  CHECK(c.weights.slack_linear == 500.0);
  CHECK(c.weights.slack_quadratic == 10.0);
  CHECK(c.weights.terminal_e_y == 2.0);
  CHECK(c.weights.terminal_e_psi == 3.0);
  CHECK(c.weights.speed == 1.5);
  CHECK(c.weights.accel == 0.25);
  CHECK(c.weights.accel_rate == 0.125);
  CHECK(c.max_steer_increment == 2 * kPi / 180);
  CHECK(c.linearisation == Linearisation::moving);
  CHECK(c.discretisation == Discretisation::exact);
  CHECK(c.safety_margin == 0.02);
  CHECK(c.delay_steps == 1);
  CHECK(c.body_points_per_side == 4);
  CHECK_FALSE(c.steer_reference_from_curvature);
  CHECK(c.relaxed_threshold == 0.002);
  CHECK(c.max_obstacles == 80);  // more than the obstacles: the file's
  CHECK(c.min_speed == 0.2);
  // The projection's two derived settings keep the file's values where they are the larger.
  CHECK(c.projection.max_distance == 2.5);
  CHECK(c.projection.search_window == 3.5);
  CHECK(c.projection.max_iterations == 30);
  CHECK_FALSE(c.projection.global_fallback);
  CHECK(c.qp.primal_tol == 1e-8);
  CHECK(c.qp.dual_tol == 2e-8);
  CHECK(c.qp.zero_tol == 1e-11);
  CHECK(c.qp.max_iterations == 50);
  CHECK(c.qp.time_limit == 0.5);
  CHECK(c.qp.prox_eps == 1e-5);
  CHECK(c.qp.prox_eps_min == 1e-9);
  CHECK(c.qp.max_prox_iterations == 200);
  CHECK(c.qp.nonconvex_tol == 1e-4);
  CHECK(c.qp.prox_eps_raise == 5.0);
  CHECK(c.qp.prox_slow_ratio == 0.25);
  CHECK(c.qp.prox_slow_steps == 4);
  CHECK(c.qp.prox_eps_shrink == 0.125);
  CHECK_FALSE(c.longitudinal.enabled);
  CHECK(c.longitudinal.stage_length == 0.25);
  CHECK(c.longitudinal.max_accel_increment == 0.0);
  CHECK(c.longitudinal.standstill_speed == 0.03);
  CHECK(c.corridor.turn_weight == 2.5);
  CHECK(c.corridor.relevance_distance == 3.0);
  CHECK(c.corridor.center_tolerance == 0.002);
  CHECK(c.corridor.boundary_samples == 12);
  CHECK(c.corridor.match_tolerance == 0.1);
  CHECK_FALSE(c.corridor.use_path_widths);
  CHECK(c.corridor.preview_distance == 0.5);
  CHECK(c.corridor.preview_clearance == 0.03);
  CHECK(s.simulation.distance_m == 0.0);
  CHECK(s.simulation.max_time_s == 30.0);
  CHECK(s.simulation.stop_time_s == 1.25);
  CHECK(s.plant.internal_step == 0.001);
  CHECK(s.plant.delay_steps == 2);
  CHECK(s.plant.vehicle.wheelbase == 0.352);
  CHECK(s.plant.noise_lateral == 0.005);
  CHECK(s.plant.noise_yaw == 0.5 * kPi / 180.0);
  CHECK(s.plant.seed == 18446744073709551615u);
  // distance 0 on an open path: the rest of it from the start
  CHECK(s.run_distance(0.5) == Approx(s.reference_path.length() - 0.5));
}

TEST_CASE("A CSV path: widths bound the road unless road overrides, scale, relative file",
          "[scenario]") {
  TempDir dir("csv");
  dir.write("track.csv",
            "# x_m,y_m,w_tr_right_m,w_tr_left_m\n"
            "0,0,2,3\n10,0,2,3\n10,10,2,3\n0,10,2,3\n");
  SECTION("widths from the file, scaled") {
    const std::string f = dir.write("a.json", R"({"path": {"csv": "track.csv", "closed": true,
                                                  "scale": 0.1}, "simulation": {"distance_m": 0}})");
    const Scenario s = load_scenario(f);
    CHECK(s.name == "a");
    CHECK(s.path.source == PathSpec::Source::csv);
    CHECK(s.path.csv == "track.csv");
    CHECK(fs::equivalent(s.path.csv_path, fs::path(dir.path()) / "track.csv"));
    CHECK(s.path.closed);
    CHECK(s.path.scale == 0.1);
    CHECK(s.path_has_track_widths);
    CHECK(s.reference_path.closed());
    CHECK(s.reference_path.width_right(0.3) == Approx(0.2));
    CHECK(s.reference_path.width_left(0.3) == Approx(0.3));
    CHECK(s.reference_path.length() > 3.0);
    CHECK(s.reference_path.length() < 5.0);  // the periodic spline bulges past the square
    CHECK(s.run_distance(0.0) == s.reference_path.length());  // a lap
  }
  SECTION("road overrides one side, the other keeps the track width") {
    const std::string f = dir.write("b.json", R"({"path": {"csv": "track.csv", "closed": true},
                                                  "road": {"left_m": 0.5}})");
    const Scenario s = load_scenario(f);
    CHECK(s.reference_path.width_left(1.0) == Approx(0.5));
    CHECK(s.reference_path.width_right(1.0) == Approx(2.0));
  }
  SECTION("closed defaults to false, a 2-column file gets the default road") {
    dir.write("xy.csv", "x,y\n0,0\n1,0\n2,0.1\n");
    const std::string f = dir.write("c.json", R"({"path": {"csv": "xy.csv"}})");
    const Scenario s = load_scenario(f);
    CHECK_FALSE(s.path.closed);
    CHECK_FALSE(s.path_has_track_widths);
    CHECK(s.reference_path.width_left(0.5) == 1.0);
  }
}

TEST_CASE("A start pose instead of a path-frame start", "[scenario]") {
  const Scenario s =
      parse_scenario(R"({"start": {"pose": {"x_m": 0.5, "y_m": 0.4, "yaw_deg": -10}}})");
  CHECK(s.start.from_pose);
  CHECK(s.start.x_m == 0.5);
  CHECK(s.start.y_m == 0.4);
  CHECK(s.start.yaw_deg == -10.0);
  const Scenario d = parse_scenario(R"({"start": {"pose": {"y_m": 0.2}}})");
  CHECK(d.start.x_m == 0.0);
  CHECK(d.start.yaw_deg == 0.0);
}

TEST_CASE("Unknown keys are errors that name the key path", "[scenario][bad-input]") {
  CHECK_THAT(error_of(R"({"nmae": "x"})"),
             StartsWith("nmae | nmae: unknown key (expected one of: name, vehicle,"));
  CHECK_THAT(error_of(R"({"controller": {"horizn": 25}})"),
             StartsWith("controller.horizn | controller.horizn: unknown key (expected one of: "
                        "sample_time_s, horizon,"));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"Q1": 1}}})"),
             StartsWith("controller.weights.Q1 | controller.weights.Q1: unknown key"));
  CHECK_THAT(error_of(R"({"obstacles": [{"x_m": 1, "y_m": 0}, {"x_m": 1, "y_m": 0, "r": 1}]})"),
             StartsWith("obstacles[1].r | obstacles[1].r: unknown key"));
  CHECK_THAT(error_of(R"({"simulation": {"noise": {"sed": 3}}})"),
             StartsWith("simulation.noise.sed | simulation.noise.sed: unknown key"));
  CHECK_THAT(error_of(R"({"plant": {"sed": 3}})"),
             StartsWith("plant.sed | plant.sed: unknown key (expected one of: vehicle, "
                        "internal_step_s, delay_steps,"));
  CHECK_THAT(error_of(R"({"plant": {"vehicle": {"wheelbase": 0.3}}})"),
             StartsWith("plant.vehicle.wheelbase | plant.vehicle.wheelbase: unknown key "
                        "(expected one of: wheelbase_m,"));
  CHECK_THAT(error_of(R"({"start": {"pose": {"x": 3}}})"),
             StartsWith("start.pose.x | start.pose.x: unknown key"));
  CHECK_THAT(error_of(R"({"horizon": 3, "horizon": 4})"),
             Equals("horizon | horizon: duplicate key (each key may appear only once per object)"));
}

TEST_CASE("Values of the wrong type are errors that name the key path", "[scenario][bad-input]") {
  CHECK_THAT(error_of(R"({"controller": {"horizon": "25"}})"),
             Equals("controller.horizon | controller.horizon: expected an integer, got a string "
                    "\"25\""));
  CHECK_THAT(error_of(R"({"controller": {"horizon": 2.5}})"),
             Equals("controller.horizon | controller.horizon: expected an integer, got a number "
                    "2.5"));
  CHECK_THAT(error_of(R"({"speed_m_s": true})"),
             Equals("speed_m_s | speed_m_s: expected a number, got a boolean true"));
  CHECK_THAT(error_of(R"({"path": {"closed": 1}})"),
             Equals("path.closed | path.closed: expected a boolean (true or false), got an "
                    "integer 1"));
  CHECK_THAT(error_of(R"({"name": 3})"),
             Equals("name | name: expected a string, got an integer 3"));
  CHECK_THAT(error_of(R"({"vehicle": []})"),
             Equals("vehicle | vehicle: expected an object, got an array []"));
  CHECK_THAT(error_of(R"([1, 2])"), Contains("(top level): expected an object"));
  CHECK_THAT(error_of(R"({"obstacles": {"x_m": 1}})"),
             StartsWith("obstacles | obstacles: expected an array of obstacles"));
  CHECK_THAT(error_of(R"({"path": {"waypoints": [[0, 0], [1]]}})"),
             Equals("path.waypoints[1] | path.waypoints[1]: expected a point [x, y], got an "
                    "array [1]"));
  CHECK_THAT(error_of(R"({"path": {"waypoints": [[0, 0], [1, "a"]]}})"),
             StartsWith("path.waypoints[1][1] | path.waypoints[1][1]: expected a number"));
  CHECK_THAT(error_of(R"({"path": {"csv": 5}})"),
             StartsWith("path.csv | path.csv: expected a file name (string)"));
  CHECK_THAT(error_of(R"({"controller": {"linearisation": 1}})"),
             StartsWith("controller.linearisation | controller.linearisation: expected \"fixed\" "
                        "or \"moving\""));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"slack_linear": null}}})"),
             Equals("controller.weights.slack_linear | controller.weights.slack_linear: expected "
                    "a number, got null null"));
  CHECK_THAT(error_of(R"({"controller": {"longitudinal": "on"}})"),
             StartsWith("controller.longitudinal | controller.longitudinal: expected a boolean "
                        "(the shorthand for {\"enabled\": ...}) or an object"));
  // A renamed key's error names the key as written.
  CHECK_THAT(error_of(R"({"controller": {"linearization": 1}})"),
             StartsWith("controller.linearization | controller.linearization: expected \"fixed\" "
                        "or \"moving\""));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"slack": null}}})"),
             Equals("controller.weights.slack | controller.weights.slack: expected a number, got "
                    "null null"));
  CHECK_THAT(error_of(R"({"simulation": {"noise": {"seed": 1.5}}})"),
             StartsWith("simulation.noise.seed | simulation.noise.seed: expected an integer"));
  CHECK_THAT(error_of(R"({"plant": {"seed": 1.5}})"),
             StartsWith("plant.seed | plant.seed: expected an integer"));
  CHECK_THAT(error_of(R"({"controller": {"qp": {"max_iterations": 1e3}}})"),
             StartsWith("controller.qp.max_iterations | controller.qp.max_iterations: expected an "
                        "integer"));
}

TEST_CASE("Values out of range are errors that name the key path and the value",
          "[scenario][bad-input]") {
  // The rules are the library's own (the settings tables), in the key's unit.
  CHECK_THAT(error_of(R"({"controller": {"horizon": 0}})"),
             Equals("controller.horizon | controller.horizon: must be in [1, 100] "
                    "(limits::max_horizon), got 0"));
  CHECK_THAT(error_of(R"({"controller": {"horizon": 100000}})"),
             Equals("controller.horizon | controller.horizon: must be in [1, 100] "
                    "(limits::max_horizon), got 100000"));
  CHECK_THAT(error_of(R"({"controller": {"sample_time_s": 0}})"),
             Equals("controller.sample_time_s | controller.sample_time_s: must be finite and >= "
                    "0.001 (limits::min_sample_time), got 0"));
  CHECK_THAT(error_of(R"({"controller": {"max_steer_increment_deg": -1}})"),
             Equals("controller.max_steer_increment_deg | controller.max_steer_increment_deg: "
                    "must be finite and > 0, got -1"));
  CHECK_THAT(error_of(R"({"controller": {"max_steer_step_rad": -0.1}})"),
             Equals("controller.max_steer_step_rad | controller.max_steer_step_rad: must be "
                    "finite and > 0, got -0.1"));
  CHECK_THAT(error_of(R"({"controller": {"delay_steps": -1}})"),
             Equals("controller.delay_steps | controller.delay_steps: must be in [0, 100] "
                    "(limits::max_delay_steps), got -1"));
  CHECK_THAT(error_of(R"({"controller": {"body_points_per_side": 1}})"),
             Equals("controller.body_points_per_side | controller.body_points_per_side: must be "
                    "in [2, 10] (limits::max_body_points_per_side), got 1"));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"steer_rate": 0}}})"),
             Equals("controller.weights.steer_rate | controller.weights.steer_rate: must be "
                    "finite and > 0, got 0"));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"e_y": -1}}})"),
             Equals("controller.weights.e_y | controller.weights.e_y: must be finite and >= 0, "
                    "got -1"));
  CHECK_THAT(error_of(R"({"controller": {"qp": {"zero_tol": 1}}})"),
             Equals("controller.qp.zero_tol | controller.qp.zero_tol: must be in (0, 1), got 1"));
  // A rule between two fields (QpSettings::validate()), named by its key.
  CHECK_THAT(error_of(R"({"controller": {"qp": {"prox_eps_min": 0.1}}})"),
             Equals("controller.qp.prox_eps_min | controller.qp.prox_eps_min: must be <= "
                    "prox_eps, got 0.1"));
  CHECK_THAT(error_of(R"({"controller": {"projection": {"max_iterations": 0}}})"),
             Equals("controller.projection.max_iterations | controller.projection.max_iterations: "
                    "must be in [1, 100] (limits::max_projection_iterations), got 0"));
  CHECK_THAT(
      error_of(R"({"controller": {"longitudinal": {"standstill_speed_m_s": -1}}})"),
      Equals("controller.longitudinal.standstill_speed_m_s | "
             "controller.longitudinal.standstill_speed_m_s: must be finite and >= 0, got -1"));
  CHECK_THAT(error_of(R"({"controller": {"linearisation": "ltv"}})"),
             Equals("controller.linearisation | controller.linearisation: must be \"fixed\" or "
                    "\"moving\", got \"ltv\""));
  CHECK_THAT(error_of(R"({"controller": {"discretization": "rk4"}})"),
             Equals("controller.discretization | controller.discretization: must be \"euler\" or "
                    "\"exact\", got \"rk4\""));
  CHECK_THAT(error_of(R"({"vehicle": {"max_steer_deg": 90}})"),
             Equals("vehicle.max_steer_deg | vehicle.max_steer_deg: must be in (0, 90), got 90"));
  CHECK_THAT(error_of(R"({"vehicle": {"wheelbase_m": 0}})"),
             Equals("vehicle.wheelbase_m | vehicle.wheelbase_m: must be finite and > 0, got 0"));
  CHECK_THAT(error_of(R"({"vehicle": {"length_m": 0.05}})"),
             Equals("vehicle.rear_overhang_m | vehicle.rear_overhang_m: must be < length (0.05), "
                    "got 0.065"));
  CHECK_THAT(error_of(R"({"plant": {"vehicle": {"length_m": 0.05}}})"),
             Equals("plant.vehicle.rear_overhang_m | plant.vehicle.rear_overhang_m: must be < "
                    "length (0.05), got 0.065"));
  CHECK_THAT(error_of(R"({"speed_m_s": 0})"), Equals("speed_m_s | speed_m_s: must be > 0, got 0"));
  CHECK_THAT(error_of(R"({"road": {"left_m": 0}})"),
             Equals("road.left_m | road.left_m: must be > 0, got 0"));
  CHECK_THAT(error_of(R"({"start": {"e_psi_deg": 90}})"),
             Equals("start.e_psi_deg | start.e_psi_deg: must be in (-90, 90), got 90"));
  CHECK_THAT(error_of(R"({"start": {"s_m": 12}})"),
             Equals("start.s_m | start.s_m: must be in [0, 11] (the path's length), got 12"));
  CHECK_THAT(error_of(R"({"obstacles": [{"x_m": 1, "y_m": 0, "width_m": -0.1}]})"),
             Equals("obstacles[0].width_m | obstacles[0].width_m: must be >= 0, got -0.1"));
  CHECK_THAT(error_of(R"({"simulation": {"distance_m": -1}})"),
             Equals("simulation.distance_m | simulation.distance_m: must be finite and >= 0 (0: a "
                    "lap of a closed path, to the end of an open one), got -1"));
  CHECK_THAT(error_of(R"({"simulation": {"max_time_s": 0}})"),
             Equals("simulation.max_time_s | simulation.max_time_s: must be finite and > 0, got "
                    "0"));
  CHECK_THAT(error_of(R"({"plant": {"vehicle": {"wheelbase_m": -0.3}}})"),
             Equals("plant.vehicle.wheelbase_m | plant.vehicle.wheelbase_m: must be finite and > "
                    "0, got -0.3"));
  CHECK_THAT(error_of(R"({"simulation": {"plant_wheelbase_m": -0.3}})"),
             Equals("simulation.plant_wheelbase_m | simulation.plant_wheelbase_m: must be finite "
                    "and > 0, got -0.3"));
  CHECK_THAT(error_of(R"({"plant": {"noise_lateral_m": -0.01}})"),
             Equals("plant.noise_lateral_m | plant.noise_lateral_m: must be finite and >= 0, got "
                    "-0.01"));
  CHECK_THAT(error_of(R"({"plant": {"noise_yaw_deg": -1}})"),
             Equals("plant.noise_yaw_deg | plant.noise_yaw_deg: must be finite and >= 0, got -1"));
  CHECK_THAT(error_of(R"({"plant": {"internal_step_s": -1}})"),
             Equals("plant.internal_step_s | plant.internal_step_s: must be finite and >= 0 (0: "
                    "dt / 10), got -1"));
  CHECK_THAT(error_of(R"({"plant": {"internal_step_s": 1e-9}})"),
             Equals("plant.internal_step_s | plant.internal_step_s: must be >= dt / 100000 = "
                    "5e-07 s (dt = 0.05 s), got 1e-09"));
  CHECK_THAT(error_of(R"({"simulation": {"noise": {"e_y_m": -0.01}}})"),
             Equals("simulation.noise.e_y_m | simulation.noise.e_y_m: must be finite and >= 0, "
                    "got -0.01"));
  CHECK_THAT(error_of(R"({"simulation": {"noise": {"seed": -1}}})"),
             Equals("simulation.noise.seed | simulation.noise.seed: must be >= 0, got -1"));
  CHECK_THAT(error_of(R"({"path": {"csv": "a.csv", "scale": 0}})"),
             Equals("path.scale | path.scale: must be > 0, got 0"));
}

TEST_CASE("Inconsistent combinations are errors", "[scenario][bad-input]") {
  CHECK_THAT(error_of(R"({"path": {"waypoints": [[0, 0], [1, 0]], "csv": "a.csv"}})"),
             Equals("path | path: give either \"waypoints\" or \"csv\", not both"));
  CHECK_THAT(error_of(R"({"path": {"scale": 2}})"),
             Equals("path.scale | path.scale: only allowed together with path.csv"));
  CHECK_THAT(error_of(R"({"start": {"s_m": 1, "pose": {"x_m": 0}}})"),
             Equals("start | start: give either s_m / e_y_m / e_psi_deg or pose, not both"));
  CHECK_THAT(error_of(R"({"obstacles": [{"y_m": 0}]})"),
             Equals("obstacles[0].x_m | obstacles[0].x_m: required key is missing"));
  CHECK_THAT(error_of(R"({"path": {"waypoints": [[0, 0]]}})"),
             Equals("path.waypoints | path.waypoints: needs at least 2 points, got 1"));
  CHECK_THAT(error_of(R"({"path": {"waypoints": [[0, 0], [1, 0], [1, 0], [2, 0]]}})"),
             StartsWith("path.waypoints[2] | path.waypoints[2]: waypoints 1 and 2 are duplicates"));
  CHECK_THAT(error_of(R"({"start": {"s_m": 11}, "simulation": {"distance_m": 0}})"),
             StartsWith("simulation.distance_m | simulation.distance_m: 0 means"));
}

TEST_CASE("Malformed JSON is an error with its line and column", "[scenario][bad-input]") {
  const std::string e = error_of("{\n  \"name\": \"x\",\n  \"speed_m_s\": ,\n}");
  CHECK_THAT(e, StartsWith(" | test.json: invalid JSON: parse error at line 3, column"));
}

TEST_CASE("Missing files and malformed CSV are errors", "[scenario][bad-input]") {
  TempDir dir("files");
  SECTION("missing scenario file") {
    try {
      load_scenario(dir.path() + "/nope.json");
      FAIL("no error");
    } catch (const ScenarioError& e) {
      CHECK(e.key().empty());
      CHECK_THAT(e.what(), StartsWith("cannot open scenario file '"));
      CHECK_THAT(e.what(), Contains("nope.json'"));
    }
  }
  SECTION("missing CSV file, relative to the scenario file") {
    const std::string f = dir.write("s.json", R"({"path": {"csv": "missing.csv"}})");
    try {
      load_scenario(f);
      FAIL("no error");
    } catch (const ScenarioError& e) {
      CHECK(e.key() == "path.csv");
      CHECK_THAT(e.what(), StartsWith("path.csv: cannot open path file '"));
      CHECK_THAT(e.what(), Contains("missing.csv'"));
    }
  }
  SECTION("a non-numeric CSV field, with the file and line") {
    dir.write("bad.csv", "x,y\n0,0\n1,abc\n");
    const std::string f = dir.write("s.json", R"({"path": {"csv": "bad.csv"}})");
    try {
      load_scenario(f);
      FAIL("no error");
    } catch (const ScenarioError& e) {
      CHECK(e.key() == "path.csv");
      CHECK_THAT(e.what(), Contains("bad.csv:3: column 2 (y) is not a number: 'abc'"));
    }
  }
  SECTION("a CSV with a wrong column count") {
    dir.write("cols.csv", "0,0\n1,0,5\n");
    const std::string f = dir.write("s.json", R"({"path": {"csv": "cols.csv"}})");
    CHECK_THROWS_WITH(load_scenario(f), Contains("cols.csv:2: expected 2 columns"));
  }
  SECTION("a CSV whose points the path rejects, with the line") {
    dir.write("dup.csv", "# comment\n0,0\n1,0\n1,0\n2,1\n");
    const std::string f = dir.write("s.json", R"({"path": {"csv": "dup.csv"}})");
    CHECK_THROWS_WITH(load_scenario(f), Contains("dup.csv:4: waypoints 1 and 2 are duplicates"));
  }
}

TEST_CASE("Overrides are applied before parsing and validated like the file", "[scenario]") {
  TempDir dir("set");
  const std::string f = dir.write("s.json", R"({"controller": {"horizon": 25}, "name": "base"})");
  const Scenario s = load_scenario(
      f, {"controller.horizon=35", "controller.linearization=moving",
          "controller.weights.steer=0.3", "name=\"swept\"", "simulation.noise.seed=7"});
  CHECK(s.controller.horizon == 35);
  CHECK(s.controller.linearisation == Linearisation::moving);
  CHECK(s.controller.weights.steer == 0.3);
  CHECK(s.name == "swept");
  CHECK(s.plant.seed == 7u);
  CHECK_THROWS_WITH(load_scenario(f, {"controller.horizon=0"}),
                    Equals("controller.horizon: must be in [1, 100] (limits::max_horizon), got 0"));
  CHECK_THROWS_WITH(load_scenario(f, {"controller.horizn=3"}),
                    StartsWith("controller.horizn: unknown key"));
  CHECK_THROWS_WITH(load_scenario(f, {"horizon"}), Contains("expected KEY=VALUE"));
  CHECK_THROWS_WITH(load_scenario(f, {"name.x=1"}), Contains("not an object"));
}

// The keys of the previous release that the settings tables renamed: each is read for one release
// as its new key (the same resolved scenario, every value), with one warning naming both.
TEST_CASE("Renamed keys are read as their new keys, with a warning each", "[scenario]") {
  struct Case {
    const char* old_json;
    const char* new_json;
    const char* old_key;
    const char* new_key;
  };
  const Case cases[] = {
      {R"({"controller": {"max_steer_step_rad": 0.03490658503988659}})",
       R"({"controller": {"max_steer_increment_deg": 2}})", "controller.max_steer_step_rad",
       "controller.max_steer_increment_deg"},
      {R"({"controller": {"linearization": "moving"}})",
       R"({"controller": {"linearisation": "moving"}})", "controller.linearization",
       "controller.linearisation"},
      {R"({"controller": {"discretization": "exact"}})",
       R"({"controller": {"discretisation": "exact"}})", "controller.discretization",
       "controller.discretisation"},
      {R"({"controller": {"max_qp_iterations": 77}})",
       R"({"controller": {"qp": {"max_iterations": 77}}})", "controller.max_qp_iterations",
       "controller.qp.max_iterations"},
      {R"({"controller": {"longitudinal": true, "stage_length_m": 0.2}})",
       R"({"controller": {"longitudinal": {"enabled": true, "stage_length_m": 0.2}}})",
       "controller.stage_length_m", "controller.longitudinal.stage_length_m"},
      {R"({"controller": {"stage_length_m": 0.3}})",
       R"({"controller": {"longitudinal": {"stage_length_m": 0.3}}})", "controller.stage_length_m",
       "controller.longitudinal.stage_length_m"},
      {R"({"controller": {"longitudinal": true, "max_accel_step_m_s2": 7}})",
       R"({"controller": {"longitudinal": {"enabled": true, "max_accel_increment_m_s2": 7}}})",
       "controller.max_accel_step_m_s2", "controller.longitudinal.max_accel_increment_m_s2"},
      {R"({"controller": {"weights": {"slack": 12.5}}})",
       R"({"controller": {"weights": {"slack_linear": 12.5}}})", "controller.weights.slack",
       "controller.weights.slack_linear"},
      {R"({"simulation": {"delay_steps": 2}})", R"({"plant": {"delay_steps": 2}})",
       "simulation.delay_steps", "plant.delay_steps"},
      {R"({"simulation": {"plant_wheelbase_m": 0.352}})",
       R"({"plant": {"vehicle": {"wheelbase_m": 0.352}}})", "simulation.plant_wheelbase_m",
       "plant.vehicle.wheelbase_m"},
      {R"({"simulation": {"plant_steer_time_constant_s": 0.1}})",
       R"({"plant": {"vehicle": {"steer_time_constant_s": 0.1}}})",
       "simulation.plant_steer_time_constant_s", "plant.vehicle.steer_time_constant_s"},
      {R"({"simulation": {"plant_accel_time_constant_s": 0.2}})",
       R"({"plant": {"vehicle": {"accel_time_constant_s": 0.2}}})",
       "simulation.plant_accel_time_constant_s", "plant.vehicle.accel_time_constant_s"},
      {R"({"plant": {"accel_time_constant_s": 0.2}})",
       R"({"plant": {"vehicle": {"accel_time_constant_s": 0.2}}})", "plant.accel_time_constant_s",
       "plant.vehicle.accel_time_constant_s"},
      {R"({"simulation": {"noise": {"e_y_m": 0.005}}})", R"({"plant": {"noise_lateral_m": 0.005}})",
       "simulation.noise.e_y_m", "plant.noise_lateral_m"},
      {R"({"simulation": {"noise": {"yaw_deg": 0.5}}})", R"({"plant": {"noise_yaw_deg": 0.5}})",
       "simulation.noise.yaw_deg", "plant.noise_yaw_deg"},
      {R"({"controller": {"longitudinal": true}, "simulation": {"noise": {"speed_m_s": 0.01}}})",
       R"({"controller": {"longitudinal": true}, "plant": {"noise_speed_m_s": 0.01}})",
       "simulation.noise.speed_m_s", "plant.noise_speed_m_s"},
      {R"({"simulation": {"noise": {"seed": 7}}})", R"({"plant": {"seed": 7}})",
       "simulation.noise.seed", "plant.seed"}};
  for (const Case& c : cases) {
    INFO(c.old_json);
    const Scenario a = parse_scenario(c.old_json);
    const Scenario b = parse_scenario(c.new_json);
    CHECK(scenario_to_json(a) == scenario_to_json(b));
    CHECK(b.warnings.empty());
    REQUIRE(a.warnings.size() == 1);
    CHECK(a.warnings[0].key == c.old_key);
    CHECK(a.warnings[0].new_key == c.new_key);
    CHECK_THAT(a.warnings[0].message,
               StartsWith(std::string(c.old_key) + " is deprecated: it is " + c.new_key));
  }
  // The old key's radians are the new key's degrees, bit for bit where a decimal of degrees reads
  // back as them (pi/90 is 2 degrees); else the nearest such radians (0.0175 has none).
  CHECK(parse_scenario(cases[0].old_json).controller.max_steer_increment == 0.03490658503988659);
  const double near = parse_scenario(R"({"controller": {"max_steer_step_rad": 0.0175}})")
                          .controller.max_steer_increment;
  CHECK(std::abs(near - 0.0175) <= 4 * std::numeric_limits<double>::epsilon() * 0.0175);
  // Every old key at once, as the example files had them: one warning each.
  const Scenario all = parse_scenario(R"({"controller": {"max_steer_step_rad": 0.05,
      "linearization": "fixed", "discretization": "euler", "max_qp_iterations": 400,
      "longitudinal": true, "stage_length_m": 0.1, "max_accel_step_m_s2": 5,
      "weights": {"slack": 10}}, "simulation": {"delay_steps": 1, "plant_wheelbase_m": 0.3,
      "plant_steer_time_constant_s": 0.05, "plant_accel_time_constant_s": 0.1,
      "noise": {"e_y_m": 0.01, "yaw_deg": 1, "speed_m_s": 0.02, "seed": 5}}})");
  CHECK(all.warnings.size() == 15);
  CHECK(all.controller.longitudinal.enabled);
  CHECK(all.plant.seed == 5u);
  CHECK(all.plant.vehicle.wheelbase == 0.3);
  CHECK(all.vehicle.wheelbase == 0.32);
}

TEST_CASE("A renamed key together with its new key, and renamed keys in --set",
          "[scenario][bad-input]") {
  CHECK(error_of(R"({"controller": {"linearization": "fixed", "linearisation": "moving"}})") ==
        "controller.linearization | controller.linearization: is the old name of "
        "controller.linearisation, which is given too: give controller.linearisation only");
  CHECK(error_of(R"({"simulation": {"noise": {"seed": 3}}, "plant": {"seed": 4}})")
            .rfind("simulation.noise.seed | ", 0) == 0);
  TempDir dir("renamed");
  const std::string f = dir.write(
      "s.json",
      R"({"controller": {"max_steer_step_rad": 0.05}, "simulation": {"noise": {"seed": 2}}})");
  // --set with the new key replaces the file's old one; with an old key it warns as in a file.
  const Scenario s = load_scenario(
      f, {"controller.max_steer_increment_deg=2", "controller.max_qp_iterations=300"});
  CHECK(s.controller.max_steer_increment == 2 * kPi / 180);
  CHECK(s.controller.qp.max_iterations == 300);
  REQUIRE(s.warnings.size() == 3);
  CHECK(s.warnings[0].key == "controller.max_steer_step_rad");
  CHECK(s.warnings[1].key == "simulation.noise.seed");
  CHECK(s.warnings[2].key == "controller.max_qp_iterations");
  CHECK_THAT(s.warnings[2].message, StartsWith("--set controller.max_qp_iterations is deprecated"));
  // A key given twice (the file and --set) warns once.
  CHECK(load_scenario(f, {"simulation.noise.seed=9"}).warnings.size() == 2);
  CHECK(load_scenario(f, {"simulation.noise.seed=9"}).plant.seed == 9u);
  CHECK_THROWS_WITH(load_scenario(f, {"controller.max_steer_step_rad=0"}),
                    Equals("controller.max_steer_step_rad: must be finite and > 0, got 0"));
  CHECK_THROWS_WITH(load_scenario(f, {"controller.max_qp_iterations=0"}),
                    Equals("controller.max_qp_iterations: must be >= 1, got 0"));
  // The boolean form of controller.longitudinal takes a member set with --set.
  const std::string g = dir.write("l.json", R"({"controller": {"longitudinal": true}})");
  const Scenario l = load_scenario(g, {"controller.longitudinal.stage_length_m=0.25"});
  CHECK(l.controller.longitudinal.enabled);
  CHECK(l.controller.longitudinal.stage_length == 0.25);
}

TEST_CASE("The resolved scenario round-trips through its JSON", "[scenario]") {
  const Scenario a = parse_scenario(R"({"name": "rt", "start": {"e_y_m": 0.4},
      "obstacles": [{"x_m": 2, "y_m": 0.03}], "controller": {"linearisation": "moving"},
      "road": {"right_m": 0.7}})");
  const std::string text = scenario_to_json(a);
  const Scenario b = parse_scenario(text);
  CHECK(scenario_to_json(b) == text);
  CHECK(b.start.e_y_m == 0.4);
  CHECK(b.controller.linearisation == Linearisation::moving);
  CHECK(*b.road.right_m == 0.7);
  CHECK_FALSE(b.road.left_m.has_value());
}

// Angles are radians inside and degrees in the file: the writer must pick degrees that the
// parser turns back into the same radians, bit for bit, and the shortest such decimal.
TEST_CASE("Angles in degrees round-trip to the same radians", "[scenario]") {
  for (const double deg : {30.0, 60.0, 0.5, 25.123456789, 89.99999999, 1e-7, 33.3, 45.0}) {
    INFO(deg);
    const std::string text =
        "{\"vehicle\": {\"max_steer_deg\": " + fmt::format("{}", std::min(deg, 89.0)) +
        ", \"max_steer_rate_deg_s\": " + fmt::format("{}", deg) +
        "}, \"plant\": {\"noise_yaw_deg\": " + fmt::format("{}", deg) + "}}";
    const Scenario a = parse_scenario(text);
    CHECK(a.vehicle.max_steer_rate == deg * kPi / 180.0);
    const Scenario b = parse_scenario(scenario_to_json(a));
    CHECK(b.vehicle.max_steer == a.vehicle.max_steer);
    CHECK(b.vehicle.max_steer_rate == a.vehicle.max_steer_rate);
    CHECK(b.plant.noise_yaw == a.plant.noise_yaw);
  }
  // The library's own default, 30 deg in radians, is written as 30.
  CHECK_THAT(scenario_to_json(parse_scenario("{}"), -1), Contains("\"max_steer_deg\":30.0"));
}

TEST_CASE("Every example scenario file parses", "[scenario]") {
  const fs::path dir = fs::path(PATHMPC_EXAMPLES_DIR) / "scenarios";
  int count = 0;
  if (fs::is_directory(dir)) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.path().extension() != ".json") continue;
      INFO(entry.path().string());
      CHECK_NOTHROW(load_scenario(entry.path().string()));
      ++count;
    }
  }
  std::printf("parsed %d example scenario files\n", count);
  CHECK(count >= 1);
}

TEST_CASE("fmt formatters print the status enums by name and a step compactly", "[format]") {
  CHECK(fmt::format("{}", pathmpc::ControllerStatus::optimal) == "optimal");
  CHECK(fmt::format("{}", pathmpc::ControllerStatus::fallback_shifted) == "fallback_shifted");
  CHECK(fmt::format("{}", pathmpc::ControllerStatus::projection_failed) == "projection_failed");
  CHECK(fmt::format("{}", pathmpc::QpStatus::iteration_limit) == "iteration_limit");
  CHECK(fmt::format("{}", pathmpc::ProjectionStatus::too_far_from_path) == "too_far_from_path");
  CHECK(fmt::format("{}", pathmpc::PassSide::left) == "left");
  CHECK(fmt::format("{}", pathmpc::PassSide::right) == "right");
  CHECK(fmt::format("{}", Linearisation::moving) == "moving");
  CHECK(fmt::format("{}", Discretisation::exact) == "exact");
  CHECK(fmt::format("[{:>9}]", pathmpc::QpStatus::optimal) == "[  optimal]");
  CHECK(fmt::format("[{:<9}]", pathmpc::PassSide::left) == "[left     ]");

  pathmpc::StepResult<double> r;
  r.steering = 3.0 * kPi / 180;
  r.steering_increment = -0.5 * kPi / 180;
  r.status = pathmpc::ControllerStatus::relaxed;
  r.qp_status = pathmpc::QpStatus::optimal;
  r.qp_iterations = 4;
  r.max_slack = 0.0012;
  r.frenet = {2.5, -0.0123, 0.0};
  r.relaxed_stages = 2;
  r.first_relaxed_stage = 7;
  r.time_total_us = 41.26;
  CHECK(fmt::format("{}", r) ==
        "u=+3.00deg du=-0.50deg relaxed qp=4it(optimal) slack=0.0012 s=2.500m e_y=-0.0123m "
        "relaxed=2@7 t=41.3us");
  pathmpc::StepResult<float> f;
  f.status = pathmpc::ControllerStatus::invalid_input;
  CHECK_THAT(fmt::format("{}", f), StartsWith("u=+0.00deg du=+0.00deg invalid_input qp=0it("));
}

// ---- Hardening: inputs found by fuzzing
// -----------------------------------------------

TEST_CASE("A number beyond the range of double is an error naming its key",
          "[scenario][bad-input]") {
  // nlohmann throws out_of_range (not parse_error) for these; it used to escape and abort.
  CHECK(error_of(R"({"speed_m_s": 1e400})") ==
        "speed_m_s | speed_m_s: number out of range: number overflow parsing '1e400'");
  CHECK_THAT(error_of(R"({"controller": {"weights": {"e_y": -1e309}}})"),
             StartsWith("controller.weights.e_y | controller.weights.e_y: number out of range"));
  CHECK_THAT(error_of(R"({"path": {"waypoints": [[0, 0], [1e999, 0]]}})"),
             StartsWith("path.waypoints[1][0] | path.waypoints[1][0]: number out of range"));
  CHECK_THAT(error_of(R"({"obstacles": [{"x_m": 1, "y_m": 0}, {"x_m": 1, "y_m": 2e308}]})"),
             StartsWith("obstacles[1].y_m | obstacles[1].y_m: number out of range"));
  TempDir dir("range");
  const std::string f = dir.write("s.json", "{}");
  try {
    load_scenario(f, {"speed_m_s=1e400"});
    FAIL("no error");
  } catch (const ScenarioError& e) {
    CHECK(e.key() == "speed_m_s");
    CHECK_THAT(e.what(), StartsWith("speed_m_s: number out of range"));
  }
  CHECK_THROWS_WITH(load_scenario(f, {"obstacles=[{\"x_m\": 1, \"y_m\": 1e400}]"}),
                    StartsWith("obstacles[0].y_m: number out of range"));
}

TEST_CASE("Deep nesting is refused while parsing, with a short message", "[scenario][bad-input]") {
  // 100,000 '[' under a key of the wrong type used to overflow the stack while the message
  // printed the value.
  const std::string deep =
      "{\"name\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  const std::string e = error_of(deep);
  CHECK(e == "name | name: nested more than 16 levels deep");
  // Within the limit: the wrong type is reported with a bounded rendering of the value.
  const std::string shallow = "{\"name\": " + std::string(10, '[') + std::string(10, ']') + "}";
  CHECK(error_of(shallow) == "name | name: expected a string, got an array [[[[[[[[[[]]]]]]]]]]");
  std::string wide = "{\"name\": [0";
  for (int i = 0; i < 20000; ++i) wide += ",1";
  CHECK(error_of(wide + "]}") ==
        "name | name: expected a string, got an array [0,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,...");
  TempDir dir("deep");
  const std::string f = dir.write("s.json", "{}");
  CHECK_THROWS_WITH(load_scenario(f, {"vehicle=" + std::string(50, '[') + std::string(50, ']')}),
                    Equals("vehicle: nested more than 16 levels deep"));
}

TEST_CASE("Invalid UTF-8 is an error naming the key, or replaced in names",
          "[scenario][bad-input]") {
  TempDir dir("utf8");
  const std::string f = dir.write("s.json", "{}");
  // A value that is not JSON and not UTF-8 (nlohmann could not even print it).
  CHECK_THROWS_WITH(load_scenario(f, {"controller.horizon=\xff"}),
                    Equals("controller.horizon: --set: the value is not valid UTF-8"));
  CHECK_THROWS_WITH(load_scenario(f, {"name=a\xff"}),
                    Equals("name: --set: the value is not valid UTF-8"));
  CHECK_THROWS_WITH(load_scenario(f, {"na\xc3me=1"}),
                    StartsWith("na?me: --set: the key is not valid UTF-8"));
  // JSON text with invalid UTF-8 in a string is invalid JSON.
  CHECK_THAT(error_of("{\"name\": \"a\xff\"}"), Contains("invalid JSON"));
  // The file's own name: the default scenario name replaces the bytes, and everything that is
  // written (the resolved JSON) stays valid UTF-8.
  const std::string g = dir.write("bad\xff\xc3name.json", R"({"speed_m_s": 0.4})");
  const Scenario s = load_scenario(g);
  CHECK(s.name == "bad??name");
  CHECK_NOTHROW(parse_scenario(scenario_to_json(s)));
  // Well-formed multi-byte names are kept.
  CHECK(parse_scenario(R"({"name": "Spa–Francorchamps ∅"})").name == "Spa–Francorchamps ∅");
}

TEST_CASE("A duplicate key is named by its whole key path", "[scenario][bad-input]") {
  CHECK(error_of(R"({"obstacles": [{"x_m": 1, "y_m": 0}, {"x_m": 1, "x_m": 2, "y_m": 0}]})") ==
        "obstacles[1].x_m | obstacles[1].x_m: duplicate key (each key may appear only once per "
        "object)");
  CHECK_THAT(error_of(R"({"controller": {"weights": {"e_y": 1, "e_y": 2}}})"),
             StartsWith("controller.weights.e_y | controller.weights.e_y: duplicate key"));
  // The same key in two different objects is not a duplicate.
  CHECK_NOTHROW(parse_scenario(R"({"obstacles": [{"x_m": 1, "y_m": 0}, {"x_m": 2, "y_m": 0}]})"));
}

TEST_CASE("A scenario name becomes one safe file-name component", "[scenario][bad-input]") {
  using pathmpc::tools::safe_file_name;
  CHECK(safe_file_name("thesis-obstacles") == "thesis-obstacles");
  CHECK(safe_file_name("/somewhere/else") == "_somewhere_else");
  CHECK(safe_file_name("../../x") == "_.._.._x");
  CHECK(safe_file_name("..") == "_..");
  CHECK(safe_file_name(".") == "_.");
  CHECK(safe_file_name("") == "_");
  CHECK(safe_file_name("a\\b:c d\xc3\xa9") == "a_b_c_d__");
  CHECK(safe_file_name(std::string(300, 'x')).size() == 100);
  // Whatever the name, the folder it gives stays directly under its parent.
  for (const std::string name : {"../../x", "/abs", "a/../../b", "..", "~", "x/\0y"}) {
    const fs::path p = fs::path("pathmpc-sim-out") / safe_file_name(name);
    CHECK(p.lexically_normal().parent_path() == fs::path("pathmpc-sim-out"));
  }
}

// The scenario layer takes its defaults from the library, so that a scenario file and a program
// that constructs the library's structs itself run the same controller and plant.
TEST_CASE("Scenario defaults are the library's", "[scenario]") {
  const Scenario s = parse_scenario("{}");
  const pathmpc::ControllerSettings<double> lib;
  const pathmpc::VehicleParameters<double> car;
  const pathmpc::sim::PlantSettings<double> plant;
  CHECK(s.vehicle.wheelbase == car.wheelbase);
  CHECK(s.vehicle.width == car.width);
  CHECK(s.vehicle.length == car.length);
  CHECK(s.vehicle.rear_overhang == car.rear_overhang);
  CHECK(s.vehicle.max_steer == car.max_steer);
  CHECK(s.vehicle.max_steer_rate == car.max_steer_rate);
  CHECK(s.controller.qp.max_iterations == lib.qp.max_iterations);
  CHECK(s.controller.sample_time == lib.sample_time);
  CHECK(s.controller.horizon == lib.horizon);
  CHECK(s.controller.max_steer_increment == lib.max_steer_increment);
  CHECK(s.controller.linearisation == lib.linearisation);
  CHECK(s.controller.discretisation == lib.discretisation);
  CHECK(s.controller.safety_margin == lib.safety_margin);
  CHECK(s.controller.delay_steps == lib.delay_steps);
  CHECK(s.controller.min_speed == lib.min_speed);
  CHECK(s.controller.steer_reference_from_curvature == lib.steer_reference_from_curvature);
  CHECK(s.controller.relaxed_threshold == lib.relaxed_threshold);
  CHECK(s.controller.weights == lib.weights);
  CHECK(s.controller.corridor.turn_weight == lib.corridor.turn_weight);
  CHECK(s.controller.corridor.relevance_distance == lib.corridor.relevance_distance);
  CHECK(s.controller.corridor.center_tolerance == lib.corridor.center_tolerance);
  CHECK(s.controller.corridor.boundary_samples == lib.corridor.boundary_samples);
  CHECK(s.controller.corridor.match_tolerance == lib.corridor.match_tolerance);
  CHECK(s.controller.corridor.use_path_widths == lib.corridor.use_path_widths);
  CHECK(s.controller.corridor.road_left == lib.corridor.road_left);
  CHECK(s.controller.corridor.road_right == lib.corridor.road_right);
  CHECK(s.controller.projection.max_iterations == lib.projection.max_iterations);
  CHECK(s.controller.projection.global_fallback == lib.projection.global_fallback);
  CHECK(s.plant.vehicle.wheelbase == plant.vehicle.wheelbase);
  CHECK(s.plant.internal_step == plant.internal_step);
  CHECK(s.plant.vehicle.steer_time_constant == plant.vehicle.steer_time_constant);
  CHECK(s.plant.delay_steps == plant.delay_steps);
  CHECK(s.plant.noise_lateral == plant.noise_lateral);
  CHECK(s.plant.noise_yaw == plant.noise_yaw);
  CHECK(s.plant.seed == plant.seed);
}

// The settings the tool derives are the library's default or more, and are listed with it.
TEST_CASE("Derived settings: the projection reaches across the road, room for the obstacles",
          "[scenario]") {
  const pathmpc::ControllerSettings<double> lib;
  const Scenario d = parse_scenario("{}");
  REQUIRE(d.derived.size() == 3);
  // The default road is 1 m each side: 1.5 m; 0.5 m/s x 0.05 s x 4 = 0.1 m < 2 m; 0 obstacles.
  CHECK(d.derived[0].name == "projection.max_distance");
  CHECK(d.controller.projection.max_distance == 1.5);
  CHECK(d.derived[0].value == 1.5);
  CHECK(d.derived[0].library_default == lib.projection.max_distance);
  CHECK(d.controller.projection.search_window == lib.projection.search_window);
  CHECK(d.derived[1].value == d.derived[1].library_default);
  CHECK(d.controller.max_obstacles == lib.max_obstacles);
  // A narrow road keeps the library's 1 m; a fast, coarse run widens the search window.
  std::string many = "[";
  for (int i = 0; i < 70; ++i)
    many += (i ? ", " : "") + fmt::format("{{\"x_m\": {}, \"y_m\": 5}}", i);
  const Scenario e = parse_scenario(R"({"road": {"left_m": 0.3, "right_m": 0.4}, "speed_m_s": 20,
      "controller": {"sample_time_s": 0.1}, "obstacles": )" +
                                    many + "]}");
  CHECK(e.controller.projection.max_distance == lib.projection.max_distance);
  CHECK(e.controller.projection.search_window == Approx(8.0));
  CHECK(e.controller.max_obstacles == 70);
  CHECK(e.derived[2].value == 70.0);
  CHECK(e.derived[2].library_default == double(lib.max_obstacles));
  // Reparsing the written scenario derives the same.
  const Scenario f = parse_scenario(scenario_to_json(e));
  CHECK(f.controller.projection.search_window == e.controller.projection.search_window);
  CHECK(f.controller.max_obstacles == e.controller.max_obstacles);
}

TEST_CASE("controller.min_speed_m_s: a speed below it is refused, naming speed_m_s",
          "[scenario][bad-input]") {
  CHECK(parse_scenario(R"({"speed_m_s": 0.05})").controller.min_speed == 0.05);
  CHECK(error_of(R"({"speed_m_s": 0.04})") ==
        "speed_m_s | speed_m_s: must be >= controller.min_speed_m_s (0.05), got 0.04");
  CHECK(parse_scenario(R"({"speed_m_s": 0.04, "controller": {"min_speed_m_s": 0.02}})")
            .controller.min_speed == 0.02);
  CHECK(error_of(R"({"controller": {"min_speed_m_s": 0}})") ==
        "controller.min_speed_m_s | controller.min_speed_m_s: must be finite and > 0, got 0");
}

// Each controller.corridor key reaches the settings of the controller built from the scenario.
TEST_CASE("controller.corridor keys reach the controller's CorridorSettings", "[scenario]") {
  const Scenario s = parse_scenario(R"({"controller": {"corridor": {"turn_weight": 0.25,
      "relevance_distance_m": 2.5, "center_tolerance_m": 0.004, "boundary_samples": 3,
      "match_tolerance_m": 0.02, "use_path_widths": false}}})");
  const pathmpc::MpcController<double> mpc(s.vehicle, s.reference_path, s.controller);
  const pathmpc::CorridorSettings<double>& c = mpc.settings().corridor;
  CHECK(c.turn_weight == 0.25);
  CHECK(c.relevance_distance == 2.5);
  CHECK(c.center_tolerance == 0.004);
  CHECK(c.boundary_samples == 3);
  CHECK(c.match_tolerance == 0.02);
  CHECK_FALSE(c.use_path_widths);
  // The rest of the controller's settings are those of the file's other keys.
  CHECK(mpc.settings().horizon == 25);
}

TEST_CASE("A bad controller.corridor value is refused, naming its key", "[scenario][bad-input]") {
  CHECK(error_of(R"({"controller": {"corridor": {"turn_weight": -1}}})") ==
        "controller.corridor.turn_weight | controller.corridor.turn_weight: must be finite and "
        ">= 0, got -1");
  CHECK(error_of(R"({"controller": {"corridor": {"relevance_distance_m": 0}}})") ==
        "controller.corridor.relevance_distance_m | controller.corridor.relevance_distance_m: "
        "must be > 0, got 0");
  CHECK(error_of(R"({"controller": {"corridor": {"center_tolerance_m": -0.1}}})") ==
        "controller.corridor.center_tolerance_m | controller.corridor.center_tolerance_m: must "
        "be >= 0, got -0.1");
  CHECK(error_of(R"({"controller": {"corridor": {"boundary_samples": 0}}})") ==
        "controller.corridor.boundary_samples | controller.corridor.boundary_samples: must be "
        "in [1, 50] (limits::max_boundary_samples), got 0");
  CHECK(error_of(R"({"controller": {"corridor": {"boundary_samples": 2.5}}})") ==
        "controller.corridor.boundary_samples | controller.corridor.boundary_samples: expected "
        "an integer, got a number 2.5");
  CHECK(error_of(R"({"controller": {"corridor": {"match_tolerance_m": "x"}}})") ==
        "controller.corridor.match_tolerance_m | controller.corridor.match_tolerance_m: "
        "expected a number or null (none), got a string \"x\"");
  CHECK(error_of(R"({"controller": {"corridor": {"use_path_widths": 1}}})") ==
        "controller.corridor.use_path_widths | controller.corridor.use_path_widths: expected a "
        "boolean (true or false), got an integer 1");
  CHECK_THAT(error_of(R"({"controller": {"corridor": {"road_left_m": 1}}})"),
             StartsWith("controller.corridor.road_left_m | controller.corridor.road_left_m: "
                        "unknown key (expected one of: use_path_widths, center_tolerance_m, "
                        "turn_weight, relevance_distance_m"));
}

TEST_CASE("Longitudinal keys reach the controller, the vehicle and the plant", "[scenario]") {
  const Scenario s = parse_scenario(R"({"speed_m_s": 3.0,
      "vehicle": {"max_accel_m_s2": 1.5, "max_decel_m_s2": 6.0, "max_lat_accel_m_s2": 4.5},
      "start": {"s_m": 0.5, "speed_m_s": 0.0},
      "controller": {"longitudinal": {"enabled": true, "stage_length_m": 0.2,
                                      "max_accel_increment_m_s2": 7.0},
                     "weights": {"speed": 2.0, "accel": 0.5, "accel_rate": 0.25}},
      "simulation": {"stop_time_s": 1.5},
      "plant": {"vehicle": {"accel_time_constant_s": 0.2}, "noise_speed_m_s": 0.01}})");
  CHECK(s.vehicle.max_accel == 1.5);
  CHECK(s.vehicle.max_decel == 6.0);
  CHECK(s.vehicle.max_lat_accel == 4.5);
  CHECK(s.plant.vehicle.max_lat_accel == 4.5);
  REQUIRE(s.start.speed_m_s);
  CHECK(*s.start.speed_m_s == 0.0);
  CHECK(s.controller.longitudinal.enabled);
  CHECK(s.controller.longitudinal.cruise_speed == 3.0);  // speed_m_s is the cruise speed
  CHECK(s.controller.longitudinal.stage_length == 0.2);
  CHECK(s.controller.longitudinal.max_accel_increment == 7.0);
  CHECK(s.controller.weights.speed == 2.0);
  CHECK(s.controller.weights.accel == 0.5);
  CHECK(s.controller.weights.accel_rate == 0.25);
  CHECK(s.plant.vehicle.accel_time_constant == 0.2);
  CHECK(s.vehicle.accel_time_constant == 0.0);  // the plant's alone: a mismatch
  CHECK(s.plant.noise_speed == 0.01);
  CHECK(s.simulation.stop_time_s == 1.5);
  // Without the lateral limit it is infinite; the keys round-trip.
  CHECK(std::isinf(parse_scenario("{}").vehicle.max_lat_accel));
  const Scenario again = parse_scenario(pathmpc::tools::scenario_to_json(s));
  CHECK(again.vehicle.max_lat_accel == 4.5);
  CHECK(*again.start.speed_m_s == 0.0);
  CHECK(again.controller.longitudinal.stage_length == 0.2);
  CHECK(again.plant.vehicle.accel_time_constant == 0.2);
  // The vehicle's acceleration lag is the controller's model and, by default, the plant's.
  const Scenario lagged = parse_scenario(R"({"vehicle": {"accel_time_constant_s": 0.3}})");
  CHECK(lagged.vehicle.accel_time_constant == 0.3);
  CHECK(lagged.plant.vehicle.accel_time_constant == 0.3);
  CHECK(error_of(R"({"vehicle": {"accel_time_constant_s": 10.5}})") ==
        "vehicle.accel_time_constant_s | vehicle.accel_time_constant_s: must be in [0, 10] "
        "(limits::max_accel_time_constant; 0: none), got 10.5");
}

TEST_CASE("Bad longitudinal keys are refused, naming the key", "[scenario][bad-input]") {
  CHECK(error_of(R"({"vehicle": {"max_decel_m_s2": 0}})") ==
        "vehicle.max_decel_m_s2 | vehicle.max_decel_m_s2: must be finite and > 0, got 0");
  CHECK(error_of(R"({"vehicle": {"max_lat_accel_m_s2": -1}})") ==
        "vehicle.max_lat_accel_m_s2 | vehicle.max_lat_accel_m_s2: must be > 0 (inf: none), got "
        "-1");
  CHECK(error_of(R"({"start": {"speed_m_s": -0.5}, "controller": {"longitudinal": true}})") ==
        "start.speed_m_s | start.speed_m_s: must be >= 0, got -0.5");
  CHECK(error_of(R"({"start": {"speed_m_s": 0.5}})").rfind("start.speed_m_s | ", 0) == 0);
  CHECK(error_of(R"({"plant": {"noise_speed_m_s": 0.1}})").rfind("plant.noise_speed_m_s | ", 0) ==
        0);
  CHECK(error_of(R"({"simulation": {"noise": {"speed_m_s": 0.1}}})")
            .rfind("simulation.noise.speed_m_s | ", 0) == 0);
  CHECK(error_of(R"({"controller": {"longitudinal": {"enabled": true,
                                                      "max_accel_increment_m_s2": 1}}})") ==
        "controller.longitudinal.max_accel_increment_m_s2 | "
        "controller.longitudinal.max_accel_increment_m_s2: must be 0 or >= "
        "vehicle.max_decel_m_s2 (4), got 1");
  CHECK(error_of(R"({"controller": {"longitudinal": true, "max_accel_step_m_s2": 1}})")
            .rfind("controller.max_accel_step_m_s2 | ", 0) == 0);
  CHECK(error_of(R"({"controller": {"longitudinal": 1}})").rfind("controller.longitudinal | ", 0) ==
        0);
  // With longitudinal control a start at rest and a cruise speed below min_speed are fine.
  CHECK(parse_scenario(R"({"speed_m_s": 0.01, "controller": {"longitudinal": true}})")
            .controller.longitudinal.cruise_speed == 0.01);
}

TEST_CASE("path.speed_limits_m_s: one per waypoint, null for none", "[scenario]") {
  const Scenario s = parse_scenario(R"({"path": {"waypoints": [[0, 0], [5, 0], [10, 0]],
      "speed_limits_m_s": [2.0, null, 1.0]}})");
  REQUIRE(s.reference_path.has_speed_limits());
  CHECK(s.reference_path.speed_limit(1.0) == 2.0);
  CHECK(std::isinf(s.reference_path.speed_limit(6.0)));
  const Scenario again = parse_scenario(pathmpc::tools::scenario_to_json(s));
  CHECK(again.reference_path.speed_limit(1.0) == 2.0);
  CHECK(std::isinf(again.reference_path.speed_limit(6.0)));
  CHECK(error_of(R"({"path": {"waypoints": [[0, 0], [5, 0]], "speed_limits_m_s": [1.0]}})") ==
        "path.speed_limits_m_s | path.speed_limits_m_s: needs one limit per waypoint (2), got 1");
  CHECK(error_of(R"({"path": {"waypoints": [[0, 0], [5, 0]], "speed_limits_m_s": [1.0, 0]}})") ==
        "path.speed_limits_m_s[1] | path.speed_limits_m_s[1]: must be > 0, got 0");
}

// Every size-like and time-like key has the bound of pathmpc/limits.hpp, the
// same as the library's validate(), and a run has at most limits::max_run_steps steps.
TEST_CASE("Size-like and time-like keys have the library's bounds", "[scenario][bad-input]") {
  CHECK_THAT(error_of(R"({"controller": {"horizon": 101}})"),
             Equals("controller.horizon | controller.horizon: must be in [1, 100] "
                    "(limits::max_horizon), got 101"));
  CHECK_THAT(error_of(R"({"controller": {"sample_time_s": 1e-7}})"),
             Equals("controller.sample_time_s | controller.sample_time_s: must be finite and >= "
                    "0.001 (limits::min_sample_time), got 1e-07"));
  CHECK_THAT(error_of(R"({"controller": {"delay_steps": 1000000000}})"),
             StartsWith("controller.delay_steps | controller.delay_steps: must be in [0, 100]"));
  CHECK_THAT(error_of(R"({"plant": {"delay_steps": 101}})"),
             StartsWith("plant.delay_steps | plant.delay_steps: must be in [0, 100]"));
  CHECK_THAT(
      error_of(R"({"controller": {"max_obstacles": 1001}})"),
      StartsWith("controller.max_obstacles | controller.max_obstacles: must be in [0, 1000]"));
  // QpSettings alone allows more working-set changes; a controller's are bounded
  // (ControllerSettings::validate()).
  CHECK_THAT(error_of(R"({"controller": {"qp": {"max_iterations": 1001}}})"),
             Equals("controller.qp.max_iterations | controller.qp.max_iterations: must be <= "
                    "1000 (limits::max_controller_qp_iterations), got 1001"));
  CHECK_THAT(error_of(R"({"controller": {"qp": {"max_iterations": 4294967296}}})"),
             StartsWith("controller.qp.max_iterations | controller.qp.max_iterations: must be <= "
                        "2147483647 (the field's integer type)"));
  CHECK_THAT(error_of(R"({"controller": {"max_qp_iterations": 1001}})"),
             StartsWith("controller.max_qp_iterations | controller.max_qp_iterations: must be <= "
                        "1000"));
  CHECK_THAT(error_of(R"({"controller": {"corridor": {"boundary_samples": 10000}}})"),
             StartsWith("controller.corridor.boundary_samples | controller.corridor."
                        "boundary_samples: must be in [1, 50]"));
  // 1e-3 s x 1e6 steps = 1000 s.
  CHECK_THAT(
      error_of(R"({"controller": {"sample_time_s": 0.001}, "simulation": {"max_time_s": 1001}})"),
      StartsWith("simulation.max_time_s | simulation.max_time_s: must be <= 1000000 x "
                 "controller.sample_time_s = 1000 s"));
  CHECK_THAT(
      error_of(R"({"controller": {"sample_time_s": 0.001}, "simulation": {"max_time_s": 1000}})"),
      Equals("(no error)"));
  std::string many = R"({"obstacles": [)";
  for (int i = 0; i <= 1000; ++i) many += std::string(i ? "," : "") + R"({"x_m": 1, "y_m": 5})";
  many += "]}";
  CHECK_THAT(error_of(many),
             Equals("obstacles | obstacles: must have at most 1000 obstacles, got 1001"));
}

// A scenario whose path.csv is /dev/zero (or the scenario file itself) was read
// without bound. Every file read stops at limits::max_file_bytes with an error naming it.
TEST_CASE("Scenario and path files larger than the read limit are errors naming the file",
          "[scenario][bad-input]") {
  if (!fs::exists("/dev/zero")) return;  // not a POSIX system
  try {
    load_scenario("/dev/zero");
    FAIL("no error");
  } catch (const ScenarioError& e) {
    CHECK_THAT(e.what(), Contains("scenario file '/dev/zero': larger than 67108864 bytes"));
  }
  TempDir dir("devzero");
  const std::string f = dir.write("s.json", R"({"path": {"csv": "/dev/zero"}})");
  try {
    load_scenario(f);
    FAIL("no error");
  } catch (const ScenarioError& e) {
    CHECK(e.key() == "path.csv");
    CHECK_THAT(e.what(), Contains("/dev/zero: larger than 67108864 bytes"));
  }
}
