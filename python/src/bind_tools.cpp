// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// The tools' libraries: scenario files (what pathmpc-sim runs) and the Monte Carlo generator and
// runner (what pathmpc-montecarlo runs), so that sweeps can be scripted (docs/python.md).

#include "sim_convert.hpp"

#include "montecarlo.hpp"
#include "runner.hpp"
#include "scenario.hpp"

#include <filesystem>
#include <memory>
#include <mutex>

namespace pathmpc {
namespace python {

namespace mc = tools::montecarlo;

/// GeneratorSettings::validate() names the command-line option ("--speed: ..."); Python names
/// the field.
template <>
struct Validator<mc::GeneratorSettings> {
  static void run(const mc::GeneratorSettings& g) {
    static const std::map<std::string, std::string> fields{
        {"--speed", "speed_m_s"},
        {"--road-half-width", "road_half_width_m"},
        {"--obstacles", "min_obstacles/max_obstacles"},
        {"--obstacle-size", "obstacle_size_m"},
        {"--obstacle-offset", "obstacle_offset_m"},
        {"--obstacle-spacing", "obstacle_spacing_m"},
        {"--gap-extra", "gap_extra_m"},
        {"--manoeuvre-radius", "manoeuvre_radius_m"},
        {"--min-turn-radius", "min_turn_radius_m"},
        {"--waypoint-spacing", "waypoint_spacing_m"},
        {"--start-offset", "start_offset_m"},
        {"--start-heading", "start_heading_deg"},
        {"--wheelbase-error", "wheelbase_error_pct"},
        {"--lag", "lag_s"},
        {"--max-delay", "max_delay_steps"},
        {"--noise-e-y", "noise_e_y_m"},
        {"--noise-yaw", "noise_yaw_deg"},
        {"--horizon", "horizon"},
        {"--safety-margin", "safety_margin_m"},
        {"--surprise-speed", "surprise_speed_m_s"},
        {"--surprise-distance", "surprise_distance_factor"},
        {"--vehicle", "vehicle"},
        {"--tyre", "tyre"},
        {"--steer-offset", "steer_offset_deg"}};
    try {
      g.validate();
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      const std::size_t colon = what.find(':');
      const auto it = fields.find(what.substr(0, colon));
      if (colon == std::string::npos || it == fields.end()) throw;
      throw py::value_error("GeneratorSettings." + it->second + what.substr(colon));
    }
  }
};

template <>
struct Validator<mc::BatchSettings> {
  static void run(const mc::BatchSettings& b) {
    Validator<mc::GeneratorSettings>::run(b.generator);
    // The C++ rules (mc::BatchSettings::validate(): the counts' bounds, the last seed), named by
    // the field instead of the command line's option.
    static const std::map<std::string, std::string> fields = {
        {"--scenes", "scenes_per_class"}, {"--jobs", "jobs"}, {"--seed", "base_seed"}};
    try {
      b.validate();
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      const std::size_t colon = what.find(':');
      const auto it = fields.find(what.substr(0, colon));
      if (colon == std::string::npos || it == fields.end()) throw;
      throw py::value_error("BatchSettings." + it->second + what.substr(colon));
    }
  }
};

namespace {

/// A bad scenario: pathmpc.ScenarioError (a ValueError) with the key path as `key`.
void register_scenario_error(py::module_& m) {
  // Never destroyed: a static py::object would be released after the interpreter has gone.
  static const auto* error =
      new py::exception<tools::ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const tools::ScenarioError& e) {
      py::object instance = py::reinterpret_borrow<py::object>(error->ptr())(e.what());
      instance.attr("key") = e.key();
      instance.attr("message") = e.message();
      PyErr_SetObject(error->ptr(), instance.ptr());
    }
  });
}

tools::Scenario scenario_of(const py::handle& h, const std::vector<std::string>& overrides) {
  if (py::isinstance<tools::Scenario>(h)) {
    if (!overrides.empty())
      throw py::value_error("overrides apply to a scenario file, not to a Scenario object");
    return h.cast<tools::Scenario>();
  }
  return tools::load_scenario(py::str(h).cast<std::string>(), overrides);
}

