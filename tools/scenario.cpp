// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
// Strict JSON scenario parser (see scenario.hpp and docs/scenario-format.md).
#include "scenario.hpp"

#include <pathmpc/path_csv.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace pathmpc {
namespace tools {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

std::string join(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

/// The deepest nesting of arrays and objects a scenario may have (the format needs 4: e.g.
/// path.waypoints[i][0]); deeper input is refused while parsing, so that no later recursion
/// (printing, destruction) runs deep.
constexpr int kMaxNesting = 16;

/// A short rendering of a JSON value for messages: strings quoted, long values cut, invalid UTF-8
/// replaced. (Printing recurses: parse_json() bounds the depth first.)
std::string show(const json& v) {
  std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

/// The length of the well-formed UTF-8 sequence that starts at s[i] (RFC 3629: no overlong
/// forms, no surrogates, <= U+10FFFF), 0 when the bytes there are not one.
std::size_t utf8_sequence_length(const std::string& s, std::size_t i) {
  const auto c = static_cast<unsigned char>(s[i]);
  if (c < 0x80) return 1;
  std::size_t len = 0;
  unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    len = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    len = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;
  } else if (c >= 0xF0 && c <= 0xF4) {
    len = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + len > s.size()) return 0;
  for (std::size_t k = 1; k < len; ++k) {
    const auto byte = static_cast<unsigned char>(s[i + k]);
    if (byte < (k == 1 ? lo : 0x80) || byte > (k == 1 ? hi : 0xBF)) return 0;
  }
  return len;
}

bool valid_utf8(const std::string& s) {
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t len = utf8_sequence_length(s, i);
    if (len == 0) return false;
    i += len;
  }
  return true;
}

/// s with every byte that is not part of well-formed UTF-8 replaced by '?'.
std::string replace_invalid_utf8(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t len = utf8_sequence_length(s, i);
    out += len == 0 ? std::string("?") : s.substr(i, len);
    i += len == 0 ? 1 : len;
  }
  return out;
}

std::string checked_string(const json& v, const std::string& key) {
  std::string s = v.get<std::string>();
  if (!valid_utf8(s)) throw ScenarioError(key, fmt::format("is not valid UTF-8: {}", show(v)));
  return s;
}

const char* type_word(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::string:
      return "a string";
    case json::value_t::array:
      return "an array";
    case json::value_t::object:
      return "an object";
    case json::value_t::number_float:
      return "a number";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return "an integer";
    default:
      return "a value";
  }
}

[[noreturn]] void wrong_type(const std::string& key, const char* expected, const json& v) {
  throw ScenarioError(key, fmt::format("expected {}, got {} {}", expected, type_word(v), show(v)));
}

/// A range rule on a double: describes itself for the message.
struct Range {
  enum Kind { any, gt, ge, open_interval, half_open } kind{any};
  double lo{0}, hi{0};
  bool ok(double v) const {
    switch (kind) {
      case any:
        return true;
      case gt:
        return v > lo;
      case ge:
        return v >= lo;
      case open_interval:
        return v > lo && v < hi;
      case half_open:
        return v >= lo && v < hi;
    }
    return false;
  }
  std::string rule() const {
    switch (kind) {
      case gt:
        return fmt::format("> {}", lo);
      case ge:
        return fmt::format(">= {}", lo);
      case open_interval:
        return fmt::format("in ({}, {})", lo, hi);
      case half_open:
        return fmt::format("in [{}, {})", lo, hi);
      default:
        return "finite";
    }
  }
};
Range any() { return {}; }
Range gt(double lo) { return {Range::gt, lo, 0}; }
Range ge(double lo) { return {Range::ge, lo, 0}; }
Range open(double lo, double hi) { return {Range::open_interval, lo, hi}; }

double as_number(const json& v, const std::string& key, Range r = any()) {
  if (!v.is_number()) wrong_type(key, "a number", v);
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw ScenarioError(key, fmt::format("must be finite, got {}", show(v)));
  if (!r.ok(d)) throw ScenarioError(key, fmt::format("must be {}, got {}", r.rule(), show(v)));
  return d;
}

std::int64_t as_integer(const json& v, const std::string& key, std::int64_t lo, std::int64_t hi) {
  if (!v.is_number_integer()) wrong_type(key, "an integer", v);
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(hi))
    throw ScenarioError(key, fmt::format("must be <= {}, got {}", hi, show(v)));
  const std::int64_t i = v.get<std::int64_t>();
  if (i < lo) throw ScenarioError(key, fmt::format("must be >= {}, got {}", lo, i));
  if (i > hi) throw ScenarioError(key, fmt::format("must be <= {}, got {}", hi, i));
  return i;
}

/// The degrees to write for an angle of `rad` radians: a value that radians_from_degrees() turns
/// back into exactly `rad` (so that scenario_to_json() reparses to the same bits), the shortest
/// decimal one where there is one (30, not 30.000000000000004).
double degrees_for_json(double rad) {
  if (!std::isfinite(rad)) return rad;
  const double approx = rad * 180.0 / pi<double>();
  for (int digits = 15; digits <= 17; ++digits) {
    const double d = std::strtod(fmt::format("{:.{}g}", approx, digits).c_str(), nullptr);
    if (radians_from_degrees(d) == rad) return d;
  }
  // The conversion rounds twice; a preimage lies within a few units in the last place.
  double lo = approx, hi = approx;
  for (int k = 0; k < 64; ++k) {
    lo = std::nextafter(lo, -std::numeric_limits<double>::infinity());
    hi = std::nextafter(hi, std::numeric_limits<double>::infinity());
    if (radians_from_degrees(lo) == rad) return lo;
    if (radians_from_degrees(hi) == rad) return hi;
  }
  return approx;
}

/// Reads the members of one JSON object; finish() rejects the keys nobody asked for.
class Object {
 public:
  Object(const json& j, std::string path) : j_(j), path_(std::move(path)) {
    if (!j.is_object())
      wrong_type(path_.empty() ? std::string("(top level)") : path_, "an object", j);
  }

  const std::string& path() const { return path_; }
  std::string key(const char* name) const { return join(path_, name); }
  bool has(const char* name) const { return j_.contains(name); }

  /// The member, or nullptr when absent; marks the name as known.
  const json* get(const char* name) {
    known_.push_back(name);
    const auto it = j_.find(name);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& require(const char* name) {
    const json* v = get(name);
    if (!v) throw ScenarioError(key(name), "required key is missing");
    return *v;
  }

  void number(const char* name, double& out, Range r = any()) {
    if (const json* v = get(name)) out = as_number(*v, key(name), r);
  }
  void optional_number(const char* name, std::optional<double>& out, Range r = any()) {
    if (const json* v = get(name)) out = as_number(*v, key(name), r);
  }
  /// An angle given in degrees (the key's unit, range-checked in degrees), stored in radians.
  void degrees(const char* name, double& radians, Range r = any()) {
    if (const json* v = get(name)) radians = radians_from_degrees(as_number(*v, key(name), r));
  }
  template <typename Int>
  void integer(const char* name, Int& out, std::int64_t lo, std::int64_t hi) {
    if (const json* v = get(name)) out = static_cast<Int>(as_integer(*v, key(name), lo, hi));
  }
  void boolean(const char* name, bool& out) {
    if (const json* v = get(name)) {
      if (!v->is_boolean()) wrong_type(key(name), "a boolean (true or false)", *v);
      out = v->get<bool>();
    }
  }
  void string(const char* name, std::string& out) {
    if (const json* v = get(name)) {
      if (!v->is_string()) wrong_type(key(name), "a string", *v);
      out = checked_string(*v, key(name));
    }
  }

  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (std::find(known_.begin(), known_.end(), it.key()) == known_.end()) {
        std::string list;
        for (const std::string& k : known_) list += (list.empty() ? "" : ", ") + k;
        throw ScenarioError(join(path_, it.key()),
                            fmt::format("unknown key (expected one of: {})", list));
      }
    }
  }

 private:
  const json& j_;
  std::string path_;
  std::vector<std::string> known_;
};

