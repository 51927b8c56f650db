// Tests of the one description of the metrics' fields (sim::for_each_field(), sim/metrics.hpp)
// and of the serialisers made from it: Metrics::write_json() and pathmpc-sim's summary.json
// (tools/runner.cpp's summary_json()). Each field is set by hand to a value of its own, and the
// JSON text, parsed back, must carry exactly the documented keys (docs/scenario-format.md
// "summary.json"), in the struct's order, with those values. The Python dict is checked against
// the same key list in python/tests/test_sim.py.
#include "runner.hpp"

#include <pathmpc/sim/metrics.hpp>

#include "test_helpers.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

using MetricsFieldsJson = nlohmann::ordered_json;

/// The keys of sim::Metrics in declaration order, written out from the struct and the docs
/// (not taken from for_each_field()).
const std::vector<std::string> kMetricsFieldKeys = {
    "steps",
    "completed",
    "termination",
    "distance_m",
    "settling_distance_m",
    "overshoot_m",
    "max_abs_e_y_m",
    "obstacles",
    "collisions",
    "reference_point_collisions",
    "min_clearance_m",
    "max_clearance_m",
    "reference_point_min_clearance_m",
    "reference_point_max_clearance_m",
    "road_departure",
    "min_road_margin_m",
    "reference_point_road_departure",
    "reference_point_min_road_margin_m",
    "solve_time_median_us",
    "solve_time_p99_us",
    "solve_time_max_us",
    "step_time_median_us",
    "step_time_p99_us",
    "step_time_max_us",
    "qp_iterations_median",
    "qp_iterations_max",
    "status_counts",
    "max_slack",
    "outcome",
    "time_s",
    "peak_lat_accel_m_s2",
    "peak_lat_jerk_m_s3",
    "min_speed_m_s",
    "max_speed_m_s",
    "stop_clearance_m",
    "peak_grip_usage",
};
/// The keys of sim::ObstacleMetrics in declaration order.
const std::vector<std::string> kObstacleFieldKeys = {
    "clearance_m",  "reference_point_clearance_m", "side", "closest_row", "closest_s", "closest_t",
    "closest_pose",
};

std::vector<std::string> metrics_fields_keys_of(const MetricsFieldsJson& j) {
  std::vector<std::string> keys;
  for (auto it = j.begin(); it != j.end(); ++it) keys.push_back(it.key());
  return keys;
}

/// Metrics with every field set to a value of its own, each with at most 2 decimals and 6
/// significant digits (so that write_json()'s 6 digits and the summary's rounding keep it
/// exactly), exactly representable in float where it is a Scalar. Two obstacles, one of them
/// without a finite clearance (an empty log's: null); unset optionals stay unset.
template <typename S>
pathmpc::sim::Metrics<S> metrics_with_distinct_fields() {
  pathmpc::sim::Metrics<S> m;
  m.steps = 412;
  m.completed = true;
  m.termination = "distance \"travelled\"";  // quotes are escaped in the JSON text
  m.distance_m = S(12.25);
  m.settling_distance_m = std::nullopt;
  m.overshoot_m = S(0.0625);
  m.max_abs_e_y_m = S(0.375);
  m.obstacles.resize(2);
  m.obstacles[0].clearance_m = S(0.125);
  m.obstacles[0].reference_point_clearance_m = S(-0.03125);
  m.obstacles[0].side = "left";
  m.obstacles[0].closest_row = 57;
  m.obstacles[0].closest_s = S(3.5);
  m.obstacles[0].closest_t = S(7.75);
  m.obstacles[0].closest_pose = {S(3.25), S(-0.5), S(0.25)};
  m.obstacles[1].side = "none";  // clearances +inf (the defaults), closest_row -1
  m.collisions = 3;
  m.reference_point_collisions = 1;
  m.min_clearance_m = S(0.125);
  m.max_clearance_m = S(1.5);
  m.reference_point_min_clearance_m = S(-0.03125);
  m.reference_point_max_clearance_m = std::nullopt;
  m.road_departure = true;
  m.min_road_margin_m = S(-0.046875);
  m.reference_point_road_departure = false;
  m.reference_point_min_road_margin_m = S(0.21875);
  m.solve_time_median_us = 1.75;
  m.solve_time_p99_us = 4.5;
  m.solve_time_max_us = 9.25;
  m.step_time_median_us = 5.5;
  m.step_time_p99_us = 11.25;
  m.step_time_max_us = 20.75;
  m.qp_iterations_median = 2.5;
  m.qp_iterations_max = 14;
  m.status_counts = {{"optimal", 400}, {"relaxed", 12}};
  m.max_slack = S(0.0078125);
  m.outcome = "collision";
  m.time_s = S(27.5);
  m.peak_lat_accel_m_s2 = S(2.375);
  m.peak_lat_jerk_m_s3 = S(11.5);
  m.min_speed_m_s = S(0.25);
  m.max_speed_m_s = S(0.75);
  m.stop_clearance_m = S(0.09375);
  m.peak_grip_usage = S(0.625);
  return m;
}

