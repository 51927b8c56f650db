// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// bench_closed_loop: the thesis's three-obstacle scenario in closed loop, timed stage by stage.
//
// Scenario: straight path (-1, 0) -> (10, 0), road half-widths 1 m, v = 0.5 m/s, Ts = 0.05 s,
// start at x = 0 (s = 1 m), e_y = -0.4 m, heading 0; obstacles 0.14 m x 0.14 m at (2.0, 0.03),
// (4.0, -0.03), (6.0, 0.0); 320 steps (8 m). Every other setting is the ControllerSettings default
// (the thesis's weights, du_max = pi/60, Euler) except the horizon. The plant is sim::Plant with
// its defaults (ideal servo with the same rate limit, RK4 at Ts/10, no delay, no noise), so every
// repetition of the loop sees exactly the same poses and solves the same QPs.
//
// For every Np, linearisation (fixed, moving) and scalar (double, float) the whole loop is run
// once untimed (warm-up) and then --repeat times; the repetitions of all configurations are
// interleaved (rep 0 of every configuration, then rep 1, ...) so that a burst of load on the
// machine spreads over all of them instead of spoiling one. The times are the controller's own
// (StepResult::time_*_us, std::chrono::steady_clock).
//
//   bench_closed_loop [--np 20,35] [--repeat N] [--steps K] [--json FILE] [--plot FILE.png]
//                     [--linearisation fixed|moving] [--scalar double|float] [--csv FILE]
//                     [--steer-time-constant T1,T2,..] [--longitudinal off|on|both]
//                     [--model kinematic|dynamic|both]
//   (--steer-time-constant: the steering lag [s] of the plant and of the controller's model,
//    one configuration per value, side by side in one run; default 0)
//   (--csv: one row per configuration and step: QP iterations and each stage's median time)
//   bench_closed_loop --dump-qps DIR --np K [--linearisation fixed|moving]
//   bench_closed_loop --budget [--np 20,25,35] [--repeat N]      (the ctest budget check)

#include <pathmpc/controller.hpp>
#include <pathmpc/qp/qps.hpp>
#include <pathmpc/sim/metrics.hpp>
#include <pathmpc/sim/plant.hpp>
#include "../tests/controller_fixture.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <time.h>

#ifndef PATHMPC_BENCH_FLAGS
#define PATHMPC_BENCH_FLAGS "unknown"
#endif
#ifndef PATHMPC_BENCH_BUILD_TYPE
#define PATHMPC_BENCH_BUILD_TYPE "unknown"
#endif
#ifndef PATHMPC_BENCH_SOURCE_DIR
#define PATHMPC_BENCH_SOURCE_DIR "."
#endif

namespace {

using pathmpc::Index;
using pathmpc::Linearisation;

constexpr double kBudgetUs = 50000.0;  // 50 ms: one sample at 20 Hz
constexpr int kStages = 4;
const char* const kStageNames[kStages] = {"project_linearise", "condense", "solve", "step"};

// CPU time of the calling thread [us] (excludes time the thread was preempted).
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e6 + double(t.tv_nsec) * 1e-3;
}

// ---- the scenario ------------------------------------------------------------------------------

// The thesis's path and obstacles: one definition, shared with the controller tests.
using pathmpc_test::thesis_obstacles;
using pathmpc_test::thesis_path;

template <typename S>
pathmpc::ControllerSettings<S> thesis_settings(Index np, Linearisation lin) {
  pathmpc::ControllerSettings<S> s;  // defaults: the thesis scenario
  s.horizon = np;
  s.linearisation = lin;
  s.corridor.road_left = S(1);
  s.corridor.road_right = S(1);
  return s;
}

// ---- per-configuration record ------------------------------------------------------------------

struct Config {
  Index np;
  Linearisation lin;
  bool is_float;
  double tau{0};             // the steering lag [s] of the plant and of the controller's model
  bool longitudinal{false};  // the acceleration as a second input (cruise 0.5 m/s)
  // the prediction model; dynamic: blended in from 0.3 m/s, fully dynamic at the loop's speed
  pathmpc::ModelKind model{pathmpc::ModelKind::kinematic};
  std::string label() const {
    char t[32] = "";
    if (tau > 0) std::snprintf(t, sizeof(t), " tau=%g", tau);
    return "Np=" + std::to_string(np) + " " + pathmpc::to_string(lin) + " " +
           (is_float ? "float" : "double") + t + (longitudinal ? " long" : "") +
           (model == pathmpc::ModelKind::dynamic ? " dynamic" : "");
  }
};

