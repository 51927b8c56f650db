// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/condensed_stages.hpp
/// Forwarding header, kept for one release: the condensing kernel now lives in the condenser's
/// own folder, pathmpc/condense/condensed_stages.hpp (detail/ holds only numerics that know
/// nothing of the optimal control problem). Include that header, or pathmpc/condense.hpp.

#include <pathmpc/condense/condensed_stages.hpp>
