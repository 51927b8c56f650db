// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tools/example_support.hpp
/// Small helpers shared by the numbered examples: where the scenario files are, the output
/// folder, requirement checks that set the exit status, number formatting and the figure.

#include "plot.hpp"
#include "runner.hpp"
#include "scenario.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#ifndef PATHMPC_SCENARIO_DIR
#error "PATHMPC_SCENARIO_DIR must name the examples/scenarios folder"
#endif

namespace pathmpc {
namespace tools {

/// examples/scenarios/<file>.
inline std::string scenario_file(const std::string& file) {
  return (std::filesystem::path(PATHMPC_SCENARIO_DIR) / file).string();
}

/// The output folder: argv[1] when given, else `default_name` in the working directory; created.
inline std::string output_dir(int argc, char** argv, const std::string& default_name) {
  const std::string dir = argc > 1 ? std::string(argv[1]) : default_name;
  std::filesystem::create_directories(dir);
  return dir;
}

/// Requirement checks: each prints one line; failures() is the example's exit status.
class Requirements {
 public:
  /// Prints "  [ ok ] what" or "  [FAIL] what" and counts the failure.
  bool check(bool ok, const std::string& what) {
    fmt::print("  [{}] {}\n", ok ? " ok " : "FAIL", what);
    if (!ok) ++failures_;
    return ok;
  }
  int failures() const { return failures_; }
  /// Prints the verdict and returns the exit status (0 = every requirement met).
  int finish(const std::string& example) const {
    if (failures_ == 0)
      fmt::print("\n{}: every requirement met\n", example);
    else
      fmt::print("\n{}: {} requirement(s) NOT met\n", example, failures_);
    return failures_ == 0 ? 0 : 1;
  }

 private:
  int failures_{0};
};

/// A length [m] with 3 decimals, or "null".
inline std::string metres(const std::optional<double>& v) {
  return v ? fmt::format("{:.3f}", *v) : std::string("null");
}

/// The clearances of a run, "0.018 / 0.019 / 0.019".
inline std::string clearances(const RunResult& r) {
  std::string out;
  for (const auto& o : r.metrics.obstacles)
    out += fmt::format("{}{:.3f}{}", out.empty() ? "" : " / ", o.clearance_m, o.side[0]);
  return out.empty() ? "-" : out;
}

/// The thesis's obstacle requirements: no collision, every clearance in [0, 0.07] m, overshoot
/// <= 0.07 m, completed.
inline bool passes_obstacle_requirements(const RunResult& r) {
  const auto& m = r.metrics;
  return m.completed && m.collisions == 0 && m.min_clearance_m && *m.min_clearance_m >= 0 &&
         *m.max_clearance_m <= 0.07 && m.overshoot_m <= 0.07;
}

/// Writes the figure DIR/STEM.png (data and script always; the image when gnuplot is present)
/// and says where it is.
inline void figure(const std::string& dir, const std::string& stem, const Scenario& sc,
                   const std::vector<PlotSeries>& series, const std::string& title) {
  const std::string script = write_trajectory_plot(dir, stem, sc, series, title);
  const std::string where = (std::filesystem::path(dir) / (stem + ".png")).string();
  std::string error;
  if (!gnuplot_available())
    fmt::print("figure: gnuplot not installed; wrote {}/{} and its data\n", dir, script);
  else if (!run_gnuplot(dir, script, stem + ".png", error))
    fmt::print("figure: {}\n", error);
  else
    fmt::print("figure: {}\n", where);
}

}  // namespace tools
}  // namespace pathmpc
