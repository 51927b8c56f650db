// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file tools/thesis_requirements.hpp
/// The acceptance requirements of the reference thesis (Hatem 2018, its §I-A), the one place
/// where their thresholds are written. tests/test_closed_loop.cpp checks its runs with them, and
/// pathmpc-thesis-check (tools/thesis_check.cpp) checks the pathmpc-sim runs of the scenario
/// files with them (the ctests pathmpc_sim:*:thesis in tools/CMakeLists.txt).
///
/// Header-only and free of fmt and JSON, so that the unit tests can include it as they are.

#include <pathmpc/sim/metrics.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace pathmpc {
namespace tools {
namespace thesis {

/// [m] the initial lateral offset of the thesis's recovery runs.
constexpr double kRecoveryOffset_m = 0.4;
/// [m] settling distance <= 2 x the initial offset.
constexpr double kMaxSettlingDistance_m = 2 * kRecoveryOffset_m;
/// [m] overshoot across the path (after the recovery, or after the obstacles) <= 0.07 m.
constexpr double kMaxOvershoot_m = 0.07;
/// [m] every obstacle is passed without collision: clearance >= 0 ...
constexpr double kMinClearance_m = 0.0;
/// [m] ... and no farther than 0.07 m from it.
constexpr double kMaxClearance_m = 0.07;
/// [us] one controller step must fit the 50 ms sample of the thesis's 20 Hz loop.
constexpr double kStepTimeBudget_us = 50000.0;

/// One requirement applied to one run: its name, whether it is met, and the measured value.
struct Check {
  std::string requirement;
  bool met{false};
  double value{0};
};

/// Requirement (1), recovery from an initial offset of kRecoveryOffset_m: completed, settled
/// within kMaxSettlingDistance_m (never settled: not met, value -1), overshoot <=
/// kMaxOvershoot_m.
inline std::vector<Check> recovery_checks(const sim::Metrics<double>& m) {
  const bool settled = m.settling_distance_m.has_value();
  return {
      {"completed", m.completed, m.completed ? 1.0 : 0.0},
      {"settling distance <= 0.8 m", settled && *m.settling_distance_m <= kMaxSettlingDistance_m,
       settled ? *m.settling_distance_m : -1.0},
      {"overshoot <= 0.07 m", m.overshoot_m <= kMaxOvershoot_m, m.overshoot_m},
  };
}

/// Requirement (2), passing obstacles: completed, no collision, every clearance in
/// [kMinClearance_m, kMaxClearance_m] (a run without obstacles does not meet it), overshoot <=
/// kMaxOvershoot_m. Collision and clearance are the vehicle's body's (Metrics::collisions,
/// min/max_clearance_m; docs/conventions.md), not the rear-axle centre's.
inline std::vector<Check> obstacle_checks(const sim::Metrics<double>& m) {
  const bool measured = m.min_clearance_m.has_value() && m.max_clearance_m.has_value();
  return {
      {"completed", m.completed, m.completed ? 1.0 : 0.0},
      {"no collision", m.collisions == 0, double(m.collisions)},
      {"smallest clearance >= 0 m", measured && *m.min_clearance_m >= kMinClearance_m,
       measured ? *m.min_clearance_m : -1.0},
      {"largest clearance <= 0.07 m", measured && *m.max_clearance_m <= kMaxClearance_m,
       measured ? *m.max_clearance_m : -1.0},
      {"overshoot <= 0.07 m", m.overshoot_m <= kMaxOvershoot_m, m.overshoot_m},
  };
}

/// True when every check is met.
inline bool all_met(const std::vector<Check>& checks) {
  for (const Check& c : checks)
    if (!c.met) return false;
  return true;
}

/// True when `candidate` meets every requirement that `reference` meets (the same list of
/// checks, e.g. both from obstacle_checks()): "no worse" for the thesis's comparison of the
/// moving against the fixed linearisation.
inline bool no_worse(const std::vector<Check>& reference, const std::vector<Check>& candidate) {
  if (reference.size() != candidate.size()) return false;
  for (std::size_t i = 0; i < reference.size(); ++i)
    if (reference[i].met && !candidate[i].met) return false;
  return true;
}

}  // namespace thesis
}  // namespace tools
}  // namespace pathmpc