template <typename Enum>
Enum parse_choice(const json& v, const std::string& key, const char* a, Enum ea, const char* b,
                  Enum eb) {
  if (!v.is_string()) wrong_type(key, fmt::format("\"{}\" or \"{}\"", a, b).c_str(), v);
  const std::string s = v.get<std::string>();
  if (s == a) return ea;
  if (s == b) return eb;
  throw ScenarioError(key, fmt::format("must be \"{}\" or \"{}\", got {}", a, b, show(v)));
}

// ---- The library's settings structs, read and written through their tables --------------------
// (include/pathmpc/settings_table.hpp): a field's key is its name plus its unit's suffix, a
// nested struct is an object, and the accepted values are the table's rules; the struct's own
// validate() then checks the rules that relate two fields.

/// A unit as the file writes it: the key's suffix, the symbol, and whether the file gives degrees
/// for the library's radians.
struct FileUnit {
  const char* suffix;
  const char* symbol;
  bool degrees;
};

FileUnit file_unit(Unit u) {
  switch (u) {
    case Unit::metre:
      return {"_m", "m", false};
    case Unit::second:
      return {"_s", "s", false};
    case Unit::metre_per_second:
      return {"_m_s", "m/s", false};
    case Unit::metre_per_second2:
      return {"_m_s2", "m/s²", false};
    case Unit::radian:
      return {"_deg", "deg", true};
    case Unit::radian_per_second:
      return {"_deg_s", "deg/s", true};
    case Unit::kilogram:
      return {"_kg", "kg", false};
    case Unit::kilogram_metre2:
      return {"_kg_m2", "kg m²", false};
    case Unit::newton_per_radian:
      return {"_N_rad", "N/rad", false};
    default:  // counts, samples, stages and weights: no suffix
      return {"", unit_symbol(u), false};
  }
}

/// The factor from the library's unit to the file's (180 / pi for degrees), for messages only:
/// values are converted by radians_from_degrees() and degrees_for_json().
double display_scale(Unit u) { return file_unit(u).degrees ? 180.0 / pi<double>() : 1.0; }

/// The key of a table row: the field's name and its unit's suffix.
template <typename Row>
std::string key_of(const Row& row) {
  return std::string(row.name) + file_unit(row.unit).suffix;
}

/// Fields that a scenario sets through other keys, not as keys of their struct's object: the key
/// that sets them ("" for every other field).
std::string set_elsewhere(const char* owner, const char* field) {
  struct Entry {
    const char* owner;
    const char* field;
    const char* by;
  };
  static constexpr Entry kEntries[] = {{"CorridorSettings", "road_left", "road.left_m"},
                                       {"CorridorSettings", "road_right", "road.right_m"},
                                       {"LongitudinalSettings", "cruise_speed", "speed_m_s"},
                                       {"SimulationSettings", "speed", "speed_m_s"},
                                       {"SimulationSettings", "road_left", "road.left_m"},
                                       {"SimulationSettings", "road_right", "road.right_m"}};
  for (const Entry& e : kEntries)
    if (std::strcmp(e.owner, owner) == 0 && std::strcmp(e.field, field) == 0) return e.by;
  return "";
}

template <typename E>
std::string choice_list() {
  const auto& values = EnumValues<E>::values;
  std::string list;
  for (std::size_t i = 0; i < values.size(); ++i)
    list += fmt::format("{}\"{}\"", i == 0 ? "" : (i + 1 == values.size() ? " or " : ", "),
                        to_string(values[i]));
  return list;
}

/// A number in the row's unit of the file (degrees converted), null for +inf where the rule
/// admits it; checked against the row's rule, named by key.
template <typename Row>
double read_number(const json& v, const std::string& key, const Row& row) {
  const bool degrees = file_unit(row.unit).degrees;
  double value = infinity<double>();
  if (!v.is_null() || !row.rule.admits_infinity()) {
    if (!v.is_number())
      wrong_type(key, row.rule.admits_infinity() ? "a number or null (none)" : "a number", v);
    value = v.get<double>();
    if (!std::isfinite(value))
      throw ScenarioError(key, fmt::format("must be finite, got {}", show(v)));
    if (degrees) value = radians_from_degrees(value);
  }
  if (!row.rule.admits(value))
    throw ScenarioError(
        key, fmt::format("must be {}, got {}", row.rule.text(display_scale(row.unit)), show(v)));
  return value;
}

/// An integer of the field's type, checked against the row's rule.
template <typename Int, typename Row>
Int read_integer(const json& v, const std::string& key, const Row& row) {
  if (!v.is_number_integer()) wrong_type(key, "an integer", v);
  const bool is_unsigned = v.is_number_unsigned();
  const double value = is_unsigned ? double(v.get<std::uint64_t>()) : double(v.get<std::int64_t>());
  if (!row.rule.admits(value))
    throw ScenarioError(key, fmt::format("must be {}, got {}", row.rule.text(), show(v)));
  const bool fits =
      is_unsigned ? v.get<std::uint64_t>() <= std::uint64_t(std::numeric_limits<Int>::max())
                  : v.get<std::int64_t>() >= std::int64_t(std::numeric_limits<Int>::min()) &&
                        v.get<std::int64_t>() <= std::int64_t(std::numeric_limits<Int>::max());
  if (!fits)
    throw ScenarioError(key, fmt::format("must be <= {} (the field's integer type), got {}",
                                         std::numeric_limits<Int>::max(), show(v)));
  return static_cast<Int>(v.get<std::int64_t>());
}

template <typename E>
E read_choice(const json& v, const std::string& key) {
  const std::string list = choice_list<E>();
  if (!v.is_string()) wrong_type(key, list.c_str(), v);
  for (const E e : EnumValues<E>::values)
    if (v.get<std::string>() == to_string(e)) return e;
  throw ScenarioError(key, fmt::format("must be {}, got {}", list, show(v)));
}

template <typename T>
void read_settings(Object o, T& t);

/// The nested settings whose key also takes a boolean, the shorthand for {"enabled": ...}.
template <typename M>
constexpr bool has_enabled_shorthand = std::is_same_v<M, LongitudinalSettings<double>> ||
                                       std::is_same_v<M, DisturbanceSettings<double>>;

/// The keys of those settings in a scenario file.
bool is_shorthand_key(const std::string& key) {
  return key == "controller.longitudinal" || key == "controller.disturbance";
}