struct Record {
  Config config;
  int steps = 0;
  int repeats = 0;
  std::array<std::vector<double>, kStages> us;  // [stage][rep * steps + k]
  std::vector<int> iterations;                  // [rep * steps + k]
  int unusable = 0;
  // Steps whose wall time reached the budget, and those whose thread CPU time did: a step over
  // 50 ms of wall time but far less CPU time was stalled by the machine (preempted), not slow.
  int over_budget_wall = 0;
  int over_budget_cpu = 0;
  std::string first_unusable;  // "rep r step k: status"
  std::string over_budget;     // "rep r step k: t us (it i), ..." (the first few)
};

// One closed loop: a controller and a plant that are reset before every run.
class LoopBase {
 public:
  virtual ~LoopBase() = default;
  virtual void run(Record& rec, bool keep) = 0;
};

template <typename S>
class Loop : public LoopBase {
 public:
  Loop(Index np, Linearisation lin, int steps, double tau, bool longitudinal,
       pathmpc::ModelKind model = pathmpc::ModelKind::kinematic)
      : path_(thesis_path<S>()),
        controller_(vehicle(tau), path_, settings(np, lin, longitudinal, model)),
        plant_(plant_settings(tau)),
        steps_(steps),
        longitudinal_(longitudinal) {
    controller_.set_obstacles(thesis_obstacles<S>());
  }

  // Calls on_step(k, result) after every step.
  template <typename F>
  void drive(F&& on_step) {
    plant_.reset(pathmpc::Pose2<S>{S(0), S(-0.4), S(0)}, S(0), speed_);
    controller_.reset(S(0));
    const S ts = controller_.settings().sample_time;
    for (int k = 0; k < steps_; ++k) {
      const S v = longitudinal_ ? plant_.measured_speed() : speed_;
      const double c0 = thread_cpu_us();
      const pathmpc::StepResult<S>& r = controller_.step(plant_.measured_pose(), v);
      const double cpu = thread_cpu_us() - c0;
      on_step(k, r, cpu);
      if (longitudinal_)
        plant_.drive(r.steering, r.acceleration, ts);
      else
        plant_.step(r.steering, speed_, ts);
    }
  }

  void run(Record& rec, bool keep) override {
    const int rep = rec.repeats;
    drive([&](int k, const pathmpc::StepResult<S>& r, double cpu_us) {
      if (!keep) return;
      rec.us[0].push_back(r.time_project_linearise_us);
      rec.us[1].push_back(r.time_condense_us);
      rec.us[2].push_back(r.time_solve_us);
      rec.us[3].push_back(r.time_total_us);
      rec.over_budget_cpu += cpu_us >= kBudgetUs ? 1 : 0;
      if (r.time_total_us >= kBudgetUs) {
        ++rec.over_budget_wall;
        if (rec.over_budget.size() < 400) {
          char buf[128];
          std::snprintf(buf, sizeof(buf), "%srep %d step %d: %.0f us wall, %.0f us CPU (%d it)",
                        rec.over_budget.empty() ? "" : "; ", rep, k, r.time_total_us, cpu_us,
                        r.qp_iterations);
          rec.over_budget += buf;
        }
      }
      rec.iterations.push_back(r.qp_iterations);
      if (!pathmpc::usable(r.status)) {
        if (rec.unusable == 0)
          rec.first_unusable = "rep " + std::to_string(rep) + " step " + std::to_string(k) + ": " +
                               pathmpc::to_string(r.status) + " (qp " +
                               pathmpc::to_string(r.qp_status) + ")";
        ++rec.unusable;
      }
    });
    if (keep) {
      rec.steps = steps_;
      ++rec.repeats;
    }
  }

  const pathmpc::MpcController<S>& controller() const { return controller_; }

 private:
  static pathmpc::VehicleParameters<S> vehicle(double tau) {
    pathmpc::VehicleParameters<S> v;
    v.steer_time_constant = S(tau);
    v.max_lat_accel = S(2);  // used with longitudinal control only
    return v;
  }
  static pathmpc::ControllerSettings<S> settings(Index np, Linearisation lin, bool longitudinal,
                                                 pathmpc::ModelKind model) {
    pathmpc::ControllerSettings<S> cs = thesis_settings<S>(np, lin);
    cs.longitudinal.enabled = longitudinal;
    cs.longitudinal.cruise_speed = S(0.5);
    cs.model = model;
    if (model == pathmpc::ModelKind::dynamic) {
      cs.dynamic_blend_speed = S(0.3);  // the tyres at 0.5 m/s: the model's full cost
      cs.discretisation = pathmpc::Discretisation::exact;
    }
    return cs;
  }
  static pathmpc::sim::PlantSettings<S> plant_settings(double tau) {
    pathmpc::sim::PlantSettings<S> p;
    p.vehicle = vehicle(tau);
    return p;
  }

