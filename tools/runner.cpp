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
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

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

/// The decimals a number of this unit keeps in the summary: 2 for computation times (10 ns), 9
/// for a slack, else 6 (1 um, 1 us, 1 urad, ...). Iterations are written as they are.
int summary_decimals(sim::MetricUnit unit) {
  switch (unit) {
    case sim::MetricUnit::microsecond:
      return 2;
    case sim::MetricUnit::slack:
      return 9;
    default:
      return 6;
  }
}

/// The visitor that writes sim::Metrics into the summary (sim::for_each_field()): each field
/// under its name, numbers rounded by unit (summary_decimals()), null for std::nullopt and for
/// non-finite numbers, closest_pose as [x, y, yaw].
class MetricsJson {
 public:
  explicit MetricsJson(json& j) : j_(j) {}

  template <typename T>
  void operator()(const char* key, const T& value, sim::MetricUnit unit) {
    j_[key] = value_of(value, unit);
  }

 private:
  template <typename T>
  static json value_of(const T& v, sim::MetricUnit unit) {
    if constexpr (std::is_floating_point<T>::value) {
      if (!std::isfinite(v)) return json(nullptr);
      return unit == sim::MetricUnit::iterations ? json(v)
                                                 : json(round_to(v, summary_decimals(unit)));
    } else {
      return json(v);  // bool, integers, text
    }
  }
  static json value_of(const std::optional<double>& v, sim::MetricUnit unit) {
    return v ? value_of(*v, unit) : json(nullptr);
  }
  static json value_of(const Pose2<double>& p, sim::MetricUnit unit) {
    return json::array({value_of(p.x, unit), value_of(p.y, unit), value_of(p.yaw, unit)});
  }
  static json value_of(const std::map<std::string, Index>& counts, sim::MetricUnit /*unit*/) {
    json o = json::object();
    for (const auto& kv : counts) o[kv.first] = kv.second;
    return o;
  }
  static json value_of(const std::vector<sim::ObstacleMetrics<double>>& obstacles,
                       sim::MetricUnit /*unit*/) {
    json list = json::array();
    for (const auto& o : obstacles) {
      json e = json::object();
      sim::for_each_field(o, MetricsJson(e));
      list.push_back(std::move(e));
    }
    return list;
  }

  json& j_;
};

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
  ss.measure_motion = sc.simulation.measure_motion;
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
  json j;
  j["name"] = sc.name;
  sim::for_each_field(run.metrics, MetricsJson(j));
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