/// One field from its key's value.
template <typename Row, typename M>
void read_setting(const json& v, const std::string& key, const Row& row, M& out) {
  if constexpr (has_settings_table<M>::value) {
    if constexpr (has_enabled_shorthand<M>) {
      if (v.is_boolean()) {  // "longitudinal": true, the shorthand for {"enabled": true}
        out.enabled = v.get<bool>();
        return;
      }
      if (!v.is_object())
        wrong_type(key, "a boolean (the shorthand for {\"enabled\": ...}) or an object", v);
    }
    read_settings(Object(v, key), out);
  } else if constexpr (std::is_same_v<M, bool>) {
    if (!v.is_boolean()) wrong_type(key, "a boolean (true or false)", v);
    out = v.get<bool>();
  } else if constexpr (is_choice<M>::value) {
    out = read_choice<M>(v, key);
  } else if constexpr (pathmpc::detail::is_optional_setting<M>::value) {
    out = read_number(v, key, row);
  } else if constexpr (std::is_same_v<M, std::uint64_t>) {
    if (!v.is_number_integer()) wrong_type(key, "an integer", v);
    if (!v.is_number_unsigned())
      throw ScenarioError(key, fmt::format("must be >= 0, got {}", show(v)));
    out = v.get<std::uint64_t>();
  } else if constexpr (std::is_integral_v<M>) {
    out = read_integer<M>(v, key, row);
  } else {
    static_assert(std::is_floating_point_v<M>, "a setting of a type the file format lacks");
    out = static_cast<M>(read_number(v, key, row));
  }
}

/// The key path (relative to T's object) and the unit of T's field `field` ("qp.max_iterations":
/// a field of a nested struct); false when T has no such field.
template <typename T>
bool field_key(const std::string& field, std::string& key, Unit& unit) {
  const std::size_t dot = field.find('.');
  const std::string head = field.substr(0, dot);
  bool found = false;
  T::settings_table().for_each([&](const auto& row) {
    using M = typename std::decay_t<decltype(row)>::Member;
    if (found || head != row.name) return;
    if constexpr (has_settings_table<M>::value) {
      std::string sub;
      if (dot != std::string::npos && field_key<M>(field.substr(dot + 1), sub, unit)) {
        key = head + "." + sub;
        found = true;
      }
    } else if (dot == std::string::npos) {
      key = key_of(row);
      unit = row.unit;
      found = true;
    }
  });
  return found;
}

/// The members of T's object (the object at `o`): every row's key, then T::validate() for the
/// rules between fields, each error named by its key.
template <typename T>
void read_settings(Object o, T& t) {
  const auto table = T::settings_table();
  table.for_each([&](const auto& row) {
    if (!set_elsewhere(table.owner, row.name).empty()) return;
    const std::string name = key_of(row);
    if (const json* v = o.get(name.c_str()))
      read_setting(*v, o.key(name.c_str()), row, t.*(row.member));
  });
  o.finish();
  try {
    t.validate();
  } catch (const SettingError& e) {
    std::string key;
    Unit unit = Unit::none;
    if (e.owner() != table.owner || !field_key<T>(e.field(), key, unit))
      throw ScenarioError(o.path(), e.what());
    const double scale = display_scale(unit);
    const std::string value = scale == 1.0 ? pathmpc::detail::format_number(e.value())
                                           : pathmpc::detail::format_rounded(e.value() * scale);
    throw ScenarioError(o.key(key.c_str()), fmt::format("must be {}, got {}", e.rule(), value));
  }
}

template <typename T>
json settings_json(const T& t, const T* baseline = nullptr);

/// A field's value as the file writes it: degrees for radians (the shortest that reads back to
/// the same radians), null for +inf, the name of a choice, an object for a nested struct.
template <typename Row, typename M>
json setting_json(const Row& row, const M& v) {
  if constexpr (has_settings_table<M>::value) {
    return settings_json(v);
  } else if constexpr (std::is_same_v<M, bool> || std::is_same_v<M, std::uint64_t>) {
    return json(v);
  } else if constexpr (is_choice<M>::value) {
    return json(to_string(v));
  } else if constexpr (pathmpc::detail::is_optional_setting<M>::value) {
    return v ? setting_json(row, *v) : json(nullptr);
  } else if constexpr (std::is_integral_v<M>) {
    return json(std::int64_t(v));
  } else {
    const double d = double(v);
    if (std::isinf(d) && d > 0) return json(nullptr);
    return json(file_unit(row.unit).degrees ? degrees_for_json(d) : d);
  }
}

/// T's object: every field that has a key; with a baseline, only the fields that differ from it
/// (plant.vehicle: what the plant has of its own).
template <typename T>
json settings_json(const T& t, const T* baseline) {
  json j = json::object();
  const auto table = T::settings_table();
  table.for_each([&](const auto& row) {
    using M = typename std::decay_t<decltype(row)>::Member;
    if (!set_elsewhere(table.owner, row.name).empty()) return;
    if constexpr (!has_settings_table<M>::value)
      if (baseline && t.*(row.member) == baseline->*(row.member)) return;
    j[key_of(row)] = setting_json(row, t.*(row.member));
  });
  return j;
}

void parse_path(Object o, PathSpec& p, const std::string& base_dir) {
  const json* wp = o.get("waypoints");
  const json* csv = o.get("csv");
  o.boolean("closed", p.closed);
  const json* scale = o.get("scale");
  if (const json* lim = o.get("speed_limits_m_s")) {
    const std::string key = o.key("speed_limits_m_s");
    if (!lim->is_array()) wrong_type(key, "an array of speeds (m/s) or null", *lim);
    p.speed_limits.clear();
    for (std::size_t i = 0; i < lim->size(); ++i) {
      const json& v = (*lim)[i];
      p.speed_limits.push_back(v.is_null() ? infinity<double>()
                                           : as_number(v, fmt::format("{}[{}]", key, i), gt(0)));
    }
  }
  o.finish();
  if (wp && csv) throw ScenarioError(o.path(), "give either \"waypoints\" or \"csv\", not both");
  if (csv) {
    p.source = PathSpec::Source::csv;
    if (!csv->is_string()) wrong_type(o.key("csv"), "a file name (string)", *csv);
    p.csv = checked_string(*csv, o.key("csv"));
    if (p.csv.empty()) throw ScenarioError(o.key("csv"), "must not be empty");
    fs::path f(p.csv);
    p.csv_path =
        f.is_absolute() ? f.string() : (fs::path(base_dir) / f).lexically_normal().string();
    if (scale) p.scale = as_number(*scale, o.key("scale"), gt(0));
    return;
  }
  if (scale) throw ScenarioError(o.key("scale"), "only allowed together with path.csv");
  if (!wp) return;  // default waypoints
  p.source = PathSpec::Source::waypoints;
  const std::string key = o.key("waypoints");
  if (!wp->is_array()) wrong_type(key, "an array of [x, y] points", *wp);
  if (wp->size() < 2)
    throw ScenarioError(key, fmt::format("needs at least 2 points, got {}", wp->size()));
  p.waypoints.clear();
  for (std::size_t i = 0; i < wp->size(); ++i) {
    const json& pt = (*wp)[i];
    const std::string k = fmt::format("{}[{}]", key, i);
    if (!pt.is_array() || pt.size() != 2) wrong_type(k, "a point [x, y]", pt);
    p.waypoints.push_back({as_number(pt[0], k + "[0]"), as_number(pt[1], k + "[1]")});
  }
}