  pathmpc::ReferencePath<S> path_;
  pathmpc::MpcController<S> controller_;
  pathmpc::sim::Plant<S> plant_{};
  S speed_{S(0.5)};
  int steps_;
  bool longitudinal_;
};

std::unique_ptr<LoopBase> make_loop(const Config& c, int steps) {
  if (c.is_float)
    return std::make_unique<Loop<float>>(c.np, c.lin, steps, c.tau, c.longitudinal, c.model);
  return std::make_unique<Loop<double>>(c.np, c.lin, steps, c.tau, c.longitudinal, c.model);
}

// ---- statistics --------------------------------------------------------------------------------

// Quantiles: pathmpc::sim::percentile_sorted, the one definition of median / p90 / p99 that
// summary.json uses too (linear interpolation between order statistics).
using pathmpc::sim::percentile_sorted;

double median_of(std::vector<double> x) {
  std::sort(x.begin(), x.end());
  return percentile_sorted(x, 0.5);
}

struct StageStats {
  double median = 0, p90 = 0, p99 = 0, max = 0, worst_step_median = 0;
  int worst_step = 0;                 // the step that gives worst_step_median
  double worst_step_median_warm = 0;  // the same over steps 1.. (step 0 starts cold)
  int over_budget = 0;
};

struct Stats {
  std::array<StageStats, kStages> stage;
  double iterations_median = 0;
  int iterations_max = 0;
};

Stats compute(const Record& rec) {
  Stats st;
  for (int s = 0; s < kStages; ++s) {
    std::vector<double> all = rec.us[static_cast<std::size_t>(s)];
    StageStats& o = st.stage[static_cast<std::size_t>(s)];
    for (double v : all) o.over_budget += v >= kBudgetUs ? 1 : 0;
    std::sort(all.begin(), all.end());
    o.median = percentile_sorted(all, 0.5);
    o.p90 = percentile_sorted(all, 0.9);
    o.p99 = percentile_sorted(all, 0.99);
    o.max = all.empty() ? 0.0 : all.back();
    // Robust worst case: the slowest step, each step taken at its median over the repetitions.
    std::vector<double> per(static_cast<std::size_t>(rec.repeats));
    for (int k = 0; k < rec.steps; ++k) {
      for (int r = 0; r < rec.repeats; ++r)
        per[static_cast<std::size_t>(r)] =
            rec.us[static_cast<std::size_t>(s)][static_cast<std::size_t>(r * rec.steps + k)];
      const double m = median_of(per);
      if (m > o.worst_step_median) {
        o.worst_step_median = m;
        o.worst_step = k;
      }
      if (k > 0) o.worst_step_median_warm = std::max(o.worst_step_median_warm, m);
    }
  }
  std::vector<double> it(rec.iterations.begin(), rec.iterations.end());
  st.iterations_median = median_of(it);
  for (int v : rec.iterations) st.iterations_max = std::max(st.iterations_max, v);
  return st;
}

// Least-squares slope of log(y) against log(x).
double loglog_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  if (n < 2) return std::nan("");
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += std::log(x[i]);
    my += std::log(y[i]);
  }
  mx /= double(n);
  my /= double(n);
  double sxy = 0, sxx = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = std::log(x[i]) - mx;
    sxy += dx * (std::log(y[i]) - my);
    sxx += dx * dx;
  }
  return sxx > 0 ? sxy / sxx : std::nan("");
}

// ---- machine description -----------------------------------------------------------------------

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        std::string v = line.substr(colon + 1);
        v.erase(0, v.find_first_not_of(" \t"));
        return v;
      }
    }
  }
  return "unknown";
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

std::string compiler() {
#if defined(__clang__)
  return std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("gcc ") + __VERSION__;
#else
  return "unknown";
#endif
}

std::string flags() {
  std::string f = PATHMPC_BENCH_FLAGS;
#ifdef NDEBUG
  f += " (NDEBUG)";
#else
  f += " (assertions on)";
#endif
  return f;
}

const char* const kBuilt = __DATE__ " " __TIME__;  // when this file was compiled

