// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// pathmpc-montecarlo: runs N seeded random closed-loop scenes per plant-mismatch class and
// reports how often the vehicle collided, left the road, did not finish or produced NaN.
//
//   pathmpc-montecarlo [--scenes N] [--seed BASE] [--classes LIST] [--jobs J] [--out DIR]
//                      [--fail-on LIST] [--write-scenario SEED] [generator options]
//
// Writes DIR/scenes.csv and DIR/summary.json; exits with 0 when it ran, 1 when a property
// named by --fail-on showed in some scene (or a file could not be written), 2 for bad
// arguments. See docs/montecarlo.md.
#include "montecarlo.hpp"

#include <pathmpc/version.hpp>

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace mc = pathmpc::tools::montecarlo;

constexpr const char* kUsage =
    "usage: pathmpc-montecarlo [options]\n"
    "\n"
    "Generates seeded random closed-loop scenes (random smooth path, road, 0-6 obstacles that\n"
    "always leave a free gap, random start and speed) for each plant-mismatch class, runs them\n"
    "(MPC controller + simulated vehicle) and writes DIR/scenes.csv and DIR/summary.json.\n"
    "Scene i of a class uses seed BASE + i; results do not depend on --jobs.\n"
    "\n"
    "Run:\n"
    "  --scenes N              scenes per class, 1..20000 (default 100)\n"
    "  --seed BASE             seed of the first scene, 0..2^64-1 (default 1)\n"
    "  --classes LIST          comma-separated: ideal,wheelbase,lag,delay,noise,\n"
    "                          lag_unmodelled,surprise,dynamic,dynamic_kinematic,accel_lag,\n"
    "                          accel_lag_unmodelled,bias,delay_declared,delay_undeclared\n"
    "                          (default all)\n"
    "  --jobs J                worker threads, 1..256 (default 2; fewer if the system cannot\n"
    "                          start them)\n"
    "  --out DIR               output folder (default pathmpc-montecarlo-out)\n"
    "  --fail-on LIST          exit 1 when any scene shows one of: body_collision,\n"
    "                          reference_collision, road_departure, reference_road_departure,\n"
    "                          incomplete, nan, unusable_status, error, surprise_failure\n"
    "  --write-scenario SEED   write scene SEED of each class as DIR/mc-CLASS-SEED.json (for\n"
    "                          pathmpc-sim) instead of running; same generator options\n"
    "  --no-timing             leave the timing column/keys empty (byte-comparable outputs)\n"
    "  --quiet                 no progress on stderr\n"
    "  --help, --version\n"
    "\n"
    "Generator (MIN,MAX ranges are drawn uniformly):\n"
    "  --speed MIN,MAX             [m/s] (default 0.3,0.8)\n"
    "  --road-half-width MIN,MAX   [m] left and right each (default 0.5,0.8)\n"
    "  --obstacles MIN,MAX         number of obstacles (default 0,6)\n"
    "  --obstacle-size MIN,MAX     [m] length and width each (default 0.08,0.30)\n"
    "  --obstacle-offset M         [m] |offset of its centre from the path| <= M (default 0.25)\n"
    "  --obstacle-spacing MIN,MAX  [m] free distance between obstacles, raised to the\n"
    "                              spacing rule's minimum (default 1.0,3.5)\n"
    "  --gap-extra M               [m] free gap >= width + 2 margin + M (default 0.10)\n"
    "  --manoeuvre-radius R        [m] S-curve radius of the spacing rule (default 1.5)\n"
    "  --min-turn-radius R         [m] of the path (default 2.0)\n"
    "  --waypoint-spacing D        [m] (default 1.0)\n"
    "  --start-offset M            [m] |start e_y| <= M (default 0.25)\n"
    "  --start-heading DEG         [deg] |start e_psi| <= DEG (default 15)\n"
    "  --wheelbase-error PCT       [%] wheelbase class: plant error in +-PCT (default 10)\n"
    "  --lag MIN,MAX               [s] lag classes: steering time constant (default 0.03,0.10)\n"
    "  --accel-lag MIN,MAX         [s] accel_lag classes: acceleration time constant\n"
    "                              (default 0.1,0.5)\n"
    "  --max-delay N               [steps] lag and delay classes: 0..N (default 2)\n"
    "  --noise-e-y MIN,MAX         [m] noise class: lateral std-dev (default 0,0.01)\n"
    "  --noise-yaw MIN,MAX         [deg] noise class: yaw std-dev (default 0,1)\n"
    "  --horizon N                 controller horizon Np (default 35)\n"
    "  --safety-margin M           [m] controller safety margin (default 0.02)\n"
    "  --surprise-speed MIN,MAX    [m/s] surprise class: cruise speed (default 0.5,3)\n"
    "  --surprise-distance MIN,MAX surprise class: distance ahead when the obstacles appear,\n"
    "                              in braking distances at max_decel (default 0.2,3)\n"
    "  --vehicle small|full        dynamic classes: the 1:10 car at 2-5 m/s or the BMW 320i\n"
    "                              at 8-25 m/s, the scenes scaled to it (default small)\n"
    "  --tyre linear|magic_formula dynamic classes: the plant's tyres (default linear)\n"
    "  --steer-offset MIN,MAX      [deg] bias class: |the plant's steering offset|, either\n"
    "                              sign (default 0.5,3)\n"
    "  --estimator off|on          every class: the controller's disturbance estimator\n"
    "                              (controller.disturbance.enabled; default off)\n"
    "\n"
    "Exit status: 0 ran, 1 a --fail-on property showed (or a file could not be written),\n"
    "2 bad arguments. Details: docs/montecarlo.md.\n";