void parse_road(Object o, RoadSpec& r) {
  o.optional_number("left_m", r.left_m, gt(0));
  o.optional_number("right_m", r.right_m, gt(0));
  o.finish();
}

void parse_start(Object o, StartSpec& s) {
  const bool frenet = o.has("s_m") || o.has("e_y_m") || o.has("e_psi_deg");
  o.number("s_m", s.s_m);
  o.number("e_y_m", s.e_y_m);
  o.number("e_psi_deg", s.e_psi_deg, open(-90, 90));
  o.optional_number("speed_m_s", s.speed_m_s, ge(0));
  const json* pose = o.get("pose");
  o.finish();
  if (!pose) return;
  if (frenet)
    throw ScenarioError(o.path(), "give either s_m / e_y_m / e_psi_deg or pose, not both");
  s.from_pose = true;
  Object p(*pose, o.key("pose"));
  p.number("x_m", s.x_m);
  p.number("y_m", s.y_m);
  p.number("yaw_deg", s.yaw_deg);
  p.finish();
}

void parse_obstacles(const json& a, std::vector<ObstacleSpec>& out) {
  if (!a.is_array()) wrong_type("obstacles", "an array of obstacles", a);
  if (a.size() > std::size_t(limits::max_obstacles))
    throw ScenarioError("obstacles", fmt::format("must have at most {} obstacles, got {}",
                                                 limits::max_obstacles, a.size()));
  out.clear();
  for (std::size_t i = 0; i < a.size(); ++i) {
    Object o(a[i], fmt::format("obstacles[{}]", i));
    ObstacleSpec ob;
    ob.x_m = as_number(o.require("x_m"), o.key("x_m"));
    ob.y_m = as_number(o.require("y_m"), o.key("y_m"));
    o.number("length_m", ob.length_m, ge(0));
    o.number("width_m", ob.width_m, ge(0));
    o.number("yaw_deg", ob.yaw_deg);
    o.number("appear_time_s", ob.appear_time_s, ge(0));
    o.finish();
    out.push_back(ob);
  }
}

/// simulation.*: the run's SimulationSettings but for the speed and the road edges (speed_m_s,
/// road), at the scenario's defaults (SimulationSpec).
sim::SimulationSettings<double> simulation_settings_of(const SimulationSpec& s) {
  sim::SimulationSettings<double> ss;
  ss.distance = s.distance_m;
  ss.max_time = s.max_time_s;
  ss.measure_steering = s.measure_steering;
  ss.measure_motion = s.measure_motion;
  ss.stop_time = s.stop_time_s;
  return ss;
}

void parse_simulation(Object o, SimulationSpec& s) {
  sim::SimulationSettings<double> ss = simulation_settings_of(s);
  read_settings(std::move(o), ss);
  s.distance_m = ss.distance;
  s.max_time_s = ss.max_time;
  s.measure_steering = ss.measure_steering;
  s.measure_motion = ss.measure_motion;
  s.stop_time_s = ss.stop_time;
}

/// Fits the path with the effective road edges as its widths.
void set_speed_limits(Scenario& sc, Index given);

void build_path(Scenario& sc) {
  MatrixX<double> xy;
  VectorX<double> wr, wl;
  std::vector<int> lines;
  const bool csv = sc.path.source == PathSpec::Source::csv;
  if (csv) {
    PathCsvData<double> d;
    try {
      d = read_path_csv_file<double>(sc.path.csv_path, sc.path.scale);
    } catch (const std::exception& e) {
      std::string msg = e.what();
      if (msg.rfind("pathmpc: ", 0) == 0) msg = msg.substr(9);
      throw ScenarioError("path.csv", msg);
    }
    xy = d.xy;
    lines = d.line;
    sc.path_has_track_widths = d.has_widths;
    if (d.has_widths) {
      wr = d.width_right;
      wl = d.width_left;
    }
  } else {
    xy.resize(static_cast<Index>(sc.path.waypoints.size()), 2);
    for (std::size_t i = 0; i < sc.path.waypoints.size(); ++i) {
      xy(Index(i), 0) = sc.path.waypoints[i][0];
      xy(Index(i), 1) = sc.path.waypoints[i][1];
    }
    sc.path_has_track_widths = false;
  }
  const Index n = xy.rows();
  if (!sc.path_has_track_widths) {
    wr.setConstant(n, RoadSpec::kDefaultRoad);
    wl.setConstant(n, RoadSpec::kDefaultRoad);
  }
  if (sc.road.right_m) wr.setConstant(n, *sc.road.right_m);
  if (sc.road.left_m) wl.setConstant(n, *sc.road.left_m);
  try {
    sc.reference_path = ReferencePath<double>(xy, wr, wl, sc.path.closed);
  } catch (const InvalidPathError& e) {
    std::string msg = e.what();
    const std::string prefix = "pathmpc::ReferencePath: ";
    if (msg.rfind(prefix, 0) == 0) msg = msg.substr(prefix.size());
    if (csv) {
      const Index w = e.waypoint();
      if (w >= 0 && w < Index(lines.size()))
        msg = fmt::format("{}:{}: {}", sc.path.csv_path, lines[std::size_t(w)], msg);
      else
        msg = fmt::format("{}: {}", sc.path.csv_path, msg);
      throw ScenarioError("path.csv", msg);
    }
    if (e.waypoint() >= 0)
      throw ScenarioError(fmt::format("path.waypoints[{}]", e.waypoint()), msg);
    throw ScenarioError("path.waypoints", msg);
  }
  set_speed_limits(sc, n);
}

// path.speed_limits_m_s: one per waypoint given (a closed path's repeated last waypoint, which
// the path drops, takes its limit along).
void set_speed_limits(Scenario& sc, Index given) {
  const std::vector<double>& lim = sc.path.speed_limits;
  if (lim.empty()) return;
  if (Index(lim.size()) != given)
    throw ScenarioError(
        "path.speed_limits_m_s",
        fmt::format("needs one limit per waypoint ({}), got {}", given, lim.size()));
  const Index kept = sc.reference_path.num_waypoints();
  VectorX<double> v(kept);
  for (Index i = 0; i < kept; ++i) v(i) = lim[std::size_t(i)];
  sc.reference_path.set_speed_limits(v);
}

