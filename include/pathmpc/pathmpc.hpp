// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file pathmpc.hpp
/// Umbrella header: every public pathmpc header of the core (Eigen only). The optional
/// pathmpc/format.hpp (fmt formatters) and pathmpc/sim.hpp (closed-loop simulation) are separate.
/// Data flows one way: path -> frenet -> model -> discretise -> obstacles -> condense -> qp ->
/// controller (one step's stages, in this order: docs/formulation.md §1). Last, aliases.hpp: the
/// double and float names (`MpcControllerd`, `ReferencePathf`, ...).

// Listed in data-flow order, not alphabetically.
// clang-format off
#include <pathmpc/version.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/bicycle.hpp>
#include <pathmpc/path.hpp>
#include <pathmpc/path_csv.hpp>
#include <pathmpc/frenet.hpp>
#include <pathmpc/footprint.hpp>
#include <pathmpc/single_track_model.hpp>
#include <pathmpc/spatial_model.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/obstacles.hpp>
#include <pathmpc/ocp_layout.hpp>
#include <pathmpc/condense.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/controller_settings.hpp>
#include <pathmpc/step_result.hpp>
#include <pathmpc/wheel_estimator.hpp>
#include <pathmpc/accel_estimator.hpp>
#include <pathmpc/lateral_motion_estimator.hpp>
#include <pathmpc/measurement.hpp>
#include <pathmpc/body_corridor.hpp>
#include <pathmpc/longitudinal_planner.hpp>
#include <pathmpc/plan.hpp>
#include <pathmpc/controller.hpp>
#include <pathmpc/aliases.hpp>
// clang-format on
