// pathmpc — Model Predictive Control for car-like vehicles. MIT licence.
#pragma once

/// @file python/src/bind_common.hpp
/// What every part of the Python module shares: the scalar (double), the binding of a settings
/// struct whose fields are validated on assignment and on construction, and the declarations of
/// the parts (one .cpp each, so that they compile in parallel).

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <pathmpc/common.hpp>
#include <pathmpc/settings_table.hpp>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace pathmpc {
namespace python {

namespace py = pybind11;
using namespace pybind11::literals;

/// The bindings are for double only: float is for embedded targets, where Python is not.
using Real = double;

/// Makes the enum's constructor refuse what is not one of its enumerators: py::enum_'s own,
/// E(int), cast any integer (Linearisation(7)), which every settings field and argument of type E
/// then took. Call after the last value(); E(v) raises ValueError naming the values.
template <typename E>
void strict_enum(py::enum_<E>& e) {
  std::vector<std::pair<py::int_, E>> valid;
  std::string names;
  for (const auto item : py::reinterpret_borrow<py::dict>(e.attr("__members__"))) {
    const E value = item.second.template cast<E>();
    valid.emplace_back(py::int_(static_cast<long long>(value)), value);
    names += (names.empty() ? "" : ", ") + std::string(py::str(item.first)) + " = " +
             std::string(py::str(valid.back().first));
  }
  const std::string name = py::str(e.attr("__name__"));
  py::delattr(e, "__init__");
  e.def(py::init([valid, name, names](const py::object& v) {
          const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
          if (!i) throw py::error_already_set();
          for (const auto& entry : valid)
            if (i.equal(entry.first)) return entry.second;
          throw py::value_error(std::string(py::repr(v)) + " is not a valid " + name + " (" +
                                names + ")");
        }),
        "value"_a);
}

template <typename T>
struct is_optional : std::false_type {};
template <typename T>
struct is_optional<std::optional<T>> : std::true_type {};

/// How a settings struct is checked: its validate() (the C++ library's own check, so Python accepts
/// exactly what C++ accepts); specialised for structs whose check needs translating.
template <typename T>
struct Validator {
  static void run(const T& t) { t.validate(); }
};

/// Binds a plain settings struct T (aggregate with defaults and validate()) so that
/// - `T(**fields)` sets the given fields, then validates the whole struct once (so fields that
///   are only valid together can be set together), raising ValueError naming the first bad field;
/// - `t.field = value` validates the struct with the new value before it is stored: a rejected
///   value raises ValueError naming the field (from T::validate()) and leaves t unchanged;
/// - nested structs are returned by reference (`settings.weights.e_y = 2` changes settings);
/// - `repr()`, `copy()`, `to_dict()`, `==` cover every field.
template <typename T>
class SettingsClass {
 public:
  using Setter = std::function<void(T&, py::handle)>;

  SettingsClass(py::module_& m, const char* name, const char* doc) : cls_(m, name, doc) {
    python_name() = name;
    cls_.def(py::init([](const py::kwargs& kwargs) { return from_kwargs(kwargs); }),
             "Sets the given fields (keyword arguments) on the defaults, then validates.");
    cls_.def(
        "copy", [](const T& t) { return T(t); }, "An independent copy.");
    cls_.def("__copy__", [](const T& t) { return T(t); });
    cls_.def("__deepcopy__", [](const T& t, const py::dict&) { return T(t); });
    cls_.def("to_dict", &to_dict, "The fields as a dict (nested structs as dicts).");
    cls_.def("__eq__", [](const py::object& a, const py::object& b) {
      return py::isinstance<T>(b) &&
             to_dict(py::cast<const T&>(a)).equal(to_dict(py::cast<const T&>(b)));
    });
    cls_.def("__repr__", [name](const T& t) {
      std::string text = std::string(name) + "(";
      bool first = true;
      for (const auto& [key, value] : to_dict(t)) {
        text += (first ? "" : ", ") + key.template cast<std::string>() + "=" +
                py::repr(value).template cast<std::string>();
        first = false;
      }
      return text + ")";
    });
  }

  /// Adds the field `name` (the C++ member's name) with its documentation.
  template <typename M>
  SettingsClass& field(const char* name, M T::*member, const char* doc) {
    const std::string label = std::string(class_name()) + "." + name;
    setters()[name] = [member, label](T& t, py::handle value) {
      t.*member = convert<M>(value, label);
    };
    names().emplace_back(name);
    auto set = [member, label](T& t, const py::object& value) {
      T trial = t;
      trial.*member = convert<M>(value, label);
      Validator<T>::run(trial);
      t = std::move(trial);
    };
    if constexpr (std::is_class_v<M> && !is_optional<M>::value) {
      cls_.def_property(
          name, [member](T& t) -> M& { return t.*member; }, set,
          py::return_value_policy::reference_internal, doc);
    } else {
      cls_.def_property(
          name, [member](const T& t) { return t.*member; }, set, doc);
    }
    return *this;
  }