void check_consistency(Scenario& sc) {
  const ReferencePath<double>& p = sc.reference_path;
  const double longest = limits::max_run_steps * sc.controller.sample_time;
  if (!(sc.simulation.max_time_s <= longest))
    throw ScenarioError("simulation.max_time_s",
                        fmt::format("must be <= {} x controller.sample_time_s = {} s (at most {} "
                                    "steps), got {}",
                                    std::int64_t(limits::max_run_steps), longest,
                                    std::int64_t(limits::max_run_steps), sc.simulation.max_time_s));
  if (!sc.start.from_pose && !p.closed() && !(sc.start.s_m >= 0 && sc.start.s_m <= p.length()))
    throw ScenarioError("start.s_m", fmt::format("must be in [0, {}] (the path's length), got {}",
                                                 p.length(), sc.start.s_m));
  if (sc.simulation.distance_m == 0 && !p.closed() && !sc.start.from_pose &&
      !(sc.start.s_m < p.length()))
    throw ScenarioError("simulation.distance_m",
                        "0 means \"to the end of the path\", but the start is at its end");
  // The plant's internal step against the sample time (Plant::step() would refuse it).
  try {
    sc.plant.validate_internal_step(sc.controller.sample_time);
  } catch (const SettingError& e) {
    throw ScenarioError(
        "plant.internal_step_s",
        fmt::format("must be {}, got {}", e.rule(), pathmpc::detail::format_number(e.value())));
  }
  // MpcController's own check (its constructor would refuse the settings).
  const double inc = sc.controller.longitudinal.max_accel_increment;
  if (inc > 0 && inc < sc.vehicle.max_decel)
    throw ScenarioError("controller.longitudinal.max_accel_increment_m_s2",
                        fmt::format("must be 0 or >= vehicle.max_decel_m_s2 ({}), got {}",
                                    sc.vehicle.max_decel, inc));
  if (sc.plant.noise_speed > 0 && !sc.controller.longitudinal.enabled)
    throw ScenarioError("plant.noise_speed_m_s",
                        "needs controller.longitudinal.enabled (without longitudinal control the "
                        "speed is constant)");
  if (sc.start.speed_m_s && !sc.controller.longitudinal.enabled)
    throw ScenarioError("start.speed_m_s",
                        "needs controller.longitudinal.enabled (without longitudinal control the "
                        "speed is the constant speed_m_s)");
  // Below min_speed every step() refuses (invalid_input): say so instead of running a car that
  // never steers. With longitudinal control any speed >= 0 works.
  if (!sc.controller.longitudinal.enabled && sc.speed_m_s < sc.controller.min_speed)
    throw ScenarioError("speed_m_s", fmt::format("must be >= controller.min_speed_m_s ({}), got {}",
                                                 sc.controller.min_speed, sc.speed_m_s));
}

/// The settings the tool derives from the scenario (docs/scenario-format.md "Settings the tool
/// derives"), applied to sc.controller and listed in sc.derived. Each is the library's default
/// or more, never less, so that the scenario's road and speed cannot defeat it.
void derive_settings(Scenario& sc) {
  const ControllerSettings<double> lib;
  ControllerSettings<double>& c = sc.controller;
  // The file's values (the library's where it gives none) are the least each can be.
  const double max_distance = c.projection.max_distance;
  const double search_window = c.projection.search_window;
  const Index max_obstacles = c.max_obstacles;
  // The road edges are the path's widths (build_path): a projection must reach across the
  // widest road, or a car still on the road would be "too far from the path".
  const ReferencePath<double>& p = sc.reference_path;
  double widest = 0;
  for (Index i = 0; i <= p.num_segments(); ++i) {
    const double si = p.waypoint_s(i);
    widest = std::max({widest, p.width_left(si), p.width_right(si)});
  }
  c.projection.max_distance = std::max(max_distance, 1.5 * widest);
  // The local search must cover what the car travels between two projections, with room.
  const double travel = sc.speed_m_s * c.sample_time;
  c.projection.search_window = std::max(search_window, 4.0 * travel);
  // Room for every obstacle, so that set_obstacles() does not allocate.
  c.max_obstacles = std::max<Index>(max_obstacles, Index(sc.obstacles.size()));
  sc.derived = {
      {"projection.max_distance", c.projection.max_distance, lib.projection.max_distance,
       fmt::format("max({}, 1.5 x the widest road half-width {} m)", max_distance, widest)},
      {"projection.search_window", c.projection.search_window, lib.projection.search_window,
       fmt::format("max({}, 4 x speed_m_s x sample_time_s = 4 x {} m)", search_window, travel)},
      {"max_obstacles", double(c.max_obstacles), double(lib.max_obstacles),
       fmt::format("max({}, the number of obstacles {})", max_obstacles, sc.obstacles.size()),
       true}};
}

/// Where the parser is in the document, as a key path ("obstacles[1].x_m"), so that errors found
/// while parsing (a duplicate key, a number out of range, too deep a nesting) name their key.
class KeyTracker {
 public:
  /// Follows one parse event; throws ScenarioError for a duplicate key or too deep a nesting.
  void on(json::parse_event_t ev, const json& parsed) {
    using E = json::parse_event_t;
    switch (ev) {
      case E::object_start:
      case E::array_start:
        if (frames_.size() >= std::size_t(kMaxNesting))  // named by the key it starts under
          throw ScenarioError(key_path_without_indices(),
                              fmt::format("nested more than {} levels deep", kMaxNesting));
        frames_.push_back({ev == E::array_start, 0, {}, {}});
        break;
      case E::object_end:
      case E::array_end:
        if (!frames_.empty()) frames_.pop_back();
        next_element();
        break;
      case E::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          throw ScenarioError(path(), "duplicate key (each key may appear only once per object)");
        break;
      }
      case E::value:
        next_element();
        break;
    }
  }

  /// The key path of the value being parsed ("" at the top level).
  std::string path() const { return path_of(frames_.size()); }

 private:
  struct Frame {
    bool array;
    std::size_t index;           // arrays: the element being parsed
    std::string key;             // objects: the member being parsed
    std::set<std::string> keys;  // objects: the members seen
  };

  /// The path without the array indices at its end ("name" for name[0][0][0]).
  std::string key_path_without_indices() const {
    std::size_t n = frames_.size();
    while (n > 0 && frames_[n - 1].array) --n;
    return path_of(n);
  }
  std::string path_of(std::size_t count) const {
    std::string p;
    for (std::size_t i = 0; i < count; ++i) {
      const Frame& f = frames_[i];
      if (f.array)
        p += fmt::format("[{}]", f.index);
      else if (!f.key.empty())
        p += (p.empty() ? "" : ".") + replace_invalid_utf8(f.key);
    }
    return p;
  }
  void next_element() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
  }
  std::vector<Frame> frames_;
};

/// Text that is not JSON (as opposed to JSON with a bad value).
class JsonSyntaxError : public ScenarioError {
 public:
  explicit JsonSyntaxError(const std::string& message) : ScenarioError("", message) {}
};

/// nlohmann's message without its "[json.exception.parse_error.101] " prefix.
std::string json_message(const json::exception& e) {
  std::string what = e.what();
  const auto pos = what.find("] ");
  return pos == std::string::npos ? what : what.substr(pos + 2);
}

