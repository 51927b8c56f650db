// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tools/runner.hpp
/// Runs a Scenario in closed loop (MpcController + sim::Plant + sim::run_closed_loop), computes
/// its metrics (sim::compute_metrics) and writes the outputs of `pathmpc-sim`: log.csv,
/// summary.json and the trajectory plot. Shared by the tool and the examples.

#include "scenario.hpp"

#include <pathmpc/controller.hpp>
#include <pathmpc/sim.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace pathmpc {
namespace tools {

/// The obstacles in the library's form (yaw_deg in radians).
std::vector<Obstacle<double>> obstacles(const Scenario& sc);
/// The start pose (start.pose, or the path-frame start mapped to the world).
Pose2<double> start_pose(const Scenario& sc);

/// [m/s] the plant's speed at the start: start.speed_m_s with longitudinal control (default
/// speed_m_s), else speed_m_s.
double start_speed(const Scenario& sc);
/// The closed loop's settings of the scenario (simulation.*, speed_m_s), without a progress
/// callback.
sim::SimulationSettings<double> simulation_settings(const Scenario& sc);

/// The metrics of a closed-loop run as pathmpc-sim measures it: on `path`, with the controller's
/// obstacles, their intervals, its horizon and lookahead, the stages' spacing (stage_length()
/// with longitudinal control, else speed Ts), the plant's vehicle (its body), and the road edges
/// of the run (unset: the path's widths).
sim::Metrics<double> run_metrics(const sim::SimulationLog<double>& log,
                                 const MpcController<double>& controller,
                                 const ReferencePath<double>& path,
                                 const VehicleParameters<double>& plant_vehicle, double speed,
                                 const std::optional<double>& road_left = {},
                                 const std::optional<double>& road_right = {});

/// Everything a run produced.
struct RunResult {
  sim::SimulationLog<double> log;
  sim::Metrics<double> metrics;
  std::vector<Obstacle<double>> obstacles;
  std::vector<ObstacleInterval<double>> intervals;  ///< as the controller mapped them
  double inflation_m{0};   ///< what the controller inflated obstacles by (w/2 + margin)
  double half_width_m{0};  ///< what the reference-point clearance inflates by (w/2)
  double wall_time_s{0};   ///< of the closed loop
};

/// Called with every logged row (progress display).
using RowCallback = std::function<void(const sim::SimulationRow<double>&)>;

/// Builds the controller and plant, runs the closed loop and computes the metrics.
/// @throws std::invalid_argument when the library rejects a setting (a bad scenario).
RunResult run_scenario(const Scenario& sc, const RowCallback& progress = {});

/// The summary (the keys of docs/scenario-format.md "Outputs") as pretty JSON text. `plot` is
/// the figure's file name, "" for none (null).
std::string summary_json(const Scenario& sc, const RunResult& run, const std::string& plot = "",
                         int indent = 2);

/// 0 = completed, the body never overlapping an obstacle nor crossing a road edge; 1 = the body
/// collided or left the road, or the run did not complete.
int exit_code(const RunResult& run);

/// Creates DIR and writes DIR/log.csv. Returns false with `error` set on failure.
bool write_log(const std::string& dir, const RunResult& run, std::string& error);
/// Writes `text` to the file. Returns false with `error` set on failure.
bool write_text(const std::string& file, const std::string& text, std::string& error);

}  // namespace tools
}  // namespace pathmpc
