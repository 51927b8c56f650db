// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// Strict JSON scenario parser (see scenario.hpp and docs/scenario-format.md).
#include "scenario.hpp"

#include <pathmpc/path_csv.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

namespace pathmpc {
namespace tools {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

/// The deepest nesting of arrays and objects a scenario may have (the format needs 4: e.g.
/// path.waypoints[i][0]); deeper input is refused while parsing, so that no later recursion
/// (printing, destruction) runs deep.
constexpr int kMaxNesting = 16;

/// A short rendering of a JSON value for messages: strings quoted, long values cut, invalid UTF-8
/// replaced. (Printing recurses: parse_json() bounds the depth first.)
std::string show(const json& v) {
  std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

/// The length of the well-formed UTF-8 sequence that starts at s[i] (RFC 3629: no overlong
/// forms, no surrogates, <= U+10FFFF), 0 when the bytes there are not one.
std::size_t utf8_sequence_length(const std::string& s, std::size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) return 1;
  std::size_t len = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    len = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const auto byte = static_cast<unsigned char>(s[i + k]);
    if (byte < (k == 1 ? lo : 0x80) || byte > (k == 1 ? hi : 0xBF)) return 0;
  }
  return len;
}

bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t len = utf8_sequence_length(s, i);
    if (len == 0) return false;
    i += len;
  }
  return true;
}

/// s with every byte that is not part of well-formed UTF-8 replaced by '?'.
std::string replace_invalid_utf8(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t len = utf8_sequence_length(s, i);
    out += len == 0 ? std::string("?") : s.substr(i, len);
    i += len == 0 ? 1 : len;
  }
  return out;
}

std::string checked_string(const json& v, const std::string& key) {
  std::string s = v.get<std::string>();
  if (!valid_utf8(s)) throw ScenarioError(key, fmt::format("is not valid UTF-8: {}", show(v)));
  return s;
}

const char* type_word(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::number_float:
      return "a number";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return "an integer";
    default:
      return "a value";
  }
}

[[noreturn]] void wrong_type(const std::string& key, const char* expected, const json& v) {
  throw ScenarioError(key, fmt::format("expected {}, got {} {}", expected, type_word(v), show(v)));
}

/// A range rule on a double: describes itself for the message.
struct Range {
  enum Kind { any, gt, ge, open_interval, half_open } kind{any};
  double lo{0}, hi{0};
  bool ok(double v) const {
    switch (kind) {
      case any:
        return true;
      case gt:
        return v > lo;
      case ge:
        return v >= lo;
      case open_interval:
        return v > lo && v < hi;
      case half_open:
        return v >= lo && v < hi;
    }
    return false;
  }
  std::string rule() const {
    switch (kind) {
      case gt:
        return fmt::format("> {}", lo);
      case ge:
        return fmt::format(">= {}", lo);
      case open_interval:
        return fmt::format("in ({}, {})", lo, hi);
      case half_open:
        return fmt::format("in [{}, {})", lo, hi);
      default:
        return "finite";
    }
  }
};
Range any() { return {}; }
Range gt(double lo) { return {Range::gt, lo, 0}; }
Range ge(double lo) { return {Range::ge, lo, 0}; }
Range open(double lo, double hi) { return {Range::open_interval, lo, hi}; }

double as_number(const json& v, const std::string& key, Range r = any()) {
  if (!v.is_number()) wrong_type(key, "a number", v);
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw ScenarioError(key, fmt::format("must be finite, got {}", show(v)));
  if (!r.ok(d)) throw ScenarioError(key, fmt::format("must be {}, got {}", r.rule(), show(v)));
  return d;
}

std::int64_t as_integer(const json& v, const std::string& key, std::int64_t lo, std::int64_t hi) {
  if (!v.is_number_integer()) wrong_type(key, "an integer", v);
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(hi))
    throw ScenarioError(key, fmt::format("must be <= {}, got {}", hi, show(v)));
  const std::int64_t i = v.get<std::int64_t>();
  if (i < lo) throw ScenarioError(key, fmt::format("must be >= {}, got {}", lo, i));
  if (i > hi) throw ScenarioError(key, fmt::format("must be <= {}, got {}", hi, i));
  return i;
}

/// The degrees to write for an angle of `rad` radians: a value that radians_from_degrees() turns
/// back into exactly `rad` (so that scenario_to_json() reparses to the same bits), the shortest
/// decimal one where there is one (30, not 30.000000000000004).
double degrees_for_json(double rad) {
  if (!std::isfinite(rad)) return rad;
  const double approx = rad * 180.0 / pi<double>();
  for (int digits = 15; digits <= 17; ++digits) {
    const double d = std::strtod(fmt::format("{:.{}g}", approx, digits).c_str(), nullptr);
    if (radians_from_degrees(d) == rad) return d;
  }
  // The conversion rounds twice; a preimage lies within a few units in the last place.
  double lo = approx, hi = approx;
  for (int k = 0; k < 64; ++k) {
    lo = std::nextafter(lo, -std::numeric_limits<double>::infinity());
    hi = std::nextafter(hi, std::numeric_limits<double>::infinity());
    if (radians_from_degrees(lo) == rad) return lo;
    if (radians_from_degrees(hi) == rad) return hi;
  }
  return approx;
}

