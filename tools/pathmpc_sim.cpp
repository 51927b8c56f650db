// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// pathmpc-sim: runs a scenario file in closed loop and reports what happened.
//
//   pathmpc-sim SCENARIO.json [--out DIR] [--quiet] [--set KEY=VALUE]... [--no-plot]
//
// Writes DIR/log.csv (one row per step), DIR/summary.json and DIR/trajectory.png (with
// gnuplot; its script and data are written either way), prints the summary JSON on stdout and
// exits with 0 when the run completed, or stopped before a closed road (longitudinal control),
// with the vehicle's body never overlapping an obstacle nor crossing a road edge, 1 when the body
// collided or left the road or the run timed out or lost the path, 2 for a bad scenario file or
// bad arguments. See docs/scenario-format.md.
#include "plot.hpp"
#include "runner.hpp"
#include "scenario.hpp"

#include <pathmpc/format.hpp>
#include <pathmpc/version.hpp>

#include <fmt/format.h>

#include <unistd.h>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

namespace {

constexpr const char* kUsage =
    "usage: pathmpc-sim SCENARIO.json [--out DIR] [--quiet] [--set KEY=VALUE]... [--no-plot]\n"
    "       pathmpc-sim --describe-settings\n"
    "\n"
    "Runs the scenario in closed loop (MPC controller + simulated vehicle) and writes\n"
    "DIR/log.csv, DIR/summary.json and DIR/trajectory.png; prints the summary on stdout.\n"
    "\n"
    "  --out DIR        output folder (default: pathmpc-sim-out/<scenario name>)\n"
    "  --quiet          no progress or notes on stderr\n"
    "  --set KEY=VALUE  override a scenario key before it is checked, e.g.\n"
    "                   --set controller.horizon=35 --set controller.linearisation=moving\n"
    "  --no-plot        do not write or draw the figure\n"
    "  --describe-settings  print the reference tables of the settings' keys (Markdown)\n"
    "  --help, --version\n"
    "\n"
    "Exit status: 0 completed, or stopped before a closed road, without collision or leaving\n"
    "the road (the vehicle's body); 1 collided, left the road, timed out or lost the path;\n"
    "2 bad scenario file or arguments.\n"
    "Keys and defaults: docs/scenario-format.md.\n";

int bad_usage(const std::string& message) {
  fmt::print(stderr, "pathmpc-sim: {}\n{}", message, kUsage);
  return 2;
}

/// A progress line on stderr, shown only for runs that last longer than a second.
class Progress {
 public:
  Progress(bool enabled, std::string name, double distance)
      : enabled_(enabled),
        tty_(::isatty(STDERR_FILENO) == 1),
        name_(std::move(name)),
        distance_(distance),
        start_(Clock::now()),
        last_(start_) {}

  void update(const pathmpc::sim::SimulationRow<double>& row, double s_start) {
    if (!enabled_) return;
    ++steps_;
    if ((steps_ & 63) != 0) return;
    const auto now = Clock::now();
    const double since_start = std::chrono::duration<double>(now - start_).count();
    const double since_last = std::chrono::duration<double>(now - last_).count();
    if (since_start < 1.0 || since_last < (tty_ ? 0.25 : 5.0)) return;
    last_ = now;
    shown_ = true;
    const double done = row.s - s_start;
    fmt::print(stderr,
               "{}pathmpc-sim: {}: s = {:.1f} / {:.1f} m ({:.0f} %), t = {:.1f} s, "
               "step {}{}",
               tty_ ? "\r" : "", name_, done, distance_,
               distance_ > 0 ? 100.0 * done / distance_ : 0.0, row.t, steps_, tty_ ? "" : "\n");
    std::fflush(stderr);
  }
  void finish() {
    if (enabled_ && shown_ && tty_) fmt::print(stderr, "\n");
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_, tty_;
  std::string name_;
  double distance_;
  Clock::time_point start_, last_;
  long steps_{0};
  bool shown_{false};
};

/// The command line, parsed.
struct Arguments {
  std::string scenario_file, out_dir;
  std::vector<std::string> overrides;
  bool quiet = false, plot = true;
};

/// Parses argv into `args`; returns -1 to go on, else the exit status (--help, --version, bad
/// usage).
int parse_arguments(int argc, char** argv, Arguments& args) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      fmt::print("{}", kUsage);
      return 0;
    } else if (a == "--version") {
      fmt::print("pathmpc-sim {}\n", pathmpc::kVersionString);
      return 0;
    } else if (a == "--describe-settings") {
      fmt::print("{}", pathmpc::tools::settings_reference_markdown());
      return 0;
    } else if (a == "--quiet" || a == "-q") {
      args.quiet = true;
    } else if (a == "--no-plot") {
      args.plot = false;
    } else if (a == "--out" || a == "--set") {
      if (i + 1 >= argc) return bad_usage(a + " needs a value");
      (a == "--out" ? args.out_dir : (args.overrides.emplace_back(), args.overrides.back())) =
          argv[++i];
      if (a == "--out" && args.out_dir.empty()) return bad_usage("--out needs a folder name");
    } else if (a.rfind("--out=", 0) == 0) {
      args.out_dir = a.substr(6);
    } else if (a.rfind("--set=", 0) == 0) {
      args.overrides.push_back(a.substr(6));
    } else if (!a.empty() && a[0] == '-') {
      return bad_usage("unknown option '" + a + "'");
    } else if (args.scenario_file.empty()) {
      args.scenario_file = a;
    } else {
      return bad_usage("more than one scenario file ('" + args.scenario_file + "', '" + a + "')");
    }
  }
  if (args.scenario_file.empty()) return bad_usage("no scenario file given");
  return -1;
}

