// Example 03: fixed vs moving linearisation (thesis Fig. 11).
//
// The three obstacles with the thesis's obstacle weights (scenarios
// thesis_linearisation_fixed.json and thesis_linearisation_moving.json: Q1 0.8, Q2 0, Q4 0.1,
// R 0.1, Np 35, safety margin 0.01 m) for du_max = pi/60 and pi/80 (the thesis's Fig. 11) and a
// looser pi/30 (the plant's servo still limits the rate to 60 deg/s = pi/60 per step).
// "fixed" linearises about the path (e_y = e_psi = 0, steady-state steering); "moving" about the
// previous prediction shifted by one step.
// Requirements: at du_max = pi/60 both pass the thesis's obstacle requirements (no collision,
// clearances in [0, 0.07] m, overshoot <= 0.07 m); at every du_max the moving linearisation
// passes whenever the fixed one does (it is no worse).
//
// Usage: example_03_linearisation [OUTPUT_DIR]   (exit status 0 = every requirement met)
#include "example_support.hpp"

#include <pathmpc/format.hpp>

#include <fmt/format.h>

#include <string>
#include <vector>

using namespace pathmpc::tools;

int main(int argc, char** argv) {
  const std::string out = output_dir(argc, argv, "example_03_out");
  Requirements req;
  const double pi = pathmpc::pi<double>();
  const Scenario fixed = load_scenario(scenario_file("thesis_linearisation_fixed.json"));
  const Scenario moving = load_scenario(scenario_file("thesis_linearisation_moving.json"));

  struct Limit {
    const char* label;
    double du;
  };
  const std::vector<Limit> limits = {{"pi/60", pi / 60}, {"pi/80", pi / 80}, {"pi/30", pi / 30}};
  std::vector<RunResult> runs;  // fixed, moving for each limit
  fmt::print("{:<8} {:<7} {:>4} {:>9} {:>9} {:>28} {:>7} {:>8} {:>20}\n", "du_max", "lin.", "col",
             "overshoot", "max|e_y|", "clearance [m] (side l/r)", "passes", "max it",
             "solve us med/p99/max");
  for (const Limit& l : limits) {
    for (const Scenario* base : {&fixed, &moving}) {
      Scenario sc = *base;
      sc.controller.max_steer_step_rad = l.du;
      runs.push_back(run_scenario(sc));
      const auto& m = runs.back().metrics;
      fmt::print("{:<8} {:<7} {:>4} {:>9.4f} {:>9.4f} {:>28} {:>7} {:>8} {:>8.1f}/{:.1f}/{:.1f}\n",
                 l.label, sc.controller.linearization, m.collisions, m.overshoot_m, m.max_abs_e_y_m,
                 clearances(runs.back()), passes_obstacle_requirements(runs.back()) ? "yes" : "no",
                 m.qp_iterations_max, m.solve_time_median_us, m.solve_time_p99_us,
                 m.solve_time_max_us);
    }
  }
  fmt::print("\n");
  req.check(passes_obstacle_requirements(runs[0]), "pi/60, fixed: meets the obstacle requirements");
  req.check(passes_obstacle_requirements(runs[1]),
            "pi/60, moving: meets the obstacle requirements");
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const bool f = passes_obstacle_requirements(runs[2 * i]);
    const bool m = passes_obstacle_requirements(runs[2 * i + 1]);
    req.check(m || !f,
              fmt::format("{}: moving is no worse than fixed (fixed {}, moving {})",
                          limits[i].label, f ? "passes" : "fails", m ? "passes" : "fails"));
  }
  figure(out, "fig11_linearisation", fixed,
         {{"pi/60 fixed", &runs[0]},
          {"pi/60 moving", &runs[1]},
          {"pi/80 fixed", &runs[2]},
          {"pi/80 moving", &runs[3]}},
         "Thesis Fig. 11: fixed vs moving linearisation (Q1 0.8, Q2 0, Q4 0.1, R 0.1, Np 35)");
  return req.finish("example 03");
}