/// Reads the members of one JSON object; finish() rejects the keys nobody asked for.
class Object {
 public:
  Object(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j.is_object())
      wrong_type(path_.empty() ? std::string("(top level)") : path_, "an object", j);
  }

  const std::string& path() const { return path_; }
  std::string key(const char* name) const { return join(path_, name); }
  bool has(const char* name) const { return j_.contains(name); }

  /// The member, or nullptr when absent; marks the name as known.
  const json* get(const char* name) {
    known_.push_back(name);
    const auto it = j_.find(name);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& require(const char* name) {
    const json* v = get(name);
    if (!v) throw ScenarioError(key(name), "required key is missing");
    return *v;
  }

  void number(const char* name, double& out, Range r = any()) {
    if (const json* v = get(name)) out = as_number(*v, key(name), r);
  }
  void optional_number(const char* name, std::optional<double>& out, Range r = any()) {
    if (const json* v = get(name)) out = as_number(*v, key(name), r);
  }
  /// An angle given in degrees (the key's unit, range-checked in degrees), stored in radians.
  void degrees(const char* name, double& radians, Range r = any()) {
    if (const json* v = get(name)) radians = radians_from_degrees(as_number(*v, key(name), r));
  }
  template <typename Int>
  void integer(const char* name, Int& out, std::int64_t lo, std::int64_t hi) {
    if (const json* v = get(name)) out = static_cast<Int>(as_integer(*v, key(name), lo, hi));
  }
  void boolean(const char* name, bool& out) {
    if (const json* v = get(name)) {
      if (!v->is_boolean()) wrong_type(key(name), "a boolean (true or false)", *v);
      out = v->get<bool>();
    }
  }
  void string(const char* name, std::string& out) {
    if (const json* v = get(name)) {
      if (!v->is_string()) wrong_type(key(name), "a string", *v);
      out = checked_string(*v, key(name));
    }
  }

  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (std::find(known_.begin(), known_.end(), it.key()) == known_.end()) {
        std::string list;
        for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw ScenarioError(join(path_, it.key()),
                            fmt::format("unknown key (expected one of: {})", list));
      }
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::vector<std::string> known_;
};

template <typename Enum>
Enum parse_choice(const json& v, const std::string& key, const char* a, Enum ea, const char* b,
                  Enum eb) {
  if (!v.is_string()) wrong_type(key, fmt::format("\"{}\" or \"{}\"", a, b).c_str(), v);
  const std::string s = v.get<std::string>();
  if (s == a) return ea;
  if (s == b) return eb;
  throw ScenarioError(key, fmt::format("must be \"{}\" or \"{}\", got {}", a, b, show(v)));
}

/// vehicle.*: the VehicleParameters of the controller and (unless simulation.* overrides them)
/// of the plant.
void parse_vehicle(Object o, VehicleParameters<double>& v) {
  o.number("wheelbase_m", v.wheelbase, gt(0));
  o.number("width_m", v.width, gt(0));
  o.number("length_m", v.length, gt(0));
  o.number("rear_overhang_m", v.rear_overhang, ge(0));
  o.degrees("max_steer_deg", v.max_steer, open(0, 90));
  o.degrees("max_steer_rate_deg_s", v.max_steer_rate, gt(0));
  o.number("steer_time_constant_s", v.steer_time_constant, ge(0));
  o.number("max_accel_m_s2", v.max_accel, gt(0));
  o.number("max_decel_m_s2", v.max_decel, gt(0));
  std::optional<double> lat;
  o.optional_number("max_lat_accel_m_s2", lat, gt(0));
  if (lat) v.max_lat_accel = *lat;
  o.finish();
  if (!(v.rear_overhang < v.length))
    throw ScenarioError(
        o.key("rear_overhang_m"),
        fmt::format("must be < vehicle.length_m ({}), got {}", v.length, v.rear_overhang));
}

