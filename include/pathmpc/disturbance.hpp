// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file disturbance.hpp
/// The constant disturbances of the lateral dynamics that the offset-free controller estimates
/// and predicts with (docs/formulation.md §20): a steering offset and a lateral drift.

#include <pathmpc/settings_table.hpp>

#include <array>

namespace pathmpc {

/// Constant disturbances on the lateral dynamics (docs/formulation.md §20, Eq. (20.1)). Zero is
/// the model without them.
template <typename Scalar>
struct Disturbance {
  /// d_delta [rad]: the road wheels steer at the wheel angle plus this (a steering sensor's zero,
  /// the alignment, a road crown: the effect of a constant steering error)
  Scalar steer_offset{0};
  /// d_y [rad]: the lateral offset grows by this per metre of path beyond the model's rate, the
  /// angle between the rear axle's velocity and its heading that the model misses (tyre slip,
  /// a road bank, a heading sensor's offset)
  Scalar lateral_drift{0};
};

/// What the disturbance estimator did at a step (StepResult::disturbance_status).
enum class DisturbanceStatus {
  off,       ///< the estimator is off (DisturbanceSettings::enabled false)
  updated,   ///< the estimate was updated from this measurement
  frozen,    ///< held: below min_speed, while manoeuvring (the steering faster than
             ///< steady_steer_rate or an obstacle shaping the plan, and the calm time after), or
             ///< no prediction to compare with (the first step, after reset(), set_path(), a
             ///< fallback, a projection failure or invalid input)
  rejected,  ///< held: the measurement's innovation failed the gate (a jump, not a disturbance)
  clamped,   ///< updated, and an estimate beyond its bound was clamped to it
};

/// The enumerator's name ("off", "updated", "frozen", "rejected", "clamped").
inline const char* to_string(DisturbanceStatus s) {
  switch (s) {
    case DisturbanceStatus::off:
      return "off";
    case DisturbanceStatus::updated:
      return "updated";
    case DisturbanceStatus::frozen:
      return "frozen";
    case DisturbanceStatus::rejected:
      return "rejected";
    case DisturbanceStatus::clamped:
      return "clamped";
  }
  return "?";
}

/// The choices of DisturbanceStatus (settings_table.hpp).
template <>
struct EnumValues<DisturbanceStatus> {
  /// Every value, in the order Python lists them.
  static constexpr std::array<DisturbanceStatus, 5> values{
      DisturbanceStatus::off, DisturbanceStatus::updated, DisturbanceStatus::frozen,
      DisturbanceStatus::rejected, DisturbanceStatus::clamped};
};

}  // namespace pathmpc
