// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file detail/validate.hpp
/// One way to reject a setting: every settings struct's validate() throws a SettingError (a
/// std::invalid_argument) "Owner.field: must be RULE, got VALUE", with VALUE the shortest text
/// that reads back as the value (1e-09, not std::to_string's 0.000000). The rules themselves are
/// in each struct's settings table (settings_table.hpp).

#include <pathmpc/limits.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <utility>

namespace pathmpc {

/// A setting out of its range: what() is "owner.field: must be rule, got value"; the parts are
/// kept apart, so that a file format can name its own key for the field (tools/scenario.cpp).
class SettingError : public std::invalid_argument {
 public:
  SettingError(std::string owner, std::string field, double value, std::string rule,
               std::string value_text)
      : std::invalid_argument(owner + "." + field + ": must be " + rule + ", got " + value_text),
        owner_(std::move(owner)),
        field_(std::move(field)),
        rule_(std::move(rule)),
        value_(value) {}
  /// The struct, e.g. "ControllerSettings".
  const std::string& owner() const { return owner_; }
  /// The field, a dotted path for a field of a nested struct ("qp.max_iterations").
  const std::string& field() const { return field_; }
  /// The rule the value breaks, in the field's own unit ("finite and > 0").
  const std::string& rule() const { return rule_; }
  /// The value, in the field's own unit.
  double value() const { return value_; }

 private:
  std::string owner_, field_, rule_;
  double value_;
};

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

/// v to at most 12 significant digits, as format_number() writes them ("90" for
/// 89.99999999999999): for a bound converted to another unit (radians to degrees).
inline std::string format_rounded(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.12g", v);
  return format_number(std::strtod(text, nullptr));
}

/// Throws SettingError "owner.field: must be rule, got value" unless ok.
inline void require(bool ok, const char* owner, const char* field, double value, const char* rule) {
  if (!ok) throw SettingError(owner, field, value, rule, format_number(value));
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
