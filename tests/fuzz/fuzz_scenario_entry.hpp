// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tests/fuzz/fuzz_scenario_entry.hpp
/// Fuzz entry for the scenario parser (tools/scenario.hpp): parse_scenario() on arbitrary text.
/// Expected rejection: ScenarioError. Anything else escaping, a crash, a hang or a sanitizer report
/// is a defect. A scenario that parses must survive the round trip scenario_to_json() ->
/// parse_scenario() with the same values.
///
/// File access: relative path.csv names are resolved against PATHMPC_FUZZ_DATA_DIR
/// (tests/fuzz/data, a few small CSV files). Inputs whose path.csv is absolute or contains a '/'
/// are skipped, so that the fuzzer cannot make the parser read /dev/zero or a large file
/// elsewhere. The target writes no files.

#include "fuzz_common.hpp"
#include "scenario.hpp"

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

#ifndef PATHMPC_FUZZ_DATA_DIR
#error "PATHMPC_FUZZ_DATA_DIR must name tests/fuzz/data"
#endif

namespace pathmpc_fuzz {

namespace scenario_detail {

using pathmpc::tools::Scenario;

/// False when the text names a path.csv the target must not open (absolute, or with a folder).
inline bool csv_name_allowed(const std::string& text) {
  // Cheap test first: the key "csv" can only be spelt "csv" or with \u escapes.
  if (text.find("csv") == std::string::npos && text.find("\\u") == std::string::npos) return true;
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object()) return true;
  const auto p = j.find("path");
  if (p == j.end() || !p->is_object()) return true;
  const auto c = p->find("csv");
  if (c == p->end() || !c->is_string()) return true;
  const std::string& name = c->get_ref<const std::string&>();
  return name.find('/') == std::string::npos && name.find('\0') == std::string::npos;
}

/// Largest nesting depth of [ and { outside strings (campaign mode only: the deep-nesting defect).
inline std::size_t nesting_depth(const std::string& text) {
  std::size_t depth = 0, best = 0;
  bool in_string = false, escape = false;
  for (const char ch : text) {
    if (in_string) {
      if (escape) {
        escape = false;
      } else if (ch == '\\') {
        escape = true;
      } else if (ch == '"') {
        in_string = false;
      }
    } else if (ch == '"') {
      in_string = true;
    } else if (ch == '[' || ch == '{') {
      best = std::max(best, ++depth);
    } else if ((ch == ']' || ch == '}') && depth > 0) {
      --depth;
    }
  }
  return best;
}

#define PATHMPC_FUZZ_SAME(field)                                      \
  fuzz_check(                                                         \
      same_number(double(a.field), double(b.field)), "fuzz_scenario", \
      "round trip changed " #field ": " + num(double(a.field)) + " -> " + num(double(b.field)))
#define PATHMPC_FUZZ_EQ(field) \
  fuzz_check(a.field == b.field, "fuzz_scenario", "round trip changed " #field)

inline void check_same(const Scenario& a, const Scenario& b) {
  PATHMPC_FUZZ_EQ(name);
  PATHMPC_FUZZ_SAME(vehicle.wheelbase);
  PATHMPC_FUZZ_SAME(vehicle.width);
  PATHMPC_FUZZ_SAME(vehicle.length);
  PATHMPC_FUZZ_SAME(vehicle.rear_overhang);
  PATHMPC_FUZZ_SAME(vehicle.max_steer);
  PATHMPC_FUZZ_SAME(vehicle.max_steer_rate);
  PATHMPC_FUZZ_SAME(vehicle.steer_time_constant);
  PATHMPC_FUZZ_SAME(vehicle.max_accel);
  PATHMPC_FUZZ_SAME(vehicle.max_decel);
  PATHMPC_FUZZ_SAME(vehicle.accel_time_constant);
  PATHMPC_FUZZ_SAME(vehicle.max_lat_accel);
  PATHMPC_FUZZ_SAME(plant.vehicle.steer_time_constant);
  PATHMPC_FUZZ_EQ(path.source);
  PATHMPC_FUZZ_EQ(path.waypoints);
  PATHMPC_FUZZ_EQ(path.csv_path);
  PATHMPC_FUZZ_EQ(path.closed);
  PATHMPC_FUZZ_SAME(path.scale);
  PATHMPC_FUZZ_EQ(path.speed_limits.size());
  for (std::size_t i = 0; i < a.path.speed_limits.size(); ++i)
    PATHMPC_FUZZ_SAME(path.speed_limits[i]);
  PATHMPC_FUZZ_EQ(road.left_m);
  PATHMPC_FUZZ_EQ(road.right_m);
  PATHMPC_FUZZ_EQ(start.from_pose);
  PATHMPC_FUZZ_SAME(start.s_m);
  PATHMPC_FUZZ_SAME(start.e_y_m);
  PATHMPC_FUZZ_SAME(start.e_psi_deg);
  PATHMPC_FUZZ_SAME(start.x_m);
  PATHMPC_FUZZ_SAME(start.y_m);
  PATHMPC_FUZZ_SAME(start.yaw_deg);
  PATHMPC_FUZZ_EQ(start.speed_m_s);
  PATHMPC_FUZZ_SAME(speed_m_s);
  PATHMPC_FUZZ_EQ(obstacles.size());
  for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
    PATHMPC_FUZZ_SAME(obstacles[i].x_m);
    PATHMPC_FUZZ_SAME(obstacles[i].y_m);
    PATHMPC_FUZZ_SAME(obstacles[i].length_m);
    PATHMPC_FUZZ_SAME(obstacles[i].width_m);
    PATHMPC_FUZZ_SAME(obstacles[i].yaw_deg);
  }
  PATHMPC_FUZZ_SAME(controller.sample_time);
  PATHMPC_FUZZ_EQ(controller.horizon);
  PATHMPC_FUZZ_SAME(controller.weights.e_y);
  PATHMPC_FUZZ_SAME(controller.weights.e_psi);
  PATHMPC_FUZZ_SAME(controller.weights.steer);
  PATHMPC_FUZZ_SAME(controller.weights.steer_rate);
  PATHMPC_FUZZ_SAME(controller.weights.slack_linear);
  PATHMPC_FUZZ_SAME(controller.weights.slack_quadratic);
  PATHMPC_FUZZ_SAME(controller.weights.terminal_e_y);
  PATHMPC_FUZZ_SAME(controller.weights.terminal_e_psi);
  PATHMPC_FUZZ_SAME(controller.weights.speed);
  PATHMPC_FUZZ_SAME(controller.weights.accel);
  PATHMPC_FUZZ_SAME(controller.weights.accel_rate);
  PATHMPC_FUZZ_SAME(controller.max_steer_increment);
  PATHMPC_FUZZ_EQ(controller.linearisation);
  PATHMPC_FUZZ_EQ(controller.discretisation);
  PATHMPC_FUZZ_SAME(controller.safety_margin);
  PATHMPC_FUZZ_EQ(controller.delay_steps);
  PATHMPC_FUZZ_EQ(controller.steer_reference_from_curvature);
  PATHMPC_FUZZ_EQ(controller.qp.max_iterations);
  PATHMPC_FUZZ_SAME(controller.min_speed);
  PATHMPC_FUZZ_EQ(controller.longitudinal.enabled);
  PATHMPC_FUZZ_SAME(controller.longitudinal.cruise_speed);
  PATHMPC_FUZZ_SAME(controller.longitudinal.stage_length);
  PATHMPC_FUZZ_SAME(controller.longitudinal.max_accel_increment);
  PATHMPC_FUZZ_SAME(controller.corridor.turn_weight);
  PATHMPC_FUZZ_SAME(controller.corridor.relevance_distance);
  PATHMPC_FUZZ_SAME(controller.corridor.center_tolerance);
  PATHMPC_FUZZ_EQ(controller.corridor.boundary_samples);
  PATHMPC_FUZZ_SAME(controller.corridor.match_tolerance);
  PATHMPC_FUZZ_EQ(controller.corridor.use_path_widths);
  PATHMPC_FUZZ_SAME(controller.projection.max_distance);
  PATHMPC_FUZZ_SAME(controller.projection.search_window);
  PATHMPC_FUZZ_EQ(controller.max_obstacles);
  PATHMPC_FUZZ_SAME(simulation.distance_m);
  PATHMPC_FUZZ_SAME(simulation.max_time_s);
  PATHMPC_FUZZ_EQ(simulation.measure_steering);
  PATHMPC_FUZZ_SAME(simulation.stop_time_s);
  PATHMPC_FUZZ_SAME(plant.vehicle.accel_time_constant);
  PATHMPC_FUZZ_SAME(plant.noise_speed);
  PATHMPC_FUZZ_EQ(plant.delay_steps);
  PATHMPC_FUZZ_SAME(plant.vehicle.wheelbase);
  PATHMPC_FUZZ_SAME(plant.noise_lateral);
  PATHMPC_FUZZ_SAME(plant.noise_yaw);
  PATHMPC_FUZZ_EQ(plant.seed);
  PATHMPC_FUZZ_EQ(path_has_track_widths);
  PATHMPC_FUZZ_EQ(reference_path.closed());
  PATHMPC_FUZZ_EQ(reference_path.num_waypoints());
  PATHMPC_FUZZ_SAME(reference_path.length());
  PATHMPC_FUZZ_SAME(run_distance(a.start.s_m));
}

#undef PATHMPC_FUZZ_SAME
#undef PATHMPC_FUZZ_EQ

inline int run(const std::string& text) {
  using pathmpc::tools::parse_scenario;
  using pathmpc::tools::scenario_to_json;
  using pathmpc::tools::ScenarioError;
  if (!csv_name_allowed(text)) return -1;
  const std::string base = PATHMPC_FUZZ_DATA_DIR;
  Scenario a;
  try {
    a = parse_scenario(text, base, "fuzz.json");
  } catch (const ScenarioError&) {
    return 0;  // the expected rejection
  }
  fuzz_check(a.reference_path.num_segments() >= 1 && std::isfinite(a.reference_path.length()) &&
                 a.reference_path.length() > 0,
             "fuzz_scenario", "parsed scenario with an empty or non-finite path");
  const std::string out = scenario_to_json(a);
  Scenario b;
  try {
    b = parse_scenario(out, base, "fuzz.json");
  } catch (const ScenarioError& e) {
    fuzz_fail("fuzz_scenario", std::string("scenario_to_json() output does not parse again: ") +
                                   e.what() + "\n" + out);
  }
  check_same(a, b);
  fuzz_check(scenario_to_json(b) == out, "fuzz_scenario", "second round trip differs");
  return 0;
}

}  // namespace scenario_detail

/// The fuzz entry: returns 0 (-1: input skipped, libFuzzer does not add it to the corpus).
inline int fuzz_scenario(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (!skip_known_defects()) return scenario_detail::run(text);
  // Campaign mode: the known defects of tools/scenario.cpp (README "Known defects").
  if (scenario_detail::nesting_depth(text) > 1000) return -1;  // deep nesting
  try {
    return scenario_detail::run(text);
  } catch (const nlohmann::json::out_of_range& e) {
    if (e.id != 406) throw;  // number out of double range (1e400)
  } catch (const nlohmann::json::type_error& e) {
    if (e.id != 316) throw;  // invalid UTF-8 in dump()
  }
  return -1;
}

}  // namespace pathmpc_fuzz