void parse_path(Object o, PathSpec& p, const std::string& base_dir) {
  const json* wp = o.get("waypoints");
  const json* csv = o.get("csv");
  o.boolean("closed", p.closed);
  const json* scale = o.get("scale");
  if (const json* lim = o.get("speed_limits_m_s")) {
    const std::string key = o.key("speed_limits_m_s");
    if (!lim->is_array()) wrong_type(key, "an array of speeds (m/s) or null", *lim);
    p.speed_limits.clear();
    for (std::size_t i = 0; i < lim->size(); ++i) {
      const json& v = (*lim)[i];
      p.speed_limits.push_back(v.is_null() ? infinity<double>()
                                           : as_number(v, fmt::format("{}[{}]", key, i), gt(0)));
    }
  }
  o.finish();
  if (wp && csv) throw ScenarioError(o.path(), "give either \"waypoints\" or \"csv\", not both");
  if (csv) {
    p.source = PathSpec::Source::csv;
    if (!csv->is_string()) wrong_type(o.key("csv"), "a file name (string)", *csv);
    p.csv = checked_string(*csv, o.key("csv"));
    if (p.csv.empty()) throw ScenarioError(o.key("csv"), "must not be empty");
    fs::path f(p.csv);
    p.csv_path =
        f.is_absolute() ? f.string() : (fs::path(base_dir) / f).lexically_normal().string();
    if (scale) p.scale = as_number(*scale, o.key("scale"), gt(0));
    return;
  }
  if (scale) throw ScenarioError(o.key("scale"), "only allowed together with path.csv");
  if (!wp) return;  // default waypoints
  p.source = PathSpec::Source::waypoints;
  const std::string key = o.key("waypoints");
  if (!wp->is_array()) wrong_type(key, "an array of [x, y] points", *wp);
  if (wp->size() < 2)
    throw ScenarioError(key, fmt::format("needs at least 2 points, got {}", wp->size()));
  p.waypoints.clear();
  for (std::size_t i = 0; i < wp->size(); ++i) {
    const json& pt = (*wp)[i];
    const std::string k = fmt::format("{}[{}]", key, i);
    if (!pt.is_array() || pt.size() != 2) wrong_type(k, "a point [x, y]", pt);
    p.waypoints.push_back({as_number(pt[0], k + "[0]"), as_number(pt[1], k + "[1]")});
  }
}

void parse_road(Object o, RoadSpec& r) {
  o.optional_number("left_m", r.left_m, gt(0));
  o.optional_number("right_m", r.right_m, gt(0));
  o.finish();
}

void parse_start(Object o, StartSpec& s) {
  const bool frenet = o.has("s_m") || o.has("e_y_m") || o.has("e_psi_deg");
  o.number("s_m", s.s_m);
  o.number("e_y_m", s.e_y_m);
  o.number("e_psi_deg", s.e_psi_deg, open(-90, 90));
  o.optional_number("speed_m_s", s.speed_m_s, ge(0));
  const json* pose = o.get("pose");
  o.finish();
  if (!pose) return;
  if (frenet)
    throw ScenarioError(o.path(), "give either s_m / e_y_m / e_psi_deg or pose, not both");
  s.from_pose = true;
  Object p(*pose, o.key("pose"));
  p.number("x_m", s.x_m);
  p.number("y_m", s.y_m);
  p.number("yaw_deg", s.yaw_deg);
  p.finish();
}

void parse_obstacles(const json& a, std::vector<ObstacleSpec>& out) {
  if (!a.is_array()) wrong_type("obstacles", "an array of obstacles", a);
  if (a.size() > std::size_t(limits::max_obstacles))
    throw ScenarioError("obstacles", fmt::format("must have at most {} obstacles, got {}",
                                                 limits::max_obstacles, a.size()));
  out.clear();
  for (std::size_t i = 0; i < a.size(); ++i) {
    Object o(a[i], fmt::format("obstacles[{}]", i));
    ObstacleSpec ob;
    ob.x_m = as_number(o.require("x_m"), o.key("x_m"));
    ob.y_m = as_number(o.require("y_m"), o.key("y_m"));
    o.number("length_m", ob.length_m, ge(0));
    o.number("width_m", ob.width_m, ge(0));
    o.number("yaw_deg", ob.yaw_deg);
    o.number("appear_time_s", ob.appear_time_s, ge(0));
    o.finish();
    out.push_back(ob);
  }
}

void parse_weights(Object o, CostWeights<double>& w) {
  o.number("e_y", w.e_y, ge(0));
  o.number("e_psi", w.e_psi, ge(0));
  o.number("steer", w.steer, ge(0));
  o.number("steer_rate", w.steer_rate, gt(0));
  o.number("slack", w.slack_linear, ge(0));
  o.number("slack_quadratic", w.slack_quadratic, gt(0));
  o.number("terminal_e_y", w.terminal_e_y, ge(0));
  o.number("terminal_e_psi", w.terminal_e_psi, ge(0));
  o.number("speed", w.speed, ge(0));
  o.number("accel", w.accel, ge(0));
  o.number("accel_rate", w.accel_rate, gt(0));
  o.finish();
}

/// controller.corridor.*: the corridor planner's CorridorSettings (the road edges come from the
/// `road` section, as the path's widths).
void parse_corridor(Object o, CorridorSettings<double>& c) {
  o.number("turn_weight", c.turn_weight, ge(0));
  o.number("relevance_distance_m", c.relevance_distance, gt(0));
  o.number("preview_distance_m", c.preview_distance, ge(0));
  o.number("preview_clearance_m", c.preview_clearance, ge(0));
  o.number("center_tolerance_m", c.center_tolerance, ge(0));
  o.integer("boundary_samples", c.boundary_samples, 1, limits::max_boundary_samples);
  o.number("match_tolerance_m", c.match_tolerance, ge(0));
  o.boolean("use_path_widths", c.use_path_widths);
  o.finish();
}