// The source tree's commit (git describe --always --dirty), or "unknown".
std::string source_commit() {
  std::FILE* p =
      popen("git -C '" PATHMPC_BENCH_SOURCE_DIR "' describe --always --dirty 2>/dev/null", "r");
  if (p == nullptr) return "unknown";
  char buf[128] = {0};
  std::string v = std::fgets(buf, sizeof(buf), p) != nullptr ? buf : "";
  pclose(p);
  while (!v.empty() && (v.back() == '\n' || v.back() == ' ')) v.pop_back();
  return v.empty() ? "unknown" : v;
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '"' || ch == '\\') {
      o += '\\';
      o += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      o += ' ';
    } else {
      o += ch;
    }
  }
  return o;
}

// ---- command line ------------------------------------------------------------------------------

struct Options {
  std::vector<Index> nps{10, 20, 25, 35, 50, 100, 200};
  bool nps_given = false;
  int repeat = 30;
  int steps = 320;
  std::string json, plot, dump_dir, csv;
  std::vector<Linearisation> lins{Linearisation::fixed, Linearisation::moving};
  std::vector<bool> floats{false, true};  // scalar: double, float
  std::vector<double> taus{0.0};          // steering lags [s], each a configuration
  std::vector<bool> longitudinal{false};  // without and/or with the acceleration input
  std::vector<pathmpc::ModelKind> models{pathmpc::ModelKind::kinematic};  // prediction models
  bool budget = false;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "bench_closed_loop: %s\n"
               "usage: bench_closed_loop [--np 20,35] [--repeat N] [--steps K] [--json FILE]\n"
               "                         [--plot FILE.png] [--linearisation fixed|moving]\n"
               "                         [--scalar double|float] [--csv FILE]\n"
               "                         [--steer-time-constant T1,T2,..] "
               "[--longitudinal off|on|both] [--model kinematic|dynamic|both]\n"
               "       bench_closed_loop --dump-qps DIR --np K [--linearisation fixed|moving]\n"
               "       bench_closed_loop --budget [--np 20,25,35] [--repeat N]\n",
               why);
  std::exit(2);
}

long parse_int(const char* s, long lo, const char* what) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (end == s || *end != '\0' || v < lo) usage((std::string("bad ") + what + ": " + s).c_str());
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* {
      if (i + 1 >= argc) usage((a + " needs a value").c_str());
      return argv[++i];
    };
    if (a == "--np") {
      o.nps.clear();
      o.nps_given = true;
      std::string list = value();
      std::size_t pos = 0;
      while (pos <= list.size()) {
        const std::size_t comma = std::min(list.find(',', pos), list.size());
        o.nps.push_back(parse_int(list.substr(pos, comma - pos).c_str(), 1, "--np"));
        pos = comma + 1;
      }
    } else if (a == "--repeat") {
      o.repeat = static_cast<int>(parse_int(value(), 1, "--repeat"));
    } else if (a == "--steps") {
      o.steps = static_cast<int>(parse_int(value(), 1, "--steps"));
    } else if (a == "--json") {
      o.json = value();
    } else if (a == "--csv") {
      o.csv = value();
    } else if (a == "--plot") {
      o.plot = value();
    } else if (a == "--dump-qps") {
      o.dump_dir = value();
    } else if (a == "--linearisation" || a == "--linearization") {
      const std::string v = value();
      if (v == "fixed")
        o.lins = {Linearisation::fixed};
      else if (v == "moving")
        o.lins = {Linearisation::moving};
      else
        usage(("bad --linearisation: " + v).c_str());
    } else if (a == "--scalar") {
      const std::string v = value();
      if (v == "double")
        o.floats = {false};
      else if (v == "float")
        o.floats = {true};
      else
        usage(("bad --scalar: " + v).c_str());
    } else if (a == "--steer-time-constant") {
      o.taus.clear();
      const std::string list = value();
      for (std::size_t pos = 0; pos <= list.size();) {
        const std::size_t comma = std::min(list.find(',', pos), list.size());
        const std::string item = list.substr(pos, comma - pos);
        char* end = nullptr;
        const double t = std::strtod(item.c_str(), &end);
        if (item.empty() || *end != '\0' || !(t >= 0 && t < 10))
          usage(("bad --steer-time-constant: " + list).c_str());
        o.taus.push_back(t);
        pos = comma + 1;
      }
    } else if (a == "--longitudinal") {
      const std::string v = value();
      if (v == "off")
        o.longitudinal = {false};
      else if (v == "on")
        o.longitudinal = {true};
      else if (v == "both")
        o.longitudinal = {false, true};
      else
        usage(("bad --longitudinal: " + v).c_str());
    } else if (a == "--model") {
      const std::string v = value();
      if (v == "kinematic")
        o.models = {pathmpc::ModelKind::kinematic};
      else if (v == "dynamic")
        o.models = {pathmpc::ModelKind::dynamic};
      else if (v == "both")
        o.models = {pathmpc::ModelKind::kinematic, pathmpc::ModelKind::dynamic};
      else
        usage(("bad --model: " + v).c_str());
    } else if (a == "--budget") {
      o.budget = true;
    } else if (a == "-h" || a == "--help") {
      usage("help");
    } else {
      usage(("unknown argument " + a).c_str());
    }
  }
  return o;
}

