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

const double kPi = 3.14159265358979323846;

}  // namespace

TEST_CASE("Omitted keys take the thesis scenario's defaults", "[scenario]") {
  const Scenario s = parse_scenario("{}", ".", "dir/thesis.json");
  CHECK(s.name == "thesis");
  CHECK(s.vehicle.wheelbase_m == 0.32);
  CHECK(s.vehicle.width_m == 0.20);
  CHECK(s.vehicle.length_m == 0.45);
  CHECK(s.vehicle.rear_overhang_m == 0.065);
  CHECK(s.vehicle.max_steer_deg == 30.0);
  CHECK(s.vehicle.max_steer_rate_deg_s == 60.0);
  CHECK(s.vehicle.steer_time_constant_s == 0.0);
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
  CHECK(s.controller.sample_time_s == 0.05);
  CHECK(s.controller.horizon == 25);
  CHECK(s.controller.weights.e_y == 0.8);
  CHECK(s.controller.weights.e_psi == 0.03);
  CHECK(s.controller.weights.steer == 0.0015);
  CHECK(s.controller.weights.steer_rate == 0.1);
  CHECK(s.controller.weights.slack == 1000.0);
  CHECK(s.controller.weights.slack_quadratic == 100.0);
  CHECK(s.controller.max_steer_step_rad == Approx(kPi / 60).epsilon(1e-15));
  CHECK(s.controller.linearization == Linearisation::fixed);
  CHECK(s.controller.discretization == Discretisation::euler);
  CHECK(s.controller.safety_margin_m == 0.0);
  CHECK(s.controller.delay_steps == 0);
  CHECK(s.controller.steer_reference_from_curvature);
  CHECK(s.controller.max_qp_iterations == 500);
  CHECK(s.simulation.distance_m == 9.0);
  CHECK(s.simulation.max_time_s == 60.0);
  CHECK(s.simulation.delay_steps == 0);
  CHECK_FALSE(s.simulation.plant_wheelbase_m.has_value());
  CHECK(s.plant_wheelbase() == 0.32);
  CHECK(s.simulation.noise.e_y_m == 0.0);
  CHECK(s.simulation.noise.yaw_deg == 0.0);
  CHECK(s.simulation.noise.seed == 1u);
  CHECK(s.run_distance(0.0) == 9.0);
}

