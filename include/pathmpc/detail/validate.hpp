// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/validate.hpp
/// One way to reject a setting: every settings struct's validate() throws
/// std::invalid_argument("Owner.field: must be RULE, got VALUE"), with VALUE the shortest text
/// that reads back as the value (1e-09, not std::to_string's 0.000000).

#include <pathmpc/limits.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace pathmpc {
namespace detail {

/// The shortest "%g" text of v that reads back as v ("0.1", "1e-09", "-2", "inf", "nan"); an
/// integer below 1e15 in magnitude in full ("200", "1000000", not "2e+02").
inline std::string format_number(double v) {
  char text[32];
  if (v == std::trunc(v) && std::abs(v) < 1e15) {
    std::snprintf(text, sizeof text, "%.0f", v);
    return text;
  }
  for (int digits = 1; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, "%.*g", digits, v);
    if (std::strtod(text, nullptr) == v) break;
  }
  return text;
}

/// Throws std::invalid_argument "owner.field: must be rule, got value" unless ok.
inline void require(bool ok, const char* owner, const char* field, double value, const char* rule) {
  if (!ok)
    throw std::invalid_argument(std::string(owner) + "." + field + ": must be " + rule + ", got " +
                                format_number(value));
}

/// require() with the rule "finite and > 0".
inline void require_positive(const char* owner, const char* field, double value) {
  require(std::isfinite(value) && value > 0, owner, field, value, "finite and > 0");
}

/// require() with the rule "finite and >= 0".
inline void require_non_negative(const char* owner, const char* field, double value) {
  require(std::isfinite(value) && value >= 0, owner, field, value, "finite and >= 0");
}

/// require() with the rule "<= max" (the upper bounds of limits.hpp).
inline void require_at_most(const char* owner, const char* field, double value, double max) {
  if (!(value <= max)) require(false, owner, field, value, ("<= " + format_number(max)).c_str());
}

}  // namespace detail
}  // namespace pathmpc
