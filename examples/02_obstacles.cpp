// Example 02: obstacle avoidance, the thesis's three 0.14 m x 0.14 m boxes at (2, 0.03),
// (4, -0.03) and (6, 0) on the straight line.
//
//  1. Thesis Fig. 9/10 (scenario thesis_fig9_obstacles.json: the thesis's obstacle weights
//     Q1 0.8, Q2 0, Q4 0.1, R 0.1; safety margin 0.01 m): du_max = pi/60 and pi/90 with
//     Np = 25 and 35. The thesis needed Np = 35 (at Np = 25 the 0.625 m look-ahead is shorter
//     than the swing between two obstacles passed on opposite sides), so the requirements are
//     checked for Np = 35; the Np = 25 rows are reported.
//  2. The tuned weights (scenario thesis_obstacles.json, the pathmpc-sim demo: Q2 0.03,
//     Q4 0.0015, Np 35, pi/60).
//  3. Robustness (thesis_obstacles_robust.json): plant wheelbase +10 %, a one-step command delay
//     (compensated), measurement noise 0.005 m / 0.5 deg, safety margin 0.02 m; five seeds.
//     Requirement: no collision; the other metrics are reported.
// Requirements (thesis §I-A): no collision, every clearance in [0, 0.07] m, overshoot <= 0.07 m.
//
// Usage: example_02_obstacles [OUTPUT_DIR]   (exit status 0 = every requirement met)
#include "example_support.hpp"

#include <pathmpc/format.hpp>

#include <fmt/format.h>

#include <string>
#include <vector>

using namespace pathmpc::tools;

namespace {

void header() {
  fmt::print("{:<24} {:>4} {:>9} {:>9} {:>28} {:>8} {:>20}\n", "case", "col", "overshoot",
             "max|e_y|", "clearance [m] (side l/r)", "relaxed", "solve us med/p99/max");
}

void row(const std::string& label, const RunResult& r) {
  const auto& m = r.metrics;
  const auto relaxed = m.status_counts.count("relaxed") ? m.status_counts.at("relaxed") : 0;
  fmt::print("{:<24} {:>4} {:>9.4f} {:>9.4f} {:>28} {:>8} {:>8.1f}/{:.1f}/{:.1f}\n", label,
             m.collisions, m.overshoot_m, m.max_abs_e_y_m, clearances(r), relaxed,
             m.solve_time_median_us, m.solve_time_p99_us, m.solve_time_max_us);
}

/// The obstacle requirements, each with its value: "collisions 0, clearances 0.018r / ... m
/// (required in [0, 0.07]), overshoot 0.0082 m (required <= 0.07)".
std::string verdict(const RunResult& r) {
  const auto& m = r.metrics;
  return fmt::format(
      "collisions {}, clearances {} m (required in [0, 0.07]), overshoot {:.4f} m "
      "(required <= 0.07)",
      m.collisions, clearances(r), m.overshoot_m);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out = output_dir(argc, argv, "example_02_out");
  Requirements req;
  const double pi = pathmpc::pi<double>();

  fmt::print("== 1. Thesis Fig. 9/10: du_max and Np (Q1 0.8, Q2 0, Q4 0.1, R 0.1) ==\n\n");
  const Scenario fig9 = load_scenario(scenario_file("thesis_fig9_obstacles.json"));
  struct Case {
    const char* label;
    double du;
    int np;
  };
  const std::vector<Case> cases = {{"du pi/60, Np 25", pi / 60, 25},
                                   {"du pi/90, Np 25", pi / 90, 25},
                                   {"du pi/90, Np 35", pi / 90, 35},
                                   {"du pi/60, Np 35 (Fig 10)", pi / 60, 35}};
  std::vector<RunResult> runs;
  header();
  for (const Case& c : cases) {
    Scenario sc = fig9;
    sc.controller.max_steer_step_rad = c.du;
    sc.controller.horizon = c.np;
    runs.push_back(run_scenario(sc));
    row(c.label, runs.back());
  }
  fmt::print("\n");
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (cases[i].np == 35) {
      req.check(passes_obstacle_requirements(runs[i]),
                fmt::format("{}: {}", cases[i].label, verdict(runs[i])));
    } else {
      fmt::print("  [info] {}: {} requirements ({})\n", cases[i].label,
                 passes_obstacle_requirements(runs[i]) ? "meets the" : "misses the",
                 verdict(runs[i]));
    }
  }
  std::vector<PlotSeries> series;
  for (std::size_t i = 0; i < cases.size(); ++i) series.push_back({cases[i].label, &runs[i]});
  figure(out, "fig9_obstacles", fig9, series,
         "Thesis Fig. 9/10: three obstacles, du_max and Np (Q1 0.8, Q2 0, Q4 0.1, R 0.1)");

  fmt::print("\n== 2. Tuned weights (thesis_obstacles.json, the demo) ==\n\n");
  const Scenario tuned = load_scenario(scenario_file("thesis_obstacles.json"));
  const RunResult tuned_run = run_scenario(tuned);
  header();
  row("Q2 0.03, Q4 0.0015", tuned_run);
  fmt::print("\n");
  req.check(passes_obstacle_requirements(tuned_run),
            fmt::format("{}: {}", tuned.name, verdict(tuned_run)));
  figure(out, "obstacles_tuned", tuned, {{tuned.name, &tuned_run}},
         "Three obstacles, tuned weights (Q1 0.8, Q2 0.03, Q4 0.0015, R 0.1, pi/60, Np 35)");

  fmt::print("\n== 3. Robustness: wheelbase +10 %, 1-step delay, noise 0.005 m / 0.5 deg ==\n\n");
  const Scenario robust = load_scenario(scenario_file("thesis_obstacles_robust.json"));
  std::vector<RunResult> robust_runs;
  header();
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    Scenario sc = robust;
    sc.simulation.noise.seed = seed;
    robust_runs.push_back(run_scenario(sc));
    row(fmt::format("seed {}", seed), robust_runs.back());
  }
  fmt::print("\n");
  for (std::size_t i = 0; i < robust_runs.size(); ++i) {
    const auto& m = robust_runs[i].metrics;
    req.check(m.completed && m.collisions == 0,
              fmt::format("seed {}: completed, no collision (clearances {} m)", i + 1,
                          clearances(robust_runs[i])));
    if (!passes_obstacle_requirements(robust_runs[i]))
      fmt::print("  [info] seed {}: misses the clearance/overshoot requirements: {}\n", i + 1,
                 verdict(robust_runs[i]));
  }
  std::vector<PlotSeries> rs;
  for (std::size_t i = 0; i < robust_runs.size(); ++i)
    rs.push_back({fmt::format("seed {}", i + 1), &robust_runs[i]});
  figure(out, "obstacles_robust", robust, rs,
         "Three obstacles with model mismatch, delay and noise (Np 35, margin 0.02 m)");
  return req.finish("example 02");
}