/// Checks that j (a parsed metrics object, or a summary) holds m's fields, value by value.
template <typename S>
void check_metrics_fields_json(const MetricsFieldsJson& j, const pathmpc::sim::Metrics<S>& m) {
  auto number = [](const MetricsFieldsJson& v, double want) {
    REQUIRE(v.is_number());
    CHECK(v.get<double>() == want);
  };
  auto optional_number = [&number](const MetricsFieldsJson& v, const std::optional<S>& want) {
    if (want)
      number(v, double(*want));
    else
      CHECK(v.is_null());
  };
  CHECK(j.at("steps").get<pathmpc::Index>() == m.steps);
  CHECK(j.at("completed").get<bool>() == m.completed);
  CHECK(j.at("termination").get<std::string>() == m.termination);
  number(j.at("distance_m"), double(m.distance_m));
  optional_number(j.at("settling_distance_m"), m.settling_distance_m);
  number(j.at("overshoot_m"), double(m.overshoot_m));
  number(j.at("max_abs_e_y_m"), double(m.max_abs_e_y_m));
  REQUIRE(j.at("obstacles").size() == m.obstacles.size());
  for (std::size_t i = 0; i < m.obstacles.size(); ++i) {
    const auto& o = m.obstacles[i];
    const MetricsFieldsJson& e = j.at("obstacles").at(i);
    CHECK(metrics_fields_keys_of(e) == kObstacleFieldKeys);
    const std::pair<const char*, S> clearances[] = {
        {"clearance_m", o.clearance_m},
        {"reference_point_clearance_m", o.reference_point_clearance_m}};
    for (const auto& [key, want] : clearances) {
      if (std::isfinite(want))
        number(e.at(key), double(want));
      else
        CHECK(e.at(key).is_null());  // +inf has no JSON form
    }
    CHECK(e.at("side").get<std::string>() == o.side);
    CHECK(e.at("closest_row").get<pathmpc::Index>() == o.closest_row);
    number(e.at("closest_s"), double(o.closest_s));
    number(e.at("closest_t"), double(o.closest_t));
    REQUIRE(e.at("closest_pose").size() == 3);
    number(e.at("closest_pose").at(0), double(o.closest_pose.x));
    number(e.at("closest_pose").at(1), double(o.closest_pose.y));
    number(e.at("closest_pose").at(2), double(o.closest_pose.yaw));
  }
  CHECK(j.at("collisions").get<pathmpc::Index>() == m.collisions);
  CHECK(j.at("reference_point_collisions").get<pathmpc::Index>() == m.reference_point_collisions);
  optional_number(j.at("min_clearance_m"), m.min_clearance_m);
  optional_number(j.at("max_clearance_m"), m.max_clearance_m);
  optional_number(j.at("reference_point_min_clearance_m"), m.reference_point_min_clearance_m);
  optional_number(j.at("reference_point_max_clearance_m"), m.reference_point_max_clearance_m);
  CHECK(j.at("road_departure").get<bool>() == m.road_departure);
  optional_number(j.at("min_road_margin_m"), m.min_road_margin_m);
  CHECK(j.at("reference_point_road_departure").get<bool>() == m.reference_point_road_departure);
  optional_number(j.at("reference_point_min_road_margin_m"), m.reference_point_min_road_margin_m);
  number(j.at("solve_time_median_us"), m.solve_time_median_us);
  number(j.at("solve_time_p99_us"), m.solve_time_p99_us);
  number(j.at("solve_time_max_us"), m.solve_time_max_us);
  number(j.at("step_time_median_us"), m.step_time_median_us);
  number(j.at("step_time_p99_us"), m.step_time_p99_us);
  number(j.at("step_time_max_us"), m.step_time_max_us);
  number(j.at("qp_iterations_median"), m.qp_iterations_median);
  CHECK(j.at("qp_iterations_max").get<int>() == m.qp_iterations_max);
  CHECK(j.at("status_counts").size() == m.status_counts.size());
  for (const std::pair<const std::string, pathmpc::Index>& kv : m.status_counts)
    CHECK(j.at("status_counts").at(kv.first).get<pathmpc::Index>() == kv.second);
  number(j.at("max_slack"), double(m.max_slack));
  CHECK(j.at("outcome").get<std::string>() == m.outcome);
  number(j.at("time_s"), double(m.time_s));
  number(j.at("peak_lat_accel_m_s2"), double(m.peak_lat_accel_m_s2));
  number(j.at("peak_lat_jerk_m_s3"), double(m.peak_lat_jerk_m_s3));
  number(j.at("min_speed_m_s"), double(m.min_speed_m_s));
  number(j.at("max_speed_m_s"), double(m.max_speed_m_s));
  optional_number(j.at("stop_clearance_m"), m.stop_clearance_m);
  number(j.at("peak_grip_usage"), double(m.peak_grip_usage));
}

}  // namespace

