// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file settings_table.hpp
/// One description per setting. Every settings struct lists its fields once, in the table that
/// its static `settings_table()` returns, next to its declaration: each row names the field (the
/// C++ member), its unit, its rule (the accepted range, with the limits:: constant a bound comes
/// from) and one line of meaning. The table feeds
/// - the struct's validate(): validate_fields() checks every row's rule (rules that relate two
///   fields are written out next to it, after that call);
/// - the scenario files (tools/scenario.cpp): a field's key is its name plus its unit's suffix
///   (`sample_time_s`, `max_steer_deg`), nested structs are objects, and the accepted ranges are
///   these rules;
/// - the Python binding: the fields and their docstrings (python/src/bind_common.hpp);
/// - the settings tables of docs/scenario-format.md (`pathmpc-sim --describe-settings`, checked
///   against the document by a ctest).
/// Where to add a setting: a member with its default, one row in its struct's table; nothing else.

#include <pathmpc/detail/validate.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

namespace pathmpc {

/// The unit of a setting, in the library's SI units (angles in radians).
enum class Unit {
  none,                ///< dimensionless, a count, a flag or a choice
  metre,               ///< m
  second,              ///< s
  metre_per_second,    ///< m/s
  metre_per_second2,   ///< m/s²
  radian,              ///< rad
  radian_per_second,   ///< rad/s
  sample,              ///< samples (of the sample time)
  stage,               ///< stages of the horizon
  per_metre2,          ///< 1/m² (a cost weight)
  per_radian2,         ///< 1/rad² (a cost weight)
  second2_per_metre2,  ///< s²/m² (a cost weight)
  second4_per_metre2,  ///< s⁴/m² (a cost weight)
  metre_or_radian,     ///< m or rad (a slack of either kind)
  kilogram,            ///< kg
  kilogram_metre2,     ///< kg m²
  newton_per_radian,   ///< N/rad (a cornering stiffness)
};

/// The unit's symbol ("m/s²"; "" for Unit::none).
inline const char* unit_symbol(Unit u) {
  switch (u) {
    case Unit::metre:
      return "m";
    case Unit::second:
      return "s";
    case Unit::metre_per_second:
      return "m/s";
    case Unit::metre_per_second2:
      return "m/s²";
    case Unit::radian:
      return "rad";
    case Unit::radian_per_second:
      return "rad/s";
    case Unit::sample:
      return "samples";
    case Unit::stage:
      return "stages";
    case Unit::per_metre2:
      return "1/m²";
    case Unit::per_radian2:
      return "1/rad²";
    case Unit::second2_per_metre2:
      return "s²/m²";
    case Unit::second4_per_metre2:
      return "s⁴/m²";
    case Unit::metre_or_radian:
      return "m or rad";
    case Unit::kilogram:
      return "kg";
    case Unit::kilogram_metre2:
      return "kg m²";
    case Unit::newton_per_radian:
      return "N/rad";
    case Unit::none:
      break;
  }
  return "";
}

/// The accepted values of a numeric setting: NaN never; +-inf only where `finite` is off (and a
/// bound admits it); an optional lower and upper bound, each closed or open, each written as its
/// number or as a symbol ("pi/2"); the limits:: constant a bound comes from; a note on what
/// special values mean ("0: none").
class Rule {
 public:
  constexpr Rule() = default;

  /// finite and > 0.
  static constexpr Rule positive() { return Rule().finite().above(0); }
  /// finite and >= 0.
  static constexpr Rule non_negative() { return Rule().finite().at_least(0); }
  /// An integer count in [lo, hi] (closed).
  static constexpr Rule count(double lo, double hi) { return Rule().at_least(lo).at_most(hi); }

  /// Only finite values.
  constexpr Rule finite() const {
    Rule r = *this;
    r.finite_ = true;
    return r;
  }
  /// > v.
  constexpr Rule above(double v, const char* symbol = nullptr) const {
    return with_lower(Bound{true, v, true, symbol});
  }
  /// >= v.
  constexpr Rule at_least(double v, const char* symbol = nullptr) const {
    return with_lower(Bound{true, v, false, symbol});
  }
  /// < v.
  constexpr Rule below(double v, const char* symbol = nullptr) const {
    return with_upper(Bound{true, v, true, symbol});
  }
  /// <= v.
  constexpr Rule at_most(double v, const char* symbol = nullptr) const {
    return with_upper(Bound{true, v, false, symbol});
  }
  /// The limits:: constant a bound comes from, written after the rule ("limits::max_horizon").
  constexpr Rule from(const char* source) const {
    Rule r = *this;
    r.source_ = source;
    return r;
  }
  /// What a special value means, written after the rule ("0: none", "inf: none").
  constexpr Rule note(const char* note) const {
    Rule r = *this;
    r.note_ = note;
    return r;
  }

  /// True when the rule has any condition at all (a flag or a choice has none).
  constexpr bool any() const { return finite_ || lower_.present || upper_.present; }
  /// True when +inf is accepted (no finiteness, no upper bound).
  constexpr bool admits_infinity() const { return !finite_ && !upper_.present; }
  /// Whether v is accepted.
  bool admits(double v) const {
    if (std::isnan(v)) return false;
    if (finite_ && !std::isfinite(v)) return false;
    if (lower_.present && !(lower_.strict ? v > lower_.value : v >= lower_.value)) return false;
    if (upper_.present && !(upper_.strict ? v < upper_.value : v <= upper_.value)) return false;
    return true;
  }