// ---- modes -------------------------------------------------------------------------------------

int dump_qps(const Options& o) {
  if (!o.nps_given || o.nps.size() != 1) usage("--dump-qps needs exactly one --np K");
  const Index np = o.nps.front();
  const Linearisation lin = o.lins.size() == 1 ? o.lins.front() : Linearisation::fixed;
  std::filesystem::create_directories(o.dump_dir);
  Loop<double> loop(np, lin, o.steps, o.taus.front(), o.longitudinal.front());
  int written = 0, unusable = 0;
  loop.drive([&](int k, const pathmpc::StepResult<double>& r, double) {
    if (!pathmpc::usable(r.status)) ++unusable;
    char name[32];
    std::snprintf(name, sizeof(name), "step_%04d.qps", k);
    const std::string file = (std::filesystem::path(o.dump_dir) / name).string();
    std::ofstream out(file);
    if (!out) throw std::runtime_error("cannot write " + file);
    char title[64];
    std::snprintf(title, sizeof(title), "PATHMPC_NP%ld_%s_%04d", static_cast<long>(np),
                  pathmpc::to_string(lin), k);
    const pathmpc::QpProblem<double>& qp = loop.controller().last_qp();
    pathmpc::write_qps(out, qp, title);
    out.close();
    if (!out) throw std::runtime_error("error writing " + file);
    // The file must give back exactly the QP that was solved.
    const pathmpc::QpProblem<double> back = pathmpc::read_qps_file(file).problem;
    if (!(back.H == qp.H && back.g == qp.g && back.A == qp.A && back.lbA == qp.lbA &&
          back.ubA == qp.ubA && back.lb == qp.lb && back.ub == qp.ub &&
          back.objective_constant == qp.objective_constant))
      throw std::runtime_error(file + " does not read back to the same QP");
    ++written;
  });
  const pathmpc::QpProblem<double>& qp = loop.controller().last_qp();
  std::printf("wrote %d QPs (Np = %ld, %s linearisation, n = %ld, m = %ld) to %s; %d unusable\n",
              written, static_cast<long>(np), pathmpc::to_string(lin),
              static_cast<long>(qp.num_variables()), static_cast<long>(qp.num_constraints()),
              o.dump_dir.c_str(), unusable);
  return unusable == 0 ? 0 : 1;
}

std::vector<Config> configs_for(const std::vector<Index>& nps, const Options& o) {
  std::vector<Config> cs;
  for (Index np : nps)
    for (bool f : o.floats)
      for (Linearisation lin : o.lins)
        for (double tau : o.taus)
          for (bool lon : o.longitudinal)
            for (pathmpc::ModelKind m : o.models) cs.push_back(Config{np, lin, f, tau, lon, m});
  return cs;
}

std::vector<Record> measure(const std::vector<Config>& cs, int repeat, int steps, bool verbose) {
  std::vector<std::unique_ptr<LoopBase>> loops;
  std::vector<Record> recs(cs.size());
  for (std::size_t i = 0; i < cs.size(); ++i) {
    loops.push_back(make_loop(cs[i], steps));
    recs[i].config = cs[i];
    for (auto& v : recs[i].us) v.reserve(static_cast<std::size_t>(repeat * steps));
    recs[i].iterations.reserve(static_cast<std::size_t>(repeat * steps));
    loops[i]->run(recs[i], false);  // warm-up, not recorded
  }
  for (int r = 0; r < repeat; ++r) {
    for (std::size_t i = 0; i < cs.size(); ++i) loops[i]->run(recs[i], true);
    if (verbose && (r + 1) % 10 == 0) std::fprintf(stderr, "  repetition %d/%d\n", r + 1, repeat);
  }
  return recs;
}

