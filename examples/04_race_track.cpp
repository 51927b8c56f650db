// Example 04: a lap of a real race track with obstacles.
//
// Scenario race_monza.json: the centre line and track widths of Monza (TUMFTM racetrack-database,
// LGPL-3.0, tests/data/tracks/, see SOURCE.md there) scaled 1:10 for the R/C car (a 579 m lap,
// track half-widths 0.37..0.60 m), driven at 1.0 m/s with five 0.14 m boxes on the straights and
// in two curves, Np 35, safety margin 0.02 m, the track edges bounding the corridor.
// Requirements: the lap completes, no collision, the car's body (width 0.2 m) stays between the
// track edges at every sample, and the median controller step stays within the thesis's 50 ms
// budget.
//
// Usage: example_04_race_track [OUTPUT_DIR]   (exit status 0 = every requirement met)
#include "example_support.hpp"

#include <pathmpc/format.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <string>

using namespace pathmpc::tools;

int main(int argc, char** argv) {
  const std::string out = output_dir(argc, argv, "example_04_out");
  Requirements req;
  const Scenario sc = load_scenario(scenario_file("race_monza.json"));
  const auto& path = sc.reference_path;
  fmt::print("{}: closed path of {:.1f} m, {} obstacles, v = {} m/s, Np = {}\n\n", sc.name,
             path.length(), sc.obstacles.size(), sc.speed_m_s, sc.controller.horizon);
  const RunResult run = run_scenario(sc);
  const auto& m = run.metrics;

  fmt::print("{:>5} {:>6} {:>12} {:>14} {:>10}\n", "index", "side", "clearance", "footprint cl.",
             "s [m]");
  for (std::size_t i = 0; i < m.obstacles.size(); ++i) {
    const auto& o = m.obstacles[i];
    fmt::print("{:>5} {:>6} {:>12.4f} {:>14.4f} {:>10.2f}\n", i, o.side, o.clearance_m,
               o.footprint_clearance_m, o.closest_s);
  }
  // The car's body against the track edges.
  double margin = 1e9, margin_s = 0;
  for (const auto& r : run.log.rows) {
    const double half = sc.vehicle.width_m / 2;
    const double left = path.width_left(r.s) - (r.e_y + half);
    const double right = path.width_right(r.s) - (half - r.e_y);
    if (std::min(left, right) < margin) {
      margin = std::min(left, right);
      margin_s = r.s;
    }
  }
  fmt::print("\nsteps {}, distance {:.1f} m, max |e_y| {:.4f} m, overshoot {:.4f} m\n", m.steps,
             m.distance_m, m.max_abs_e_y_m, m.overshoot_m);
  fmt::print("closest approach of the body to a track edge: {:.4f} m at s = {:.1f} m\n", margin,
             margin_s);
  fmt::print("statuses:");
  for (const auto& kv : m.status_counts) fmt::print(" {} {}", kv.first, kv.second);
  fmt::print("; QP iterations median {} max {}; max slack {:.2e}\n", m.qp_iterations_median,
             m.qp_iterations_max, m.max_slack);
  fmt::print(
      "solve time [us] median {:.1f} p99 {:.1f} max {:.1f}; step time median {:.1f} "
      "p99 {:.1f} max {:.1f}\n\n",
      m.solve_time_median_us, m.solve_time_p99_us, m.solve_time_max_us, m.step_time_median_us,
      m.step_time_p99_us, m.step_time_max_us);

  req.check(m.completed, fmt::format("the lap completes ({})", m.termination));
  req.check(m.collisions == 0 && m.footprint_collisions == 0,
            fmt::format("no collision (min clearance {} m)", metres(m.min_clearance_m)));
  req.check(margin >= 0,
            fmt::format("the body stays between the track edges (closest {:.4f} m)", margin));
  req.check(
      m.step_time_median_us <= 50000,
      fmt::format("median step time {:.1f} us within the 50 ms budget", m.step_time_median_us));
  figure(out, "race_monza", sc, {{sc.name, &run}},
         "Monza at 1:10, 1.0 m/s, five obstacles (Np 35, margin 0.02 m)");
  return req.finish("example 04");
}
