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

/// @cond
#define PATHMPC_DETAIL_STR2(x) #x
#define PATHMPC_DETAIL_STR(x) PATHMPC_DETAIL_STR2(x)
/// @endcond

/// Library version as "major.minor.patch", built from the three macros above.
inline constexpr const char* kVersionString =
    PATHMPC_DETAIL_STR(PATHMPC_VERSION_MAJOR) "." PATHMPC_DETAIL_STR(
        PATHMPC_VERSION_MINOR) "." PATHMPC_DETAIL_STR(PATHMPC_VERSION_PATCH);

}  // namespace pathmpc