TEST_CASE("The issue's example scenario parses with every key", "[scenario]") {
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
                               "slack": 1000.0},
                   "max_steer_step_rad": 0.05236, "linearization": "fixed",
                   "discretization": "euler", "safety_margin_m": 0.0, "delay_steps": 0},
    "simulation": {"distance_m": 9.0, "max_time_s": 60.0, "delay_steps": 0,
                   "plant_wheelbase_m": 0.32, "noise": {"e_y_m": 0.0, "yaw_deg": 0.0, "seed": 1}}
  })";
  const Scenario s = parse_scenario(text);
  CHECK(s.name == "thesis-obstacles");
  REQUIRE(s.obstacles.size() == 1);
  CHECK(s.obstacles[0].x_m == 2.0);
  CHECK(s.obstacles[0].y_m == 0.03);
  CHECK(s.controller.max_steer_step_rad == 0.05236);
  CHECK(*s.road.left_m == 1.0);
  CHECK(*s.simulation.plant_wheelbase_m == 0.32);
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
                               "slack": 500, "slack_quadratic": 10, "terminal_e_y": 2,
                               "terminal_e_psi": 3},
                   "max_steer_step_rad": 0.0349, "linearization": "moving",
                   "discretization": "exact", "safety_margin_m": 0.02, "delay_steps": 1,
                   "steer_reference_from_curvature": false, "max_qp_iterations": 50},
    "simulation": {"distance_m": 0, "max_time_s": 30.0, "delay_steps": 2,
                   "plant_wheelbase_m": 0.352, "noise": {"e_y_m": 0.005, "yaw_deg": 0.5,
                   "seed": 18446744073709551615}}
  })";
  const Scenario s = parse_scenario(text);
  CHECK(s.name == "all-keys");
  CHECK(s.vehicle.wheelbase_m == 0.3);
  CHECK(s.vehicle.width_m == 0.25);
  CHECK(s.vehicle.length_m == 0.5);
  CHECK(s.vehicle.rear_overhang_m == 0.07);
  CHECK(s.vehicle.max_steer_deg == 25.0);
  CHECK(s.vehicle.max_steer_rate_deg_s == 90.0);
  CHECK(s.vehicle.steer_time_constant_s == 0.05);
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
  CHECK(c.sample_time_s == 0.1);
  CHECK(c.horizon == 35);
  CHECK(c.weights.e_y == 1.0);
  CHECK(c.weights.e_psi == 0.0);
  CHECK(c.weights.steer == 0.5);
  CHECK(c.weights.steer_rate == 0.2);
  CHECK(c.weights.slack == 500.0);
  CHECK(c.weights.slack_quadratic == 10.0);
  CHECK(c.weights.terminal_e_y == 2.0);
  CHECK(c.weights.terminal_e_psi == 3.0);
  CHECK(c.max_steer_step_rad == 0.0349);
  CHECK(c.linearization == Linearisation::moving);
  CHECK(c.discretization == Discretisation::exact);
  CHECK(c.safety_margin_m == 0.02);
  CHECK(c.delay_steps == 1);
  CHECK_FALSE(c.steer_reference_from_curvature);
  CHECK(c.max_qp_iterations == 50);
  CHECK(s.simulation.distance_m == 0.0);
  CHECK(s.simulation.max_time_s == 30.0);
  CHECK(s.simulation.delay_steps == 2);
  CHECK(s.plant_wheelbase() == 0.352);
  CHECK(s.simulation.noise.e_y_m == 0.005);
  CHECK(s.simulation.noise.yaw_deg == 0.5);
  CHECK(s.simulation.noise.seed == 18446744073709551615u);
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
  CHECK_THAT(error_of(R"({"controller": {"linearization": 1}})"),
             StartsWith("controller.linearization | controller.linearization: expected \"fixed\" "
                        "or \"moving\""));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"slack": null}}})"),
             Equals("controller.weights.slack | controller.weights.slack: expected a number, got "
                    "null null"));
  CHECK_THAT(error_of(R"({"simulation": {"noise": {"seed": 1.5}}})"),
             StartsWith("simulation.noise.seed | simulation.noise.seed: expected an integer"));
}