/// What pathmpc-sim --no-plot computes and writes (log.csv and summary.json in out_dir when
/// given), as a dict: 'summary' (summary.json), 'exit_code', 'wall_time_s', the log as in
/// run_closed_loop and 'metrics'.
py::dict run_scenario(const py::handle& scenario, const std::vector<std::string>& overrides,
                      const std::optional<std::string>& out_dir) {
  const tools::Scenario sc = scenario_of(scenario, overrides);
  tools::RunResult run;
  std::string summary;
  {
    py::gil_scoped_release release;
    run = tools::run_scenario(sc, row_callback(py::none()));  // Ctrl-C ends it
    summary = tools::summary_json(sc, run, "");
  }
  if (out_dir) {
    std::string error;
    if (!tools::write_log(*out_dir, run, error) ||
        !tools::write_text((std::filesystem::path(*out_dir) / "summary.json").string(),
                           summary + "\n", error))
      throw py::value_error(error);
  }
  py::dict d = log_dict(run.log);
  d["metrics"] = metrics_dict(run.metrics);
  d["summary"] = py::module_::import("json").attr("loads")(summary);
  d["exit_code"] = tools::exit_code(run);
  d["wall_time_s"] = run.wall_time_s;
  return d;
}

void bind_scenario(py::module_& m) {
  register_scenario_error(m);
  using S = tools::Scenario;
  py::class_<S>(m, "Scenario", "A parsed scenario file (docs/scenario-format.md).")
      .def_readwrite("name", &S::name)
      .def_readonly("file", &S::file)
      .def_readwrite("vehicle", &S::vehicle, "the controller's VehicleParameters")
      .def_readwrite("controller", &S::controller, "ControllerSettings (derived ones applied)")
      .def_readwrite("plant", &S::plant, "PlantSettings of the simulated vehicle")
      .def_readwrite("speed_m_s", &S::speed_m_s)
      .def_property_readonly(
          "reference_path", [](const S& s) { return s.reference_path; },
          "A copy of the fitted path (with the road edges as its widths).")
      .def_property_readonly("obstacles", [](const S& s) { return tools::obstacles(s); })
      .def_property_readonly(
          "appear_time_s",
          [](const S& s) {
            std::vector<double> t;
            for (const tools::ObstacleSpec& o : s.obstacles) t.push_back(o.appear_time_s);
            return t;
          },
          "[s] per obstacle: when the run gives it to the controller (obstacles[].appear_time_s)")
      .def_property_readonly("start_pose", [](const S& s) { return tools::start_pose(s); })
      .def_property_readonly(
          "start_speed", &tools::start_speed,
          "[m/s] the plant's speed at the start (as the scenario runner sets it)")
      .def_property_readonly("simulation_settings", &tools::simulation_settings,
                             "SimulationSettings of the run, as the scenario runner sets them")
      .def_property_readonly(
          "warnings",
          [](const S& s) {
            py::list out;
            for (const tools::ScenarioWarning& w : s.warnings)
              out.append(
                  py::dict("key"_a = w.key, "new_key"_a = w.new_key, "message"_a = w.message));
            return out;
          },
          "The renamed keys the file or the overrides used (each still read as its new key, for "
          "one release): a list of dicts with 'key', 'new_key' and 'message'.")
      .def(
          "to_json", [](const S& s) { return tools::scenario_to_json(s); },
          "The scenario with every value resolved, as JSON text.");
  m.def("load_scenario", &tools::load_scenario, "file"_a,
        "overrides"_a = std::vector<std::string>{},
        "Reads a scenario file; overrides are 'key.path=value' (pathmpc-sim --set). Raises "
        "ScenarioError (a ValueError) with .key naming the bad key.");
  m.def("parse_scenario", &tools::parse_scenario, "json_text"_a, "base_dir"_a = ".",
        "source"_a = "", "Parses scenario JSON text.");
  m.def("run_scenario", &run_scenario, "scenario"_a, "overrides"_a = std::vector<std::string>{},
        "out_dir"_a = py::none(),
        "Runs a scenario (a file name or a Scenario) as pathmpc-sim --no-plot does, without the "
        "GIL. Returns a dict: 'summary' (summary.json as a dict), 'exit_code' (pathmpc-sim's), "
        "'log', 'metrics', 'completed', 'stopped', 'termination', 'wall_time_s'.");
}