void parse_controller(Object o, ControllerSettings<double>& c) {
  o.number("sample_time_s", c.sample_time, ge(limits::min_sample_time));
  o.integer("horizon", c.horizon, 1, limits::max_horizon);
  if (const json* w = o.get("weights")) parse_weights(Object(*w, o.key("weights")), c.weights);
  o.number("max_steer_step_rad", c.max_steer_increment, gt(0));
  if (const json* v = o.get("linearization"))
    c.linearisation = parse_choice(*v, o.key("linearization"), "fixed", Linearisation::fixed,
                                   "moving", Linearisation::moving);
  if (const json* v = o.get("discretization"))
    c.discretisation = parse_choice(*v, o.key("discretization"), "euler", Discretisation::euler,
                                    "exact", Discretisation::exact);
  o.number("safety_margin_m", c.safety_margin, ge(0));
  o.integer("delay_steps", c.delay_steps, 0, limits::max_delay_steps);
  o.boolean("steer_reference_from_curvature", c.steer_reference_from_curvature);
  o.integer("max_qp_iterations", c.qp.max_iterations, 1, limits::max_controller_qp_iterations);
  o.number("min_speed_m_s", c.min_speed, gt(0));
  o.boolean("longitudinal", c.longitudinal.enabled);
  o.number("stage_length_m", c.longitudinal.stage_length, ge(0));
  o.number("max_accel_step_m_s2", c.longitudinal.max_accel_increment, ge(0));
  if (const json* v = o.get("corridor")) parse_corridor(Object(*v, o.key("corridor")), c.corridor);
  o.finish();
}

/// The plant's own values where simulation.* sets them (else the vehicle's).
struct PlantOverrides {
  std::optional<double> wheelbase;            ///< simulation.plant_wheelbase_m
  std::optional<double> steer_time_constant;  ///< simulation.plant_steer_time_constant_s
};

/// simulation.*: the run's length, and the plant's delay, wheelbase, steering lag and
/// measurement noise.
void parse_simulation(Object o, SimulationSpec& s, sim::PlantSettings<double>& plant,
                      PlantOverrides& overrides) {
  o.number("distance_m", s.distance_m, ge(0));
  o.number("max_time_s", s.max_time_s, gt(0));
  o.boolean("measure_steering", s.measure_steering);
  o.integer("delay_steps", plant.delay_steps, 0, limits::max_delay_steps);
  o.optional_number("plant_wheelbase_m", overrides.wheelbase, gt(0));
  o.optional_number("plant_steer_time_constant_s", overrides.steer_time_constant, ge(0));
  o.number("plant_accel_time_constant_s", plant.accel_time_constant, ge(0));
  o.number("stop_time_s", s.stop_time_s, ge(0));
  if (const json* n = o.get("noise")) {
    Object no(*n, o.key("noise"));
    no.number("e_y_m", plant.noise_lateral, ge(0));
    no.degrees("yaw_deg", plant.noise_yaw, ge(0));
    no.number("speed_m_s", plant.noise_speed, ge(0));
    if (const json* seed = no.get("seed")) {
      const std::string k = no.key("seed");
      if (!seed->is_number_integer()) wrong_type(k, "an integer", *seed);
      if (!seed->is_number_unsigned())
        throw ScenarioError(k, fmt::format("must be >= 0, got {}", show(*seed)));
      plant.seed = seed->get<std::uint64_t>();
    }
    no.finish();
  }
  o.finish();
}

/// Fits the path with the effective road edges as its widths.
void set_speed_limits(Scenario& sc, Index given);

void build_path(Scenario& sc) {
  MatrixX<double> xy;
  VectorX<double> wr, wl;
  std::vector<int> lines;
  const bool csv = sc.path.source == PathSpec::Source::csv;
  if (csv) {
    PathCsvData<double> d;
    try {
      d = read_path_csv_file<double>(sc.path.csv_path, sc.path.scale);
    } catch (const std::exception& e) {
      std::string msg = e.what();
      if (msg.rfind("pathmpc: ", 0) == 0) msg = msg.substr(9);
      throw ScenarioError("path.csv", msg);
    }
    xy = d.xy;
    lines = d.line;
    sc.path_has_track_widths = d.has_widths;
    if (d.has_widths) {
      wr = d.width_right;
      wl = d.width_left;
    }
  } else {
    xy.resize(static_cast<Index>(sc.path.waypoints.size()), 2);
    for (std::size_t i = 0; i < sc.path.waypoints.size(); ++i) {
      xy(Index(i), 0) = sc.path.waypoints[i][0];
      xy(Index(i), 1) = sc.path.waypoints[i][1];
    }
    sc.path_has_track_widths = false;
  }
  const Index n = xy.rows();
  if (!sc.path_has_track_widths) {
    wr.setConstant(n, RoadSpec::kDefaultRoad);
    wl.setConstant(n, RoadSpec::kDefaultRoad);
  }
  if (sc.road.right_m) wr.setConstant(n, *sc.road.right_m);
  if (sc.road.left_m) wl.setConstant(n, *sc.road.left_m);
  try {
    sc.reference_path = ReferencePath<double>(xy, wr, wl, sc.path.closed);
  } catch (const InvalidPathError& e) {
    std::string msg = e.what();
    const std::string prefix = "pathmpc::ReferencePath: ";
    if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
    if (csv) {
      const Index w = e.waypoint();
      if (w >= 0 && w < Index(lines.size()))
        msg = fmt::format("{}:{}: {}", sc.path.csv_path, lines[std::size_t(w)], msg);
      else
        msg = fmt::format("{}: {}", sc.path.csv_path, msg);
      throw ScenarioError("path.csv", msg);
    }
    if (e.waypoint() >= 0)
      throw ScenarioError(fmt::format("path.waypoints[{}]", e.waypoint()), msg);
    throw ScenarioError("path.waypoints", msg);
  }
  set_speed_limits(sc, n);
}