  /// Adds every field of T's settings table (settings_table.hpp) under its C++ name, documented
  /// by its row: "[unit] rule: description".
  SettingsClass& fields_from_table() {
    T::settings_table().for_each([this](const auto& row) {
      std::string doc;
      if (*unit_symbol(row.unit)) doc = std::string("[") + unit_symbol(row.unit) + "] ";
      if (row.rule.any()) doc += row.rule.text() + ": ";
      doc += row.description;
      field(row.name, row.member, doc.c_str());
    });
    return *this;
  }

  py::class_<T>& cls() { return cls_; }

 private:
  static std::map<std::string, Setter>& setters() {
    static std::map<std::string, Setter> s;
    return s;
  }
  static std::string& python_name() {
    static std::string n;
    return n;
  }
  static std::vector<std::string>& names() {
    static std::vector<std::string> n;
    return n;
  }

  static const char* class_name() { return python_name().c_str(); }

  /// value as an M; a dict for a nested settings struct is taken as its keyword arguments.
  template <typename M>
  static M convert(py::handle value, const std::string& label) {
    try {
      if constexpr (std::is_base_of_v<py::detail::type_caster_generic,
                                      py::detail::make_caster<M>>) {  // a bound class
        if (py::isinstance<py::dict>(value))
          return py::type::of<M>()(**py::reinterpret_borrow<py::dict>(value)).template cast<M>();
      }
      if constexpr (std::is_integral_v<M> && !std::is_same_v<M, bool>) {
        if (py::isinstance<py::bool_>(value))  // True is an int in Python; not a count here
          throw py::type_error(label + ": expected an integer, got a bool");
      }
      return py::cast<M>(value);
    } catch (const py::cast_error&) {
      throw py::type_error(label + ": cannot take " + std::string(py::repr(value)));
    }
  }

  static T from_kwargs(const py::kwargs& kwargs) {
    T t{};
    for (const auto& [key, value] : kwargs) {
      const std::string k = py::cast<std::string>(key);
      const auto it = setters().find(k);
      if (it == setters().end())
        throw py::type_error(std::string(class_name()) + ": unknown field '" + k + "'");
      it->second(t, value);
    }
    Validator<T>::run(t);
    return t;
  }

  static py::dict to_dict(const T& t) {
    py::dict d;
    py::object self = py::cast(t);  // a copy: the dict never refers into t
    for (const std::string& n : names()) {
      py::object v = self.attr(n.c_str());
      if (py::hasattr(v, "to_dict") && !py::isinstance<py::str>(v)) v = v.attr("to_dict")();
      d[n.c_str()] = v;
    }
    return d;
  }

  py::class_<T> cls_;
};

/// A numpy array of strings from C++ strings (log columns such as the status).
inline py::array string_array(const std::vector<std::string>& values) {
  py::list list;
  for (const std::string& v : values) list.append(v);
  return py::module_::import("numpy").attr("array")(list, py::arg("dtype") = "U");
}

/// A Pose2, or any sequence of three numbers (x, y, yaw); TypeError otherwise.
inline Pose2<Real> pose_from(const py::handle& h) {
  if (py::isinstance<Pose2<Real>>(h)) return h.cast<Pose2<Real>>();
  if (py::isinstance<py::sequence>(h) && !py::isinstance<py::str>(h) && py::len(h) == 3) {
    const py::sequence s = py::reinterpret_borrow<py::sequence>(h);
    try {
      return Pose2<Real>{s[0].cast<Real>(), s[1].cast<Real>(), s[2].cast<Real>()};
    } catch (const py::cast_error&) {
    }
  }
  throw py::type_error("pose: expected a Pose2 or a sequence of three numbers (x, y, yaw), got " +
                       std::string(py::repr(h)));
}

/// Raises ValueError unless every entry is finite (NaN and Inf would be silent garbage in a
/// geometry computation).
template <typename Derived>
void require_finite(const Eigen::MatrixBase<Derived>& m, const char* what) {
  if (!m.allFinite()) throw py::value_error(std::string(what) + ": must be finite (NaN or Inf)");
}

void bind_path(py::module_& m);
void bind_settings(py::module_& m);
void bind_controller(py::module_& m);
void bind_sim(py::module_& m);
void bind_tools(py::module_& m);
void bind_qp(py::module_& m);

}  // namespace python
}  // namespace pathmpc