TEMPLATE_TEST_CASE("metrics fields: write_json has every field, in order, with its value",
                   "[sim][metrics]", float, double) {
  using S = TestType;
  const pathmpc::sim::Metrics<S> m = metrics_with_distinct_fields<S>();
  std::ostringstream os;
  os.precision(3);  // write_json() sets its own precision and restores the stream's
  m.write_json(os);
  const std::string text = os.str();
  CHECK(os.precision() == 3);
  CHECK(text.find('\n') == std::string::npos);  // one line
  const MetricsFieldsJson j = MetricsFieldsJson::parse(text);
  CHECK(metrics_fields_keys_of(j) == kMetricsFieldKeys);
  check_metrics_fields_json(j, m);
  CHECK(text.find("inf") == std::string::npos);
}

TEST_CASE("metrics fields: summary.json holds the same keys as write_json with the same values",
          "[sim][metrics][tools]") {
  pathmpc::tools::Scenario sc;
  sc.name = "fields";
  pathmpc::tools::RunResult run;
  run.metrics = metrics_with_distinct_fields<double>();
  run.wall_time_s = 0.125;
  const MetricsFieldsJson summary =
      MetricsFieldsJson::parse(pathmpc::tools::summary_json(sc, run, "trajectory.png"));
  // The summary: its name, the metrics (for_each_field()'s keys), the tool's own keys.
  std::vector<std::string> expected = {"name"};
  expected.insert(expected.end(), kMetricsFieldKeys.begin(), kMetricsFieldKeys.end());
  for (const char* key : {"wall_time_s", "derived_settings", "plot"}) expected.push_back(key);
  CHECK(metrics_fields_keys_of(summary) == expected);
  CHECK(summary.at("name") == "fields");
  CHECK(summary.at("wall_time_s") == 0.125);
  CHECK(summary.at("plot") == "trajectory.png");
  check_metrics_fields_json(summary, run.metrics);

  // The same keys and values as write_json() (whose values the test above checks).
  std::ostringstream os;
  run.metrics.write_json(os);
  MetricsFieldsJson metrics_part = summary;
  for (const char* key : {"name", "wall_time_s", "derived_settings", "plot"})
    metrics_part.erase(key);
  CHECK(metrics_part == MetricsFieldsJson::parse(os.str()));
}

TEST_CASE("metrics fields: the summary rounds lengths to 1 um, times to 10 ns, slack to 1e-9",
          "[sim][metrics][tools]") {
  pathmpc::tools::Scenario sc;
  pathmpc::tools::RunResult run;
  pathmpc::sim::Metrics<double>& m = run.metrics;
  m.distance_m = 1.23456789;
  m.settling_distance_m = 0.1234564;
  m.solve_time_median_us = 3.14159;
  m.max_slack = 1.2345678912e-3;
  m.qp_iterations_median = 2.5;
  m.obstacles.resize(1);
  m.obstacles[0].closest_pose = {1.00000049, -2.0000005, 0.12345678};
  const MetricsFieldsJson j = MetricsFieldsJson::parse(pathmpc::tools::summary_json(sc, run));
  CHECK(j.at("distance_m").get<double>() == 1.234568);
  CHECK(j.at("settling_distance_m").get<double>() == 0.123456);
  CHECK(j.at("solve_time_median_us").get<double>() == 3.14);
  CHECK(j.at("max_slack").get<double>() == 0.001234568);
  CHECK(j.at("qp_iterations_median").get<double>() == 2.5);
  CHECK(j.at("obstacles").at(0).at("closest_pose").at(0).get<double>() == 1.0);
  CHECK(j.at("obstacles").at(0).at("closest_pose").at(2).get<double>() == 0.123457);
  // Non-finite numbers are null: an obstacle of an empty log has no clearance.
  CHECK(j.at("obstacles").at(0).at("clearance_m").is_null());
}