/// Parses JSON text, rejecting duplicate keys (nlohmann keeps the last one silently), numbers
/// outside the range of double and nesting deeper than kMaxNesting, each with its key path.
json parse_json(const std::string& text, const std::string& source) {
  KeyTracker tracker;
  const json::parser_callback_t cb = [&](int, json::parse_event_t ev, json& parsed) {
    tracker.on(ev, parsed);
    return true;
  };
  const std::string where = source.empty() ? "<string>" : replace_invalid_utf8(source);
  try {
    return json::parse(text, cb, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    throw JsonSyntaxError(fmt::format("{}: invalid JSON: {}", where, json_message(e)));
  } catch (const json::out_of_range& e) {  // a number beyond the range of double (1e400)
    throw ScenarioError(tracker.path(), fmt::format("number out of range: {}", json_message(e)));
  } catch (const json::exception& e) {
    throw ScenarioError(tracker.path(), fmt::format("invalid JSON: {}", json_message(e)));
  }
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::string cur;
  for (const char c : key) {
    if (c == '.') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  return parts;
}

// ---- Keys of the previous release: accepted, with a warning, until the next one ---------------

/// A key renamed by the release that gave every library setting its C++ name as key; `radians`:
/// the old key gave radians where the new one gives degrees.
struct RenamedKey {
  const char* old_key;
  const char* new_key;
  bool radians;
};

constexpr RenamedKey kRenamedKeys[] = {
    {"controller.max_steer_step_rad", "controller.max_steer_increment_deg", true},
    {"controller.linearization", "controller.linearisation", false},
    {"controller.discretization", "controller.discretisation", false},
    {"controller.max_qp_iterations", "controller.qp.max_iterations", false},
    {"controller.stage_length_m", "controller.longitudinal.stage_length_m", false},
    {"controller.max_accel_step_m_s2", "controller.longitudinal.max_accel_increment_m_s2", false},
    {"controller.weights.slack", "controller.weights.slack_linear", false},
    {"simulation.delay_steps", "plant.delay_steps", false},
    {"simulation.plant_wheelbase_m", "plant.vehicle.wheelbase_m", false},
    {"simulation.plant_steer_time_constant_s", "plant.vehicle.steer_time_constant_s", false},
    {"simulation.plant_accel_time_constant_s", "plant.vehicle.accel_time_constant_s", false},
    {"plant.accel_time_constant_s", "plant.vehicle.accel_time_constant_s", false},
    {"simulation.noise.e_y_m", "plant.noise_lateral_m", false},
    {"simulation.noise.yaw_deg", "plant.noise_yaw_deg", false},
    {"simulation.noise.speed_m_s", "plant.noise_speed_m_s", false},
    {"simulation.noise.seed", "plant.seed", false}};

/// For the key paths that hold a renamed key's value: the key as it was written, so that an error
/// in the value names it.
using MovedKeys = std::map<std::string, std::string>;

void add_warning(std::vector<ScenarioWarning>& warnings, const RenamedKey& r, const char* how) {
  for (const ScenarioWarning& w : warnings)
    if (w.key == r.old_key) return;  // once per key
  warnings.push_back({r.old_key, r.new_key,
                      fmt::format("{}{} is deprecated: it is {}{} now; the old key will be removed "
                                  "in the next release",
                                  how, r.old_key, r.new_key, r.radians ? " (in degrees)" : "")});
}

/// The value at a dotted key path, nullptr when absent.
json* find_key(json& doc, const std::string& key) {
  json* node = &doc;
  for (const std::string& part : split_key(key)) {
    if (!node->is_object()) return nullptr;
    const auto it = node->find(part);
    if (it == node->end()) return nullptr;
    node = &*it;
  }
  return node;
}

void erase_key(json& doc, const std::string& key) {
  const std::size_t dot = key.rfind('.');
  json* parent = dot == std::string::npos ? &doc : find_key(doc, key.substr(0, dot));
  if (parent && parent->is_object()) parent->erase(key.substr(dot + 1));
}

/// The object under which `key`'s last component goes, made where missing; the boolean form of
/// controller.longitudinal becomes its object form {"enabled": ...}.
json& parent_object(json& doc, const std::string& key) {
  json* node = &doc;
  const std::vector<std::string> parts = split_key(key);
  std::string at;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    at = join(at, parts[i]);
    if (!node->contains(parts[i])) (*node)[parts[i]] = json::object();
    json& next = (*node)[parts[i]];
    if (next.is_boolean() && is_shorthand_key(at)) next = json{{"enabled", next.get<bool>()}};
    if (!next.is_object()) wrong_type(at, "an object", next);
    node = &next;
  }
  return *node;
}

/// An old key's radians as its new key's degrees (the same radians again once read), checked
/// against the setting's rule first, so that a bad value is reported as it was given.
json degrees_of_radians(const json& v, const std::string& old_key) {
  if (!v.is_number()) return v;  // the type error is reported at the (old) key
  Rule rule;
  ControllerSettings<double>::settings_table().for_each([&](const auto& row) {
    if (std::string(row.name) == "max_steer_increment") rule = row.rule;
  });
  const double rad = v.get<double>();
  if (!rule.admits(rad))
    throw ScenarioError(old_key, fmt::format("must be {}, got {}", rule.text(), show(v)));
  return degrees_for_json(rad);
}

/// Moves every renamed key of the document to its new key, with a warning.
void move_renamed_keys(json& doc, std::vector<ScenarioWarning>& warnings, MovedKeys& moved) {
  if (!doc.is_object()) return;
  for (const RenamedKey& r : kRenamedKeys) {
    const json* old_value = find_key(doc, r.old_key);
    if (!old_value) continue;
    if (find_key(doc, r.new_key))
      throw ScenarioError(r.old_key, fmt::format("is the old name of {}, which is given too: give "
                                                 "{} only",
                                                 r.new_key, r.new_key));
    json value = r.radians ? degrees_of_radians(*old_value, r.old_key) : *old_value;
    erase_key(doc, r.old_key);
    parent_object(doc, r.new_key)[split_key(r.new_key).back()] = std::move(value);
    moved[r.new_key] = r.old_key;
    add_warning(warnings, r, "");
  }
  // simulation.noise held renamed keys only.
  if (json* noise = find_key(doc, "simulation.noise")) {
    if (noise->is_object() && !noise->empty())
      throw ScenarioError(
          "simulation.noise." + replace_invalid_utf8(noise->begin().key()),
          "unknown key (simulation.noise is deprecated: its keys e_y_m, yaw_deg, speed_m_s and "
          "seed are plant.noise_lateral_m, plant.noise_yaw_deg, plant.noise_speed_m_s and "
          "plant.seed)");
    if (!noise->is_object()) wrong_type("simulation.noise", "an object", *noise);
    erase_key(doc, "simulation.noise");
  }
}

/// e, named by the key as written where its value came from a renamed key.
ScenarioError as_written(const ScenarioError& e, const MovedKeys& moved) {
  const std::string& k = e.key();
  for (const auto& [now, old] : moved)
    if (k == now || (k.size() > now.size() && k.compare(0, now.size(), now) == 0 &&
                     (k[now.size()] == '.' || k[now.size()] == '[')))
      return ScenarioError(old + k.substr(now.size()), e.message());
  return e;
}

void apply_override(json& doc, const std::string& assignment,
                    std::vector<ScenarioWarning>& warnings, MovedKeys& moved) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ScenarioError("", fmt::format("--set {}: expected KEY=VALUE", assignment));
  std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  if (!valid_utf8(key))
    throw ScenarioError(replace_invalid_utf8(key), "--set: the key is not valid UTF-8");
  json value;
  try {
    value = parse_json(text, "");
  } catch (const JsonSyntaxError&) {
    // A bare word that is not JSON is a string (nlohmann could not print invalid UTF-8).
    if (!valid_utf8(text)) throw ScenarioError(key, "--set: the value is not valid UTF-8");
    value = text;
  } catch (const ScenarioError& e) {  // a number out of range, too deep a nesting: this key's
    const std::string inner = e.key().empty() || e.key()[0] == '[' ? e.key() : "." + e.key();
    throw ScenarioError(key + inner, e.message());
  }
  for (const RenamedKey& r : kRenamedKeys) {
    if (key != r.old_key) continue;
    add_warning(warnings, r, "--set ");
    if (r.radians) value = degrees_of_radians(value, key);
    moved[r.new_key] = key;
    key = r.new_key;
    break;
  }
  // The value replaces the key's old name too (a file that has it, --set with the new name).
  for (const RenamedKey& r : kRenamedKeys)
    if (key == r.new_key) erase_key(doc, r.old_key);
  json* node = &doc;
  const std::vector<std::string> parts = split_key(key);
  std::string at;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) throw ScenarioError(key, "--set: empty component in the key");
    if (node->is_boolean() && is_shorthand_key(at))  // the shorthand's object form
      *node = json{{"enabled", node->get<bool>()}};
    if (!node->is_object())
      throw ScenarioError(key, "--set: cannot set a member of a value that is not an object");
    at = join(at, parts[i]);
    if (i + 1 == parts.size()) {
      (*node)[parts[i]] = value;
    } else {
      if (!node->contains(parts[i])) (*node)[parts[i]] = json::object();
      node = &(*node)[parts[i]];
    }
  }
}

