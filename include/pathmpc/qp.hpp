// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file qp.hpp
/// The QP layer: standard form, settings, result, the dense active-set solver and QPS files.

#include <pathmpc/qp/active_set.hpp>
#include <pathmpc/qp/problem.hpp>
#include <pathmpc/qp/qps.hpp>
#include <pathmpc/qp/result.hpp>
#include <pathmpc/qp/settings.hpp>
