// Example 01: path tracking on the thesis's straight line.
//
//  1. Recovery from a lateral offset of +0.4 m and -0.4 m (scenarios thesis_track_0.4.json and
//     thesis_track_-0.4.json: the thesis's tuned weights Q1 0.8, Q2 0.03, Q4 0.0015, R 0.1,
//     du_max = pi/60, Np = 25). Requirements (thesis §I-A): settling distance <= 2 x the initial
//     offset (0.8 m), overshoot across the path <= 0.07 m.
//  2. The thesis's Fig. 6: the steering weight Q4 swept over 0, 0.01, 0.1, 0.3, 0.5 with only the
//     lateral error weighted (Q2 = 0) and no rate limit in the controller (the plant's servo
//     still limits the rate to 60 deg/s); scenario thesis_fig6_sweep.json. The thesis finds an
//     oscillating vehicle without a steering weight and slow, long-period oscillations with too
//     large a weight; both are checked.
//
// Usage: example_01_track_straight_line [OUTPUT_DIR]   (exit status 0 = every requirement met)
#include "example_support.hpp"

#include <pathmpc/format.hpp>

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

using namespace pathmpc::tools;

int main(int argc, char** argv) {
  const std::string out = output_dir(argc, argv, "example_01_out");
  Requirements req;

  fmt::print("== 1. Recovery from a 0.4 m lateral offset (thesis Fig. 7 weights) ==\n\n");
  fmt::print("{:>8} {:>12} {:>10} {:>10} {:>22}\n", "e_y(0)", "settling [m]", "overshoot", "steps",
             "solve us med/p99/max");
  std::vector<Scenario> recovery_sc;
  std::vector<RunResult> recovery;
  for (const char* file : {"thesis_track_0.4.json", "thesis_track_-0.4.json"}) {
    recovery_sc.push_back(load_scenario(scenario_file(file)));
    recovery.push_back(run_scenario(recovery_sc.back()));
    const auto& m = recovery.back().metrics;
    fmt::print("{:>+8.2f} {:>12} {:>10.4f} {:>10} {:>8.1f}/{:.1f}/{:.1f}\n",
               recovery_sc.back().start.e_y_m, metres(m.settling_distance_m), m.overshoot_m,
               m.steps, m.solve_time_median_us, m.solve_time_p99_us, m.solve_time_max_us);
  }
  fmt::print("\n");
  for (std::size_t i = 0; i < recovery.size(); ++i) {
    const auto& m = recovery[i].metrics;
    const double offset = std::abs(recovery_sc[i].start.e_y_m);
    req.check(m.completed && m.collisions == 0,
              fmt::format("{}: completed ({})", recovery_sc[i].name, m.termination));
    req.check(m.settling_distance_m && *m.settling_distance_m <= 2 * offset,
              fmt::format("{}: settling distance {} m <= 2 x {:.2f} m", recovery_sc[i].name,
                          metres(m.settling_distance_m), offset));
    req.check(m.overshoot_m <= 0.07,
              fmt::format("{}: overshoot {:.4f} m <= 0.07 m", recovery_sc[i].name, m.overshoot_m));
  }
  figure(out, "recovery", recovery_sc[0],
         {{"e_y(0) = +0.4 m", &recovery[0]}, {"e_y(0) = -0.4 m", &recovery[1]}},
         "Recovery from a 0.4 m offset (Q1 0.8, Q2 0.03, Q4 0.0015, R 0.1, pi/60, Np 25)");

  fmt::print(
      "\n== 2. Thesis Fig. 6: the steering weight Q4 (Q2 = 0, no controller rate limit) ==\n\n");
  const Scenario base = load_scenario(scenario_file("thesis_fig6_sweep.json"));
  const std::vector<double> weights = {0.0, 0.01, 0.1, 0.3, 0.5};
  std::vector<RunResult> sweep;
  fmt::print("{:>6} {:>12} {:>10} {:>12} {:>14}\n", "Q4", "settling [m]", "overshoot", "max |e_y|",
             "meets 0.8/0.07");
  for (const double w : weights) {
    Scenario sc = base;
    sc.controller.weights.steer = w;
    sweep.push_back(run_scenario(sc));
    const auto& m = sweep.back().metrics;
    const bool meets =
        m.settling_distance_m && *m.settling_distance_m <= 0.8 && m.overshoot_m <= 0.07;
    fmt::print("{:>6.2f} {:>12} {:>10.4f} {:>12.4f} {:>14}\n", w, metres(m.settling_distance_m),
               m.overshoot_m, m.max_abs_e_y_m, meets ? "yes" : "no");
  }
  fmt::print("\n");
  bool all_completed = true;
  for (const auto& r : sweep) all_completed = all_completed && r.metrics.completed;
  req.check(all_completed, "every run of the sweep completes on the road");
  const auto& q0 = sweep[0].metrics;
  const auto& q01 = sweep[2].metrics;
  const auto& q05 = sweep[4].metrics;
  req.check(q0.overshoot_m > q01.overshoot_m,
            fmt::format("Q4 = 0 oscillates more than Q4 = 0.1 (overshoot {:.3f} > {:.3f} m), as "
                        "in the thesis",
                        q0.overshoot_m, q01.overshoot_m));
  req.check(q05.settling_distance_m.value_or(1e9) > q01.settling_distance_m.value_or(1e9),
            fmt::format("Q4 = 0.5 settles slower than Q4 = 0.1 ({} > {} m), as in the thesis",
                        metres(q05.settling_distance_m), metres(q01.settling_distance_m)));
  std::vector<PlotSeries> series;
  for (std::size_t i = 0; i < weights.size(); ++i)
    series.push_back({fmt::format("Q4 = {}", weights[i]), &sweep[i]});
  figure(out, "fig6_steering_weight", base, series,
         "Thesis Fig. 6: steering weight Q4 (Q1 0.8, Q2 0, R 0.1, servo 60 deg/s)");
  return req.finish("example 01");
}
