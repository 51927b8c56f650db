// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#include "runner.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace pathmpc {
namespace tools {
namespace {

using json = nlohmann::ordered_json;  // keys in the documented order

double deg(double d) { return d * pi<double>() / 180.0; }

/// The double nearest to v rounded to `decimals` decimals, so that the JSON reads well
/// (0.019258 rather than 0.019257999999999998). Lengths: 6 decimals (1 um), times: 2 (10 ns).
double round_to(double v, int decimals) {
  if (!std::isfinite(v)) return v;
  return std::strtod(fmt::format("{:.{}f}", v, decimals).c_str(), nullptr);
}
json length_json(double v) { return std::isfinite(v) ? json(round_to(v, 6)) : json(nullptr); }
json optional_length(const std::optional<double>& v) { return v ? length_json(*v) : json(nullptr); }

}  // namespace

std::vector<Obstacle<double>> obstacles(const Scenario& sc) {
  std::vector<Obstacle<double>> out;
  for (const ObstacleSpec& o : sc.obstacles)
    out.push_back({o.x_m, o.y_m, o.length_m, o.width_m, deg(o.yaw_deg)});
  return out;
}

Pose2<double> start_pose(const Scenario& sc) {
  if (sc.start.from_pose) return {sc.start.x_m, sc.start.y_m, deg(sc.start.yaw_deg)};
  return frenet_to_pose(sc.reference_path,
                        FrenetState<double>{sc.start.s_m, sc.start.e_y_m, deg(sc.start.e_psi_deg)});
}

double start_speed(const Scenario& sc) {
  return sc.controller.longitudinal.enabled ? sc.start.speed_m_s.value_or(sc.speed_m_s)
                                            : sc.speed_m_s;
}

sim::SimulationSettings<double> simulation_settings(const Scenario& sc) {
  sim::SimulationSettings<double> ss;
  ss.distance = sc.simulation.distance_m;
  ss.max_time = sc.simulation.max_time_s;
  ss.speed = sc.speed_m_s;
  ss.measure_steering = sc.simulation.measure_steering;
  ss.stop_time = sc.simulation.stop_time_s;
  return ss;
}

RunResult run_scenario(const Scenario& sc, const RowCallback& progress) {
  RunResult run;
  const VehicleParameters<double>& vehicle = sc.vehicle;
  const ControllerSettings<double>& settings = sc.controller;
  MpcController<double> controller(vehicle, sc.reference_path, settings);
  run.obstacles = obstacles(sc);
  // Obstacles with an appear_time_s join the controller's set at the first control step at or
  // after that time (between steps, from the row callback of the step before).
  std::vector<Obstacle<double>> visible;
  auto visible_at = [&](double t) {
    visible.clear();
    for (std::size_t i = 0; i < sc.obstacles.size(); ++i)
      if (sc.obstacles[i].appear_time_s <= t) visible.push_back(run.obstacles[i]);
    return visible.size();
  };
  std::size_t shown = visible_at(1e-9 * settings.sample_time);
  controller.set_obstacles(visible);
  sim::Plant<double> plant(sc.plant);
  plant.reset(start_pose(sc), 0.0, start_speed(sc));
  controller.reset(plant.steering());

  sim::SimulationSettings<double> ss = simulation_settings(sc);
  ss.progress = [&](const sim::SimulationRow<double>& row) {
    if (shown < run.obstacles.size()) {
      const double next = row.t + settings.sample_time * (1 + 1e-9);
      if (visible_at(next) != shown) {
        shown = visible.size();
        controller.set_obstacles(visible);
      }
    }
    if (progress) progress(row);
  };

  const auto t0 = std::chrono::steady_clock::now();
  run.log = sim::run_closed_loop(controller, plant, controller.path(), ss);
  run.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The metrics measure every obstacle, appeared or not.
  if (shown < run.obstacles.size()) controller.set_obstacles(run.obstacles);
  run.intervals = controller.obstacle_intervals();
  // What the controller's corridor planner used (derived once, in MpcController).
  run.inflation_m = controller.corridor().inflation().obstacle;
  run.half_width_m = controller.corridor().inflation().road_edge;
  // The road is the scenario's: build_path made its edges the path's widths.
  run.metrics = run_metrics(run.log, controller, controller.path(), sc.plant.vehicle, sc.speed_m_s);
  return run;
}

sim::Metrics<double> run_metrics(const sim::SimulationLog<double>& log,
                                 const MpcController<double>& controller,
                                 const ReferencePath<double>& path,
                                 const VehicleParameters<double>& plant_vehicle, double speed,
                                 const std::optional<double>& road_left,
                                 const std::optional<double>& road_right) {
  const ControllerSettings<double>& settings = controller.settings();
  const double ds =
      settings.longitudinal.enabled ? settings.stage_length() : speed * settings.sample_time;
  sim::MetricsSettings<double> ms;
  ms.road_left = road_left;
  ms.road_right = road_right;
  ms.lookahead_m =
      sim::controller_lookahead(controller.vehicle(), ds, settings.corridor.preview_distance);
  return sim::compute_metrics(log, path, controller.corridor().obstacles(),
                              controller.obstacle_intervals(), plant_vehicle, settings.horizon, ds,
                              ms);
}

std::string summary_json(const Scenario& sc, const RunResult& run, const std::string& plot,
                         int indent) {
  const sim::Metrics<double>& m = run.metrics;
  json j;
  j["name"] = sc.name;
  j["completed"] = m.completed;
  j["collisions"] = m.collisions;
  j["steps"] = m.steps;
  j["settling_distance_m"] = optional_length(m.settling_distance_m);
  j["overshoot_m"] = length_json(m.overshoot_m);
  j["max_abs_e_y_m"] = length_json(m.max_abs_e_y_m);
  json obs = json::array();
  for (std::size_t i = 0; i < m.obstacles.size(); ++i) {
    const auto& o = m.obstacles[i];
    json e;
    e["index"] = i;
    e["side"] = o.side;
    e["clearance_m"] = length_json(o.clearance_m);
    e["reference_point_clearance_m"] = length_json(o.reference_point_clearance_m);
    obs.push_back(e);
  }
  j["obstacles"] = obs;
  j["min_clearance_m"] = optional_length(m.min_clearance_m);
  j["max_clearance_m"] = optional_length(m.max_clearance_m);
  j["road_departure"] = m.road_departure;
  j["min_road_margin_m"] = optional_length(m.min_road_margin_m);
  auto timing = [](double median, double p99, double max) {
    json t;
    t["median"] = round_to(median, 2);
    t["p99"] = round_to(p99, 2);
    t["max"] = round_to(max, 2);
    return t;
  };
  j["solve_time_us"] = timing(m.solve_time_median_us, m.solve_time_p99_us, m.solve_time_max_us);
  json it;
  it["median"] = m.qp_iterations_median;
  it["max"] = m.qp_iterations_max;
  j["qp_iterations"] = it;
  json counts = json::object();
  for (const auto& kv : m.status_counts) counts[kv.first] = kv.second;
  j["status_counts"] = counts;
  j["max_slack"] = round_to(m.max_slack, 9);
  j["outcome"] = m.outcome;
  j["time_s"] = round_to(m.time_s, 6);
  j["peak_lat_accel_m_s2"] = round_to(m.peak_lat_accel_m_s2, 6);
  j["peak_lat_jerk_m_s3"] = round_to(m.peak_lat_jerk_m_s3, 6);
  j["min_speed_m_s"] = round_to(m.min_speed_m_s, 6);
  j["max_speed_m_s"] = round_to(m.max_speed_m_s, 6);
  j["stop_clearance_m"] = optional_length(m.stop_clearance_m);
  // Beyond the required keys:
  j["termination"] = m.termination;
  j["distance_m"] = length_json(m.distance_m);
  j["reference_point_collisions"] = m.reference_point_collisions;
  j["reference_point_min_clearance_m"] = optional_length(m.reference_point_min_clearance_m);
  j["reference_point_max_clearance_m"] = optional_length(m.reference_point_max_clearance_m);
  j["reference_point_road_departure"] = m.reference_point_road_departure;
  j["reference_point_min_road_margin_m"] = optional_length(m.reference_point_min_road_margin_m);
  j["step_time_us"] = timing(m.step_time_median_us, m.step_time_p99_us, m.step_time_max_us);
  j["wall_time_s"] = round_to(run.wall_time_s, 3);
  json derived = json::object();
  for (const DerivedSetting& d : sc.derived)
    derived[d.name] = d.integer ? json(std::llround(d.value)) : json(d.value);
  j["derived_settings"] = derived;
  j["plot"] = plot.empty() ? json(nullptr) : json(plot);
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

int exit_code(const RunResult& run) {
  // The body counts: a collision is the body overlapping an obstacle, leaving the road a body
  // corner crossing an edge (the reference point's figures are reported, not judged).
  const sim::Metrics<double>& m = run.metrics;
  // A safe stop before a closed corridor is the right outcome, as is completing the run.
  return m.outcome == "completed" || m.outcome == "stopped" ? 0 : 1;
}

bool write_log(const std::string& dir, const RunResult& run, std::string& error) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    error = fmt::format("cannot create the output folder '{}': {}", dir, ec.message());
    return false;
  }
  const std::string file = (fs::path(dir) / "log.csv").string();
  std::ofstream log(file);
  if (log) run.log.write_csv(log);
  if (!log) {
    error = fmt::format("cannot write '{}'", file);
    return false;
  }
  return true;
}

bool write_text(const std::string& file, const std::string& text, std::string& error) {
  std::ofstream f(file);
  if (f) f << text;
  if (!f) {
    error = fmt::format("cannot write '{}'", file);
    return false;
  }
  return true;
}

}  // namespace tools
}  // namespace pathmpc