Scenario parse_sections(const json& j, const std::string& base_dir, const std::string& source) {
  Scenario sc;
  sc.file = source;
  // A file name is bytes, a scenario name is text (it is written into summary.json).
  sc.name = source.empty() ? std::string("scenario")
                           : replace_invalid_utf8(fs::path(source).stem().string());
  Object top(j, "");
  top.string("name", sc.name);
  if (const json* v = top.get("vehicle")) read_settings(Object(*v, "vehicle"), sc.vehicle);
  if (const json* v = top.get("path")) parse_path(Object(*v, "path"), sc.path, base_dir);
  if (const json* v = top.get("road")) parse_road(Object(*v, "road"), sc.road);
  if (const json* v = top.get("start")) parse_start(Object(*v, "start"), sc.start);
  top.number("speed_m_s", sc.speed_m_s, gt(0));
  if (const json* v = top.get("obstacles")) parse_obstacles(*v, sc.obstacles);
  if (const json* v = top.get("controller")) read_settings(Object(*v, "controller"), sc.controller);
  if (const json* v = top.get("simulation"))
    parse_simulation(Object(*v, "simulation"), sc.simulation);
  // The plant is the controller's vehicle but for what plant.vehicle gives (model mismatch).
  sc.plant.vehicle = sc.vehicle;
  if (const json* v = top.get("plant")) read_settings(Object(*v, "plant"), sc.plant);
  top.finish();
  sc.controller.longitudinal.cruise_speed = sc.speed_m_s;
  build_path(sc);
  check_consistency(sc);
  derive_settings(sc);
  return sc;
}

/// The scenario of a document whose renamed keys `moved` already holds (the --set overrides'),
/// with those warnings.
Scenario parse_document(json j, const std::string& base_dir, const std::string& source,
                        std::vector<ScenarioWarning> warnings = {}, MovedKeys moved = {}) {
  try {
    move_renamed_keys(j, warnings, moved);
    Scenario sc = parse_sections(j, base_dir, source);
    sc.warnings = std::move(warnings);
    return sc;
  } catch (const ScenarioError& e) {
    throw as_written(e, moved);
  }
}

}  // namespace

double radians_from_degrees(double degrees) { return degrees * pi<double>() / 180.0; }

std::string safe_file_name(const std::string& name) {
  std::string out;
  for (const char c : name) {
    const bool keep = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ||
                      c == '.' || c == '+' || c == '=' || c == ',';
    out += keep && static_cast<unsigned char>(c) < 0x80 ? c : '_';
  }
  if (out.empty() || out[0] == '.') out.insert(out.begin(), '_');  // never "", "." or ".."
  return out.size() > 100 ? out.substr(0, 100) : out;
}

double Scenario::run_distance(double start_s) const {
  if (simulation.distance_m > 0) return simulation.distance_m;
  if (reference_path.closed()) return reference_path.length();
  return std::max(0.0, reference_path.length() - start_s);
}

Scenario parse_scenario(const std::string& json_text, const std::string& base_dir,
                        const std::string& source) {
  return parse_document(parse_json(json_text, source), base_dir, source);
}

Scenario load_scenario(const std::string& file, const std::vector<std::string>& overrides) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError("", fmt::format("cannot open scenario file '{}'", file));
  std::string text;
  try {  // at most limits::max_file_bytes: /dev/zero or a pipe stops there
    text = pathmpc::detail::read_bounded(in, fmt::format("scenario file '{}'", file));
  } catch (const std::runtime_error& e) {
    throw ScenarioError("", e.what());
  }
  json doc = parse_json(text, file);
  std::vector<ScenarioWarning> warnings;
  MovedKeys moved;
  try {
    move_renamed_keys(doc, warnings, moved);  // the file's, before --set replaces any
    for (const std::string& o : overrides) apply_override(doc, o, warnings, moved);
  } catch (const ScenarioError& e) {
    throw as_written(e, moved);
  }
  std::string base = fs::path(file).parent_path().string();
  if (base.empty()) base = ".";
  return parse_document(std::move(doc), base, file, std::move(warnings), std::move(moved));
}

namespace {

json path_json(const PathSpec& p) {
  json j;
  if (p.source == PathSpec::Source::csv) {
    j = {{"csv", p.csv_path}, {"closed", p.closed}, {"scale", p.scale}};
  } else {
    json pts = json::array();
    for (const auto& pt : p.waypoints) pts.push_back({pt[0], pt[1]});
    j = {{"waypoints", pts}, {"closed", p.closed}};
  }
  if (!p.speed_limits.empty()) {
    json lim = json::array();
    for (const double v : p.speed_limits) lim.push_back(std::isfinite(v) ? json(v) : json(nullptr));
    j["speed_limits_m_s"] = lim;
  }
  return j;
}

json start_json(const StartSpec& s) {
  if (s.from_pose) {
    json j = {{"pose", {{"x_m", s.x_m}, {"y_m", s.y_m}, {"yaw_deg", s.yaw_deg}}}};
    if (s.speed_m_s) j["speed_m_s"] = *s.speed_m_s;
    return j;
  }
  json j = {{"s_m", s.s_m}, {"e_y_m", s.e_y_m}, {"e_psi_deg", s.e_psi_deg}};
  if (s.speed_m_s) j["speed_m_s"] = *s.speed_m_s;
  return j;
}

/// plant.*: the plant's settings, its vehicle as what differs from the `vehicle` section.
json plant_json(const Scenario& sc) {
  json j = settings_json(sc.plant);
  j["vehicle"] = settings_json(sc.plant.vehicle, &sc.vehicle);
  if (j["vehicle"].empty()) j.erase("vehicle");
  return j;
}

}  // namespace