// path.speed_limits_m_s: one per waypoint given (a closed path's repeated last waypoint, which
// the path drops, takes its limit along).
void set_speed_limits(Scenario& sc, Index given) {
  const std::vector<double>& lim = sc.path.speed_limits;
  if (lim.empty()) return;
  if (Index(lim.size()) != given)
    throw ScenarioError(
        "path.speed_limits_m_s",
        fmt::format("needs one limit per waypoint ({}), got {}", given, lim.size()));
  const Index kept = sc.reference_path.num_waypoints();
  VectorX<double> v(kept);
  for (Index i = 0; i < kept; ++i) v(i) = lim[std::size_t(i)];
  sc.reference_path.set_speed_limits(v);
}

void check_consistency(Scenario& sc) {
  const ReferencePath<double>& p = sc.reference_path;
  const double longest = limits::max_run_steps * sc.controller.sample_time;
  if (!(sc.simulation.max_time_s <= longest))
    throw ScenarioError("simulation.max_time_s",
                        fmt::format("must be <= {} x controller.sample_time_s = {} s (at most {} "
                                    "steps), got {}",
                                    std::int64_t(limits::max_run_steps), longest,
                                    std::int64_t(limits::max_run_steps), sc.simulation.max_time_s));
  if (!sc.start.from_pose && !p.closed() && !(sc.start.s_m >= 0 && sc.start.s_m <= p.length()))
    throw ScenarioError("start.s_m", fmt::format("must be in [0, {}] (the path's length), got {}",
                                                 p.length(), sc.start.s_m));
  if (sc.simulation.distance_m == 0 && !p.closed() && !sc.start.from_pose &&
      !(sc.start.s_m < p.length()))
    throw ScenarioError("simulation.distance_m",
                        "0 means \"to the end of the path\", but the start is at its end");
  const double inc = sc.controller.longitudinal.max_accel_increment;
  if (inc > 0 && inc < sc.vehicle.max_decel)
    throw ScenarioError("controller.max_accel_step_m_s2",
                        fmt::format("must be 0 or >= vehicle.max_decel_m_s2 ({}), got {}",
                                    sc.vehicle.max_decel, inc));
  if (sc.plant.noise_speed > 0 && !sc.controller.longitudinal.enabled)
    throw ScenarioError("simulation.noise.speed_m_s",
                        "needs controller.longitudinal: true (without it the speed is constant)");
  if (sc.start.speed_m_s && !sc.controller.longitudinal.enabled)
    throw ScenarioError("start.speed_m_s",
                        "needs controller.longitudinal: true (without it the speed is the "
                        "constant speed_m_s)");
  // Below min_speed every step() refuses (invalid_input): say so instead of running a car that
  // never steers. With longitudinal control any speed >= 0 works.
  if (!sc.controller.longitudinal.enabled && sc.speed_m_s < sc.controller.min_speed)
    throw ScenarioError("speed_m_s", fmt::format("must be >= controller.min_speed_m_s ({}), got {}",
                                                 sc.controller.min_speed, sc.speed_m_s));
}

