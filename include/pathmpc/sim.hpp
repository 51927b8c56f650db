// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file sim.hpp
/// Umbrella header of the closed-loop simulation tools (namespace pathmpc::sim): the plant
/// (sim/plant.hpp), the closed-loop runner (sim/closed_loop.hpp) and the run metrics
/// (sim/metrics.hpp).

#include <pathmpc/sim/closed_loop.hpp>
#include <pathmpc/sim/metrics.hpp>
#include <pathmpc/sim/plant.hpp>
