// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
//
// pathmpc-thesis-check: checks what pathmpc-sim wrote (DIR/summary.json, DIR/log.csv) against
// the thesis's requirements of thesis_requirements.hpp, so that the ctests of the scenario files
// use the same thresholds as tests/test_closed_loop.cpp. Test-only; not installed.
//
//   pathmpc-thesis-check recovery DIR                     requirement (1)
//   pathmpc-thesis-check obstacles DIR                    requirement (2)
//   pathmpc-thesis-check no-worse obstacles|recovery REFERENCE_DIR CANDIDATE_DIR
//   pathmpc-thesis-check steering-weight DIR_Q4_0 DIR_Q4_0.1 DIR_Q4_0.5   (thesis Fig. 6)
//   pathmpc-thesis-check race DIR                         a lap with obstacles and track edges
//
// Prints one line per check; exit status 0 when every check holds, 1 when one does not, 2 for
// bad arguments or unreadable files.
#include "thesis_requirements.hpp"

#include <pathmpc/detail/read_bounded.hpp>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using pathmpc::sim::Metrics;
using pathmpc::tools::thesis::Check;
namespace thesis = pathmpc::tools::thesis;
using json = nlohmann::json;

json read_json(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open '" + file + "'");
  return json::parse(pathmpc::detail::read_bounded(in, "'" + file + "'"));
}

std::optional<double> optional_number(const json& j, const char* key) {
  if (j.at(key).is_null()) return std::nullopt;
  return j.at(key).get<double>();
}

// The figures the requirements look at, from pathmpc-sim's DIR/summary.json.
Metrics<double> read_summary(const std::string& dir) {
  const json j = read_json(dir + "/summary.json");
  Metrics<double> m;
  m.completed = j.at("completed").get<bool>();
  m.termination = j.at("termination").get<std::string>();
  m.collisions = j.at("collisions").get<pathmpc::Index>();
  m.reference_point_collisions = j.at("reference_point_collisions").get<pathmpc::Index>();
  m.settling_distance_m = optional_number(j, "settling_distance_m");
  m.overshoot_m = j.at("overshoot_m").get<double>();
  m.max_abs_e_y_m = j.at("max_abs_e_y_m").get<double>();
  m.min_clearance_m = optional_number(j, "min_clearance_m");
  m.max_clearance_m = optional_number(j, "max_clearance_m");
  m.road_departure = j.at("road_departure").get<bool>();
  m.min_road_margin_m = optional_number(j, "min_road_margin_m");
  m.step_time_median_us = j.at("step_time_median_us").get<double>();
  return m;
}

// Prints "  [ ok ] what (value)" or "  [FAIL] ..." per check; true when all are met.
bool report(const std::string& run, const std::vector<Check>& checks) {
  for (const Check& c : checks)
    fmt::print("  [{}] {}: {} ({:.6g})\n", c.met ? " ok " : "FAIL", run, c.requirement, c.value);
  return thesis::all_met(checks);
}

std::vector<Check> requirement_checks(const std::string& which, const Metrics<double>& m) {
  if (which == "recovery") return thesis::recovery_checks(m);
  if (which == "obstacles") return thesis::obstacle_checks(m);
  throw std::invalid_argument("unknown requirement '" + which + "' (recovery or obstacles)");
}

bool check_no_worse(const std::string& which, const std::string& ref_dir,
                    const std::string& cand_dir) {
  const auto ref = requirement_checks(which, read_summary(ref_dir));
  const auto cand = requirement_checks(which, read_summary(cand_dir));
  report(ref_dir, ref);
  report(cand_dir, cand);
  const bool ok = thesis::no_worse(ref, cand);
  fmt::print("  [{}] {} meets every requirement that {} meets\n", ok ? " ok " : "FAIL", cand_dir,
             ref_dir);
  return ok;
}

// Thesis Fig. 6: without a steering weight the car oscillates more than with Q4 = 0.1, and too
// large a weight (0.5) settles slower than 0.1 ("oscillations although with longer periods").
bool check_steering_weight(const std::string& q0, const std::string& q01, const std::string& q05) {
  const Metrics<double> m0 = read_summary(q0), m01 = read_summary(q01), m05 = read_summary(q05);
  const double never = 1e9;  // a run that never settles settles slowest
  return report(
      "Q4 sweep",
      {{"Q4 = 0 completed", m0.completed, m0.completed ? 1.0 : 0.0},
       {"Q4 = 0.1 completed", m01.completed, m01.completed ? 1.0 : 0.0},
       {"Q4 = 0.5 completed", m05.completed, m05.completed ? 1.0 : 0.0},
       {"Q4 = 0 overshoots more than Q4 = 0.1", m0.overshoot_m > m01.overshoot_m,
        m0.overshoot_m - m01.overshoot_m},
       {"Q4 = 0.5 settles later than Q4 = 0.1",
        m05.settling_distance_m.value_or(never) > m01.settling_distance_m.value_or(never),
        m05.settling_distance_m.value_or(never) - m01.settling_distance_m.value_or(never)}});
}

// A lap of a race track: completed, no collision of the body or of the reference point, every
// body corner between the track edges at every sample (pathmpc-sim's road: the scenario's track
// widths; null without them, which fails), the median step within the thesis's sample time.
bool check_race(const std::string& dir) {
  const Metrics<double> m = read_summary(dir);
  const bool measured = m.min_road_margin_m.has_value();
  return report(dir,
                {{"completed", m.completed, m.completed ? 1.0 : 0.0},
                 {"no body collision", m.collisions == 0, double(m.collisions)},
                 {"no reference-point collision", m.reference_point_collisions == 0,
                  double(m.reference_point_collisions)},
                 {"body corners between the track edges [m]", measured && !m.road_departure,
                  measured ? *m.min_road_margin_m : -1.0},
                 {"median step within the 50 ms sample [us]",
                  m.step_time_median_us <= thesis::kStepTimeBudget_us, m.step_time_median_us}});
}

bool run(const std::vector<std::string>& a) {
  const std::string mode = a.empty() ? "" : a[0];
  if ((mode == "recovery" || mode == "obstacles") && a.size() == 2)
    return report(a[1], requirement_checks(mode, read_summary(a[1])));
  if (mode == "no-worse" && a.size() == 4) return check_no_worse(a[1], a[2], a[3]);
  if (mode == "steering-weight" && a.size() == 4) return check_steering_weight(a[1], a[2], a[3]);
  if (mode == "race" && a.size() == 2) return check_race(a[1]);
  throw std::invalid_argument(
      "usage: pathmpc-thesis-check recovery|obstacles DIR | no-worse "
      "KIND REF CAND | steering-weight Q0 Q01 Q05 | race DIR");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(std::vector<std::string>(argv + 1, argv + argc)) ? 0 : 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "pathmpc-thesis-check: {}\n", e.what());
    return 2;
  }
}