/// The settings the tool derives from the scenario (docs/scenario-format.md "Settings the tool
/// derives"), applied to sc.controller and listed in sc.derived. Each is the library's default
/// or more, never less, so that the scenario's road and speed cannot defeat it.
void derive_settings(Scenario& sc) {
  const ControllerSettings<double> lib;
  ControllerSettings<double>& c = sc.controller;
  // The road edges are the path's widths (build_path): a projection must reach across the
  // widest road, or a car still on the road would be "too far from the path".
  const ReferencePath<double>& p = sc.reference_path;
  double widest = 0;
  for (Index i = 0; i <= p.num_segments(); ++i) {
    const double si = p.waypoint_s(i);
    widest = std::max({widest, p.width_left(si), p.width_right(si)});
  }
  c.projection.max_distance = std::max(lib.projection.max_distance, 1.5 * widest);
  // The local search must cover what the car travels between two projections, with room.
  const double travel = sc.speed_m_s * c.sample_time;
  c.projection.search_window = std::max(lib.projection.search_window, 4.0 * travel);
  // Room for every obstacle, so that set_obstacles() does not allocate.
  c.max_obstacles = std::max<Index>(lib.max_obstacles, Index(sc.obstacles.size()));
  sc.derived = {
      {"projection.max_distance", c.projection.max_distance, lib.projection.max_distance,
       fmt::format("max({}, 1.5 x the widest road half-width {} m)", lib.projection.max_distance,
                   widest)},
      {"projection.search_window", c.projection.search_window, lib.projection.search_window,
       fmt::format("max({}, 4 x speed_m_s x sample_time_s = 4 x {} m)",
                   lib.projection.search_window, travel)},
      {"max_obstacles", double(c.max_obstacles), double(lib.max_obstacles),
       fmt::format("max({}, the number of obstacles {})", lib.max_obstacles, sc.obstacles.size()),
       true}};
}

/// Where the parser is in the document, as a key path ("obstacles[1].x_m"), so that errors found
/// while parsing (a duplicate key, a number out of range, too deep a nesting) name their key.
class KeyTracker {
 public:
  /// Follows one parse event; throws ScenarioError for a duplicate key or too deep a nesting.
  void on(json::parse_event_t ev, const json& parsed) {
    using E = json::parse_event_t;
    switch (ev) {
      case E::object_start:
      case E::array_start:
        if (frames_.size() >= std::size_t(kMaxNesting))  // named by the key it starts under
          throw ScenarioError(key_path_without_indices(),
                              fmt::format("nested more than {} levels deep", kMaxNesting));
        frames_.push_back({ev == E::array_start, 0, {}, {}});
        break;
      case E::object_end:
      case E::array_end:
        if (!frames_.empty()) frames_.pop_back();
        next_element();
        break;
      case E::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          throw ScenarioError(path(), "duplicate key (each key may appear only once per object)");
        break;
      }
      case E::value:
        next_element();
        break;
    }
  }

  /// The key path of the value being parsed ("" at the top level).
  std::string path() const { return path_of(frames_.size()); }

 private:
  struct Frame {
    bool array;
    std::size_t index;           // arrays: the element being parsed
    std::string key;             // objects: the member being parsed
    std::set<std::string> keys;  // objects: the members seen
  };

  /// The path without the array indices at its end ("name" for name[0][0][0]).
  std::string key_path_without_indices() const {
    std::size_t n = frames_.size();
    while (n > 0 && frames_[n - 1].array) --n;
    return path_of(n);
  }
  std::string path_of(std::size_t count) const {
    std::string p;
    for (std::size_t i = 0; i < count; ++i) {
      const Frame& f = frames_[i];
      if (f.array)
        p += fmt::format("[{}]", f.index);
      else if (!f.key.empty())
        p += (p.empty() ? "" : ".") + replace_invalid_utf8(f.key);
    }
    return p;
  }
  void next_element() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
  }
  std::vector<Frame> frames_;
};

/// Text that is not JSON (as opposed to JSON with a bad value).
class JsonSyntaxError : public ScenarioError {
 public:
  explicit JsonSyntaxError(const std::string& message) : ScenarioError("", message) {}
};

/// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string json_message(const json::exception& e) {
  std::string what = e.what();
  const auto pos = what.find("] ");
  return pos == std::string::npos ? what : what.substr(pos + 2);
}

/// Parses JSON text, rejecting duplicate keys (nlohmann keeps the last one silently), numbers
/// outside the range of double and nesting deeper than kMaxNesting, each with its key path.
json parse_json(const std::string& text, const std::string& source) {
  KeyTracker tracker;
  const json::parser_callback_t cb = [&](int, json::parse_event_t ev, json& parsed) {
    tracker.on(ev, parsed);
    return true;
  };
  const std::string where = source.empty() ? "<string>" : replace_invalid_utf8(source);
  try {
    return json::parse(text, cb, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    throw JsonSyntaxError(fmt::format("{}: invalid JSON: {}", where, json_message(e)));
  } catch (const json::out_of_range& e) {  // a number beyond the range of double (1e400)
    throw ScenarioError(tracker.path(), fmt::format("number out of range: {}", json_message(e)));
  } catch (const json::exception& e) {
    throw ScenarioError(tracker.path(), fmt::format("invalid JSON: {}", json_message(e)));
  }
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::string cur;
  for (const char c : key) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

void apply_override(json& doc, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("", fmt::format("--set {}: expected KEY=VALUE", assignment));
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (!valid_utf8(key))
    throw ScenarioError(replace_invalid_utf8(key), "--set: the key is not valid UTF-8");
  json value;
  try {
    value = parse_json(text, "");
  } catch (const JsonSyntaxError&) {
    // A bare word that is not JSON is a string (nlohmann could not print invalid UTF-8).
    if (!valid_utf8(text)) throw ScenarioError(key, "--set: the value is not valid UTF-8");
    value = text;
  } catch (const ScenarioError& e) {  // a number out of range, too deep a nesting: this key's
    const std::string inner = e.key().empty() || e.key()[0] == '[' ? e.key() : "." + e.key();
    throw ScenarioError(key + inner, e.message());
  }
  json* node = &doc;
  const std::vector<std::string> parts = split_key(key);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) throw ScenarioError(key, "--set: empty component in the key");
    if (!node->is_object())
      throw ScenarioError(key, "--set: cannot set a member of a value that is not an object");
    if (i + 1 == parts.size()) {
      (*node)[parts[i]] = value;
    } else {
      if (!node->contains(parts[i])) (*node)[parts[i]] = json::object();
      node = &(*node)[parts[i]];
    }
  }
}