/// A bad argument: the option and what is wrong with it.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

[[noreturn]] void bad(const std::string& option, const std::string& message) {
  throw UsageError(option + ": " + message);
}

double parse_number(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !std::isfinite(v))
    bad(option, fmt::format("expected a number, got '{}'", text));
  return v;
}

/// A decimal integer of the int range: an optional '-' and digits only (no spaces, no '+'),
/// without overflow.
long long parse_integer(const std::string& option, const std::string& text) {
  const std::size_t first = !text.empty() && text[0] == '-' ? 1 : 0;
  bool digits = text.size() > first;
  for (std::size_t i = first; i < text.size(); ++i)
    digits = digits && text[i] >= '0' && text[i] <= '9';
  if (!digits) bad(option, fmt::format("expected an integer, got '{}'", text));
  errno = 0;
  const long long v = std::strtoll(text.c_str(), nullptr, 10);
  if (errno == ERANGE || v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    bad(option, fmt::format("must be in [{}, {}], got '{}'", std::numeric_limits<int>::min(),
                            std::numeric_limits<int>::max(), text));
  return v;
}

/// A seed: a decimal integer in [0, 2^64 - 1], digits only (no sign, no spaces), without overflow.
std::uint64_t parse_seed(const std::string& option, const std::string& text) {
  constexpr std::uint64_t max = std::numeric_limits<std::uint64_t>::max();
  if (text.empty() || text.size() > 20 ||
      !std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    bad(option, fmt::format("expected a seed in [0, {}] (digits only), got '{}'", max, text));
  std::uint64_t v = 0;
  for (const char c : text) {
    const auto d = static_cast<std::uint64_t>(c - '0');
    if (v > (max - d) / 10)
      bad(option, fmt::format("expected a seed in [0, {}], got '{}' (too large)", max, text));
    v = v * 10 + d;
  }
  return v;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t comma; (comma = text.find(',', start)) != std::string::npos; start = comma + 1)
    parts.push_back(text.substr(start, comma - start));
  parts.push_back(text.substr(start));
  return parts;
}

mc::Range parse_range(const std::string& option, const std::string& text) {
  const std::vector<std::string> p = split(text);
  if (p.size() != 2) bad(option, fmt::format("expected MIN,MAX, got '{}'", text));
  return {parse_number(option, p[0]), parse_number(option, p[1])};
}

/// Everything the command line sets.
struct Options {
  mc::BatchSettings batch;
  std::string out_dir{"pathmpc-montecarlo-out"};
  std::vector<mc::Property> fail_on;
  std::optional<std::uint64_t> write_scenario;
  bool timings{true};
  bool quiet{false};
};

using Handler = std::function<void(Options&, const std::string& option, const std::string& value)>;

using S = const std::string&;

int positive_int(S option, S value, long long max) {
  const long long n = parse_integer(option, value);
  if (n < 1 || n > max) bad(option, fmt::format("must be in [1, {}], got {}", max, n));
  return static_cast<int>(n);
}

/// The options of the run that take a value, each with what it sets.
std::map<std::string, Handler> run_options() {
  using O = Options;
  return {
      {"--scenes",
       [](O& x, S o, S v) {
         x.batch.scenes_per_class = positive_int(o, v, mc::BatchSettings::kMaxScenesPerClass);
       }},
      {"--seed", [](O& x, S o, S v) { x.batch.base_seed = parse_seed(o, v); }},
      {"--classes",
       [](O& x, S o, S v) {
         x.batch.classes.clear();
         for (const std::string& name : split(v)) {
           const auto c = mc::parse_class(name);
           if (!c)
             bad(o, fmt::format("unknown class '{}' (expected ideal, wheelbase, lag, delay, "
                                "noise, lag_unmodelled, surprise, dynamic, dynamic_kinematic, "
                                "accel_lag, accel_lag_unmodelled, bias, delay_declared, "
                                "delay_undeclared)",
                                name));
           x.batch.classes.push_back(*c);
         }
       }},
      {"--jobs",
       [](O& x, S o, S v) { x.batch.jobs = positive_int(o, v, mc::BatchSettings::kMaxJobs); }},
      {"--out",
       [](O& x, S o, S v) {
         if (v.empty()) bad(o, "needs a folder name");
         x.out_dir = v;
       }},
      {"--fail-on",
       [](O& x, S o, S v) {
         for (const std::string& name : split(v)) {
           const auto p = mc::parse_property(name);
           if (!p) bad(o, fmt::format("unknown property '{}' (see --help)", name));
           x.fail_on.push_back(*p);
         }
       }},
      {"--write-scenario", [](O& x, S o, S v) { x.write_scenario = parse_seed(o, v); }},
  };
}

/// The generator's options (GeneratorSettings), each with what it sets.
std::map<std::string, Handler> generator_options() {
  using O = Options;
  return {
      {"--speed", [](O& x, S o, S v) { x.batch.generator.speed_m_s = parse_range(o, v); }},
      {"--road-half-width",
       [](O& x, S o, S v) { x.batch.generator.road_half_width_m = parse_range(o, v); }},
      {"--obstacles",
       [](O& x, S o, S v) {
         const std::vector<std::string> p = split(v);
         if (p.size() != 2) bad(o, fmt::format("expected MIN,MAX, got '{}'", v));
         x.batch.generator.min_obstacles = static_cast<int>(parse_integer(o, p[0]));
         x.batch.generator.max_obstacles = static_cast<int>(parse_integer(o, p[1]));
       }},
      {"--obstacle-size",
       [](O& x, S o, S v) { x.batch.generator.obstacle_size_m = parse_range(o, v); }},
      {"--obstacle-offset",
       [](O& x, S o, S v) { x.batch.generator.obstacle_offset_m = parse_number(o, v); }},
      {"--obstacle-spacing",
       [](O& x, S o, S v) { x.batch.generator.obstacle_spacing_m = parse_range(o, v); }},
      {"--gap-extra", [](O& x, S o, S v) { x.batch.generator.gap_extra_m = parse_number(o, v); }},
      {"--manoeuvre-radius",
       [](O& x, S o, S v) { x.batch.generator.manoeuvre_radius_m = parse_number(o, v); }},
      {"--min-turn-radius",
       [](O& x, S o, S v) { x.batch.generator.min_turn_radius_m = parse_number(o, v); }},
      {"--waypoint-spacing",
       [](O& x, S o, S v) { x.batch.generator.waypoint_spacing_m = parse_number(o, v); }},
      {"--start-offset",
       [](O& x, S o, S v) { x.batch.generator.start_offset_m = parse_number(o, v); }},
      {"--start-heading",
       [](O& x, S o, S v) { x.batch.generator.start_heading_deg = parse_number(o, v); }},
      {"--wheelbase-error",
       [](O& x, S o, S v) { x.batch.generator.wheelbase_error_pct = parse_number(o, v); }},
      {"--lag", [](O& x, S o, S v) { x.batch.generator.lag_s = parse_range(o, v); }},
      {"--accel-lag", [](O& x, S o, S v) { x.batch.generator.accel_lag_s = parse_range(o, v); }},
      {"--max-delay",
       [](O& x, S o, S v) {
         x.batch.generator.max_delay_steps = static_cast<int>(parse_integer(o, v));
       }},
      {"--noise-e-y", [](O& x, S o, S v) { x.batch.generator.noise_e_y_m = parse_range(o, v); }},
      {"--noise-yaw", [](O& x, S o, S v) { x.batch.generator.noise_yaw_deg = parse_range(o, v); }},
      {"--horizon",
       [](O& x, S o, S v) {
         x.batch.generator.horizon = positive_int(o, v, pathmpc::limits::max_horizon);
       }},
      {"--safety-margin",
       [](O& x, S o, S v) { x.batch.generator.safety_margin_m = parse_number(o, v); }},
      {"--surprise-speed",
       [](O& x, S o, S v) { x.batch.generator.surprise_speed_m_s = parse_range(o, v); }},
      {"--surprise-distance",
       [](O& x, S o, S v) { x.batch.generator.surprise_distance_factor = parse_range(o, v); }},
      {"--vehicle",
       [](O& x, S o, S v) {
         const auto size = mc::parse_vehicle_size(v);
         if (!size) bad(o, fmt::format("expected small or full, got '{}'", v));
         x.batch.generator.vehicle = *size;
       }},
      {"--tyre",
       [](O& x, S o, S v) {
         if (v == "linear")
           x.batch.generator.tyre = pathmpc::sim::TyreModel::linear;
         else if (v == "magic_formula")
           x.batch.generator.tyre = pathmpc::sim::TyreModel::magic_formula;
         else
           bad(o, fmt::format("expected linear or magic_formula, got '{}'", v));
       }},
      {"--steer-offset",
       [](O& x, S o, S v) { x.batch.generator.steer_offset_deg = parse_range(o, v); }},
      {"--estimator",
       [](O& x, S o, S v) {
         if (v == "off")
           x.batch.generator.estimator = false;
         else if (v == "on")
           x.batch.generator.estimator = true;
         else
           bad(o, fmt::format("expected off or on, got '{}'", v));
       }},
  };
}

/// Every option that takes a value.
const std::map<std::string, Handler>& value_options() {
  static const std::map<std::string, Handler> table = [] {
    std::map<std::string, Handler> t = run_options();
    t.merge(generator_options());
    return t;
  }();
  return table;
}

/// Parses the arguments. Returns nothing after --help / --version (printed).
/// @throws UsageError naming the option.
std::optional<Options> parse_arguments(int argc, char** argv) {
  Options opt;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i], value;
    if (a == "--help" || a == "-h") {
      fmt::print("{}", kUsage);
      return std::nullopt;
    }
    if (a == "--version") {
      fmt::print("pathmpc-montecarlo {}\n", pathmpc::kVersionString);
      return std::nullopt;
    }
    if (a == "--quiet" || a == "-q") {
      opt.quiet = true;
      continue;
    }
    if (a == "--no-timing") {
      opt.timings = false;
      continue;
    }
    const std::size_t eq = a.find('=');
    const bool inline_value = a.rfind("--", 0) == 0 && eq != std::string::npos;
    if (inline_value) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
    }
    const auto it = value_options().find(a);
    if (it == value_options().end()) {
      if (!a.empty() && a[0] == '-') bad(a, "unknown option");
      bad(a, "unexpected argument (this command takes options only)");
    }
    if (!inline_value) {
      if (i + 1 >= argc) bad(a, "needs a value");
      value = argv[++i];
    }
    it->second(opt, a, value);
  }
  try {
    opt.batch.validate();  // the generator's settings, the counts and the seeds
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());  // its message starts with the option's name
  }
  return opt;
}

