// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// The outputs of `pathmpc-montecarlo` (montecarlo.hpp): scenes.csv, summary.json and the
// properties that --fail-on asserts. Columns and keys are documented in docs/montecarlo.md.
#include "montecarlo.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace pathmpc {
namespace tools {
namespace montecarlo {
namespace {

using json = nlohmann::ordered_json;

std::string length_text(double v) { return std::isfinite(v) ? fmt::format("{:.6f}", v) : ""; }
std::string optional_text(const std::optional<double>& v) { return v ? length_text(*v) : ""; }
const char* bool_text(bool b) { return b ? "true" : "false"; }

/// CSV quoting: the termination text is free text.
std::string quoted(const std::string& text) {
  std::string q = "\"";
  for (char c : text) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

const char* estimator_text(bool on) { return on ? "on" : "off"; }

const char* tyre_text(sim::TyreModel t) {
  return t == sim::TyreModel::magic_formula ? "magic_formula" : "linear";
}

/// The surprise class's columns (empty in the other classes).
std::string surprise_columns(const SceneOutcome& o) {
  if (!o.surprise) return fmt::format("{},,,,,,,", o.scene.surprise_kind);
  const SurpriseOutcome& u = *o.surprise;
  return fmt::format("{},{:.6f},{:.6f},{},{},{:.6f},{},{}", o.scene.surprise_kind, u.distance_m,
                     u.speed_m_s, bool_text(u.stop_exists), optional_text(u.impact_speed_m_s),
                     u.impact_speed_bound_m_s, u.emergency_steps, bool_text(u.failure));
}

std::string csv_row(const SceneOutcome& o, bool timings) {
  const Scene& s = o.scene;
  auto count = [&o](const char* status) {
    const auto it = o.status_counts.find(status);
    return it == o.status_counts.end() ? Index(0) : it->second;
  };
  return fmt::format(
      "{},{},{:.3f},{:.3f},{:.3f},{},{:.3f},{:.6f},{:.6f},{},{},{},{},{:.6f},{:.6f},{},{},{},{},{},"
      "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{:.6f},{:.6f},{:.6f},{:.3f},{:.6f},{:.6f},{}\n",
      to_string(s.mismatch), s.seed, s.speed_m_s, s.road_left_m, s.road_right_m, s.obstacles,
      s.distance_m, s.wheelbase_error_pct, s.steer_time_constant_s, bool_text(s.lag_declared),
      s.plant_delay_steps, s.controller_delay_steps,
      bool_text(s.controller_delay_steps == s.plant_delay_steps), s.noise_e_y_m, s.noise_yaw_deg,
      bool_text(o.completed), quoted(o.termination), o.body_collisions, o.reference_collisions,
      optional_text(o.body_clearance_m), optional_text(o.reference_clearance_m),
      bool_text(o.body_road_departure), length_text(o.road.body_m),
      bool_text(o.reference_road_departure), length_text(o.road.reference_m), bool_text(o.nan),
      o.steps, count("optimal"), count("relaxed"), count("suboptimal"), o.unusable_steps,
      timings ? fmt::format("{:.2f}", o.solve_time_max_us) : std::string(), surprise_columns(o),
      to_string(s.vehicle), s.tyre ? tyre_text(*s.tyre) : "", o.max_abs_e_y_m, o.peak_grip_usage,
      o.peak_lat_accel_m_s2, o.time_s, o.end_e_y_m, s.steer_offset_deg,
      estimator_text(s.estimator));
}

/// Rounded to 1 um (lengths) so the JSON reads well; null for none / non-finite.
json length_json(double v) {
  if (!std::isfinite(v)) return nullptr;
  return std::strtod(fmt::format("{:.6f}", v).c_str(), nullptr);
}
json optional_json(const std::optional<double>& v) { return v ? length_json(*v) : json(nullptr); }
json rate_json(Index n, Index total) {
  return total ? json(std::round(1e6 * double(n) / double(total)) / 1e6) : json(nullptr);
}

/// The surprise class's figures (docs/montecarlo.md, "The surprise class"); null without
/// surprise scenes.
json surprise_json(const std::vector<const SceneOutcome*>& group) {
  Index scenes = 0, with_stop = 0, hit_with_stop = 0, without_stop = 0, emergency_without = 0;
  Index hits = 0, over_bound = 0, failures = 0;
  double excess = -infinity<double>();
  for (const SceneOutcome* o : group) {
    if (!o->surprise) continue;
    const SurpriseOutcome& u = *o->surprise;
    ++scenes;
    const bool hit = u.impact_speed_m_s.has_value();
    hits += hit ? 1 : 0;
    if (u.stop_exists) {
      ++with_stop;
      hit_with_stop += hit ? 1 : 0;
    } else {
      ++without_stop;
      emergency_without += u.emergency_steps > 0 ? 1 : 0;
    }
    if (hit) {
      excess = std::max(excess, *u.impact_speed_m_s - (u.impact_speed_bound_m_s - 0.05));
      over_bound += *u.impact_speed_m_s > u.impact_speed_bound_m_s ? 1 : 0;
    }
    failures += u.failure ? 1 : 0;
  }
  if (scenes == 0) return nullptr;
  json j;
  j["scenes"] = scenes;
  j["scenes_stop_exists"] = with_stop;
  j["collisions_where_stop_exists"] = hit_with_stop;
  j["scenes_no_stop"] = without_stop;
  j["emergency_braking_where_no_stop"] = emergency_without;
  j["collisions"] = hits;
  j["impact_speed_over_bound"] = over_bound;
  // The largest impact speed above braking at max_decel from the first step (without the
  // 0.05 m/s allowance); null without contact.
  j["max_impact_speed_excess_m_s"] = length_json(excess);
  j["failures"] = failures;
  j["failure_rate"] = rate_json(failures, scenes);
  return j;
}

/// The accel_lag classes' figures (docs/montecarlo.md, "The accel_lag classes"): how many scenes
/// ended stopped, the body collisions, and the stop clearance's error against the safety margin
/// (the goal: within 2 cm) with the worst seeds; null without such scenes.
json accel_lag_json(const std::vector<const SceneOutcome*>& group) {
  Index scenes = 0, stopped = 0, collisions = 0, outside = 0;
  double safety_margin = 0;
  double worst_error = 0, lowest = infinity<double>(), highest = -infinity<double>();
  std::vector<const SceneOutcome*> ranked;
  for (const SceneOutcome* o : group) {
    if (o->scene.mismatch != MismatchClass::accel_lag &&
        o->scene.mismatch != MismatchClass::accel_lag_unmodelled)
      continue;
    ++scenes;
    safety_margin = o->scene.safety_margin_m;  // the generator's: one per batch
    collisions += o->body_collisions > 0 ? 1 : 0;
    if (!o->stop_clearance_m) {
      ++outside;  // no stop: counts as outside the goal
      continue;
    }
    ++stopped;
    const double c = *o->stop_clearance_m, error = std::abs(c - safety_margin);
    lowest = std::min(lowest, c);
    highest = std::max(highest, c);
    worst_error = std::max(worst_error, error);
    outside += error > 0.02 ? 1 : 0;
    ranked.push_back(o);
  }
  if (scenes == 0) return nullptr;
  std::stable_sort(ranked.begin(), ranked.end(), [&](const SceneOutcome* a, const SceneOutcome* b) {
    return std::abs(*a->stop_clearance_m - safety_margin) >
           std::abs(*b->stop_clearance_m - safety_margin);
  });
  json worst = json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(10, ranked.size()); ++i)
    worst.push_back({{"class", to_string(ranked[i]->scene.mismatch)},
                     {"seed", ranked[i]->scene.seed},
                     {"accel_time_constant_s", ranked[i]->scene.accel_time_constant_s},
                     {"speed_m_s", ranked[i]->scene.speed_m_s},
                     {"stop_clearance_m", optional_json(ranked[i]->stop_clearance_m)}});
  json j;
  j["scenes"] = scenes;
  j["stopped"] = stopped;
  j["body_collision_scenes"] = collisions;
  j["safety_margin_m"] = safety_margin;
  j["min_stop_clearance_m"] = length_json(lowest);
  j["max_stop_clearance_m"] = length_json(highest);
  j["max_abs_stop_error_m"] = stopped ? length_json(worst_error) : json(nullptr);
  j["scenes_outside_2cm"] = outside;  // |stop clearance - margin| > 0.02 m, or no stop
  j["worst_by_stop_error"] = worst;
  return j;
}

/// The dynamic classes' figures (docs/montecarlo.md, "The dynamic classes"): the tracking and
/// the grip, per vehicle size; null without dynamic scenes.
json dynamic_json(const std::vector<const SceneOutcome*>& group) {
  json j = json::object();
  for (VehicleSize size : {VehicleSize::small, VehicleSize::full}) {
    Index n = 0, clean = 0;
    double e_y = 0, grip = 0, lat = 0, time = 0;
    for (const SceneOutcome* o : group) {
      if (!o->scene.tyre || o->scene.vehicle != size) continue;
      ++n;
      clean += o->completed && o->body_collisions == 0 && !o->body_road_departure && !o->nan &&
                       o->error.empty()
                   ? 1
                   : 0;
      e_y = std::max(e_y, o->max_abs_e_y_m);
      grip = std::max(grip, o->peak_grip_usage);
      lat = std::max(lat, o->peak_lat_accel_m_s2);
      time += o->time_s;
    }
    if (n == 0) continue;
    j[to_string(size)] = {{"scenes", n},
                          {"clean_scenes", clean},
                          {"max_abs_e_y_m", length_json(e_y)},
                          {"peak_grip_usage", length_json(grip)},
                          {"peak_lat_accel_m_s2", length_json(lat)},
                          {"simulated_time_s", std::round(1e3 * time) / 1e3}};
  }
  return j.empty() ? json(nullptr) : j;
}

/// Counts, rates, extremes and the worst seeds of a group of outcomes.
json group_json(const std::vector<const SceneOutcome*>& group, bool timings) {
  json j;
  const Index n = static_cast<Index>(group.size());
  j["scenes"] = n;
  // --estimator: "off" or "on" for the group's scenes ("mixed" for outcomes of two batches)
  Index estimated = 0;
  for (const SceneOutcome* o : group) estimated += o->scene.estimator ? 1 : 0;
  j["estimator"] = estimated == 0 ? "off" : estimated == n ? "on" : "mixed";
  for (Property p : all_properties()) {
    Index k = 0;
    for (const SceneOutcome* o : group) k += shows(*o, p) ? 1 : 0;
    j[fmt::format("{}_scenes", to_string(p))] = k;
    j[fmt::format("{}_rate", to_string(p))] = rate_json(k, n);
  }
  double body = infinity<double>(), reference = infinity<double>();
  double body_road = infinity<double>(), wall = 0;
  Index obstacles = 0;
  for (const SceneOutcome* o : group) {
    if (o->body_clearance_m) body = std::min(body, *o->body_clearance_m);
    if (o->reference_clearance_m) reference = std::min(reference, *o->reference_clearance_m);
    body_road = std::min(body_road, o->road.body_m);
    wall += o->wall_time_s;
    obstacles += o->scene.obstacles;
  }
  j["obstacles"] = obstacles;
  j["min_body_clearance_m"] = length_json(body);
  j["min_reference_clearance_m"] = length_json(reference);
  j["min_body_road_margin_m"] = length_json(body_road);
  j["wall_time_per_scene_s"] =
      timings && n ? json(std::round(1e4 * wall / double(n)) / 1e4) : json(nullptr);
  // The 10 worst by body clearance (scenes without obstacles have none and are left out).
  std::vector<const SceneOutcome*> ranked;
  for (const SceneOutcome* o : group)
    if (o->body_clearance_m) ranked.push_back(o);
  std::stable_sort(ranked.begin(), ranked.end(), [](const SceneOutcome* a, const SceneOutcome* b) {
    return *a->body_clearance_m < *b->body_clearance_m;
  });
  json worst = json::array();
  for (std::size_t i = 0; i < std::min<std::size_t>(10, ranked.size()); ++i) {
    const SceneOutcome& o = *ranked[i];
    worst.push_back({{"class", to_string(o.scene.mismatch)},
                     {"seed", o.scene.seed},
                     {"body_clearance_m", optional_json(o.body_clearance_m)},
                     {"reference_clearance_m", optional_json(o.reference_clearance_m)},
                     {"body_road_margin_m", length_json(o.road.body_m)},
                     {"termination", o.termination}});
  }
  j["worst_by_body_clearance"] = worst;
  if (json u = surprise_json(group); !u.is_null()) j["surprise"] = u;
  if (json d = dynamic_json(group); !d.is_null()) j["dynamic"] = d;
  if (json a = accel_lag_json(group); !a.is_null()) j["accel_lag"] = a;
  return j;
}

}  // namespace

std::string scenes_csv(const std::vector<SceneOutcome>& outcomes, bool timings) {
  std::string csv =
      "class,seed,speed_m_s,road_left_m,road_right_m,obstacles,distance_m,wheelbase_error_pct,"
      "steer_time_constant_s,lag_declared,plant_delay_steps,controller_delay_steps,delay_declared,"
      "noise_e_y_m,"
      "noise_yaw_deg,completed,termination,body_collisions,reference_collisions,"
      "body_clearance_min_m,reference_clearance_min_m,body_road_departure,body_road_margin_min_m,"
      "reference_road_departure,reference_road_margin_min_m,nan,steps,steps_optimal,"
      "steps_relaxed,steps_suboptimal,steps_unusable,solve_time_max_us,surprise_kind,"
      "surprise_distance_m,surprise_speed_m_s,stop_exists,impact_speed_m_s,"
      "impact_speed_bound_m_s,steps_emergency,surprise_failure,vehicle,tyre,max_abs_e_y_m,"
      "peak_grip_usage,peak_lat_accel_m_s2,time_s,end_e_y_m,steer_offset_deg,estimator\n";
  for (const SceneOutcome& o : outcomes) csv += csv_row(o, timings);
  return csv;
}

std::string summary_json(const std::vector<SceneOutcome>& outcomes, const std::string& command_line,
                         bool timings, int indent) {
  json j;
  j["command_line"] = command_line;
  json classes = json::object();
  for (MismatchClass c : all_classes()) {
    std::vector<const SceneOutcome*> group;
    for (const SceneOutcome& o : outcomes)
      if (o.scene.mismatch == c) group.push_back(&o);
    if (!group.empty()) classes[to_string(c)] = group_json(group, timings);
  }
  j["classes"] = classes;
  std::vector<const SceneOutcome*> all;
  for (const SceneOutcome& o : outcomes) all.push_back(&o);
  j["overall"] = group_json(all, timings);
  return j.dump(indent) + "\n";
}

const std::vector<Property>& all_properties() {
  static const std::vector<Property> properties{
      Property::body_collision,      Property::reference_collision,
      Property::body_road_departure, Property::reference_road_departure,
      Property::incomplete,          Property::nan,
      Property::unusable_status,     Property::error,
      Property::surprise_failure};
  return properties;
}

const char* to_string(Property p) {
  switch (p) {
    case Property::body_collision:
      return "body_collision";
    case Property::reference_collision:
      return "reference_collision";
    case Property::body_road_departure:
      return "road_departure";
    case Property::reference_road_departure:
      return "reference_road_departure";
    case Property::incomplete:
      return "incomplete";
    case Property::nan:
      return "nan";
    case Property::unusable_status:
      return "unusable_status";
    case Property::error:
      return "error";
    case Property::surprise_failure:
      return "surprise_failure";
  }
  return "unknown";
}

std::optional<Property> parse_property(const std::string& name) {
  for (Property p : all_properties())
    if (name == to_string(p)) return p;
  return std::nullopt;
}

bool shows(const SceneOutcome& o, Property p) {
  switch (p) {
    case Property::body_collision:
      return o.body_collisions > 0;
    case Property::reference_collision:
      return o.reference_collisions > 0;
    case Property::body_road_departure:
      return o.body_road_departure;
    case Property::reference_road_departure:
      return o.reference_road_departure;
    case Property::incomplete:
      return !o.completed;
    case Property::nan:
      return o.nan;
    case Property::unusable_status:
      return o.unusable_steps > 0;
    case Property::error:
      return !o.error.empty();
    case Property::surprise_failure:
      return o.surprise && o.surprise->failure;
  }
  return false;
}

}  // namespace montecarlo
}  // namespace tools
}  // namespace pathmpc
