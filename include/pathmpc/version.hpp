// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file version.hpp
/// The single source of the library version (CMake parses these three lines).

/// Major version: incremented for incompatible API changes.
#define PATHMPC_VERSION_MAJOR 0
/// Minor version: incremented for backward-compatible additions.
#define PATHMPC_VERSION_MINOR 1
/// Patch version: incremented for backward-compatible fixes.
#define PATHMPC_VERSION_PATCH 0

namespace pathmpc {

/// Library version as "major.minor.patch".
inline constexpr const char* kVersionString = "0.1.0";

}  // namespace pathmpc