/// Runs the closed loop with a progress line. Returns -1 on success, else the exit status.
int run(const pathmpc::tools::Scenario& sc, const Arguments& args,
        pathmpc::tools::RunResult& result) {
  using namespace pathmpc::tools;
  try {
    const double s0 = sc.start.from_pose ? 0.0 : sc.start.s_m;
    Progress progress(!args.quiet, sc.name, sc.run_distance(s0));
    double s_start = 0;
    bool first = true;
    result = run_scenario(sc, [&](const pathmpc::sim::SimulationRow<double>& row) {
      if (first) s_start = row.s;
      first = false;
      progress.update(row, s_start);
    });
    progress.finish();
  } catch (const std::invalid_argument& e) {  // a setting the library rejects
    fmt::print(stderr, "pathmpc-sim: {}: {}\n", args.scenario_file, e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "pathmpc-sim: {}: the run failed: {}\n", args.scenario_file, e.what());
    return 1;
  }
  return -1;
}

/// Writes the figure (when asked and gnuplot is there); returns its file name or "".
std::string plot(const pathmpc::tools::Scenario& sc, const pathmpc::tools::RunResult& run,
                 const std::string& out_dir) {
  namespace fs = std::filesystem;
  using namespace pathmpc::tools;
  const std::string script =
      write_trajectory_plot(out_dir, "trajectory", sc, {{sc.name, &run}},
                            fmt::format("{}: {}", sc.name, run.metrics.termination));
  const std::string shown = (fs::path(out_dir) / script).string();
  std::string error;
  if (!gnuplot_available()) {
    fmt::print(stderr,
               "pathmpc-sim: gnuplot is not installed: wrote {} and its data but no image "
               "(install gnuplot and run `gnuplot {}` in {})\n",
               shown, script, out_dir);
  } else if (!run_gnuplot(out_dir, script, "trajectory.png", error)) {
    fmt::print(stderr, "pathmpc-sim: {}\n", error);
  } else {
    return "trajectory.png";
  }
  return "";
}

/// A warning on stderr for each renamed key the scenario used (once per key; also with --quiet).
void print_warnings(const pathmpc::tools::Scenario& sc, const std::string& file) {
  for (const pathmpc::tools::ScenarioWarning& w : sc.warnings)
    fmt::print(stderr, "pathmpc-sim: {}: warning: {}\n", file, w.message);
}

/// A note on stderr for each setting the tool derived that departs from the library's default
/// (docs/scenario-format.md "Settings the tool derives"; summary.json lists them all).
void print_derived_settings(const pathmpc::tools::Scenario& sc) {
  for (const pathmpc::tools::DerivedSetting& d : sc.derived) {
    if (d.value == d.library_default) continue;
    fmt::print(
        stderr,
        "pathmpc-sim: {}: note: derived controller setting {} = {} ({}; library default {})\n",
        sc.name, d.name, d.value, d.rule, d.library_default);
  }
}

int main_checked(int argc, char** argv) {
  namespace fs = std::filesystem;
  using namespace pathmpc::tools;
  Arguments args;
  if (const int rc = parse_arguments(argc, argv, args); rc >= 0) return rc;
  Scenario sc;
  try {
    sc = load_scenario(args.scenario_file, args.overrides);
  } catch (const ScenarioError& e) {
    fmt::print(stderr, "pathmpc-sim: {}: {}\n", args.scenario_file, e.what());
    return 2;
  }
  print_warnings(sc, args.scenario_file);
  if (!args.quiet) print_derived_settings(sc);
  // The name is the scenario's text; as a folder it must stay inside pathmpc-sim-out/.
  const std::string out_dir = args.out_dir.empty()
                                  ? (fs::path("pathmpc-sim-out") / safe_file_name(sc.name)).string()
                                  : args.out_dir;
  RunResult result;
  if (const int rc = run(sc, args, result); rc >= 0) return rc;
  std::string error;
  if (!write_log(out_dir, result, error)) {
    fmt::print(stderr, "pathmpc-sim: {}\n", error);
    return 1;
  }
  const std::string image = args.plot ? plot(sc, result, out_dir) : std::string();
  const std::string summary = summary_json(sc, result, image);
  if (!write_text((fs::path(out_dir) / "summary.json").string(), summary + "\n", error)) {
    fmt::print(stderr, "pathmpc-sim: {}\n", error);
    return 1;
  }
  fmt::print("{}\n", summary);
  std::fflush(stdout);  // before the note on stderr, so that the two do not interleave
  if (!args.quiet) {
    fmt::print(stderr,
               "pathmpc-sim: {}: {} after {} steps ({:.2f} s); wrote {}/log.csv, "
               "summary.json{}\n",
               sc.name, result.metrics.termination, result.metrics.steps, result.wall_time_s,
               out_dir, image.empty() ? "" : ", " + image);
  }
  return exit_code(result);
}

}  // namespace

int main(int argc, char** argv) {
  // Every expected failure has its own message and status above; this is the last guard, so
  // that nothing ends in std::terminate (an abort).
  try {
    return main_checked(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "pathmpc-sim: internal error: {}\n", e.what());
  } catch (...) {
    fmt::print(stderr, "pathmpc-sim: internal error: unknown exception\n");
  }
  return 1;
}