std::string scenario_to_json(const Scenario& sc, int indent) {
  json j;
  j["name"] = sc.name;
  j["vehicle"] = settings_json(sc.vehicle);
  j["path"] = path_json(sc.path);
  j["road"] = json::object();
  if (sc.road.left_m) j["road"]["left_m"] = *sc.road.left_m;
  if (sc.road.right_m) j["road"]["right_m"] = *sc.road.right_m;
  j["start"] = start_json(sc.start);
  j["speed_m_s"] = sc.speed_m_s;
  j["obstacles"] = json::array();
  for (const ObstacleSpec& o : sc.obstacles) {
    j["obstacles"].push_back({{"x_m", o.x_m},
                              {"y_m", o.y_m},
                              {"length_m", o.length_m},
                              {"width_m", o.width_m},
                              {"yaw_deg", o.yaw_deg}});
    if (o.appear_time_s > 0) j["obstacles"].back()["appear_time_s"] = o.appear_time_s;
  }
  j["controller"] = settings_json(sc.controller);
  j["simulation"] = settings_json(simulation_settings_of(sc.simulation));
  j["plant"] = plant_json(sc);
  return j.dump(indent, ' ', false, json::error_handler_t::replace);
}

namespace {

// ---- The reference tables of docs/scenario-format.md, from the settings tables ----------------

/// What a row means in a scenario file beyond the library's description.
const char* scenario_note(const char* owner, const char* field) {
  struct Entry {
    const char* owner;
    const char* field;
    const char* note;
  };
  static constexpr Entry kEntries[] = {
      {"ControllerSettings", "sample_time", "; also the simulation's step"},
      {"ControllerSettings", "delay_steps", "; the plant's own delay is `plant.delay_steps`"},
      {"ControllerSettings", "min_speed",
       "; without longitudinal control `speed_m_s` must be at least this, else the file is "
       "refused"},
      {"ControllerSettings", "max_obstacles",
       "; the tool raises it to the number of obstacles (see \"Settings the tool derives\")"},
      {"ControllerSettings", "longitudinal",
       "; `true` and `false` are the shorthand for `{\"enabled\": true}` and `{\"enabled\": "
       "false}`"},
      {"ControllerSettings", "disturbance",
       "; `true` and `false` are the shorthand for `{\"enabled\": true}` and `{\"enabled\": "
       "false}`"},
      {"ProjectionSettings", "max_distance",
       "; the tool raises it to 1.5 x the widest road half-width (see \"Settings the tool "
       "derives\")"},
      {"ProjectionSettings", "search_window",
       "; the tool raises it to 4 `speed_m_s` `sample_time_s` (see \"Settings the tool "
       "derives\")"},
      {"LongitudinalSettings", "max_accel_increment",
       "; 0 or >= `vehicle.max_decel_m_s2` (the controller refuses less)"},
      {"PlantSettings", "vehicle",
       "; an object with the keys of `vehicle`: each one given is the plant's own (model "
       "mismatch), the others are the `vehicle` section's"}};
  for (const Entry& e : kEntries)
    if (std::strcmp(e.owner, owner) == 0 && std::strcmp(e.field, field) == 0) return e.note;
  return "";
}

/// text with '|' escaped for a Markdown table cell.
std::string cell(const std::string& text) {
  std::string out;
  for (const char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

/// The columns type, unit, default and rule of one row, with the default `v`.
template <typename Row, typename M>
std::array<std::string, 4> describe_value(const Row& row, const M& v) {
  const FileUnit u = file_unit(row.unit);
  if constexpr (has_settings_table<M>::value) {
    return {has_enabled_shorthand<M> ? "object or boolean" : "object", "", "", ""};
  } else if constexpr (std::is_same_v<M, bool>) {
    return {"boolean", "", v ? "true" : "false", ""};
  } else if constexpr (is_choice<M>::value) {
    return {"string", "", fmt::format("`\"{}\"`", to_string(v)), choice_list<M>()};
  } else if constexpr (pathmpc::detail::is_optional_setting<M>::value) {
    return {"number", u.symbol, v ? fmt::format("{}", *v) : std::string("unset"), row.rule.text()};
  } else if constexpr (std::is_same_v<M, std::uint64_t>) {
    return {"integer", "", fmt::format("{}", v), ">= 0 (64-bit)"};
  } else if constexpr (std::is_integral_v<M>) {
    return {"integer", u.symbol, fmt::format("{}", v), row.rule.text()};
  } else {
    const double d = double(v);
    const std::string shown = std::isinf(d) && d > 0 ? std::string("null (none)")
                              : u.degrees            ? fmt::format("{}", degrees_for_json(d))
                                                     : fmt::format("{}", d);
    return {row.rule.admits_infinity() ? "number or null" : "number", u.symbol, shown,
            row.rule.text(display_scale(row.unit))};
  }
}

template <typename T>
void describe_settings(std::string& out, const std::string& path, const T& defaults) {
  const auto table = T::settings_table();
  out += fmt::format(
      "<!-- BEGIN settings {} (generated from {}::settings_table() by pathmpc-sim "
      "--describe-settings; do not edit) -->\n",
      path, table.owner);
  out += "| key | field | type | unit | default | rule | meaning |\n";
  out += "|---|---|---|---|---|---|---|\n";
  std::string elsewhere;
  std::vector<std::function<void()>> nested;
  table.for_each([&](const auto& row) {
    using M = typename std::decay_t<decltype(row)>::Member;
    const std::string by = set_elsewhere(table.owner, row.name);
    if (!by.empty()) {
      elsewhere += fmt::format("{}`{}` (by `{}`)", elsewhere.empty() ? "" : ", ", row.name, by);
      return;
    }
    const M& v = defaults.*(row.member);
    std::array<std::string, 4> c = describe_value(row, v);
    std::string meaning = std::string(row.description) + scenario_note(table.owner, row.name);
    if constexpr (has_settings_table<M>::value) {
      if constexpr (std::is_same_v<M, VehicleParameters<double>>) {
        c[2] = "the `vehicle` section's";
      } else {
        const std::string sub = path + "." + row.name;
        c[2] = fmt::format("see `{}`", sub);
        nested.push_back([&out, sub, &v] { describe_settings(out, sub, v); });
      }
    }
    out += fmt::format("| `{}` | `{}` | {} | {} | {} | {} | {} |\n", key_of(row), row.name, c[0],
                       c[1], cell(c[2]), cell(c[3]), cell(meaning));
  });
  if (!elsewhere.empty())
    out += fmt::format("\nNot keys here, set through other keys: {}.\n", elsewhere);
  out += fmt::format("<!-- END settings {} -->\n", path);
  for (const auto& f : nested) {
    out += "\n";
    f();
  }
}

}  // namespace

std::string settings_reference_markdown() {
  std::string out;
  describe_settings(out, "vehicle", VehicleParameters<double>{});
  out += "\n";
  const ControllerSettings<double> controller;
  describe_settings(out, "controller", controller);
  out += "\n";
  describe_settings(out, "simulation", simulation_settings_of(SimulationSpec{}));
  out += "\n";
  describe_settings(out, "plant", sim::PlantSettings<double>{});
  return out;
}

}  // namespace tools
}  // namespace pathmpc
