// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file limits.hpp
/// The bounds of the size-like and time-like settings: the one place that validate(), the
/// scenario file parser (tools/scenario.cpp), the Monte Carlo tool and the Python bindings take
/// them from (docs/scenario-format.md lists them). They are chosen so that no accepted
/// combination makes one MpcController::step() or set_obstacles() (up to max_obstacles
/// obstacles) take more than about 100 ms on a 2-core x86-64 build machine, or any object
/// allocate more than 1 GiB, and so that a closed-loop run has a bounded number of steps. The
/// worst accepted controller (horizon 100, 10 body points per side, longitudinal control, moving
/// linearisation, delay 100, up to 1000 working-set changes) stepped in 32-89 ms at most there
/// (400-570 working-set changes; the machine loaded by parallel builds; about 0.05 ms per change
/// above a base of 25-30 ms), and set_obstacles() of 1000 obstacles at 50 samples took 32 ms
/// (tests/test_limits.cpp prints both).

#include <cstdint>

namespace pathmpc {
namespace limits {

/// ControllerSettings::horizon <= this [stages]: the condensed QP has O(N) variables and
/// O(N P) rows, and each working-set change costs O(N^2 P).
inline constexpr std::int64_t max_horizon = 100;
/// ControllerSettings::body_points_per_side <= this (each point adds 2 N rows to the QP).
inline constexpr std::int64_t max_body_points_per_side = 10;
/// ControllerSettings::delay_steps and PlantSettings::delay_steps <= this [samples].
inline constexpr std::int64_t max_delay_steps = 100;
/// ControllerSettings::max_obstacles <= this (the obstacles stored without reallocation; the
/// timing bound of set_obstacles() holds up to this many obstacles).
inline constexpr std::int64_t max_obstacles = 1000;
/// CorridorSettings::boundary_samples <= this [samples per rectangle edge]: set_obstacles()
/// projects 4 x boundary_samples points per obstacle onto the path.
inline constexpr std::int64_t max_boundary_samples = 50;
/// ControllerSettings::qp.max_iterations <= this [working-set changes per step()] (QpSettings
/// alone, outside a controller, has no such bound).
inline constexpr std::int64_t max_controller_qp_iterations = 1000;
/// ProjectionSettings::max_iterations <= this [Newton iterations per refinement].
inline constexpr std::int64_t max_projection_iterations = 100;
/// VehicleParameters::accel_time_constant <= this [s]: a first-order lag longer than this is a
/// speed controller rather than an acceleration actuator (a brake or drive responds within
/// about 0.1-0.5 s), and the braking distance grows by about v tau_a (docs/formulation.md §17).
inline constexpr double max_accel_time_constant = 10.0;
/// ControllerSettings::sample_time >= this [s] (a run of max_time needs max_time / Ts steps).
inline constexpr double min_sample_time = 1e-3;
/// sim::run_closed_loop(): SimulationSettings::max_time / Ts <= this [steps].
inline constexpr double max_run_steps = 1e6;
/// sim::Plant::step() / drive(): dt / PlantSettings::internal_step <= this [RK4 steps per step]
/// (1e6 took about 0.5 s per step).
inline constexpr double max_plant_internal_steps = 1e5;
/// [bytes] the largest file read (path CSV, QPS, scenario JSON; also from a stream, a pipe or a
/// device): 64 MiB. Reading stops there with an error naming the file.
inline constexpr std::uint64_t max_file_bytes = std::uint64_t(64) << 20;
/// The most waypoints a path CSV file may give: a 64 MiB file of short rows held 6.7 million,
/// whose path took 1.45 GB; 10^6 waypoints take about 0.2 GB (the longest example track has a
/// few thousand).
inline constexpr std::int64_t max_path_csv_rows = 1000000;

}  // namespace limits
}  // namespace pathmpc