int budget_check(const Options& o) {
  const std::vector<Index> nps = o.nps_given ? o.nps : std::vector<Index>{20, 25, 35};
  const int repeat = o.repeat == Options{}.repeat ? 2 : o.repeat;
  const std::vector<Config> cs = configs_for(nps, o);
  const std::vector<Record> recs = measure(cs, repeat, o.steps, false);
  int failures = 0;
  for (const Record& rec : recs) {
    const Stats st = compute(rec);
    const StageStats& step = st.stage[3];
    // A step fails when its computation (thread CPU time) reached 50 ms. Wall-clock overruns with
    // less CPU time are the machine stalling the process; they are reported, not failed.
    const bool ok = rec.over_budget_cpu == 0 && rec.unusable == 0;
    std::printf(
        "%-4s %-22s steps %4d x %d  step max %9.1f us  median %7.1f us  qp it max %3d  "
        "over budget: %d CPU, %d wall  unusable %d\n",
        ok ? "ok" : "FAIL", rec.config.label().c_str(), rec.steps, rec.repeats, step.max,
        step.median, st.iterations_max, rec.over_budget_cpu, rec.over_budget_wall, rec.unusable);
    if (rec.unusable > 0) std::printf("     first unusable: %s\n", rec.first_unusable.c_str());
    if (!rec.over_budget.empty()) std::printf("     over 50 ms: %s\n", rec.over_budget.c_str());
    failures += ok ? 0 : 1;
  }
  std::printf("%s: %d of %zu configurations failed the 50 ms budget / usable-status check\n",
              failures == 0 ? "PASS" : "FAIL", failures, recs.size());
  return failures == 0 ? 0 : 1;
}

void write_json(const std::string& file, const Options& o, const std::vector<Record>& recs,
                const std::vector<Stats>& stats, const std::string& load_before,
                const std::string& load_after) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + file);
  std::fprintf(f, "{\n  \"machine\": {\n");
  std::fprintf(f, "    \"cpu\": \"%s\",\n", json_escape(cpu_model()).c_str());
  std::fprintf(f, "    \"compiler\": \"%s\",\n", json_escape(compiler()).c_str());
  std::fprintf(f, "    \"flags\": \"%s\",\n", json_escape(flags()).c_str());
  std::fprintf(f, "    \"build_type\": \"%s\",\n", PATHMPC_BENCH_BUILD_TYPE);
  std::fprintf(f, "    \"commit_at_run\": \"%s\",\n", json_escape(source_commit()).c_str());
  std::fprintf(f, "    \"built\": \"%s\",\n", kBuilt);
  std::fprintf(f, "    \"eigen\": \"%d.%d.%d\",\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
               EIGEN_MINOR_VERSION);
  std::fprintf(f, "    \"eigen_simd\": \"%s\",\n", Eigen::SimdInstructionSetsInUse());
  std::fprintf(f, "    \"load_average_before\": \"%s\",\n", load_before.c_str());
  std::fprintf(f, "    \"load_average_after\": \"%s\"\n  },\n", load_after.c_str());
  std::fprintf(f, "  \"repeat\": %d,\n  \"steps\": %d,\n  \"results\": [\n", o.repeat, o.steps);
  bool first = true;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const Record& r = recs[i];
    for (int s = 0; s < kStages; ++s) {
      const StageStats& x = stats[i].stage[static_cast<std::size_t>(s)];
      std::fprintf(f,
                   "%s    {\"np\": %ld, \"linearization\": \"%s\", \"scalar\": \"%s\", "
                   "\"steer_time_constant_s\": %g, \"longitudinal\": %s, \"model\": \"%s\", "
                   "\"stage\": \"%s\", \"median_us\": %.4f, "
                   "\"p90_us\": %.4f, \"p99_us\": %.4f, "
                   "\"max_us\": %.4f, \"worst_step_median_us\": %.4f, \"iterations_median\": %g, "
                   "\"iterations_max\": %d, \"over_budget_steps\": %d, "
                   "\"over_budget_cpu_steps\": %d, \"unusable_steps\": %d, "
                   "\"worst_step\": %d, \"worst_step_median_after_first_us\": %.4f, "
                   "\"samples\": %zu}",
                   first ? "" : ",\n", static_cast<long>(r.config.np),
                   pathmpc::to_string(r.config.lin), r.config.is_float ? "float" : "double",
                   r.config.tau, r.config.longitudinal ? "true" : "false",
                   pathmpc::to_string(r.config.model), kStageNames[s], x.median, x.p90, x.p99,
                   x.max, x.worst_step_median, stats[i].iterations_median, stats[i].iterations_max,
                   x.over_budget, r.over_budget_cpu, r.unusable, x.worst_step,
                   x.worst_step_median_warm, r.us[static_cast<std::size_t>(s)].size());
      first = false;
    }
  }
  std::fprintf(f, "\n  ]\n}\n");
  std::fclose(f);
}