void bind_generator(py::module_& m) {
  py::enum_<mc::MismatchClass> mismatch(m, "MismatchClass",
                                        "How the plant differs from the model.");
  mismatch.value("ideal", mc::MismatchClass::ideal)
      .value("wheelbase", mc::MismatchClass::wheelbase)
      .value("lag", mc::MismatchClass::lag)
      .value("delay", mc::MismatchClass::delay)
      .value("noise", mc::MismatchClass::noise)
      .value("lag_unmodelled", mc::MismatchClass::lag_unmodelled)
      .value("surprise", mc::MismatchClass::surprise)
      .value("dynamic", mc::MismatchClass::dynamic)
      .value("dynamic_kinematic", mc::MismatchClass::dynamic_kinematic)
      .value("bias", mc::MismatchClass::bias)
      .value("delay_declared", mc::MismatchClass::delay_declared)
      .value("delay_undeclared", mc::MismatchClass::delay_undeclared)
      .value("accel_lag", mc::MismatchClass::accel_lag)
      .value("accel_lag_unmodelled", mc::MismatchClass::accel_lag_unmodelled);
  strict_enum(mismatch);
  py::enum_<mc::VehicleSize> size(m, "VehicleSize",
                                  "The dynamic classes' vehicle and scene scale (montecarlo.md).");
  size.value("small", mc::VehicleSize::small, "the 1:10 car at 2-5 m/s")
      .value("full", mc::VehicleSize::full, "CommonRoad's BMW 320i at 8-25 m/s");
  strict_enum(size);
  m.def("dynamic_vehicle", &mc::dynamic_vehicle, "size"_a,
        "The dynamic classes' VehicleParameters at this VehicleSize (montecarlo.md).");
  py::class_<mc::Range>(m, "Range", "A closed interval [min, max] drawn from uniformly.")
      .def(py::init([](double lo, double hi) {
             return mc::Range{lo, hi};
           }),
           "min"_a, "max"_a)
      .def(py::init([](const py::tuple& t) {
        if (py::len(t) != 2) throw py::value_error("Range: expected (min, max)");
        return mc::Range{t[0].cast<double>(), t[1].cast<double>()};
      }))
      // Read-only: a Range is set as a whole (settings.speed_m_s = (0.3, 0.8)), and validated
      .def_readonly("min", &mc::Range::min)
      .def_readonly("max", &mc::Range::max)
      .def("to_dict", [](const mc::Range& r) { return py::make_tuple(r.min, r.max); })
      .def("__repr__", [](const mc::Range& r) {
        return "Range(" + std::string(py::repr(py::float_(r.min))) + ", " +
               std::string(py::repr(py::float_(r.max))) + ")";
      });
  py::implicitly_convertible<py::tuple, mc::Range>();
  using G = mc::GeneratorSettings;
  SettingsClass<G>(m, "GeneratorSettings", "What the Monte Carlo generator draws (montecarlo.md).")
      .field("speed_m_s", &G::speed_m_s, "Range")
      .field("road_half_width_m", &G::road_half_width_m, "Range")
      .field("min_obstacles", &G::min_obstacles, "")
      .field("max_obstacles", &G::max_obstacles, "")
      .field("obstacle_size_m", &G::obstacle_size_m, "Range")
      .field("obstacle_offset_m", &G::obstacle_offset_m, "")
      .field("obstacle_spacing_m", &G::obstacle_spacing_m, "Range")
      .field("gap_extra_m", &G::gap_extra_m, "")
      .field("manoeuvre_radius_m", &G::manoeuvre_radius_m, "")
      .field("min_turn_radius_m", &G::min_turn_radius_m, "")
      .field("waypoint_spacing_m", &G::waypoint_spacing_m, "")
      .field("start_offset_m", &G::start_offset_m, "")
      .field("start_heading_deg", &G::start_heading_deg, "")
      .field("wheelbase_error_pct", &G::wheelbase_error_pct, "")
      .field("lag_s", &G::lag_s, "Range")
      .field("max_delay_steps", &G::max_delay_steps, "")
      .field("noise_e_y_m", &G::noise_e_y_m, "Range")
      .field("noise_yaw_deg", &G::noise_yaw_deg, "Range")
      .field("horizon", &G::horizon, "")
      .field("safety_margin_m", &G::safety_margin_m, "")
      .field("surprise_speed_m_s", &G::surprise_speed_m_s, "Range")
      .field("surprise_distance_factor", &G::surprise_distance_factor, "Range")
      .field("accel_lag_s", &G::accel_lag_s, "Range (the accel_lag classes)")
      .field("vehicle", &G::vehicle, "VehicleSize (the dynamic classes)")
      .field("tyre", &G::tyre, "TyreModel (the dynamic classes' plant)")
      .field("steer_offset_deg", &G::steer_offset_deg,
             "Range [deg] (the bias class: |the plant's steering offset|, either sign)")
      .field("estimator", &G::estimator,
             "every class: the controller's disturbance estimator (controller.disturbance)");
  using Sc = mc::Scene;
  py::class_<Sc>(m, "Scene", "One generated scene: what was drawn and its scenario JSON.")
      .def_readonly("mismatch", &Sc::mismatch)
      .def_readonly("seed", &Sc::seed)
      .def_readonly("speed_m_s", &Sc::speed_m_s)
      .def_readonly("road_left_m", &Sc::road_left_m)
      .def_readonly("road_right_m", &Sc::road_right_m)
      .def_readonly("obstacles", &Sc::obstacles)
      .def_readonly("distance_m", &Sc::distance_m)
      .def_readonly("wheelbase_error_pct", &Sc::wheelbase_error_pct)
      .def_readonly("steer_time_constant_s", &Sc::steer_time_constant_s)
      .def_readonly("lag_declared", &Sc::lag_declared)
      .def_readonly("plant_delay_steps", &Sc::plant_delay_steps)
      .def_readonly("controller_delay_steps", &Sc::controller_delay_steps)
      .def_readonly("noise_e_y_m", &Sc::noise_e_y_m)
      .def_readonly("noise_yaw_deg", &Sc::noise_yaw_deg)
      .def_readonly("steer_offset_deg", &Sc::steer_offset_deg,
                    "[deg] the plant's steering offset (the bias class), else 0")
      .def_readonly("estimator", &Sc::estimator, "the controller's disturbance estimator is on")
      .def_readonly("surprise_kind", &Sc::surprise_kind)
      .def_readonly("surprise_appear_time_s", &Sc::surprise_appear_time_s)
      .def_readonly("surprise_distance_m", &Sc::surprise_distance_m)
      .def_readonly("vehicle", &Sc::vehicle)
      .def_readonly("tyre", &Sc::tyre, "TyreModel (the dynamic classes), else None")
      .def_readonly("accel_time_constant_s", &Sc::accel_time_constant_s)
      .def_readonly("accel_lag_declared", &Sc::accel_lag_declared)
      .def_readonly("safety_margin_m", &Sc::safety_margin_m)
      .def_readonly("scenario_json", &Sc::scenario_json);
  m.def(
      "generate_scene",
      [](const G& g, mc::MismatchClass c, std::uint64_t seed) {
        Validator<G>::run(g);
        return mc::generate_scene(g, c, seed);
      },
      "settings"_a, "mismatch"_a, "seed"_a, "Scene (mismatch, seed); deterministic.");
}