bool write_file(const std::string& file, const std::string& text) {
  std::string error;
  if (pathmpc::tools::write_text(file, text, error)) return true;
  fmt::print(stderr, "pathmpc-montecarlo: {}\n", error);
  return false;
}

bool make_folder(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!ec) return true;
  fmt::print(stderr, "pathmpc-montecarlo: cannot create the output folder '{}': {}\n", dir,
             ec.message());
  return false;
}

/// --write-scenario: the scene of each selected class as a scenario file.
int write_scenarios(const Options& opt) {
  if (!make_folder(opt.out_dir)) return 1;
  for (mc::MismatchClass c : opt.batch.classes) {
    const mc::Scene scene = mc::generate_scene(opt.batch.generator, c, *opt.write_scenario);
    const std::string file = (std::filesystem::path(opt.out_dir) /
                              fmt::format("mc-{}-{}.json", mc::to_string(c), scene.seed))
                                 .string();
    if (!write_file(file, scene.scenario_json)) return 1;
    fmt::print("{}\n", file);
  }
  return 0;
}

/// One line per class on stdout: the rates of the summary, in percent.
void print_table(const std::vector<mc::SceneOutcome>& outcomes) {
  fmt::print("{:<17} {:>7} {:>9} {:>9} {:>9} {:>9} {:>9} {:>6}\n", "class", "scenes", "body_col%",
             "ref_col%", "road_dep%", "ref_road%", "incompl%", "nan");
  for (mc::MismatchClass c : mc::all_classes()) {
    int n = 0, body = 0, ref = 0, road = 0, ref_road = 0, incomplete = 0, nan = 0;
    for (const mc::SceneOutcome& o : outcomes) {
      if (o.scene.mismatch != c) continue;
      ++n;
      body += mc::shows(o, mc::Property::body_collision);
      ref += mc::shows(o, mc::Property::reference_collision);
      road += mc::shows(o, mc::Property::body_road_departure);
      ref_road += mc::shows(o, mc::Property::reference_road_departure);
      incomplete += mc::shows(o, mc::Property::incomplete);
      nan += mc::shows(o, mc::Property::nan);
    }
    if (n == 0) continue;
    auto pct = [n](int k) { return 100.0 * k / n; };
    fmt::print("{:<17} {:>7} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>9.2f} {:>6}\n",
               mc::to_string(c), n, pct(body), pct(ref), pct(road), pct(ref_road), pct(incomplete),
               nan);
  }
}