// Per step: the QP iterations of the first repetition and each stage's median over repetitions.
void write_csv(const std::string& file, const std::vector<Record>& recs) {
  std::FILE* f = std::fopen(file.c_str(), "w");
  if (f == nullptr) throw std::runtime_error("cannot write " + file);
  std::fprintf(f, "np,linearization,scalar,steer_time_constant_s,step,iterations");
  for (const char* n : kStageNames) std::fprintf(f, ",%s_median_us", n);
  std::fprintf(f, "\n");
  std::vector<double> per;
  for (const Record& r : recs) {
    per.resize(static_cast<std::size_t>(r.repeats));
    for (int k = 0; k < r.steps; ++k) {
      std::fprintf(f, "%ld,%s,%s,%g,%d,%d", static_cast<long>(r.config.np),
                   pathmpc::to_string(r.config.lin), r.config.is_float ? "float" : "double",
                   r.config.tau, k, r.iterations[static_cast<std::size_t>(k)]);
      for (int s = 0; s < kStages; ++s) {
        for (int j = 0; j < r.repeats; ++j)
          per[static_cast<std::size_t>(j)] =
              r.us[static_cast<std::size_t>(s)][static_cast<std::size_t>(j * r.steps + k)];
        std::fprintf(f, ",%.4f", median_of(per));
      }
      std::fprintf(f, "\n");
    }
  }
  std::fclose(f);
}

// gnuplot: median (solid) and robust worst case (dashed) of the whole step against Np.
int write_plot(const std::string& file, const std::vector<Record>& recs,
               const std::vector<Stats>& stats) {
  std::FILE* gp = popen("gnuplot", "w");
  if (gp == nullptr) {
    std::fprintf(stderr, "bench_closed_loop: cannot run gnuplot\n");
    return 1;
  }
  const char* names[4] = {"fixed double", "moving double", "fixed float", "moving float"};
  const char* colors[4] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e"};
  for (int c = 0; c < 4; ++c) {
    std::fprintf(gp, "$d%d << EOD\n", c);
    for (std::size_t i = 0; i < recs.size(); ++i) {
      const Config& cf = recs[i].config;
      const int idx = (cf.is_float ? 2 : 0) + (cf.lin == Linearisation::moving ? 1 : 0);
      if (idx == c)
        std::fprintf(gp, "%ld %.6g %.6g\n", static_cast<long>(cf.np), stats[i].stage[3].median,
                     stats[i].stage[3].worst_step_median);
    }
    std::fprintf(gp, "EOD\n");
  }
  std::fprintf(
      gp,
      "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
      "  set terminal pngcairo size 900,480 noenhanced font 'sans,10'\n"
      "} else {\n"
      "  set terminal png size 900,480 noenhanced\n"
      "}\n"
      "set output '%s'\n"
      "set logscale xy\n"
      "set grid xtics ytics mxtics mytics lc rgb '#dddddd'\n"
      "set xlabel 'horizon Np'\n"
      "set ylabel 'step() time [us]'\n"
      "set title 'thesis closed loop: step() median (solid) and robust worst case (dashed)'\n"
      "set key outside right top\n"
      "set xrange [8:250]\n"
      "set xtics (10, 20, 25, 35, 50, 100, 200)\n",
      file.c_str());
  std::fprintf(gp, "plot ");
  for (int c = 0; c < 4; ++c)
    std::fprintf(gp,
                 "%s$d%d using 1:2 with linespoints lw 2 pt 7 lc rgb '%s' title '%s median', "
                 "$d%d using 1:3 with linespoints lw 1 dt 2 pt 6 lc rgb '%s' title '%s worst'",
                 c == 0 ? "" : ", ", c, colors[c], names[c], c, colors[c], names[c]);
  std::fprintf(gp, ", %g with lines dt 3 lw 1 lc rgb '#000000' title '50 ms budget'\n", kBudgetUs);
  const int rc = pclose(gp);
  if (rc != 0) std::fprintf(stderr, "bench_closed_loop: gnuplot failed (%d)\n", rc);
  return rc == 0 ? 0 : 1;
}