/// mc::run_batch() without the GIL. The progress callback runs on the worker threads: a Python
/// exception must not leave them (std::terminate), so the first one is kept, the callback is
/// not called again, and the exception is raised once the batch has finished.
std::vector<mc::SceneOutcome> run_batch(mc::BatchSettings batch, const py::object& progress) {
  Validator<mc::BatchSettings>::run(batch);
  struct Failure {
    std::mutex mutex;
    std::exception_ptr first;
  };
  auto failure = std::make_shared<Failure>();
  mc::BatchProgress callback;
  if (!progress.is_none())
    callback = [progress, failure](int done, int total) {
      py::gil_scoped_acquire gil;
      std::lock_guard<std::mutex> lock(failure->mutex);
      if (failure->first) return;
      try {
        progress(done, total);
      } catch (...) {
        failure->first = std::current_exception();
      }
    };
  std::vector<mc::SceneOutcome> outcomes;
  {
    py::gil_scoped_release release;
    outcomes = mc::run_batch(batch, callback);
  }
  callback = nullptr;  // its Python references go with the GIL held
  if (failure->first) std::rethrow_exception(failure->first);
  return outcomes;
}

void bind_outcomes(py::module_& m) {
  using U = mc::SurpriseOutcome;
  py::class_<U>(m, "SurpriseOutcome", "How a surprise-class scene went (montecarlo.md).")
      .def_readonly("speed_m_s", &U::speed_m_s)
      .def_readonly("distance_m", &U::distance_m)
      .def_readonly("stop_exists", &U::stop_exists)
      .def_readonly("impact_speed_m_s", &U::impact_speed_m_s)
      .def_readonly("impact_speed_bound_m_s", &U::impact_speed_bound_m_s)
      .def_readonly("emergency_steps", &U::emergency_steps)
      .def_readonly("failure", &U::failure);
  using O = mc::SceneOutcome;
  py::class_<O>(m, "SceneOutcome", "What one Monte Carlo scene gave.")
      .def_readonly("scene", &O::scene)
      .def_readonly("completed", &O::completed)
      .def_readonly("termination", &O::termination)
      .def_readonly("body_collisions", &O::body_collisions)
      .def_readonly("reference_collisions", &O::reference_collisions)
      .def_readonly("body_clearance_m", &O::body_clearance_m)
      .def_readonly("reference_clearance_m", &O::reference_clearance_m)
      .def_property_readonly("body_road_margin_m", [](const O& o) { return o.road.body_m; })
      .def_property_readonly("reference_road_margin_m",
                             [](const O& o) { return o.road.reference_m; })
      .def_readonly("body_road_departure", &O::body_road_departure)
      .def_readonly("reference_road_departure", &O::reference_road_departure)
      .def_readonly("nan", &O::nan)
      .def_readonly("steps", &O::steps)
      .def_readonly("status_counts", &O::status_counts)
      .def_readonly("unusable_steps", &O::unusable_steps)
      .def_readonly("solve_time_max_us", &O::solve_time_max_us)
      .def_readonly("wall_time_s", &O::wall_time_s)
      .def_readonly("max_abs_e_y_m", &O::max_abs_e_y_m)
      .def_readonly("peak_grip_usage", &O::peak_grip_usage)
      .def_readonly("peak_lat_accel_m_s2", &O::peak_lat_accel_m_s2)
      .def_readonly("time_s", &O::time_s)
      .def_readonly("end_e_y_m", &O::end_e_y_m, "[m] the mean true e_y of the run's last second")
      .def_readonly("error", &O::error)
      .def_readonly("surprise", &O::surprise, "SurpriseOutcome (the surprise class), else None")
      .def_readonly("stop_clearance_m", &O::stop_clearance_m,
                    "[m] the body's distance to the nearest obstacle when the run ended stopped, "
                    "else None");
  m.def(
      "run_scene",
      [](mc::Scene scene) {  // a copy: the run must not see the caller's object change
        py::gil_scoped_release release;
        return mc::run_scene(scene);
      },
      "scene"_a, "Runs one scene (never raises: a failure is in .error).");
  using B = mc::BatchSettings;
  SettingsClass<B>(m, "BatchSettings", "A Monte Carlo batch: scenes per class and seeds.")
      .field("generator", &B::generator, "GeneratorSettings")
      .field("classes", &B::classes, "list of MismatchClass")
      .field("scenes_per_class", &B::scenes_per_class,
             "seeds base_seed .. + n - 1 per class, 0..20000")
      .field("base_seed", &B::base_seed, "0..2^64-1; base_seed + scenes_per_class - 1 too")
      .field("jobs", &B::jobs, "worker threads, 1..256 (fewer when the system cannot start them)");
  m.def("run_batch", &run_batch, "batch"_a, "progress"_a = py::none(),
        "Generates and runs the batch on batch.jobs threads (without the GIL); the outcomes in "
        "(class, seed) order. progress(done, total) is called after each scene; if it raises, "
        "it is not called again and the exception is raised when the batch has finished.");
  m.def("scenes_csv", &mc::scenes_csv, "outcomes"_a, "timings"_a = true,
        "pathmpc-montecarlo's scenes.csv text.");
  m.def(
      "montecarlo_summary",
      [](const std::vector<O>& outcomes, const std::string& command_line, bool timings) {
        return py::module_::import("json").attr("loads")(
            mc::summary_json(outcomes, command_line, timings));
      },
      "outcomes"_a, "command_line"_a = "python", "timings"_a = true,
      "pathmpc-montecarlo's summary.json (per class and overall rates) as a dict.");
}

}  // namespace

void bind_tools(py::module_& m) {
  bind_scenario(m);
  bind_generator(m);
  bind_outcomes(m);
}

}  // namespace python
}  // namespace pathmpc
