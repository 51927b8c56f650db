// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/validate.hpp
/// One way to reject a setting: every settings struct's validate() throws
/// std::invalid_argument("Owner.field: must be RULE, got VALUE"), with VALUE the shortest text
/// that reads back as the value (1e-09, not std::to_string's 0.000000).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace pathmpc {
namespace detail {

/// The shortest "%g" text of v that reads back as v ("0.1", "1e-09", "-2", "inf", "nan").
inline std::string format_number(double v) {
  char text[32];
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

}  // namespace detail
}  // namespace pathmpc