/// --fail-on: names each property that showed with its first seeds; true when any did.
bool report_failures(const Options& opt, const std::vector<mc::SceneOutcome>& outcomes) {
  bool failed = false;
  for (mc::Property p : opt.fail_on) {
    std::vector<std::string> seen;
    for (const mc::SceneOutcome& o : outcomes)
      if (mc::shows(o, p))
        seen.push_back(fmt::format("{}:{}", mc::to_string(o.scene.mismatch), o.scene.seed));
    if (seen.empty()) continue;
    failed = true;
    std::string first;
    for (std::size_t i = 0; i < std::min<std::size_t>(10, seen.size()); ++i)
      first += (i ? " " : "") + seen[i];
    fmt::print(stderr, "pathmpc-montecarlo: --fail-on {}: {} scene(s), e.g. {}\n", mc::to_string(p),
               seen.size(), first);
  }
  return failed;
}

std::string command_line(int argc, char** argv) {
  std::string line;
  for (int i = 0; i < argc; ++i) line += (i ? " " : "") + std::string(argv[i]);
  return line;
}

int run(const Options& opt, const std::string& line) {
  if (!make_folder(opt.out_dir)) return 1;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  const auto progress = [&](int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    if (opt.quiet || (done < total && now - last < std::chrono::seconds(5))) return;
    last = now;
    fmt::print(stderr, "pathmpc-montecarlo: {}/{} scenes, {:.1f} s\n", done, total,
               std::chrono::duration<double>(now - start).count());
  };
  std::vector<mc::SceneOutcome> outcomes = mc::run_batch(opt.batch, progress);
  if (!opt.timings)
    for (mc::SceneOutcome& o : outcomes) o.wall_time_s = o.solve_time_max_us = 0;
  namespace fs = std::filesystem;
  if (!write_file((fs::path(opt.out_dir) / "scenes.csv").string(),
                  mc::scenes_csv(outcomes, opt.timings)) ||
      !write_file((fs::path(opt.out_dir) / "summary.json").string(),
                  mc::summary_json(outcomes, line, opt.timings)))
    return 1;
  print_table(outcomes);
  std::fflush(stdout);
  return report_failures(opt, outcomes) ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::optional<Options> opt;
  try {
    opt = parse_arguments(argc, argv);
  } catch (const UsageError& e) {
    fmt::print(stderr, "pathmpc-montecarlo: {}\n{}", e.what(), kUsage);
    return 2;
  }
  if (!opt) return 0;
  try {
    return opt->write_scenario ? write_scenarios(*opt) : run(*opt, command_line(argc, argv));
  } catch (const std::exception& e) {
    fmt::print(stderr, "pathmpc-montecarlo: {}\n", e.what());
    return 1;
  }
}