Scenario parse_document(const json& j, const std::string& base_dir, const std::string& source) {
  Scenario sc;
  sc.file = source;
  // A file name is bytes, a scenario name is text (it is written into summary.json).
  sc.name = source.empty() ? std::string("scenario")
                           : replace_invalid_utf8(fs::path(source).stem().string());
  Object top(j, "");
  top.string("name", sc.name);
  if (const json* v = top.get("vehicle")) parse_vehicle(Object(*v, "vehicle"), sc.vehicle);
  if (const json* v = top.get("path")) parse_path(Object(*v, "path"), sc.path, base_dir);
  if (const json* v = top.get("road")) parse_road(Object(*v, "road"), sc.road);
  if (const json* v = top.get("start")) parse_start(Object(*v, "start"), sc.start);
  top.number("speed_m_s", sc.speed_m_s, gt(0));
  if (const json* v = top.get("obstacles")) parse_obstacles(*v, sc.obstacles);
  if (const json* v = top.get("controller"))
    parse_controller(Object(*v, "controller"), sc.controller);
  PlantOverrides plant_overrides;
  if (const json* v = top.get("simulation"))
    parse_simulation(Object(*v, "simulation"), sc.simulation, sc.plant, plant_overrides);
  top.finish();
  // The plant is the controller's vehicle but for a mismatched wheelbase or steering lag.
  sc.plant.vehicle = sc.vehicle;
  if (plant_overrides.wheelbase) sc.plant.vehicle.wheelbase = *plant_overrides.wheelbase;
  if (plant_overrides.steer_time_constant)
    sc.plant.vehicle.steer_time_constant = *plant_overrides.steer_time_constant;
  sc.controller.longitudinal.cruise_speed = sc.speed_m_s;
  build_path(sc);
  check_consistency(sc);
  derive_settings(sc);
  return sc;
}

}  // namespace

double radians_from_degrees(double degrees) { return degrees * pi<double>() / 180.0; }

std::string safe_file_name(const std::string& name) {
  std::string out;
  for (const char c : name) {
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ||
                      c == '.' || c == '+' || c == '=' || c == ',';
    out += keep && static_cast<unsigned char>(c) < 0x80 ? c : '_';
  }
  if (out.empty() || out[0] == '.') out.insert(out.begin(), '_');  // never "", "." or ".."
  return out.size() > 100 ? out.substr(0, 100) : out;
}

double Scenario::run_distance(double start_s) const {
  if (simulation.distance_m > 0) return simulation.distance_m;
  if (reference_path.closed()) return reference_path.length();
  return std::max(0.0, reference_path.length() - start_s);
}

Scenario parse_scenario(const std::string& json_text, const std::string& base_dir,
                        const std::string& source) {
  return parse_document(parse_json(json_text, source), base_dir, source);
}

Scenario load_scenario(const std::string& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError("", fmt::format("cannot open scenario file '{}'", file));
  std::string text;
  try {  // at most limits::max_file_bytes: /dev/zero or a pipe stops there
    text = pathmpc::detail::read_bounded(in, fmt::format("scenario file '{}'", file));
  } catch (const std::runtime_error& e) {
    throw ScenarioError("", e.what());
  }
  json doc = parse_json(text, file);
  for (const std::string& o : overrides) apply_override(doc, o);
  std::string base = fs::path(file).parent_path().string();
  if (base.empty()) base = ".";
  return parse_document(doc, base, file);
}