int benchmark(const Options& o) {
  const std::string load_before = load_average();
  std::printf("pathmpc bench_closed_loop: thesis scenario, %d steps, %d repetitions (+1 warm-up)\n",
              o.steps, o.repeat);
  std::printf(
      "commit at run time: %s (binary built %s)\ncpu: %s\ncompiler: %s\nflags: %s\nEigen %d.%d.%d, "
      "SIMD: %s\n"
      "load average: %s\n\n",
      source_commit().c_str(), kBuilt, cpu_model().c_str(), compiler().c_str(), flags().c_str(),
      EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION,
      Eigen::SimdInstructionSetsInUse(), load_before.c_str());
  const std::vector<Config> cs = configs_for(o.nps, o);
  const std::vector<Record> recs = measure(cs, o.repeat, o.steps, true);
  const std::string load_after = load_average();
  std::vector<Stats> stats;
  for (const Record& r : recs) stats.push_back(compute(r));

  std::printf(
      "times in us over %d steps x %d repetitions; worst = max over steps of the step's "
      "median across repetitions (@ = that step), worst>0 = the same without step 0 (cold start)\n",
      o.steps, o.repeat);
  std::printf("%4s %-6s %-6s %5s %-4s %-17s %9s %9s %9s %9s %9s %4s %9s %6s %5s %4s %4s\n", "Np",
              "lin", "scalar", "tau", "cfg", "stage", "median", "p90", "p99", "max", "worst", "@",
              "worst>0", "it_med", "it_mx", "over", "bad");
  int over = 0, over_cpu = 0, bad = 0;
  for (std::size_t i = 0; i < recs.size(); ++i) {
    const Record& r = recs[i];
    for (int s = 0; s < kStages; ++s) {
      const StageStats& x = stats[i].stage[static_cast<std::size_t>(s)];
      std::printf(
          "%4ld %-6s %-6s %5g %-4s %-17s %9.2f %9.2f %9.2f %9.1f %9.2f %4d %9.2f %6g %5d %4d %4d\n",
          static_cast<long>(r.config.np), pathmpc::to_string(r.config.lin),
          r.config.is_float ? "float" : "double", r.config.tau,
          (std::string(r.config.longitudinal ? "L" : "-") +
           (r.config.model == pathmpc::ModelKind::dynamic ? "D" : "K"))
              .c_str(),
          kStageNames[s], x.median, x.p90, x.p99, x.max, x.worst_step_median, x.worst_step,
          x.worst_step_median_warm, stats[i].iterations_median, stats[i].iterations_max,
          x.over_budget, r.unusable);
    }
    over += stats[i].stage[3].over_budget;
    over_cpu += r.over_budget_cpu;
    bad += r.unusable;
    if (r.unusable > 0) std::printf("     first unusable step: %s\n", r.first_unusable.c_str());
    if (!r.over_budget.empty()) std::printf("     over 50 ms: %s\n", r.over_budget.c_str());
  }

  // Growth of the median times with Np: least-squares exponent on log-log axes.
  if (o.nps.size() >= 2) {
    std::printf(
        "\ngrowth exponent b of median time ~ Np^b (least squares on log-log, all Np run)\n");
    std::printf("%-6s %-6s %17s %9s %9s %9s\n", "lin", "scalar", "project_linearise", "condense",
                "solve", "step");
    for (bool fl : {false, true}) {
      for (Linearisation lin : {Linearisation::fixed, Linearisation::moving}) {
        std::printf("%-6s %-6s", pathmpc::to_string(lin), fl ? "float" : "double");
        for (int s = 0; s < kStages; ++s) {
          std::vector<double> x, y;
          for (std::size_t i = 0; i < recs.size(); ++i)
            if (recs[i].config.lin == lin && recs[i].config.is_float == fl &&
                recs[i].config.tau == o.taus.front() &&
                recs[i].config.longitudinal == o.longitudinal.front() &&
                recs[i].config.model == o.models.front()) {
              x.push_back(double(recs[i].config.np));
              y.push_back(std::max(stats[i].stage[static_cast<std::size_t>(s)].median, 1e-3));
            }
          std::printf(" %*.2f", s == 0 ? 17 : 9, loglog_slope(x, y));
        }
        std::printf("\n");
      }
    }
  }
  std::printf(
      "\nsteps over the 50 ms budget: %d wall clock, %d CPU time; unusable steps: %d; load "
      "average after: %s\n",
      over, over_cpu, bad, load_after.c_str());

  int rc = 0;
  if (!o.json.empty()) {
    write_json(o.json, o, recs, stats, load_before, load_after);
    std::printf("wrote %s\n", o.json.c_str());
  }
  if (!o.csv.empty()) {
    write_csv(o.csv, recs);
    std::printf("wrote %s\n", o.csv.c_str());
  }
  if (!o.plot.empty()) {
    rc |= write_plot(o.plot, recs, stats);
    if (rc == 0) std::printf("wrote %s\n", o.plot.c_str());
  }
  return rc != 0 || over_cpu != 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    if (!o.dump_dir.empty()) return dump_qps(o);
    if (o.budget) return budget_check(o);
    return benchmark(o);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_closed_loop: %s\n", e.what());
    return 1;
  }
}