  /// The rule in words: "finite and > 0", "in [1, 100] (limits::max_horizon)", "in (0, pi/2)",
  /// "> 0 (inf: none)". With a scale other than 1 (a file that writes the value in other units,
  /// e.g. degrees for radians) the bounds are written as value x scale, to 12 digits.
  std::string text(double scale = 1.0) const {
    std::string t;
    if (lower_.present && upper_.present) {
      t = std::string("in ") + (lower_.strict ? "(" : "[") + bound_text(lower_, scale) + ", " +
          bound_text(upper_, scale) + (upper_.strict ? ")" : "]");
    } else {
      if (finite_) t = "finite";
      const Bound& b = lower_.present ? lower_ : upper_;
      if (b.present) {
        const char* op = lower_.present ? (b.strict ? "> " : ">= ") : (b.strict ? "< " : "<= ");
        t += (t.empty() ? "" : " and ") + std::string(op) + bound_text(b, scale);
      }
      if (t.empty()) t = "any";
    }
    if (source_ || note_) {
      t += " (";
      if (source_) t += source_;
      if (source_ && note_) t += "; ";
      if (note_) t += note_;
      t += ")";
    }
    return t;
  }

 private:
  struct Bound {
    bool present{false};
    double value{0};
    bool strict{false};
    const char* symbol{nullptr};
  };
  constexpr Rule with_lower(Bound b) const {
    Rule r = *this;
    r.lower_ = b;
    return r;
  }
  constexpr Rule with_upper(Bound b) const {
    Rule r = *this;
    r.upper_ = b;
    return r;
  }
  static std::string bound_text(const Bound& b, double scale) {
    if (scale == 1.0) return b.symbol ? std::string(b.symbol) : detail::format_number(b.value);
    return detail::format_rounded(b.value * scale);
  }

  bool finite_{false};
  Bound lower_{}, upper_{};
  const char* source_{nullptr};
  const char* note_{nullptr};
};

/// One row of a settings table: the field `name` (the C++ member `member` of T), its unit, its
/// rule and one line of meaning. Flags, choices and nested structs have no unit and no rule.
template <typename T, typename M>
struct Setting {
  using Owner = T;          ///< the settings struct
  using Member = M;         ///< the field's type
  const char* name;         ///< the C++ member's name (the scenario key without its unit suffix)
  M T::*member;             ///< the member
  Unit unit;                ///< its unit (Unit::none for flags, choices and nested structs)
  Rule rule;                ///< the accepted values
  const char* description;  ///< one line of meaning
};

/// A row with a unit and a rule (a number or a count).
template <typename T, typename M>
constexpr Setting<T, M> setting(const char* name, M T::*member, Unit unit, Rule rule,
                                const char* description) {
  return {name, member, unit, rule, description};
}
/// A row without unit and rule (a flag, a choice, a nested settings struct).
template <typename T, typename M>
constexpr Setting<T, M> setting(const char* name, M T::*member, const char* description) {
  return {name, member, Unit::none, Rule(), description};
}

/// The rows of one settings struct, and its name in messages ("ControllerSettings").
template <typename... Rows>
struct SettingsTable {
  const char* owner;         ///< the struct's name in messages ("ControllerSettings")
  std::tuple<Rows...> rows;  ///< its rows, in declaration order

  /// Calls f(row) for every row, in the table's order (the struct's declaration order).
  template <typename F>
  void for_each(F&& f) const {
    std::apply([&f](const Rows&... r) { (f(r), ...); }, rows);
  }
};

/// The table of `owner` with these rows.
template <typename... Rows>
constexpr SettingsTable<Rows...> make_settings_table(const char* owner, Rows... rows) {
  return {owner, std::tuple<Rows...>(rows...)};
}

/// True for a struct with a settings table (a nested settings struct in a row).
template <typename T, typename = void>
struct has_settings_table : std::false_type {};
template <typename T>
struct has_settings_table<T, std::void_t<decltype(T::settings_table())>> : std::true_type {};

/// The enumerators of a scoped enum that a setting chooses from, for the file format, the docs and
/// the bindings (their names are to_string(value)); specialised next to the enum.
template <typename E>
struct EnumValues;

/// True for an enum with EnumValues (a choice).
template <typename E, typename = void>
struct is_choice : std::false_type {};
template <typename E>
struct is_choice<E, std::void_t<decltype(EnumValues<E>::values)>> : std::true_type {};

namespace detail {

template <typename T>
struct is_optional_setting : std::false_type {};
template <typename T>
struct is_optional_setting<std::optional<T>> : std::true_type {};

/// Throws SettingError naming owner.field unless `value` satisfies the row's rule.
template <typename T, typename M>
void check_value(const char* owner, const Setting<T, M>& row, double value) {
  if (!row.rule.admits(value))
    throw SettingError(owner, row.name, value, row.rule.text(), format_number(value));
}

/// Checks one row of t: its rule for a number or a count, an optional's value when set, a
/// nested settings struct by its own validate().
template <typename T, typename M>
void check_setting(const char* owner, const T& t, const Setting<T, M>& row) {
  const M& v = t.*(row.member);
  if constexpr (has_settings_table<M>::value) {
    v.validate();
  } else if constexpr (is_optional_setting<M>::value) {
    if (v) check_value(owner, row, double(*v));
  } else if constexpr (std::is_arithmetic_v<M> && !std::is_same_v<M, bool> &&
                       !std::is_same_v<M, std::uint64_t>) {
    check_value(owner, row, double(v));
  }
}

}  // namespace detail

/// Checks every row of `table` on t: throws SettingError ("Owner.field: must be RULE, got
/// VALUE") for the first field that breaks its rule, or that a nested struct's validate() throws.
template <typename T, typename Table>
void validate_fields(const T& t, const Table& table) {
  table.for_each([&](const auto& row) { detail::check_setting(table.owner, t, row); });
}

}  // namespace pathmpc