namespace {

json vehicle_json(const Scenario& sc) {
  const VehicleParameters<double>& v = sc.vehicle;
  json j = {{"wheelbase_m", v.wheelbase},
            {"width_m", v.width},
            {"length_m", v.length},
            {"rear_overhang_m", v.rear_overhang},
            {"max_steer_deg", degrees_for_json(v.max_steer)},
            {"max_steer_rate_deg_s", degrees_for_json(v.max_steer_rate)},
            {"steer_time_constant_s", v.steer_time_constant},
            {"max_accel_m_s2", v.max_accel},
            {"max_decel_m_s2", v.max_decel}};
  if (std::isfinite(v.max_lat_accel)) j["max_lat_accel_m_s2"] = v.max_lat_accel;
  return j;
}

json path_json(const PathSpec& p) {
  json j;
  if (p.source == PathSpec::Source::csv) {
    j = {{"csv", p.csv_path}, {"closed", p.closed}, {"scale", p.scale}};
  } else {
    json pts = json::array();
    for (const auto& pt : p.waypoints) pts.push_back({pt[0], pt[1]});
    j = {{"waypoints", pts}, {"closed", p.closed}};
  }
  if (!p.speed_limits.empty()) {
    json lim = json::array();
    for (const double v : p.speed_limits) lim.push_back(std::isfinite(v) ? json(v) : json(nullptr));
    j["speed_limits_m_s"] = lim;
  }
  return j;
}

json start_json(const StartSpec& s) {
  if (s.from_pose) {
    json j = {{"pose", {{"x_m", s.x_m}, {"y_m", s.y_m}, {"yaw_deg", s.yaw_deg}}}};
    if (s.speed_m_s) j["speed_m_s"] = *s.speed_m_s;
    return j;
  }
  json j = {{"s_m", s.s_m}, {"e_y_m", s.e_y_m}, {"e_psi_deg", s.e_psi_deg}};
  if (s.speed_m_s) j["speed_m_s"] = *s.speed_m_s;
  return j;
}

json controller_json(const ControllerSettings<double>& c) {
  const CostWeights<double>& w = c.weights;
  const CorridorSettings<double>& k = c.corridor;
  return {{"sample_time_s", c.sample_time},
          {"horizon", c.horizon},
          {"weights",
           {{"e_y", w.e_y},
            {"e_psi", w.e_psi},
            {"steer", w.steer},
            {"steer_rate", w.steer_rate},
            {"slack", w.slack_linear},
            {"slack_quadratic", w.slack_quadratic},
            {"terminal_e_y", w.terminal_e_y},
            {"terminal_e_psi", w.terminal_e_psi},
            {"speed", w.speed},
            {"accel", w.accel},
            {"accel_rate", w.accel_rate}}},
          {"max_steer_step_rad", c.max_steer_increment},
          {"linearization", to_string(c.linearisation)},
          {"discretization", to_string(c.discretisation)},
          {"safety_margin_m", c.safety_margin},
          {"delay_steps", c.delay_steps},
          {"steer_reference_from_curvature", c.steer_reference_from_curvature},
          {"max_qp_iterations", c.qp.max_iterations},
          {"min_speed_m_s", c.min_speed},
          {"longitudinal", c.longitudinal.enabled},
          {"stage_length_m", c.longitudinal.stage_length},
          {"max_accel_step_m_s2", c.longitudinal.max_accel_increment},
          {"corridor",
           {{"turn_weight", k.turn_weight},
            {"relevance_distance_m", k.relevance_distance},
            {"preview_distance_m", k.preview_distance},
            {"preview_clearance_m", k.preview_clearance},
            {"center_tolerance_m", k.center_tolerance},
            {"boundary_samples", k.boundary_samples},
            {"match_tolerance_m", k.match_tolerance},
            {"use_path_widths", k.use_path_widths}}}};
}

json simulation_json(const Scenario& sc) {
  const sim::PlantSettings<double>& p = sc.plant;
  return {{"distance_m", sc.simulation.distance_m},
          {"max_time_s", sc.simulation.max_time_s},
          {"measure_steering", sc.simulation.measure_steering},
          {"delay_steps", p.delay_steps},
          {"plant_wheelbase_m", p.vehicle.wheelbase},
          {"plant_steer_time_constant_s", p.vehicle.steer_time_constant},
          {"plant_accel_time_constant_s", p.accel_time_constant},
          {"stop_time_s", sc.simulation.stop_time_s},
          {"noise",
           {{"e_y_m", p.noise_lateral},
            {"yaw_deg", degrees_for_json(p.noise_yaw)},
            {"speed_m_s", p.noise_speed},
            {"seed", p.seed}}}};
}

}  // namespace

std::string scenario_to_json(const Scenario& sc, int indent) {
  json j;
  j["name"] = sc.name;
  j["vehicle"] = vehicle_json(sc);
  j["path"] = path_json(sc.path);
  j["road"] = json::object();
  if (sc.road.left_m) j["road"]["left_m"] = *sc.road.left_m;
  if (sc.road.right_m) j["road"]["right_m"] = *sc.road.right_m;
  j["start"] = start_json(sc.start);
  j["speed_m_s"] = sc.speed_m_s;
  j["obstacles"] = json::array();
  for (const ObstacleSpec& o : sc.obstacles) {
    j["obstacles"].push_back({{"x_m", o.x_m},
                              {"y_m", o.y_m},
                              {"length_m", o.length_m},
                              {"width_m", o.width_m},
                              {"yaw_deg", o.yaw_deg}});
    if (o.appear_time_s > 0) j["obstacles"].back()["appear_time_s"] = o.appear_time_s;
  }
  j["controller"] = controller_json(sc.controller);
  j["simulation"] = simulation_json(sc);
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

}  // namespace tools
}  // namespace pathmpc
