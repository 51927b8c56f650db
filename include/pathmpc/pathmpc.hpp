// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file pathmpc.hpp
/// Umbrella header: includes every public pathmpc header.

#include <pathmpc/bicycle.hpp>
#include <pathmpc/common.hpp>
#include <pathmpc/discretise.hpp>
#include <pathmpc/spatial_model.hpp>
#include <pathmpc/version.hpp>