TEST_CASE("Values out of range are errors that name the key path and the value",
          "[scenario][bad-input]") {
  CHECK_THAT(error_of(R"({"controller": {"horizon": 0}})"),
             Equals("controller.horizon | controller.horizon: must be >= 1, got 0"));
  CHECK_THAT(error_of(R"({"controller": {"horizon": 100000}})"),
             Equals("controller.horizon | controller.horizon: must be <= 1000, got 100000"));
  CHECK_THAT(error_of(R"({"controller": {"sample_time_s": 0}})"),
             Equals("controller.sample_time_s | controller.sample_time_s: must be > 0, got 0"));
  CHECK_THAT(error_of(R"({"controller": {"max_steer_step_rad": -0.1}})"),
             Equals("controller.max_steer_step_rad | controller.max_steer_step_rad: must be > 0, "
                    "got -0.1"));
  CHECK_THAT(error_of(R"({"controller": {"delay_steps": -1}})"),
             Equals("controller.delay_steps | controller.delay_steps: must be >= 0, got -1"));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"steer_rate": 0}}})"),
             Equals("controller.weights.steer_rate | controller.weights.steer_rate: must be > 0, "
                    "got 0"));
  CHECK_THAT(error_of(R"({"controller": {"weights": {"e_y": -1}}})"),
             Equals("controller.weights.e_y | controller.weights.e_y: must be >= 0, got -1"));
  CHECK_THAT(error_of(R"({"controller": {"linearization": "ltv"}})"),
             Equals("controller.linearization | controller.linearization: must be \"fixed\" or "
                    "\"moving\", got \"ltv\""));
  CHECK_THAT(error_of(R"({"controller": {"discretization": "rk4"}})"),
             Equals("controller.discretization | controller.discretization: must be \"euler\" or "
                    "\"exact\", got \"rk4\""));
  CHECK_THAT(error_of(R"({"vehicle": {"max_steer_deg": 90}})"),
             Equals("vehicle.max_steer_deg | vehicle.max_steer_deg: must be in (0, 90), got 90"));
  CHECK_THAT(error_of(R"({"vehicle": {"wheelbase_m": 0}})"),
             Equals("vehicle.wheelbase_m | vehicle.wheelbase_m: must be > 0, got 0"));
  CHECK_THAT(error_of(R"({"vehicle": {"length_m": 0.05}})"),
             Equals("vehicle.rear_overhang_m | vehicle.rear_overhang_m: must be < "
                    "vehicle.length_m (0.05), got 0.065"));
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
             Equals("simulation.distance_m | simulation.distance_m: must be >= 0, got -1"));
  CHECK_THAT(error_of(R"({"simulation": {"max_time_s": 0}})"),
             Equals("simulation.max_time_s | simulation.max_time_s: must be > 0, got 0"));
  CHECK_THAT(error_of(R"({"simulation": {"plant_wheelbase_m": -0.3}})"),
             Equals("simulation.plant_wheelbase_m | simulation.plant_wheelbase_m: must be > 0, "
                    "got -0.3"));
  CHECK_THAT(error_of(R"({"simulation": {"noise": {"e_y_m": -0.01}}})"),
             Equals("simulation.noise.e_y_m | simulation.noise.e_y_m: must be >= 0, got -0.01"));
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
  CHECK(s.controller.linearization == Linearisation::moving);
  CHECK(s.controller.weights.steer == 0.3);
  CHECK(s.name == "swept");
  CHECK(s.simulation.noise.seed == 7u);
  CHECK_THROWS_WITH(load_scenario(f, {"controller.horizon=0"}),
                    Equals("controller.horizon: must be >= 1, got 0"));
  CHECK_THROWS_WITH(load_scenario(f, {"controller.horizn=3"}),
                    StartsWith("controller.horizn: unknown key"));
  CHECK_THROWS_WITH(load_scenario(f, {"horizon"}), Contains("expected KEY=VALUE"));
  CHECK_THROWS_WITH(load_scenario(f, {"name.x=1"}), Contains("not an object"));
}

TEST_CASE("The resolved scenario round-trips through its JSON", "[scenario]") {
  const Scenario a = parse_scenario(R"({"name": "rt", "start": {"e_y_m": 0.4},
      "obstacles": [{"x_m": 2, "y_m": 0.03}], "controller": {"linearization": "moving"},
      "road": {"right_m": 0.7}})");
  const std::string text = scenario_to_json(a);
  const Scenario b = parse_scenario(text);
  CHECK(scenario_to_json(b) == text);
  CHECK(b.start.e_y_m == 0.4);
  CHECK(b.controller.linearization == Linearisation::moving);
  CHECK(*b.road.right_m == 0.7);
  CHECK_FALSE(b.road.left_m.has_value());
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

// ---- Hardening: inputs found by fuzzing (issue 11)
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
// that constructs ControllerSettings itself run the same controller.
TEST_CASE("Scenario defaults are the library's where the library has one", "[scenario]") {
  const Scenario s = parse_scenario("{}");
  const pathmpc::ControllerSettings<double> lib;
  CHECK(s.controller.max_qp_iterations == lib.qp.max_iterations);
  CHECK(s.controller.sample_time_s == lib.sample_time);
  CHECK(s.controller.horizon == lib.horizon);
  CHECK(s.controller.max_steer_step_rad == lib.max_steer_increment);
  CHECK(s.controller.safety_margin_m == lib.safety_margin);
  CHECK(s.controller.weights.e_y == lib.weights.e_y);
  CHECK(s.controller.weights.e_psi == lib.weights.e_psi);
  CHECK(s.controller.weights.steer == lib.weights.steer);
  CHECK(s.controller.weights.steer_rate == lib.weights.steer_rate);
  CHECK(s.controller.weights.slack == lib.weights.slack_linear);
  CHECK(s.controller.weights.slack_quadratic == lib.weights.slack_quadratic);
}
